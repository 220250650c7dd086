"""Timing that holds on a shared machine: interleaved rounds, medians with ranges, warnings.

Every speed figure of ``python -m equipose.bench`` is made here. The candidates of one
comparison (ours and its baseline, or the parts of one step) run **interleaved**, one after the
other within each round — ours, base, ours, base, … — so that a slow spell of the machine falls
on every candidate alike. A figure is the **median** over the rounds, printed with its **range**
(min–max); a comparison is the **ratio of medians**.

Two warnings say when a figure should not be trusted:

- :func:`spread_warnings` — a range reaching further than :data:`SPREAD_TOLERANCE` (±10 %) of
  its median;
- :class:`LoadWatch` — the machine's 1-minute load average (``os.getloadavg()``) above
  :data:`LOAD_SHARE` of its cores before the benchmark starts, or, while it runs, above that
  share once the benchmark's own threads are taken off (the load average counts them too).

A summary (:func:`summarize`) is a plain dict ``{"median", "min", "max", "rounds"}`` so that it
travels in the ``--json`` output; :func:`spread_warnings` finds every summary of a result by
walking it.
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager

from equipose.platform.threads import usable_cores

__all__ = ["SPREAD_TOLERANCE", "LOAD_SHARE", "DEFAULT_ROUNDS", "interleave", "timed_rounds", "summarize", "ratio",
           "is_summary", "spread_warnings", "warning_lines", "LoadWatch", "watching", "sample_load", "fmt_range", "add_rounds_argument"]

SPREAD_TOLERANCE = 0.10
"""A range wider than ±10 % of its median is reported as unreliable."""

LOAD_SHARE = 0.5
"""A 1-minute load average above half the cores (others' work) is reported as a busy machine."""

DEFAULT_ROUNDS = 5

_WATCH: list[LoadWatch] = []  # the LoadWatch of the running benchmark, sampled after each round


def add_rounds_argument(p, default: int = DEFAULT_ROUNDS) -> None:
    """The ``--rounds`` option every benchmark takes."""
    p.add_argument("--rounds", type=int, default=default,
                   help="interleaved rounds of every candidate; each figure is their median, with the range "
                        "(default: %(default)s)")


def _check_rounds(rounds: int) -> None:
    if int(rounds) < 1:
        raise ValueError(f"--rounds must be at least 1 (got {rounds}).")


def interleave(candidates: Mapping[str, Callable[[], object]], rounds: int) -> dict[str, list]:
    """Call the candidates in turn, ``rounds`` times over: a, b, a, b, … (never a, a, b, b).

    Parameters
    ----------
    candidates : mapping name -> callable
        Each called with no argument once per round, in the mapping's order; what it returns
        is that round's value (seconds, a dict of figures, …).
    rounds : int
        At least 1.

    Returns
    -------
    dict name -> list
        Each candidate's values, one per round, in round order. The running :class:`LoadWatch`
        (see :func:`watching`) is sampled after every round.
    """
    _check_rounds(rounds)
    values: dict[str, list] = {name: [] for name in candidates}
    for _ in range(int(rounds)):
        for name, fn in candidates.items():
            values[name].append(fn())
        sample_load()
    return values


def sample_load() -> None:
    """Sample the running :class:`LoadWatch` (for loops that are rounds without :func:`interleave`)."""
    for watch in _WATCH:
        watch.sample()


def timed_rounds(candidates: Mapping[str, Callable[[], object]], rounds: int, *, warmup: int = 1,
                 sync: Callable[[], None] | None = None, clock: Callable[[], float] = time.perf_counter
                 ) -> dict[str, dict]:
    """Time each candidate's call in interleaved rounds; one summary (seconds) per candidate.

    ``warmup`` untimed calls of each candidate come first (allocations, lazy tables, kernel
    caches); ``sync`` (e.g. ``torch.cuda.synchronize``) runs before and after every timed call.
    """
    for _ in range(int(warmup)):
        for fn in candidates.values():
            fn()
    sync = sync or (lambda: None)

    def timing(fn):
        def once() -> float:
            sync()
            t0 = clock()
            fn()
            sync()
            return clock() - t0
        return once

    raw = interleave({name: timing(fn) for name, fn in candidates.items()}, rounds)
    return {name: summarize(v) for name, v in raw.items()}


def summarize(values, scale: float = 1.0) -> dict:
    """``{"median", "min", "max", "rounds"}`` of the values (each times ``scale``: e.g. 1e3 for
    ms, or 1 / batch for per-image figures); ``rounds`` keeps the scaled values in order."""
    vals = [float(v) * scale for v in values]
    if not vals:
        raise ValueError("summarize: no round to summarize.")
    return {"median": statistics.median(vals), "min": min(vals), "max": max(vals), "rounds": vals}


def ratio(numerator: dict, denominator: dict) -> float:
    """Ratio of two summaries' medians (e.g. the baseline's time over ours: the speed-up)."""
    d = denominator["median"]
    return numerator["median"] / d if d else float("inf")


def is_summary(x) -> bool:
    return isinstance(x, dict) and {"median", "min", "max", "rounds"} <= set(x)


def _summaries(tree, path: str = "") -> Iterator[tuple[str, dict]]:
    if is_summary(tree):
        yield path, tree
    elif isinstance(tree, dict):
        for k, v in tree.items():
            yield from _summaries(v, f"{path}.{k}" if path else str(k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _summaries(v, f"{path}[{i}]")


def spread_warnings(result, tolerance: float = SPREAD_TOLERANCE) -> list[str]:
    """One line per summary of ``result`` whose range leaves ±``tolerance`` of its median."""
    out = []
    for path, s in _summaries(result):
        med = s["median"]
        if not med or len(s["rounds"]) < 2:
            continue
        lo, hi = (s["min"] - med) / abs(med), (s["max"] - med) / abs(med)
        if max(-lo, hi) > tolerance:
            out.append(f"{path}: rounds range {100 * lo:+.0f} % to {100 * hi:+.0f} % of the median "
                       f"(more than ±{100 * tolerance:.0f} %)")
    return out


def warning_lines(spread: list[str], load: list[str]) -> list[str]:
    """What a user reads: the figures of :func:`spread_warnings` in one line with the advice
    once, then each :class:`LoadWatch` warning."""
    lines = []
    if spread:
        lines.append(f"{len(spread)} figure(s) not steady, run again with more --rounds on a quieter machine: "
                     + "; ".join(spread))
    return lines + list(load)


class LoadWatch:
    """The 1-minute load average before and while a benchmark runs, against :data:`LOAD_SHARE`.

    Parameters
    ----------
    own_threads : int or callable returning int
        Threads the benchmark itself keeps busy (e.g. ``torch.get_num_threads``, read when the
        warnings are made): taken off the samples made while it runs, as the load average
        counts them too.
    cores : int, optional
        Default: the cores this process may run on (``os.sched_getaffinity``).
    share : float
        The stated share of the cores above which the machine is busy.
    getloadavg : callable
        Default ``os.getloadavg`` (a fake in tests).
    """

    def __init__(self, own_threads: int | Callable[[], int], cores: int | None = None, share: float = LOAD_SHARE,
                 getloadavg: Callable[[], tuple[float, float, float]] | None = None):
        self.cores = int(cores or usable_cores())
        self._own = own_threads
        self.share = float(share)
        self._getloadavg = getloadavg or os.getloadavg
        self.before: float | None = None
        self.during: list[float] = []

    def _load(self) -> float | None:
        try:
            return float(self._getloadavg()[0])
        except (OSError, AttributeError):  # no load average on this platform
            return None

    def start(self) -> None:
        self.before = self._load()

    def sample(self) -> None:
        load = self._load()
        if load is not None:
            self.during.append(load)

    @property
    def own(self) -> int:
        own = self._own() if callable(self._own) else self._own
        return min(int(own), self.cores)

    def warnings(self) -> list[str]:
        limit = self.share * self.cores
        out = []
        if self.before is not None and self.before > limit:
            out.append(f"load average {self.before:.2f} before the benchmark exceeds {100 * self.share:.0f} % of the "
                       f"{self.cores} cores ({limit:.2f}): other work is running, figures may be slow and unsteady")
        own = self.own
        others = [x - own for x in self.during]
        if others and max(others) > limit:
            out.append(f"load average up to {max(self.during):.2f} while the benchmark ran ({max(others):.2f} besides its "
                       f"own {own} threads) exceeds {100 * self.share:.0f} % of the {self.cores} cores ({limit:.2f}): "
                       "other work competed with it")
        return out


@contextmanager
def watching(watch: LoadWatch):
    """Sample ``watch`` now and after every round of :func:`interleave` inside the block."""
    watch.start()
    _WATCH.append(watch)
    try:
        yield watch
    finally:
        _WATCH.remove(watch)
        watch.sample()


def fmt_range(s: dict, fmt: str = ".1f", unit: str = "") -> str:
    """``"12.3 ms (11.9–13.0)"``: the median and the rounds' range."""
    return f"{s['median']:{fmt}}{unit} ({s['min']:{fmt}}–{s['max']:{fmt}})"
