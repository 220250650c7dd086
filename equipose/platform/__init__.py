"""``equipose.platform`` — Lightning and Hydra around the model and the datasets."""

from .datamodules import ModelNet10DataModule, Pascal3DDataModule, SymsolDataModule

__all__ = ["ModelNet10DataModule", "Pascal3DDataModule", "SymsolDataModule"]
