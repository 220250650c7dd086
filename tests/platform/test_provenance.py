"""What a run records about its environment and its data (equipose.platform.provenance)."""

import hashlib
import os
import platform

import e3nn
import lightning
import numpy as np
import torch

from equipose.platform.provenance import ENVIRONMENT_KEYS, code_version, data_fingerprint, environment


def test_the_environment_names_the_versions_threads_and_simd_level():
    env = environment()
    assert tuple(env) == ENVIRONMENT_KEYS  # stable key names, in metrics.json["environment"]
    assert (env["torch"], env["numpy"], env["lightning"], env["e3nn"]) == (
        torch.__version__, np.__version__, lightning.__version__, e3nn.__version__)
    assert env["python"] == platform.python_version() and env["machine"] == platform.machine()
    torch.set_num_threads(1)
    try:
        assert environment()["torch_threads"] == 1  # read when recorded, not once
    finally:
        torch.set_num_threads(env["torch_threads"])
    # the SIMD level numpy dispatches to: one of its dispatch targets that the CPU has, or its baseline
    from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__

    enabled = [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]
    assert env["numpy_simd"] == (enabled[-1] if enabled else __cpu_baseline__[-1])
    assert env["numpy_simd_baseline"] == list(__cpu_baseline__)
    assert env["cpu"] and env["npy_disable_cpu_features"] == os.environ.get("NPY_DISABLE_CPU_FEATURES")


def test_a_capped_dispatch_is_recorded_as_what_torch_runs_and_the_variables_that_set_it():
    import json
    import subprocess
    import sys

    code = "import json; from equipose.platform.provenance import environment; print(json.dumps(environment()))"
    variables = {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41"}
    env = {k: v for k, v in os.environ.items() if k not in ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_ENABLE_INSTRUCTIONS")}
    out = subprocess.run([sys.executable, "-c", code], env={**env, **variables}, capture_output=True, text=True, check=True)
    recorded = json.loads(out.stdout)
    assert recorded["torch_cpu_capability"] == "DEFAULT"  # torch's kernels at their baseline, as on a CPU without AVX
    assert recorded["dispatch_variables"] == variables
    from equipose.platform.provenance import DISPATCH_VARIABLES

    assert environment()["dispatch_variables"] == {k: os.environ[k] for k in DISPATCH_VARIABLES if os.environ.get(k)}


def test_the_code_version_is_read_when_recorded():
    version = code_version()
    assert set(version) == {"git_commit", "git_dirty"}
    assert version["git_commit"] is None or len(version["git_commit"]) == 40


def test_a_checkout_is_dirty_for_its_code_not_for_its_runs_or_data_folders(tmp_path):
    import subprocess

    from equipose.platform.provenance import git_dirty

    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)

    for name in ("code.py", "runs/README.md", "data/README.md"):
        _write(tmp_path / name, b"x")
    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "c")
    sub = tmp_path / "runs"
    assert git_dirty(str(tmp_path)) is False
    (tmp_path / "runs" / "README.md").unlink()  # runs/ replaced by a link to another checkout's
    (tmp_path / "data" / "README.md").write_bytes(b"y")
    assert git_dirty(str(tmp_path)) is False and git_dirty(str(sub)) is False
    (tmp_path / "code.py").write_bytes(b"changed")
    assert git_dirty(str(sub)) is True  # from any folder of the checkout


def _write(path, data: bytes):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)


def test_the_data_fingerprint_follows_labels_and_files_not_locks_or_caches(tmp_path):
    root = tmp_path / "set"
    _write(root / "render.json", b'{"seed": 0}')
    _write(root / "test" / "rotations.npz", b"labels")
    _write(root / "test" / "images" / "a.png", b"\x89PNG one")
    _write(root / "test.lmdb" / "data.mdb", b"records")
    first = data_fingerprint(str(root))
    assert len(first) == 16 and data_fingerprint(str(root)) == first
    # what a reader or a prepare step writes does not change it
    _write(root / "test.lmdb" / "lock.mdb", b"reader table")
    _write(root / "cache" / "test" / "images.npy", b"copy of the lmdb")
    _write(root / ".lock", b"1234")
    assert data_fingerprint(str(root)) == first
    # moving the folder does not either (paths are relative)
    moved = tmp_path / "elsewhere"
    os.rename(root, moved)
    assert data_fingerprint(str(moved)) == first
    root = moved

    def changed(path, data):
        old = path.read_bytes()
        path.write_bytes(data)
        try:
            return data_fingerprint(str(root)) != first
        finally:
            path.write_bytes(old)

    assert changed(root / "test" / "rotations.npz", b"LABELS")  # labels: by content
    assert changed(root / "render.json", b'{"seed": 1}')
    assert changed(root / "test.lmdb" / "data.mdb", b"RECORDS")  # a small LMDB: by content
    assert changed(root / "test" / "images" / "a.png", b"\x89PNG one, longer")  # an image: by size
    assert not changed(root / "test" / "images" / "a.png", b"\x89PNG two")  # ... only (as documented)
    _write(root / "test" / "images" / "b.png", b"\x89PNG")
    assert data_fingerprint(str(root)) != first  # an added file
    assert data_fingerprint(None, str(tmp_path / "missing")) is None


def test_a_large_file_counts_by_its_ends(tmp_path, monkeypatch):
    from equipose.platform import provenance

    monkeypatch.setattr(provenance, "FULL_HASH_BYTES", 64)
    monkeypatch.setattr(provenance, "EDGE_BYTES", 16)
    big = tmp_path / "data.mdb"
    body = bytearray(range(200))
    big.write_bytes(bytes(body))
    first = data_fingerprint(str(tmp_path))
    body[100] ^= 1  # the middle: not read
    big.write_bytes(bytes(body))
    assert data_fingerprint(str(tmp_path)) == first
    body[-1] ^= 1  # the last bytes: read
    big.write_bytes(bytes(body))
    assert data_fingerprint(str(tmp_path)) != first


def test_a_meshes_render_is_the_same_data_wherever_its_meshes_were_read_from(tmp_path):
    """A meshes job's render.json records the absolute folder it read the meshes from: two renders
    of the same meshes from two checkouts (byte-identical LMDBs) are one data set; the render's
    settings still count, and a manifest without a folder counts by its bytes as before."""
    import json

    def render(root, folder, seed=0):
        _write(root / "render.json", json.dumps({"job": "meshes", "content": "288aa5ccdbade805", "seed": seed,
                                                 "folder": folder}, indent=1).encode())
        _write(root / "train_100V.Rawjpg.lmdb" / "data.mdb", b"records")
        return data_fingerprint(str(root))

    here = render(tmp_path / "a", "/checkout/one/data/pybullet_meshes")
    assert render(tmp_path / "b", "/somewhere/else/data/pybullet_meshes") == here
    assert render(tmp_path / "c", "/checkout/one/data/pybullet_meshes", seed=1) != here
    plain = tmp_path / "d"
    _write(plain / "render.json", b'{"seed": 0}')
    before = data_fingerprint(str(plain))
    data = b'{"seed": 0}'
    h = hashlib.sha256(b"\0root\0")
    h.update(b"render.json\0" + str(len(data)).encode() + b"\0" + hashlib.sha256(data).hexdigest().encode() + b"\n")
    assert before == h.hexdigest()[:16]  # the bytes, as for any file
