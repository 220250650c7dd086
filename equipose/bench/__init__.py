"""Benchmarks: ``python -m equipose.bench <suite> [--json] [--rounds N]``.

Each suite measures ours and the baseline in one run on the same machine, in interleaved rounds
(ours, base, ours, base, …): every figure is the median over the rounds with its range, every
comparison a ratio of medians, and a warning follows the report when a range leaves ±10 % of
its median or the machine's load average says it was busy (:mod:`equipose.bench.timing`).
"""
