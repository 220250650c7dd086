"""Every job of every `make reproduce` table composes — CPU recipe and GPU recipe — and the
CPU jobs build their module (the GPU recipe is run only where a GPU is lent)."""

import itertools

import pytest
from hydra.utils import instantiate

from equipose.platform.schema import check_values as _check_values
from equipose.reproduce import REGIMES, TABLES, commands

from tests.platform.conftest import compose_cfg


def _values(spec: str) -> list[str]:
    spec = str(spec)
    if spec.startswith("range("):
        lo, hi = (int(x) for x in spec[6:-1].split(","))
        return [str(v) for v in range(lo, hi)]
    return spec.split(",")


def _jobs(cmd: list[str], tmp_path) -> tuple[str, list[list[str]]]:
    script = cmd[0].removesuffix(".py")
    args = [a for a in cmd[1:] if a != "-m" and not a.startswith("hydra.run.dir=")]
    base = [a for a in args if "," not in a.split("=", 1)[1] or a.split("=", 1)[1].startswith("[")]  # a list value is one value
    swept = {a.split("=", 1)[0]: _values(a.split("=", 1)[1]) for a in args if a not in base}
    cfg = compose_cfg(script, base, tmp_path, tmp_path)
    params = {str(k): _values(v) for k, v in (cfg.hydra.sweeper.params or {}).items()}
    params.update(swept)  # the command line's lists replace the sweep config's
    for a in base:  # ... and so does a single value given there (the sweep config's list of that key is not swept)
        params.pop(a.split("=", 1)[0], None)
    if "-m" not in cmd:
        return script, [base]
    keys = list(params)
    return script, [[*base, *(f"{k}={v}" for k, v in zip(keys, combo))] for combo in itertools.product(*params.values())]


_EXPERIMENT = {"tier": "cpu_experiment", "early": "early_experiment", "gpu": "gpu_experiment"}


def _regimes():
    """Every table's tier jobs; the early regime's and the GPU jobs of one table (the others:
    make test-full)."""
    for regime in REGIMES:
        for t in sorted(TABLES):
            if getattr(TABLES[t], _EXPERIMENT[regime]):
                slow = regime != "tier" and t != "methods"
                yield pytest.param(t, regime, marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize("table,regime", list(_regimes()))
def test_every_job_of_a_reproduce_table_composes(table, regime, tmp_path):
    cmds = commands(table, regime)
    gpu = regime == "gpu"
    if not gpu:  # results/ has a README template: the README is rewritten after the table
        assert cmds[-1] == ["-m", "equipose.report", "--readme", "results"]
        cmds = cmds[:-1]
    target = {"tier": "results", "early": "results/early", "gpu": "results/gpu"}[regime]
    assert cmds[-1][:2] == ["-m", "equipose.report"] and cmds[-1][-3:] == ["--out", target, "--replace"]
    assert all(f"experiment={getattr(TABLES[table], _EXPERIMENT[regime])}" in c for c in cmds if "train.py" in c)
    runs = [c[next(i for i, a in enumerate(c) if a.endswith(".py")):] for c in cmds if "train.py" in c or "eval.py" in c]
    assert runs
    built = 0
    for cmd in runs:
        script, jobs = _jobs(cmd, tmp_path)
        if script == "eval":
            jobs = [[o for o in job if not o.startswith("ckpt_path=")] + ["ckpt_path=x.ckpt"] for job in jobs]
        assert len(jobs) >= (3 if script == "train" and "-m" in cmd and table != "seeds" else 1)
        # jobs that differ only in their seed compose alike: one seed of each setting is composed
        # (the seeds table's jobs differ in nothing else, so each of its seeds is)
        first = {}
        for job in jobs:
            first.setdefault(tuple(o for o in job if not o.startswith("seed=")), job)
        for job in (jobs if table == "seeds" else first.values()):
            cfg = compose_cfg(script, job, tmp_path, tmp_path)
            if script == "train":
                _check_values(cfg)
                assert (cfg.trainer.accelerator == "gpu") == gpu
                if not gpu and "seed=0" in job and built < 1:  # one CPU module per table builds
                    instantiate(cfg.module, class_names=list(cfg.dataset.class_names), _convert_="all")
                    built += 1


def _first_job(table, tmp_path, regime="tier"):
    cmd = next(c for c in commands(table, regime) if c[0] == "train.py")
    script, jobs = _jobs(cmd, tmp_path)
    return compose_cfg(script, jobs[0], tmp_path, tmp_path)


_SLOW = pytest.mark.slow  # each table composes twice (seconds each on a loaded machine): two in the default suite


@pytest.mark.parametrize("table", ["loss", "fewshot", *(pytest.param(t, marks=_SLOW) for t in
                                   ("parametrization", "equivariant", "mapper", "seeds", "levers", "lmax", "fewshot_steps"))])
def test_the_modelnet_tables_train_one_recipe_outside_what_they_sweep(table, tmp_path):
    """A ModelNet CPU table's first job has the methods table's optimizer, schedule, epochs,
    batch, image size and rendered set: a table differs from another only in what it sweeps
    (the equal-steps few-shot table: but for its fixed optimizer steps and their schedule)."""
    from omegaconf import OmegaConf

    keys = ["optimizer", "batch_size", "image_size", "dataset.datamodule.render"]
    if table != "fewshot_steps":  # its cosine schedule runs over its steps
        keys += ["scheduler", "trainer.max_epochs", "trainer.max_steps"]
    regime = "tier" if TABLES[table].cpu_experiment else "early"  # the levers and equal-steps tables: early only
    ref, cfg = _first_job("methods", tmp_path, regime), _first_job(table, tmp_path, regime)
    for key in keys:
        assert OmegaConf.select(cfg, key) == OmegaConf.select(ref, key), key
    if table == "fewshot_steps":
        assert cfg.trainer.max_steps > 0 and ref.trainer.max_steps in (-1, None)


def test_a_table_is_published_where_out_says_and_only_there_is_the_readme_rewritten(tmp_path):
    cmds = commands("loss", out=str(tmp_path))
    assert cmds[-1][-3:] == ["--out", str(tmp_path), "--replace"]  # no template there: no README step
    assert commands("loss", "gpu")[-1][-3:] == ["--out", "results/gpu", "--replace"]
    assert commands("loss", "early")[-2][-3:] == ["--out", "results/early", "--replace"]


def test_a_table_not_run_in_a_regime_says_where_it_runs():
    with pytest.raises(ValueError, match=r"levers is not run in the CPU tier: it runs in the early-training regime \(--early\)"):
        commands("levers")
    with pytest.raises(ValueError, match="unknown regime"):
        commands("loss", "cluster")
    # equal steps is a table of the early regime only: no GPU sweep of it (that would be fewshot's)
    with pytest.raises(ValueError, match=r"fewshot_steps is not run in the paper's recipe: it runs in the early-training regime"):
        commands("fewshot_steps", "gpu")


@pytest.mark.parametrize("table,regime", [(t, "early") for t in sorted(TABLES) if TABLES[t].early_more_seeds]
                         + [(t, "tier") for t in sorted(TABLES) if TABLES[t].more_seeds])
def test_added_seeds_are_new_seeds_of_the_tables_own_rows_and_the_report_pools_them(table, regime, tmp_path):
    cmds = commands(table, regime)
    out = {"early": "results/early", "tier": "results"}[regime]
    base, *more = [c for c in cmds if c[0] == "train.py"]
    assert len(more) == len({"early": TABLES[table].early_more_seeds, "tier": TABLES[table].more_seeds}[regime])
    # a row: its overrides but the seed, in any order (a value swept in the base sweep may be fixed in an added one)
    rows = {frozenset(o for o in job if not o.startswith("seed=")) for job in _jobs(base, tmp_path)[1]}
    seeds = {o for job in _jobs(base, tmp_path)[1] for o in job if o.startswith("seed=")}
    folders = [c for c in cmds if c[-3:] == ["--out", out, "--replace"]][0][2:-5]
    assert len(folders) == 1 + len(more) and len(set(folders)) == len(folders)
    for cmd in more:
        jobs = _jobs(cmd, tmp_path)[1]
        assert jobs and {frozenset(o for o in job if not o.startswith("seed=")) for job in jobs} <= rows
        assert not {o for job in jobs for o in job if o.startswith("seed=")} & seeds  # only new seeds
    assert not commands(table, "gpu")[-1][2:-5][1:]  # the GPU recipe: one sweep, its own seeds


def test_unknown_table_lists_the_choices():
    with pytest.raises(ValueError, match="choose one of"):
        commands("nope")


def test_the_spread_table_runs_one_process_per_environment_with_its_variables(monkeypatch, capsys):
    """Each job of the cross-environment table is its own process (torch reads its dispatch
    variables once), in one folder the report reads; the variables reach the process's
    environment, not its command line."""
    import subprocess

    from equipose import reproduce

    cmds = commands("spread")
    runs = [c for c in cmds if "train.py" in c]
    assert len(runs) == len(TABLES["spread"].environments) == 4
    folders = {c[-1] for c in runs}
    assert folders == {f"hydra.run.dir=runs/train/multirun/cpu_tier-spread/{i}" for i in range(4)}
    assert cmds[-2] == ["-m", "equipose.report", "runs/train/multirun/cpu_tier-spread", "--table", "spread", "--out", "results", "--replace"]
    variables = [c[:c.index("train.py")] for c in runs]
    assert variables[0] == variables[3] == []  # this machine's own dispatch
    assert variables[1] == ["ATEN_CPU_CAPABILITY=avx2", "ONEDNN_MAX_CPU_ISA=AVX2", "MKL_ENABLE_INSTRUCTIONS=AVX2"]
    assert variables[2][:3] == ["ATEN_CPU_CAPABILITY=default", "ONEDNN_MAX_CPU_ISA=SSE41", "MKL_ENABLE_INSTRUCTIONS=SSE4_2"]
    assert variables[2][3].startswith("NPY_DISABLE_CPU_FEATURES=")
    assert [c for c in runs[3] if c.startswith("threads=")] == ["threads=2"]
    with pytest.raises(ValueError, match="spread is not run in the paper's recipe"):
        commands("spread", "gpu")
    calls = []
    monkeypatch.setattr(subprocess, "run", lambda cmd, **kw: calls.append((cmd, kw["env"])))
    assert reproduce.main(["spread"]) == 0
    (cmd, env), = [c for c in calls if "hydra.run.dir=runs/train/multirun/cpu_tier-spread/1" in c[0]]
    assert cmd[1:3] == ["train.py", "experiment=cpu_tier"]  # no variable left on the command line
    assert (env["ATEN_CPU_CAPABILITY"], env["ONEDNN_MAX_CPU_ISA"], env["MKL_ENABLE_INSTRUCTIONS"]) == ("avx2", "AVX2", "AVX2")
    assert "$ ATEN_CPU_CAPABILITY=avx2 ONEDNN_MAX_CPU_ISA=AVX2 MKL_ENABLE_INSTRUCTIONS=AVX2 python train.py" in capsys.readouterr().out


def test_tables_share_the_runs_of_their_settings_but_the_spread_trains_each_environment():
    """reuse_runs=true on every training of a sweep table and on an evaluation table's reference
    (one training per setting across tables), reuse_records=true on the sweeps only; never on the spread, whose jobs are one setting
    trained again in each environment on purpose."""
    for table in ("methods", "weights", "seeds", "grid_level"):
        trains = [c for c in commands(table) if "train.py" in c]
        assert trains and all("reuse_runs=true" in c for c in trains), table
        # a sweep's jobs also take published records (metrics only); a reference, whose checkpoints are evaluated, not
        reference = [c for c in trains if any(a.startswith("hydra.sweep.dir=") and a.endswith("_reference") for a in c)]
        assert all(("reuse_records=true" in c) == (c not in reference) for c in trains), table
        # ... those published where the table goes: today's defaults (results/records), not
        # the former defaults' records of results/former/
        assert all(("paths.records_dir=results/records" in c) == (c not in reference) for c in trains), table
    # an evaluation table reads Table 1's five ours checkpoints, one reading of each a setting
    train, evaluate = (c for c in commands("grid_level") if "train.py" in c or "eval.py" in c)
    assert "method=ours" in train and "seed=0,1,2,3,4" in train
    ckpts = next(a for a in evaluate if a.startswith("ckpt_path=")).removeprefix("ckpt_path=").split(",")
    assert ckpts == [f"runs/train/multirun/cpu_tier_reference/{i}/checkpoints/last.ckpt" for i in range(5)]
    early = [c for c in commands("methods", "early") if "train.py" in c]
    assert early and all("paths.records_dir=results/early/records" in c for c in early)
    spread = [c for c in commands("spread") if "train.py" in c]
    assert len(spread) > 1 and not any("reuse_runs=true" in c for c in spread)


def test_the_cpu_training_sweeps_run_two_jobs_at_a_time_and_the_launcher_leaves_the_folder_alone():
    """The tier's and the early regime's training sweeps run under hydra/launcher=parallel (the
    faster in docs/benchmarks.md); the GPU's and the evaluation sweeps do not. The launcher is how
    a sweep runs: the folder the report reads is the sweep's name without it."""
    from equipose.platform.schema import sweep_id
    from equipose.reproduce import PARALLEL

    for regime in ("tier", "early", "gpu"):
        cmds = commands("methods", regime)
        sweeps = [c for c in cmds if c[:2] == ["train.py", "-m"]]
        assert sweeps and all((PARALLEL in c) == (regime != "gpu") for c in sweeps), (regime, sweeps)
    assert not any(PARALLEL in c for c in commands("grid_type", "tier"))  # the reference and its evaluation
    import os

    cmd = next(c for c in commands("methods", "tier") if c[:2] == ["train.py", "-m"])
    folder = next(c for c in commands("methods", "tier") if c[:2] == ["-m", "equipose.report"])[2]
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    named = sweep_id("cpu_tier", "methods", [a for a in cmd[2:] if not a.startswith(("experiment=", "sweep="))])
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    assert folder.endswith(named) and named == "cpu_tier-methods"


def test_all_runs_every_table_once_in_the_order_of_the_claims_weight(monkeypatch, capsys):
    import subprocess

    from equipose import reproduce

    assert sorted(reproduce.ORDER) == sorted(TABLES)  # a new table must be given its place
    calls = []
    monkeypatch.setattr(subprocess, "run", lambda cmd, **kw: calls.append(cmd))
    assert reproduce.main(["all"]) == 0
    published = [c[c.index("--table") + 1] for c in calls if "--table" in c]
    tier = [t for t in reproduce.ORDER if TABLES[t].cpu_experiment]
    assert published == tier
    assert published[:3] == ["convergence", "seeds", "methods"]  # the default's seeds first: every table shares them
    assert published.index("parametrization") < published.index("loss") < published.index("lmax")
    assert "fewshot_steps" not in published  # not run on the tier
