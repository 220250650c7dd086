"""Jobs of a multirun folder read: their records, status (done, failed, running) and the folders a table pools."""

import pytest

from equipose.report.errors import ReportError
from equipose.report.load import load_jobs
from equipose.report.rendering import format_markdown
from equipose.report.rows import aggregate

from .jobs import job, metrics_of, write_sweep


def test_missing_folder(tmp_path):
    with pytest.raises(ReportError, match="none does not exist"):
        load_jobs(str(tmp_path / "none"))
    with pytest.raises(ReportError, match="no job folder with metrics.json or failed.json under"):
        load_jobs(str(tmp_path))


def test_one_seed_of_one_setting_in_two_folders_is_refused_by_name(tmp_path):
    from equipose.report.load import load_folders

    a, b = tmp_path / "a", tmp_path / "b"
    write_sweep(a, [("ours", 0, metrics_of(20.0))])
    write_sweep(b, [("ours", 0, metrics_of(21.0))])
    with pytest.raises(ValueError, match=r"seed 0 of the setting method=ours is in both .*a/0 and .*b/0"):
        load_folders([str(a), str(b)])


def test_a_job_being_run_again_is_running_not_failed(tmp_path):
    """A job whose earlier attempt failed and that a process is running again (it holds the job
    folder's run lock) is reported as running; once the lock is released it reads as failed."""
    from equipose.platform.outputs import RunLock

    job(tmp_path, 0, ["seed=0"], {"acc15": 0.6, "acc30": 0.7, "median_deg": 20.0})
    job(tmp_path, 1, ["seed=1"], failed=True)
    with RunLock(str(tmp_path / "1")):
        (row,) = aggregate(load_jobs(str(tmp_path)))
        assert (row.done, row.failed, row.running) == (1, 0, 1)
        assert "| 1/2 (1 running) |" in format_markdown([row], None)
    (row,) = aggregate(load_jobs(str(tmp_path)))
    assert (row.failed, row.running) == (1, 0)
