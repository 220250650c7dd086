"""Structured configs (dataclasses) that type-check the composed Hydra configuration.

``register_configs()`` stores them in Hydra's ConfigStore: ``train_schema`` and ``eval_schema``
(the roots of ``conf/train.yaml`` and ``conf/eval.yaml``) and ``model/schema`` (the base of
``conf/model/default.yaml``). A wrong type (``lmax=abc``) or an unknown key (``model.lmx=3``)
fails at composition with Hydra's message naming the key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

__all__ = ["register_configs", "TrainSchema", "EvalSchema", "ModelSchema", "ReadoutSchema"]


@dataclass
class ReadoutSchema:
    method: str = "hierarchical"  # hierarchical | flat | refine
    level: int = 5


@dataclass
class ModelSchema:
    lmax: int = 6
    image_size: int = 224
    backbone: str = "resnet50"
    backbone_stages: int = 4
    pretrained: bool = False
    channels: int = 512
    mapper: str = "spherical"
    mapper_options: dict = field(default_factory=dict)
    hidden: int = 8
    activation: str = "grid_relu"
    activation_resolution: int = 10
    so3_kernel_max_beta: float = 0.39269908169872414
    equivariant: bool = True
    head: str = "wigner"
    num_classes: int = 0


@dataclass
class _Common:
    task: str = MISSING
    name: str = MISSING
    seed: int = 0
    image_size: int = 224
    batch_size: int = 64
    readout: ReadoutSchema = field(default_factory=ReadoutSchema)
    paths: Any = MISSING
    dataset: Any = MISSING
    grid: Any = MISSING
    trainer: Any = MISSING
    logger: Any = None


@dataclass
class TrainSchema(_Common):
    lmax: int = 6
    ckpt_path: Optional[str] = None
    skip_if_done: bool = True
    model: Any = MISSING
    loss: Any = MISSING
    optimizer: Any = MISSING
    scheduler: Any = None
    callbacks: Any = None


@dataclass
class EvalSchema(_Common):
    ckpt_path: str = MISSING


def register_configs() -> None:
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainSchema)
    cs.store(name="eval_schema", node=EvalSchema)
    cs.store(group="model", name="schema", node=ModelSchema)
