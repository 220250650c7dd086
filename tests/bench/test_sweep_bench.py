"""python -m equipose.bench sweep: the two launchers run the same jobs, and jobs per hour is the
jobs over the sweep's wall time."""

import argparse
import types

import pytest

from equipose.bench import sweep


def _args(**kw):
    base = dict(experiment="cpu_tier", jobs=4, train_batches=5, eval_batches=2, override=["image_size=32"], rounds=2)
    return argparse.Namespace(**{**base, **kw})


def test_the_serial_and_parallel_commands_differ_only_by_the_launcher():
    serial = sweep._command(_args(), sweep.LAUNCHERS["serial"], "/x")
    parallel = sweep._command(_args(), sweep.LAUNCHERS["parallel"], "/x")
    assert sorted(set(parallel) - set(serial)) == ["hydra/launcher=parallel"] and set(serial) <= set(parallel)
    assert "seed=0,1,2,3" in serial and "trainer.limit_train_batches=5" in serial and "image_size=32" in serial


def test_jobs_per_hour_and_the_ratio_follow_the_wall_times(monkeypatch, tmp_path):
    clock = {"t": 0.0}
    wall = {"serial": 120.0, "parallel": 80.0}

    def fake_run(cmd, **kw):
        folder = next(c for c in cmd if c.startswith("hydra.sweep.dir=")).split("=", 1)[1]
        (tmp_path / folder.rsplit("/", 1)[-1]).mkdir()
        clock["t"] += wall["parallel" if "hydra/launcher=parallel" in cmd else "serial"]
        return types.SimpleNamespace(returncode=0, stdout="", stderr="")

    monkeypatch.setattr(sweep, "_data_root", lambda args: None)
    monkeypatch.setattr(sweep.subprocess, "run", fake_run)
    monkeypatch.setattr(sweep.time, "perf_counter", lambda: clock["t"])
    monkeypatch.setattr(sweep.tempfile, "mkdtemp", lambda prefix: str(tmp_path))
    r = sweep.run(_args())
    assert r["jobs_per_hour"]["serial"]["median"] == pytest.approx(3600 * 4 / 120)
    assert r["jobs_per_hour"]["parallel"]["median"] == pytest.approx(3600 * 4 / 80)
    assert r["parallel_over_serial"] == pytest.approx(1.5)
    assert "parallel is faster" in sweep.format_report(r)


def test_data_not_on_disk_is_refused_before_anything_is_timed(monkeypatch):
    monkeypatch.setattr(sweep, "_data_root", lambda args: "/nonexistent/modelnet10_synth_v2_64")
    with pytest.raises(ValueError, match=r"not on disk \(/nonexistent/modelnet10_synth_v2_64\)"):
        sweep.run(_args())
    with pytest.raises(ValueError, match="--jobs must be at least 2"):
        sweep.run(_args(jobs=1))
