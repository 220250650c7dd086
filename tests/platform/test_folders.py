"""Folders a run reads and writes: a data root that is a file or a dangling link, and a run or
sweep folder in a place that cannot be written, each stop with one line before any work."""

import os
import subprocess
import sys

import pytest

from equipose.platform.folders import check_data_root, output_folder_problem
from equipose.platform.training import train

from .conftest import TINY, compose_cfg

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_output_folder_problems_are_named(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert output_folder_problem(str(afile / "run" / "deeper")) == f"{afile} is a file, not a folder"
    link = tmp_path / "gone"
    link.symlink_to(tmp_path / "nowhere")
    assert output_folder_problem(str(link / "run")) == f"{link} is a symbolic link to {tmp_path / 'nowhere'}, which does not exist"
    assert output_folder_problem(str(tmp_path / "new" / "run")) is None
    assert not (tmp_path / "new").exists()  # nothing created


@pytest.mark.parametrize("kind", ["file", "dangling link"])
def test_a_data_root_that_is_a_file_or_a_dangling_link_stops_before_rendering(kind, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    root = data / "modelnet10_synth_32"
    if kind == "file":
        root.write_text("not a dataset")
    else:
        root.symlink_to(tmp_path / "unmounted" / "modelnet10_synth_32")
    out = tmp_path / "run"
    out.mkdir()
    cfg = compose_cfg("train", TINY, out, data)
    expected = "is a file, not a folder" if kind == "file" else "is a symbolic link to .*, which does not exist"
    with pytest.raises(ValueError, match=f"dataset.datamodule.root={root} {expected}"):
        train(cfg)
    assert sorted(os.listdir(data)) == ["modelnet10_synth_32"]  # no render started beside it
    assert not (out / "metrics.json").exists()
    with pytest.raises(ValueError, match="dataset.datamodule.root"):
        check_data_root(str(root))
    check_data_root(str(tmp_path / "missing"))  # a missing folder is rendered into, not refused


def _one_line_error(proc):
    assert proc.returncode == 1, proc.stderr[-2000:]
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("[equipose] error: "), proc.stderr[-2000:]
    return lines[0]


@pytest.mark.slow  # train.py and a sweep in subprocesses
def test_a_run_or_sweep_folder_that_cannot_be_created_is_one_line(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    env = {k: v for k, v in os.environ.items() if k not in ("EQUIPOSE_SWEEP_ID", "HYDRA_FULL_ERROR")}
    run = subprocess.run([sys.executable, "train.py", "logger=none", f"hydra.run.dir={afile}/run"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, env=env)
    line = _one_line_error(run)
    assert f"the run folder {afile}/run cannot be created: {afile} is a file" in line and "hydra.run.dir=" in line
    sweep = subprocess.run([sys.executable, "eval.py", "-m", "ckpt_path=x.ckpt", "readout.level=1,2",
                            f"hydra.sweep.dir={afile}/sweep"], cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    line = _one_line_error(sweep)
    assert f"the sweep folder {afile}/sweep cannot be created" in line and "hydra.sweep.dir=" in line
    assert afile.read_text() == "x"


@pytest.mark.parametrize("kind", ["file", "dangling link"])
def test_a_data_dir_that_is_a_file_or_a_dangling_link_names_paths_data_dir(kind, tmp_path):
    data = tmp_path / "data"
    if kind == "file":
        data.write_text("not a folder")
    else:
        data.symlink_to(tmp_path / "unmounted")
    out = tmp_path / "run"
    out.mkdir()
    cfg = compose_cfg("train", TINY, out, data)
    expected = "is a file, not a folder" if kind == "file" else "is a symbolic link to .*, which does not exist"
    with pytest.raises(ValueError, match=f"paths.data_dir={data} {expected}"):
        train(cfg)
    assert not (out / "metrics.json").exists()
    # a root below a file, given directly, names the file and both keys
    (tmp_path / "afile").write_text("x")
    with pytest.raises(ValueError, match=r"lies under .*afile, which is a file, not a folder; set paths.data_dir"):
        check_data_root(str(tmp_path / "afile" / "set"))


def test_a_data_folder_that_cannot_be_written_where_a_set_is_to_be_rendered_is_one_line(tmp_path, monkeypatch):
    """A rendered set missing under a paths.data_dir that cannot be written: one PermissionError
    naming the folder and paths.data_dir, before any rendering (not a bare Errno 13 from inside
    the renderer). Simulated: as root a mode bit does not stop a write."""
    import errno

    import pytest

    from equipose.platform.datamodules import render_or_check

    target = tmp_path / "ro" / "data" / "modelnet10_synth_32"
    real = os.makedirs

    def refuse(path, *a, **kw):
        if str(path).startswith(str(tmp_path / "ro")):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(os, "makedirs", refuse)
    called = []
    with pytest.raises(PermissionError) as err:
        render_or_check(str(target), False, lambda root, **kw: called.append(root), {}, {})
    message = str(err.value)
    assert "\n" not in message and str(target) in message and "paths.data_dir" in message and not called
