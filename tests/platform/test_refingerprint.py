"""Records written under the former data fingerprint brought to today's (equipose.platform.refingerprint)."""

import hashlib
import json
import os

from equipose.platform.provenance import data_fingerprint, former_data_fingerprint
from equipose.platform.refingerprint import main, refingerprint


def _render(root, folder):
    """A meshes render as the renderer leaves it: a manifest recording where its meshes were read."""
    root.mkdir(parents=True)
    (root / "render.json").write_text(json.dumps({"job": "meshes", "content": "288aa5ccdbade805", "seed": 0, "folder": folder}, indent=1))
    (root / "train_100V.Rawjpg.lmdb").mkdir()
    (root / "train_100V.Rawjpg.lmdb" / "data.mdb").write_bytes(b"records")
    return str(root)


def _record(path, record, indent):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=indent))
    return path


def test_the_former_fingerprint_is_the_manifest_by_its_bytes(tmp_path):
    data = _render(tmp_path / "data", "/checkout/one/data/pybullet_meshes")
    h = hashlib.sha256(b"\0root\0")
    for rel in ("render.json", "train_100V.Rawjpg.lmdb/data.mdb"):
        content = (tmp_path / "data" / rel).read_bytes()
        h.update(f"{rel}\0{len(content)}\0{hashlib.sha256(content).hexdigest()}\n".encode())
    assert former_data_fingerprint(data) == h.hexdigest()[:16]
    assert data_fingerprint(data) != former_data_fingerprint(data)
    # a render seen from another checkout: today's fingerprint is the same, the former one is not
    other = _render(tmp_path / "other", "/somewhere/else/data/pybullet_meshes")
    assert data_fingerprint(other) == data_fingerprint(data) and former_data_fingerprint(other) != former_data_fingerprint(data)


def test_records_of_the_former_fingerprint_are_brought_over_and_no_other(tmp_path):
    data = _render(tmp_path / "data", "/checkout/one/data/pybullet_meshes")
    former, today = former_data_fingerprint(data), data_fingerprint(data)
    runs = tmp_path / "runs"
    # as training writes a record (indent 1, the key inside) and as a copy does (indent 2, the key last)
    a = _record(runs / "sweep" / "0" / "metrics.json", {"config": {"seed": 0}, "data_fingerprint": former, "test": {"median_deg": 17.2}}, 1)
    b = _record(runs / "sweep" / "1" / "metrics.json", {"config": {"seed": 1}, "test": {"median_deg": 16.8}, "data_fingerprint": former}, 2)
    other = _record(runs / "sweep" / "2" / "metrics.json", {"config": {"seed": 2}, "data_fingerprint": "0123456789abcdef"}, 1)
    current = _record(runs / "sweep" / "3" / "metrics.json", {"config": {"seed": 3}, "data_fingerprint": today}, 1)
    before = {p: p.read_text() for p in (a, b, other, current)}
    os.utime(a, (1_000_000_000, 1_000_000_000))  # finished long ago

    assert refingerprint(data, [str(runs)], dry_run=True) == [str(a), str(b)]
    assert {p: p.read_text() for p in before} == before  # a dry run changes nothing

    assert refingerprint(data, [str(runs)]) == [str(a), str(b)]
    for path in (a, b):
        old, new = json.loads(before[path]), json.loads(path.read_text())
        assert new == {**old, "data_fingerprint": today, "data_fingerprint_former": former}
        assert new["data_fingerprint"] == data_fingerprint(data)
        # the layout kept: only the fingerprint's line differs, and one line is added beside it
        assert len(path.read_text().splitlines()) == len(before[path].splitlines()) + 1
    assert os.path.getmtime(a) == 1_000_000_000  # when the run finished, as shared_runs reads it
    assert other.read_text() == before[other] and current.read_text() == before[current]
    assert refingerprint(data, [str(runs)]) == []  # again: nothing left to bring over


def test_bad_input_is_one_line_naming_the_path(tmp_path, capsys):
    assert main([str(tmp_path / "missing"), str(tmp_path)]) == 2
    assert f"{tmp_path / 'missing'} is not a folder" in capsys.readouterr().err
    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "render.json").write_text('{"seed": 0}')  # no location: both definitions agree
    assert main([str(plain), str(tmp_path)]) == 2
    assert "by both definitions" in capsys.readouterr().err
    data = _render(tmp_path / "data", "/checkout/one/data/pybullet_meshes")
    assert main([data, str(tmp_path / "no_runs")]) == 2
    assert "no_runs is not a folder" in capsys.readouterr().err
    broken = tmp_path / "runs" / "0" / "metrics.json"
    broken.parent.mkdir(parents=True)
    broken.write_text('{"data_fingerprint": ')
    assert main([data, str(tmp_path / "runs")]) == 2
    assert f"{broken} is not JSON" in capsys.readouterr().err


def test_the_cli_prints_each_record_it_changed(tmp_path, capsys):
    data = _render(tmp_path / "data", "/checkout/one/data/pybullet_meshes")
    path = _record(tmp_path / "records" / "t" / "0" / "metrics.json", {"data_fingerprint": former_data_fingerprint(data)}, 1)
    assert main([data, str(tmp_path / "records")]) == 0
    out = capsys.readouterr().out
    assert f"brought {path} to data fingerprint {data_fingerprint(data)}" in out and "1 record(s)" in out
    assert json.loads(path.read_text())["data_fingerprint"] == data_fingerprint(data)


def test_a_record_on_one_line_is_refused_not_half_rewritten(tmp_path, capsys):
    data = _render(tmp_path / "data", "/checkout/one/data/pybullet_meshes")
    path = _record(tmp_path / "runs" / "0" / "metrics.json", {"a": 1, "data_fingerprint": former_data_fingerprint(data)}, None)
    text = path.read_text()
    assert main([data, str(tmp_path / "runs")]) == 2
    assert "not on a line of its own" in capsys.readouterr().err and path.read_text() == text
