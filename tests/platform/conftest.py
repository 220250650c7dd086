"""Composed-config fixtures (lightning-hydra-template style) on a tiny rendered dataset."""

import os

import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf, open_dict

from equipose.platform.schema import register_configs
from equipose.render import render_modelnet10_synth

CONF = os.path.join(os.path.dirname(__file__), "..", "..", "conf")
TINY_RENDER = dict(models_per_class=1, test_models_per_class=1, train_views=4, test_views=2, image_size=32)
TINY = [
    "model/backbone=resnet18", "image_size=32", "model.channels=16", "batch_size=8", "readout.level=2",
    "logger=none", "callbacks.progress=null", "callbacks.plots.level=1", "dataset.datamodule.num_workers=0",
    "trainer.fast_dev_run=2",
    # the rendered set's settings, as on disk (a folder rendered otherwise is refused)
    *[f"dataset.datamodule.render.{k}={v}" for k, v in TINY_RENDER.items() if k != "image_size"],
]


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory):
    """data_dir holding modelnet10_synth_32: 1 model per class, 4 train and 2 test views."""
    data = tmp_path_factory.mktemp("data")
    render_modelnet10_synth(str(data / "modelnet10_synth_32"), **TINY_RENDER, progress=False)
    return data


def compose_cfg(config_name, overrides, tmp_path, data_dir):
    """Compose conf/<config_name>.yaml with overrides, as a job whose output dir is tmp_path."""
    register_configs()
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=os.path.abspath(CONF), version_base="1.3"):
        cfg = compose(config_name, overrides=[*overrides, f"paths.data_dir={data_dir}"], return_hydra_config=True)
    OmegaConf.set_readonly(cfg.hydra, False)
    with open_dict(cfg):
        cfg.hydra.runtime.output_dir = str(tmp_path)
        cfg.hydra.runtime.cwd = str(tmp_path)
        cfg.hydra.job.num = 0
    HydraConfig.instance().set_config(cfg)
    return cfg
