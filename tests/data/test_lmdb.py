"""LMDB environments shared by their readers: one per release files per process, closed with the
last reader, never inherited open by a forked child (py-lmdb refuses a second environment on the
same files while one is open in the process)."""

import gc
import multiprocessing
import os

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from equipose.data import LmdbReader, ModelNet10SO3, close_lmdb_environments, open_lmdb_environments

from .test_modelnet import release  # noqa: F401 — the fixture: a release in the real LMDB layout


@pytest.fixture(autouse=True)
def _no_environment_left():
    close_lmdb_environments()  # whatever an earlier test of this worker left open
    yield
    gc.collect()


def test_two_datasets_on_one_release_share_one_environment_closed_with_the_last(release):  # noqa: F811
    root, _, _ = release
    a = ModelNet10SO3(str(root), "train", source="lmdb")
    b = ModelNet10SO3(str(root), "train", source="lmdb")
    first = a[0]["img"]
    assert torch.equal(b[0]["img"], first)
    assert open_lmdb_environments() == 1  # one environment for the two readers
    del a
    gc.collect()
    assert open_lmdb_environments() == 1  # b still reads it
    assert torch.equal(b[1]["img"], ModelNet10SO3(str(root), "train", source="lmdb")[1]["img"])
    del b
    gc.collect()
    assert open_lmdb_environments() == 0  # never kept for the life of the process


def test_a_second_path_to_the_same_files_shares_the_environment(release, tmp_path_factory):  # noqa: F811
    root, _, _ = release
    link = tmp_path_factory.mktemp("link") / "release"
    os.symlink(root, link)
    a = ModelNet10SO3(str(root), "train", source="lmdb")
    b = ModelNet10SO3(str(link), "train", source="lmdb")
    assert torch.equal(a[2]["img"], b[2]["img"])
    assert open_lmdb_environments() == 1


@pytest.mark.parametrize("workers", [1, 2])
def test_forked_workers_read_a_release_the_parent_holds_open(release, workers):  # noqa: F811
    """No explicit close before the workers start: each child drops what it inherits."""
    root, _, _ = release
    ds = ModelNet10SO3(str(root), "train", source="lmdb")
    expected = torch.stack([ds[i]["img"] for i in range(len(ds))])  # the parent's environment is open
    assert open_lmdb_environments() == 1
    fork = multiprocessing.get_context("fork")
    loader = DataLoader(ds, batch_size=4, num_workers=workers, multiprocessing_context=fork)
    assert torch.equal(torch.cat([b["img"] for b in loader]), expected)
    assert torch.equal(ds[0]["img"], expected[0])  # the parent's own environment is untouched
    assert open_lmdb_environments() == 1


def test_a_child_forked_by_hand_reads_the_release(release):  # noqa: F811
    root, _, _ = release
    reader = LmdbReader(os.path.join(root, "train_100V.Rawjpg.lmdb"))
    key = sorted(reader.keys())[0]
    value = reader.get(key)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: the inherited environment is dropped, a new one opened
        try:
            other = ModelNet10SO3(str(root), "train", source="lmdb")
            ok = reader.get(key) == value and other.image(0) is not None
            os.write(w, b"1" if ok else b"0")
        except BaseException as e:  # noqa: BLE001 — reported to the parent
            os.write(w, repr(e).encode()[:200])
        finally:
            os._exit(0)
    os.close(w)
    os.waitpid(pid, 0)
    answer = os.read(r, 256)
    os.close(r)
    assert answer == b"1", answer
    assert reader.get(key) == value


def test_a_spawned_worker_gets_a_reader_of_its_own(release):  # noqa: F811
    root, _, _ = release
    ds = ModelNet10SO3(str(root), "train", source="lmdb")
    expected = ds[3]["img"]
    loader = DataLoader(torch.utils.data.Subset(ds, [3]), batch_size=1, num_workers=1,
                        multiprocessing_context=multiprocessing.get_context("spawn"))
    assert torch.equal(next(iter(loader))["img"][0], expected)


def test_a_reader_closed_lets_go_and_reopens_on_its_next_read(release):  # noqa: F811
    root, _, _ = release
    reader = LmdbReader(os.path.join(root, "train_100V.Rawjpg.lmdb"))
    key = sorted(reader.keys())[0]
    assert open_lmdb_environments() == 1
    reader.close()
    assert open_lmdb_environments() == 0
    assert reader.get(key)
    close_lmdb_environments()  # closed under the reader: it reopens
    assert np.frombuffer(reader.get(key), np.uint8).size > 0
    assert open_lmdb_environments() == 1
