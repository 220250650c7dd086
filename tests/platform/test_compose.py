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
