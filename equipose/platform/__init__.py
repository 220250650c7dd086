"""``equipose.platform`` — Lightning and Hydra around the model and the datasets.

The names below are imported on first use, so that importing one submodule
(``equipose.platform.threads``, ``.outputs``, …) does not import Lightning and the datasets.
"""

from importlib import import_module

__all__ = ["ModelNet10DataModule", "Pascal3DDataModule", "SymsolDataModule", "PoseModule"]

_WHERE = {"ModelNet10DataModule": ".datamodules", "Pascal3DDataModule": ".datamodules",
          "SymsolDataModule": ".datamodules", "PoseModule": ".module"}


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(import_module(_WHERE[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *__all__])
