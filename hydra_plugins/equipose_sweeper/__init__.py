"""Hydra plugin of equipose: the ``equipose`` sweeper (``hydra/sweeper=equipose``)."""
