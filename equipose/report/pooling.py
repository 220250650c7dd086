"""What may be pooled into one table, checked before a table is written.

- **One recipe.** Jobs pooled into one table must differ only in what the table sweeps. From the
  resolved configuration each job records (``metrics.json["config"]``, compared as
  :func:`equipose.platform.outputs.config_differences` compares a re-run: paths, loggers and
  the like left out), the *swept keys* are those that take more than one value within one folder
  (a sweep varies only its own settings and seeds) and those that hold a job's seed. Two folders
  are of one recipe when their jobs of a shared row differ in no other key; two folders that
  share no row (a sweep of some methods and a later one of the others) compare their first
  finished jobs on every key but those the two rows' settings determine — found by composing both
  rows from the first job's overrides (:func:`setting_keys`: ``method=ipdf`` brings its loss's
  ``samples`` and its head's options) or, where they cannot be composed, on the keys both hold.
  Otherwise the table is refused, naming the differing keys and both folders.
- **One data set.** Jobs record the fingerprint of the rendered set they ran on
  (``metrics.json["data_fingerprint"]``; a job without one is of unknown data and pools with
  any). Two fingerprints in one table are refused unless ``allow_mixed_data``.
- **Distinct rows.** Two rows that would print the same label (e.g. two folders of other
  overrides: ``experiment=cpu_early`` and ``experiment=demo``) are refused, naming the overrides
  that differ.
- **The environment** of each job (``metrics.json["environment"]``: library versions, CPU,
  SIMD level, threads) is summarised for the table's header (:func:`environments`).
"""

from __future__ import annotations

import os
from collections import defaultdict

from equipose.platform.outputs import flatten_config

from .errors import ReportError

__all__ = ["check_pooling", "check_labels", "environments", "setting_keys", "swept_keys"]


def _differences(a: dict, b: dict) -> dict:
    from equipose.platform.outputs import config_differences

    return config_differences(a, b)


def _folder(job: dict) -> str:
    return os.path.dirname(job["dir"])


def swept_keys(jobs: list[dict]) -> set[str]:
    """Keys that vary within one folder's finished jobs, or that hold a job's seed."""
    keys: set[str] = {"seed"}
    by_folder = defaultdict(list)
    recorded = [j for j in jobs if j["status"] == "done" and isinstance(j.get("config"), dict)]
    for j in recorded:
        by_folder[_folder(j)].append(j)
    if len({j.get("seed") for j in recorded}) > 1:  # a key that equals the seed in every job follows it
        flats = [(j.get("seed"), flatten_config(j["config"])) for j in recorded]
        keys |= {k for k in flats[0][1] if all(f.get(k) == seed and not isinstance(f.get(k), bool) for seed, f in flats)}
    for members in by_folder.values():
        first = members[0]["config"]
        for other in members[1:]:
            keys |= set(_differences(first, other["config"]))
    return keys


def setting_keys(job_a: dict, job_b: dict, row_keys) -> set[str] | None:
    """The configuration keys that the two jobs' row settings determine: both rows composed from
    ``job_a``'s recorded overrides (less its seed), the second with each ``row_keys`` override
    (e.g. ``method=ours``; a table with a series, such as the few-shot one, has two:
    ``dataset.datamodule.views_per_model=3`` and ``method=ours``) replaced by ``job_b``'s
    (``method=ipdf``); the keys in which the two differ
    (:func:`~equipose.platform.compose.compose_config`). None where that cannot be told: no
    ``row_keys``, a job without one of them among its overrides, or overrides that no longer
    compose with this checkout's ``conf/``."""
    row_keys = (row_keys,) if isinstance(row_keys, str) else tuple(k for k in (row_keys or ()) if k)
    if not row_keys:
        return None
    pick = lambda j, key: next((o for o in j.get("overrides") or () if o.lstrip("+~").split("=", 1)[0] == key), None)  # noqa: E731
    a, b = [pick(job_a, k) for k in row_keys], [pick(job_b, k) for k in row_keys]
    if None in a or None in b:
        return None
    base = [o for o in job_a["overrides"] if o not in a and not o.startswith(("seed=", "hydra"))]
    task = "eval" if (job_a.get("config") or {}).get("task") == "eval" else "train"
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from equipose.platform.compose import compose_config

    try:
        return set(_differences(compose_config([*base, *a], task), compose_config([*base, *b], task)))
    except (HydraException, OmegaConfBaseException, ValueError):
        return None


def check_pooling(jobs: list[dict], setting, allow_mixed_data: bool = False, row_key=None) -> None:
    """Refuse (:class:`ReportError`, one line) jobs of two data sets or of two recipes (module
    docstring). ``setting``: the function giving a job's row key (overrides less the seed);
    ``row_key``: the override the table's rows are labelled by (``method``, ``model/head``), or a
    tuple of them (the table's key and its series)."""
    done = [j for j in jobs if j["status"] == "done"]
    prints = defaultdict(list)
    for j in done:
        if j.get("data_fingerprint") is not None:
            prints[j["data_fingerprint"]].append(j)
    if len(prints) > 1 and not allow_mixed_data:
        (fa, ja), (fb, jb) = list(prints.items())[:2]
        raise ReportError(f"the jobs ran on {len(prints)} different data sets (metrics.json data_fingerprint {fa} in "
                          f"{os.path.relpath(ja[0]['dir'])} and {len(ja) - 1} more, {fb} in {os.path.relpath(jb[0]['dir'])} and "
                          f"{len(jb) - 1} more): publish each data set's jobs on their own, or pass --allow-mixed-data to pool them.")
    swept = swept_keys(jobs)
    by_folder: dict = defaultdict(list)
    for j in done:
        if isinstance(j.get("config"), dict):
            by_folder[_folder(j)].append(j)
    folders = list(by_folder)
    for i, fa in enumerate(folders):
        for fb in folders[i + 1:]:
            rows_b = {setting(j): j for j in by_folder[fb]}
            pair = next(((ja, rows_b[setting(ja)]) for ja in by_folder[fa] if setting(ja) in rows_b), None)
            shared_row = pair is not None
            pair = pair or (by_folder[fa][0], by_folder[fb][0])
            diff = {k: v for k, v in _differences(pair[0]["config"], pair[1]["config"]).items() if k not in swept}
            if not shared_row:  # two settings: the keys a setting determines (its loss's, its head's) are not the recipe
                own = setting_keys(*pair, row_key)
                diff = ({k: v for k, v in diff.items() if k not in own} if own is not None
                        else {k: (a, b) for k, (a, b) in diff.items() if "<absent>" not in (a, b)})
            if diff:
                shown = "; ".join(f"{k}: {_shown(a)} against {_shown(b)}" for k, (a, b) in list(diff.items())[:4])
                more = f" (and {len(diff) - 4} more keys)" if len(diff) > 4 else ""
                raise ReportError(f"{os.path.relpath(fa)} and {os.path.relpath(fb)} ran different recipes — {shown}{more}: "
                                  f"a table pools sweeps of one recipe; publish them as separate tables.")


def _shown(value) -> str:
    return "(absent or its default)" if value == "<absent>" else repr(value) if isinstance(value, str) else str(value)


def check_labels(rows: list, label) -> None:
    """Refuse two rows of one label (``label(row)``), naming the overrides in which they differ."""
    seen = {}
    for r in rows:
        name = label(r)
        if name in seen:
            a, b = set(seen[name].setting), set(r.setting)
            raise ReportError(f"two rows would both read '{name}': their overrides differ in {' '.join(sorted(a - b)) or '(none)'} "
                              f"against {' '.join(sorted(b - a)) or '(none)'}; publish their folders as separate tables "
                              f"(or as one sweep of one recipe).")
        seen[name] = r


def _describe(env) -> str:
    if not isinstance(env, dict):
        return str(env)
    return ", ".join(f"{k} {v}" for k, v in sorted(flatten_config(env).items()))


def data_labels(jobs: list[dict]) -> list[str]:
    """The data the finished jobs name in their record (``metrics.json["data"]["label"]``, e.g.
    ``pascal (stand-in: pascal3d-synth)``), each ``<label> (<n> jobs)``, where any is a stand-in;
    empty otherwise (records of a release, and records from before the field)."""
    counts: dict = defaultdict(int)
    stand_in = False
    for j in jobs:
        data = j.get("data") if j["status"] == "done" else None
        if isinstance(data, dict) and data.get("label"):
            counts[data["label"]] += 1
            stand_in = stand_in or bool(data.get("stand_in"))
    return [f"{label} ({n} job{'s' if n != 1 else ''})" for label, n in counts.items()] if stand_in else []


def environments(jobs: list[dict]) -> list[str]:
    """The distinct environments of the finished jobs, each ``<description> (<n> jobs)``; jobs
    without ``metrics.json["environment"]`` are counted as "not recorded"."""
    counts: dict = defaultdict(int)
    for j in jobs:
        if j["status"] == "done":
            env = j.get("environment")
            counts["not recorded" if env is None else _describe(env)] += 1
    return [f"{desc} ({n} job{'s' if n != 1 else ''})" for desc, n in counts.items()]
