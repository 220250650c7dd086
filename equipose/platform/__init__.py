"""``equipose.platform`` — Lightning and Hydra around the model and the datasets."""

from .datamodules import ModelNet10DataModule, Pascal3DDataModule, SymsolDataModule
from .module import PoseModule

__all__ = ["ModelNet10DataModule", "Pascal3DDataModule", "SymsolDataModule", "PoseModule"]
