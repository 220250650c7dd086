"""Benchmarks: ``python -m equipose.bench <suite> [--json]``.

Each suite measures ours and the baseline in one run on the same machine and prints ratios.
"""
