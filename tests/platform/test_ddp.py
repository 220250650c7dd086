"""Scale-out: the metrics' states reduce across 2 gloo processes to the one-process figures;
2-process DDP evaluation on the CPU gives the metrics of one process (slow)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import torch

from .conftest import TINY

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CLASSES = ("a", "b", "c")


def _shards(seed=0, sizes=(7, 4)):
    """Uneven per-rank data: (pred, target, cls, loglik) for each rank, classes drawn per item."""
    from equipose import so3

    gen = torch.Generator().manual_seed(seed)
    out = []
    for n in sizes:
        out.append((so3.random_rotations(n, generator=gen), so3.random_rotations(n, generator=gen),
                    torch.randint(0, len(CLASSES), (n,), generator=gen), torch.randn(n, generator=gen, dtype=torch.float64)))
    return out


def _rank_main(rank: int, store: str, out_dir: str) -> None:
    import torch.distributed as dist

    from equipose.platform.metrics import LogLikelihoodMetric, RotationErrorMetric

    dist.init_process_group("gloo", init_method=f"file://{store}", rank=rank, world_size=2)
    try:
        pred, target, cls, loglik = _shards()[rank]
        errors, ll = RotationErrorMetric(CLASSES), LogLikelihoodMetric(CLASSES)
        errors.update(pred, target, cls)
        ll.update(loglik, cls)
        result = {**errors.compute(), **ll.compute()}  # torchmetrics syncs the states across the group here
        with open(os.path.join(out_dir, f"rank{rank}.json"), "w") as f:
            json.dump(result, f)
    finally:
        dist.destroy_process_group()


def test_metric_states_reduce_across_two_gloo_processes_to_the_figures_of_all_the_data(tmp_path):
    import torch.multiprocessing as mp

    mp.spawn(_rank_main, args=(str(tmp_path / "store"), str(tmp_path)), nprocs=2, join=True)
    ranks = [json.load(open(tmp_path / f"rank{r}.json")) for r in (0, 1)]
    assert ranks[0] == ranks[1]  # every rank computes the same, reduced figures
    got = ranks[0]
    # independent computation over both shards: geodesic errors in float64 numpy, per-class statistics
    shards = _shards()
    pred = np.concatenate([s[0].double().numpy() for s in shards])
    target = np.concatenate([s[1].double().numpy() for s in shards])
    cls = np.concatenate([s[2].numpy() for s in shards])
    loglik = np.concatenate([s[3].numpy() for s in shards])
    trace = np.einsum("nij,nij->n", pred, target)
    err = np.degrees(np.arccos(np.clip((trace - 1) / 2, -1, 1)))
    def median(x):  # torch.median's: the lower middle value of an even count
        return np.sort(x)[(len(x) - 1) // 2]

    assert got["count"] == 11  # 7 + 4: the uneven shards gathered whole, no padding
    assert got["global/median_deg"] == pytest.approx(median(err), abs=1e-3)
    assert got["global/mean_deg"] == pytest.approx(err.mean(), abs=1e-3)
    per_median = [median(err[cls == c]) for c in range(3) if (cls == c).any()]
    assert len(per_median) >= 2  # the draw gives several classes: the class mean is not the global figure
    for c, name in enumerate(CLASSES):
        if (cls == c).any():
            assert got[f"per_class/{name}/median_deg"] == pytest.approx(median(err[cls == c]), abs=1e-3)
            assert got[f"per_class/{name}/loglik"] == pytest.approx(loglik[cls == c].mean(), abs=1e-12)  # summed states
    assert got["median_deg"] == pytest.approx(np.mean(per_median), abs=1e-3)
    assert got["global/loglik"] == pytest.approx(loglik.mean(), abs=1e-12)


@pytest.mark.slow
def test_two_process_ddp_evaluation_equals_one_process(tiny_data, tmp_path):
    train_dir = tmp_path / "train"
    subprocess.run([sys.executable, "train.py", *TINY, f"paths.data_dir={tiny_data}", f"hydra.run.dir={train_dir}"],
                   cwd=ROOT, check=True, capture_output=True, timeout=600)
    ckpt = train_dir / "checkpoints" / "last.ckpt"
    common = [sys.executable, "eval.py", f"ckpt_path={ckpt}", "image_size=32", "readout.level=2", "batch_size=4",
              "dataset.datamodule.num_workers=0", f"paths.data_dir={tiny_data}",
              *[o for o in TINY if o.startswith("dataset.datamodule.render.")]]
    one, two = tmp_path / "one", tmp_path / "two"
    subprocess.run([*common, f"hydra.run.dir={one}"], cwd=ROOT, check=True, capture_output=True, timeout=600)
    proc = subprocess.run([*common, f"hydra.run.dir={two}", "trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2",
                           "trainer.sync_batchnorm=false"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    a, b = json.load(open(one / "metrics.json"))["test"], json.load(open(two / "metrics.json"))["test"]
    assert a["count"] == b["count"] == 20  # every test image once, across both processes
    for key, value in a.items():
        assert b[key] == pytest.approx(value, abs=1e-4), key
    # the child rank wrote into the same run folder, not a second timestamped one
    assert not any(p.name != "two" for p in tmp_path.iterdir() if p.name not in ("train", "one", "two"))
