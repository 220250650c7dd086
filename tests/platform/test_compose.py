"""compose_config: the configuration a job would run, composed outside a run."""

import glob
import json

import pytest

from equipose.platform.compose import compose_config
from equipose.platform.outputs import config_differences


def test_a_published_jobs_overrides_compose_to_the_configuration_it_recorded():
    """The former defaults' SYMSOL IPDF job (results/former/) recorded its resolved configuration when it trained; composing
    its recorded overrides (less the launcher's) gives the same configuration, key for key."""
    path = sorted(glob.glob("results/former/records/symsol1_methods/*/*/metrics.json"))
    record = next(json.load(open(p)) for p in path if "method=ipdf" in json.load(open(p))["overrides"])
    composed = compose_config([o for o in record["overrides"] if not o.startswith("hydra")])
    assert config_differences(record["config"], composed) == {}
    other = compose_config([o.replace("method=ipdf", "method=ours") for o in record["overrides"]])
    assert {"loss.samples", "model.head", "loss.name"} <= set(config_differences(record["config"], other))


def test_overrides_that_do_not_compose_raise_hydras_error():
    from hydra.errors import HydraException

    with pytest.raises(HydraException, match="nope"):
        compose_config(["method=nope"])


def test_every_sweep_of_todays_tables_composes_to_the_configuration_its_jobs_recorded():
    """Each published sweep of results/records (today's defaults): a job's recorded overrides (less
    Hydra's and the machine's paths) compose to its recorded configuration, key for key — a default
    changed since (a key added to conf/, a schema default) would make every published run
    another setting, which reuse_runs no longer shares."""
    checked = 0
    for folder in sorted(glob.glob("results/records/*/*/")):
        records = [json.load(open(p)) for p in sorted(glob.glob(folder + "*/metrics.json"))]
        record = next((r for r in records if "shared_from" not in r), None)
        if record is None or record["config"].get("task") != "train":  # an evaluation's config is its checkpoint's too
            continue
        overrides = [o for o in record["overrides"] if not o.startswith(("hydra", "paths."))]
        assert config_differences(record["config"], compose_config(overrides)) == {}, folder
        checked += 1
    assert checked >= 20
