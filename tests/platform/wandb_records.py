"""An offline wandb run read back from its ``run-<id>.wandb`` file: the LevelDB-log framing wandb
writes (a 7-byte file header ``:W&B`` + magic + version, 32 KiB blocks, each record chunk a 7-byte
header of CRC32, length and type FULL / FIRST / MIDDLE / LAST) around serialized
``wandb_internal_pb2.Record`` protobufs."""

import glob
import json
import os
import struct

BLOCK = 32768
FULL, FIRST, MIDDLE, LAST = 1, 2, 3, 4


def _records(path):
    from wandb.proto import wandb_internal_pb2 as pb

    data = open(path, "rb").read()
    assert data[:4] == b":W&B", f"{path} is not a wandb run file"
    pos, chunks = 7, b""
    while pos + 7 <= len(data):
        left = BLOCK - pos % BLOCK
        if left < 7:  # a block's tail too short for a header is padding
            pos += left
            continue
        _, length, kind = struct.unpack("<IHB", data[pos:pos + 7])
        if length == 0 and kind == 0:
            pos += left
            continue
        body, pos = data[pos + 7:pos + 7 + length], pos + 7 + length
        if kind == FIRST:
            chunks = body
            continue
        if kind == MIDDLE:
            chunks += body
            continue
        if kind == LAST:
            body, chunks = chunks + body, b""
        record = pb.Record()
        record.ParseFromString(body)
        yield record


def read_offline_run(path: str) -> dict:
    """``{"name", "group", "job_type", "tags", "config", "history"}`` of one offline run file
    (config and history values decoded from their JSON; a history key joined with ``/``)."""
    out = {"config": {}, "history": {}}
    for record in _records(path):
        kind = record.WhichOneof("record_type")
        if kind == "run":
            run = record.run
            out.update(name=run.display_name, group=run.run_group, job_type=run.job_type, tags=list(run.tags))
            items = run.config.update
        elif kind == "config":
            items = record.config.update
        elif kind == "history":
            for item in record.history.item:
                out["history"][item.key or "/".join(item.nested_key)] = json.loads(item.value_json)
            continue
        else:
            continue
        for item in items:
            out["config"][item.key] = json.loads(item.value_json)
    return out


def offline_runs(job_dir) -> list[str]:
    """The run files of a job folder's offline wandb runs."""
    return sorted(glob.glob(os.path.join(str(job_dir), "wandb", "offline-run-*", "run-*.wandb")))
