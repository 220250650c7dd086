"""The end-of-run message lists the outputs the run folder holds, and only those."""

from equipose.platform.summary import print_summary, run_outputs

METRICS = {"median_deg": 10.0, "acc15": 0.5, "acc30": 0.75, "global/median_deg": 9.0, "global/acc15": 0.4,
           "global/acc30": 0.8, "per_class/bed/median_deg": 10.0, "per_class/bed/acc15": 0.5, "per_class/bed/acc30": 0.75}


def test_the_outputs_listed_are_those_in_the_folder(tmp_path, capsys):
    (tmp_path / "metrics.json").write_text("{}")
    (tmp_path / "predictions.csv").write_text("key\n")
    (tmp_path / "plots").mkdir()  # empty: not listed
    (tmp_path / "csv" / "version_0").mkdir(parents=True)
    assert run_outputs(str(tmp_path)) == ["metrics.json", "predictions.csv", "csv/"]
    print_summary(METRICS, ("bed",), str(tmp_path))
    out = capsys.readouterr().out
    assert f"[equipose] outputs in {tmp_path}: metrics.json, predictions.csv, csv/\n" in out
    assert "wandb" not in out and "checkpoints" not in out and "plots" not in out
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "last.ckpt").write_bytes(b"")
    (tmp_path / "wandb" / "offline-run-1").mkdir(parents=True)
    print_summary(METRICS, ("bed",), str(tmp_path))
    out = capsys.readouterr().out
    assert "metrics.json, predictions.csv, checkpoints/, csv/, wandb/ (offline: `wandb sync" in out
    # the table: the class row and the class mean, as the metrics give them
    assert "bed" in out and f"{10.0:>12.3f}{0.5:>12.3f}{0.75:>12.3f}" in out
