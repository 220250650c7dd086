"""The structured schemas: defaults held against the code they configure, typos and wrong
values refused at composition, and every experiment and sweep config composing."""

import inspect
import os

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ValidationError

from equipose import so3
from equipose.nn import predictor_defaults
from equipose.nn.losses import build_loss
from equipose.platform.schema import LossSchema, ModelSchema, ReadoutSchema, sweep_id

from .conftest import CONF, compose_cfg

EVAL_SWEEPS = {"grid_level", "grid_type", "readout", "cross_dataset"}


def _defaults(fn, skip=()):
    return {k: p.default for k, p in inspect.signature(fn).parameters.items()
            if k not in skip and p.kind is p.KEYWORD_ONLY or (k not in skip and p.default is not p.empty)}


def _schema_defaults(schema):
    return {k: getattr(v, "value", v) for k, v in OmegaConf.to_container(OmegaConf.structured(schema)).items()}


def test_model_schema_is_the_predictor_signature():
    ours = _schema_defaults(ModelSchema)
    theirs = {k: d for k, (_, d) in predictor_defaults().items()}  # PosePredictor's signature + head_options
    for key in ("mapper_options", "head_options"):  # None in the signature, {} in the config
        theirs[key] = {} if theirs[key] is None else theirs[key]
    assert ours == theirs


def test_loss_schema_is_build_loss_signature():
    ours = _schema_defaults(LossSchema)
    theirs = _defaults(build_loss, skip=("head",))
    assert ours.pop("name") == "mse" and ours == theirs


def test_readout_schema_is_the_readout_signature():
    assert _schema_defaults(ReadoutSchema) == _defaults(so3.Readout)


@pytest.mark.parametrize("override,key", [
    ("dataset.invert_label=true", "invert_label"), ("dataset.label_frame=upside_down", "label_frame"),
    ("readout.method=argmax", "method"), ("readout.grid=voronoi", "grid"), ("readout.level=abc", "level"),
    ("loss.dleta=2", "dleta"), ("loss.name=focal", "name"), ("loss.delta=big", "delta"), ("trainer.fast_dev_rn=1", "fast_dev_rn"),
])
def test_typos_and_wrong_values_fail_at_composition_naming_the_key(override, key, tmp_path):
    with pytest.raises((ConfigCompositionException, ValidationError)) as err:
        compose_cfg("train", [override], tmp_path, tmp_path)
    assert key in str(err.value) + str(err.value.__cause__)


def test_lightning_options_work_without_a_plus(tmp_path):
    cfg = compose_cfg("train", ["trainer.fast_dev_run=true", "trainer.max_steps=7", "trainer.limit_train_batches=0.5",
                                "trainer.precision=bf16-mixed", "trainer.gradient_clip_val=1.0"], tmp_path, tmp_path)
    t = cfg.trainer
    assert (t.fast_dev_run, t.max_steps, t.limit_train_batches, t.precision, t.gradient_clip_val) == (True, 7, 0.5, "bf16-mixed", 1.0)


def test_readout_paper_is_the_flat_level_5_healpix_argmax(tmp_path):
    cfg = compose_cfg("eval", ["ckpt_path=x", "readout=paper"], tmp_path, tmp_path)
    r = so3.Readout(**OmegaConf.to_container(cfg.readout, enum_to_str=True))
    assert (r.method, r.level, r.grid_kind) == ("flat", 5, "healpix")
    default = compose_cfg("eval", ["ckpt_path=x"], tmp_path, tmp_path).readout
    assert (default.method.value, default.level) == ("hierarchical", 5)


def _names(group):
    return sorted(f[:-5] for f in os.listdir(os.path.join(CONF, group)) if f.endswith(".yaml"))


@pytest.mark.parametrize("name", _names("experiment"))
def test_every_experiment_composes(name, tmp_path):
    cfg = compose_cfg("train", [f"experiment={name}"], tmp_path, tmp_path)
    for key in ("dataset", "model", "loss", "readout", "optimizer", "trainer", "module"):
        OmegaConf.to_container(cfg[key], resolve=True)
    assert cfg.hydra.runtime.choices.experiment == name


def _sweep_values(value):
    value = str(value)
    if value.startswith("range("):
        lo, hi = (int(v) for v in value[6:-1].split(","))
        return [str(v) for v in range(lo, hi)]
    return value.split(",")


@pytest.mark.parametrize("name", _names("sweep"))
def test_every_sweep_composes_and_names_real_keys(name, tmp_path):
    root = "eval" if name in EVAL_SWEEPS else "train"
    base = ["ckpt_path=x"] if root == "eval" else []
    if name == "fewshot":
        base.append("experiment=modelnet10_fewshot")
    if name == "symsol_loss":
        base.append("experiment=symsol1")
    cfg = compose_cfg(root, [*base, f"sweep={name}"], tmp_path, tmp_path)
    params = cfg.hydra.sweeper.params
    assert params, f"sweep={name} sweeps nothing"
    job = []
    for key, value in params.items():
        values = _sweep_values(value)
        if "/" in key or key in ("dataset", "loss", "readout", "model", "method", "lever"):
            assert set(values) <= set(_names(key)), (key, values)
        else:
            absent = object()  # a key that exists may hold null (loss.weights_from's default)
            assert OmegaConf.select(cfg, key, default=absent, throw_on_missing=False) is not absent or key == "seed", key
        job.append(f"{key}={values[-1]}")
    composed = compose_cfg(root, [*base, *job], tmp_path, tmp_path)  # one job of the sweep composes
    OmegaConf.to_container(composed.readout, resolve=True)


@pytest.mark.parametrize("experiment", ["symsol1", "symsol2", "cpu_early_symsol1"])
def test_symsol_loss_sweep_runs_each_loss_on_each_symsol_experiment(experiment, tmp_path):
    cfg = compose_cfg("train", [f"experiment={experiment}", "sweep=symsol_loss"], tmp_path, tmp_path)
    losses = _sweep_values(cfg.hydra.sweeper.params["loss"])
    for loss in losses:
        job = compose_cfg("train", [f"experiment={experiment}", f"loss={loss}"], tmp_path, tmp_path)
        assert job.hydra.runtime.choices.loss == loss
        assert job.dataset.name.startswith("symsol"), job.dataset.name
    assert {"mse", "dist", "joint"} <= set(losses)


def test_sweep_folder_is_the_same_for_the_same_command(monkeypatch):
    monkeypatch.delenv("EQUIPOSE_SWEEP_ID", raising=False)
    a = sweep_id("demo", "loss", ["loss=mse,l1", "seed=0,1", "paths.data_dir=/a"])
    monkeypatch.delenv("EQUIPOSE_SWEEP_ID")
    b = sweep_id("demo", "loss", ["seed=0,1", "loss=mse,l1", "paths.data_dir=/elsewhere", "skip_if_done=false"])
    monkeypatch.delenv("EQUIPOSE_SWEEP_ID")
    c = sweep_id("demo", "loss", ["loss=mse,huber", "seed=0,1"])
    monkeypatch.delenv("EQUIPOSE_SWEEP_ID")
    assert a == b and a != c and a.startswith("demo-loss-") and sweep_id(None, None, []) == "default-cli"
    # the jobs of a running sweep (their own overrides) land in the sweep's folder
    assert sweep_id("demo", "loss", ["loss=l1", "seed=1"]) == "default-cli"


def test_the_default_model_config_is_the_paper_predictor(tmp_path):
    cfg = compose_cfg("train", [], tmp_path, tmp_path)
    model = OmegaConf.to_container(cfg.model, resolve=True)
    theirs = {k: d for k, (_, d) in predictor_defaults().items()}  # PosePredictor's signature + head_options
    mapper_options = model.pop("mapper_options")
    theirs.pop("mapper_options")
    assert model.pop("head_options") == {} and theirs.pop("head_options") is None  # the Wigner head takes none
    assert model == theirs
    # the spherical mapper's options are its own defaults
    sig = _defaults(__import__("equipose.nn", fromlist=["SphericalMapper"]).SphericalMapper)
    assert all(sig[k] == v for k, v in mapper_options.items()), mapper_options


@pytest.mark.parametrize("trainer", ["cpu", "gpu", "ddp"])
def test_every_trainer_has_the_channels_last_backbone(trainer, tmp_path):
    from hydra.utils import instantiate

    cfg = compose_cfg("train", [f"trainer={trainer}", "model/backbone=resnet18", "image_size=32", "model.channels=8", "lmax=2"],
                      tmp_path, tmp_path)
    assert cfg.module.channels_last is True
    module = instantiate(cfg.module, class_names=["a"], _convert_="all")
    assert module.channels_last is True


@pytest.mark.parametrize("trainer,cached", [("cpu", False), ("gpu", True)])
def test_the_paper_readout_keeps_a_half_precision_grid_matrix_on_a_gpu(trainer, cached, tmp_path):
    from equipose import so3

    cfg = compose_cfg("eval", ["ckpt_path=x", f"trainer={trainer}", "readout=paper"], tmp_path, tmp_path)
    readout = so3.Readout(**OmegaConf.to_container(cfg.readout, resolve=True))
    assert (readout.method, readout.level, readout.cache_wigner, readout.cache_dtype) == ("flat", 5, cached, "float16")


def test_cpu_early_is_the_tiers_network_with_the_early_tables_departures(tmp_path):
    """The early tables' recipe (results/early/) builds the tier's network — the same parameters,
    initialised alike at the same seed — and optimizer, and departs from it exactly where
    docs/fidelity.md says: the degree weights, the symmetric targets, every hemisphere point in
    training, the spatial S² filter, batch 16 for 3 epochs, version 1 of the models in the folder
    the tables read."""
    import torch
    from hydra.utils import instantiate

    tier = compose_cfg("train", ["experiment=cpu_tier"], tmp_path, tmp_path)
    demo = compose_cfg("train", ["experiment=demo"], tmp_path, tmp_path)
    bench = compose_cfg("train", ["experiment=cpu_early"], tmp_path, tmp_path)
    # the tier trains the 14 epochs of results/former/convergence.md, and so does the demo (its seed 0):
    # the same module, schedule and trainer
    assert (tier.batch_size, tier.trainer.max_epochs, demo.trainer.max_epochs, bench.batch_size, bench.trainer.max_epochs) == (
        8, 14, 14, 16, 3)
    demo_module, tier_module = (OmegaConf.to_container(c.module, resolve=True) for c in (demo, tier))
    assert demo_module["scheduler"]["T_max"] == tier_module["scheduler"]["T_max"] == 14
    assert demo_module == tier_module
    assert OmegaConf.to_container(demo.trainer, resolve=True) == OmegaConf.to_container(tier.trainer, resolve=True)
    assert (tier.dataset.datamodule.render.models_version, bench.dataset.datamodule.render.models_version) == (2, 1)
    assert tier.dataset.datamodule.root == f"{tmp_path}/modelnet10_synth_v2_64"
    assert bench.dataset.datamodule.root == f"{tmp_path}/modelnet10_synth_64"  # where the early tables' runs read it

    built = []
    for cfg in (tier, bench):
        torch.manual_seed(0)
        module = instantiate(cfg.module, class_names=list(cfg.dataset.class_names), _convert_="all")
        opt = module.configure_optimizers()
        built.append((module, opt["optimizer"]))
    (a, opt_a), (b, opt_b) = built
    ha, hb = dict(a.hparams), dict(b.hparams)
    assert (ha["loss"]["weights"], ha["loss"]["symmetric"]) == ("uniform", "sample")
    assert (hb["loss"]["weights"], hb["loss"]["symmetric"]) == ("degree1_heavy", "set")
    assert (ha["model"]["mapper_options"]["train_subset"], hb["model"]["mapper_options"]["train_subset"]) == (20, None)
    assert (ha["model"]["s2_filter"], hb["model"]["s2_filter"]) == ("harmonic", "spatial")
    for h in (ha, hb):
        h["loss"] = {k: v for k, v in h["loss"].items() if k not in ("weights", "symmetric")}
        h["model"] = {**{k: v for k, v in h["model"].items() if k != "s2_filter"},
                      "mapper_options": {k: v for k, v in h["model"]["mapper_options"].items() if k != "train_subset"}}
    assert ha == hb  # otherwise the same model, readout, classes and data handling
    sa, sb = a.state_dict(), b.state_dict()
    assert sa.keys() == sb.keys()
    filter_key = "model.trunk.s2_conv.weight"
    assert (sa[filter_key].shape[-1], sb[filter_key].shape[-1]) == (49, 48)  # harmonic coefficients, kernel-grid values
    # the same network otherwise; the same init of every part before the S² filter (drawn in that order)
    before = [k for k in sa if k.startswith(("model.backbone.", "model.reduce.", "model.mapper."))]
    assert before and all(torch.equal(sa[k], sb[k]) for k in before)
    assert all(sa[k].shape == sb[k].shape for k in sa if k not in ("loss.weights", filter_key))
    assert not torch.equal(sa["loss.weights"], sb["loss.weights"])
    assert type(opt_a) is type(opt_b)
    assert [{k: v for k, v in g.items() if k != "params"} for g in opt_a.param_groups] == \
           [{k: v for k, v in g.items() if k != "params"} for g in opt_b.param_groups]
    assert bench.hydra.sweeper.params.seed == "0,1,2" and tier.hydra.sweeper.params.seed == "0,1,2"


def test_the_symsol_tier_is_the_tiers_recipe_on_symsol_i_rendered_on_first_use(tmp_path):
    """experiment=cpu_tier_symsol1 repeats cpu_tier's recipe keys (a dataset of another kind
    cannot inherit the tier's modelnet10-synth settings): every one of them agrees, and the module
    differs from the tier's only by what the data decides (its classes, symmetric by nature) and
    its 7 epochs (the tier's 14 were chosen on modelnet10-synth), its cosine schedule over them."""
    tier = compose_cfg("train", ["experiment=cpu_tier"], tmp_path, tmp_path)
    sym = compose_cfg("train", ["experiment=cpu_tier_symsol1"], tmp_path, tmp_path)
    assert (sym.image_size, sym.batch_size) == (tier.image_size, tier.batch_size)
    assert (sym.trainer.max_epochs, sym.scheduler.T_max, tier.trainer.max_epochs) == (7, 7, 14)
    for cfg in (sym, tier):
        cfg.trainer.max_epochs = cfg.scheduler.T_max = 0
    for key in ("model", "loss", "optimizer", "scheduler", "readout", "trainer"):
        assert OmegaConf.to_container(sym[key], resolve=True) == OmegaConf.to_container(tier[key], resolve=True), key
    a, b = (OmegaConf.to_container(c.module, resolve=True) for c in (sym, tier))
    data_keys = {"data", "loglik_level", "class_names"}  # the dataset's name, frame and classes; SYMSOL's log-likelihood
    assert {k: v for k, v in a.items() if k not in data_keys} == {k: v for k, v in b.items() if k not in data_keys}
    assert a["data"]["normalize"] == b["data"]["normalize"] == "imagenet"
    assert sym.hydra.sweeper.params.seed == tier.hydra.sweeper.params.seed
    dm = sym.dataset.datamodule
    assert (sym.dataset.name, sym.dataset.loglik_level, dm.root, dm.normalize) == ("symsol1", 3, f"{tmp_path}/symsol_64", "imagenet")
    assert list(dm.render.shapes) == list(dm.shapes) and dm.render.image_size == 64


def test_a_symsol_set_is_rendered_on_first_use_and_a_folder_of_other_settings_refused(tmp_path):
    from equipose.platform.datamodules import SymsolDataModule

    root = str(tmp_path / "symsol_32")
    render = {"shapes": ["tet"], "train_views": 3, "test_views": 2, "image_size": 32}
    dm = SymsolDataModule(root, shapes=["tet"], image_size=32, render=render)
    dm.prepare_data()
    dm.setup("test")
    assert len(dm.test_set) == 2 and dm.test_set[0]["img"].shape[-1] == 32
    dm.prepare_data()  # rendered as asked: nothing to do
    with pytest.raises(ValueError, match=r"rendered with other settings \(train_views: 3 on disk, 5 asked"):
        SymsolDataModule(root, shapes=["tet"], image_size=32, render={**render, "train_views": 5}).prepare_data()


def test_cpu_early_fewshot_steps_is_cpu_early_at_the_recipes_optimizer_steps(tmp_path):
    """The equal-steps few-shot setting (results/fewshot_steps.md) trains every views-per-model
    for as many optimizer steps as cpu_early trains on the full 50-view set — 3 epochs of its
    training split (the images less the validation fraction) at batch 16 — with the cosine
    schedule over those steps and validation after every epoch's worth of the full set's steps;
    everything else is cpu_early."""
    import math

    bench = compose_cfg("train", ["experiment=cpu_early"], tmp_path, tmp_path)
    steps = compose_cfg("train", ["experiment=cpu_early_fewshot_steps", "dataset.datamodule.views_per_model=3"], tmp_path, tmp_path)
    dm, render = bench.dataset.datamodule, bench.dataset.datamodule.render
    images = len(bench.dataset.class_names) * render.models_per_class * render.train_views
    per_epoch = math.ceil(round(images * (1 - dm.val_fraction)) / bench.batch_size)
    assert steps.trainer.max_steps == bench.trainer.max_epochs * per_epoch == 1689  # the recipe's runs end at global step 1689
    assert (steps.trainer.max_epochs, steps.trainer.check_val_every_n_epoch, steps.trainer.val_check_interval) == (-1, None, per_epoch)
    assert (steps.module.scheduler.T_max, steps.module.scheduler_interval) == (1689, "step")
    assert (bench.module.scheduler.T_max, bench.module.scheduler_interval) == (3, "epoch")

    def rest(cfg):
        out = OmegaConf.to_container(cfg, resolve=True)
        for k in ("max_epochs", "max_steps", "check_val_every_n_epoch", "val_check_interval"):
            out["trainer"].pop(k)
        out["module"].pop("scheduler_interval"), out["module"]["scheduler"].pop("T_max"), out["scheduler"].pop("T_max")
        out["dataset"]["datamodule"].pop("views_per_model")
        for k in ("name", "hydra", "logger"):
            out.pop(k)
        return out

    assert rest(steps) == rest(bench)


@pytest.mark.parametrize("override,key", [
    ("batch_size=many", "batch_size"), ("seed=first", "seed"), ("model.lmax=six", "lmax"),
    ("model.equivariant=maybe", "equivariant"), ("readout.top_k=1.5", "top_k"), ("skip_if_done=perhaps", "skip_if_done"),
])
def test_the_schema_refuses_a_value_of_the_wrong_type_naming_the_key(override, key, tmp_path):
    with pytest.raises((ConfigCompositionException, ValidationError)) as err:
        compose_cfg("train", [override], tmp_path, tmp_path)
    message = str(err.value) + str(err.value.__cause__)
    assert key in message and override.split("=")[1] in message  # the key and the value refused


@pytest.mark.parametrize("cores,cap,workers", [(1, 4, 0), (2, 4, 1), (3, 2, 2), (16, 4, 4), (64, 2, 2)])
def test_num_workers_default_to_the_machines_cores_less_one_capped(cores, cap, workers, monkeypatch, tmp_path):
    from equipose.platform import schema

    monkeypatch.setattr(schema.os, "sched_getaffinity", lambda pid: set(range(cores)), raising=False)
    assert schema.cpus(cap) == workers
    if cores == 3:  # composing is the slow part: once, for a machine whose cores and cap differ
        cfg = compose_cfg("train", ["dataset=modelnet10_synth"], tmp_path, tmp_path)
        assert cfg.dataset.datamodule.num_workers == workers  # resolved when read, on this machine
        assert compose_cfg("train", ["dataset.datamodule.num_workers=3"], tmp_path, tmp_path).dataset.datamodule.num_workers == 3


def test_a_run_recorded_with_other_loader_workers_or_progress_line_is_the_same_settings(tmp_path):
    """num_workers now resolves per machine, the epoch line is new, and last.ckpt moved from the
    best checkpoint's ``save_last`` to a callback of its own (the best one now chosen after each
    validation, ``save_on_train_epoch_end: false``): none changes what a run computes, so
    a finished run recorded with ``num_workers: 4``, no epoch line and the former checkpoint
    callbacks is still skipped (and resumed) as the same settings."""
    from equipose.platform.outputs import config_differences, config_fingerprint

    cfg = compose_cfg("train", [], tmp_path, tmp_path)
    here = OmegaConf.to_container(cfg, resolve=True)
    here.pop("hydra")
    former = {k: v for k, v in here["callbacks"].items() if k not in ("epoch_line", "last_checkpoint")}
    former["checkpoint"] = {**{k: v for k, v in former["checkpoint"].items() if k != "save_on_train_epoch_end"},
                            "save_last": True}
    older = {**here, "callbacks": former,
             "dataset": {**here["dataset"], "datamodule": {**here["dataset"]["datamodule"], "num_workers": 4}}}
    assert config_fingerprint(older) == config_fingerprint(here) and config_differences(older, here) == {}
    other = {**here, "seed": 7}
    assert config_differences(other, here) == {"seed": (7, 0)}  # what does change a result still counts


def test_experiments_pin_only_what_differs_from_their_recipe():
    """An experiment on a recipe base (conf/recipe/cpu.yaml, conf/recipe/paper.yaml) sets no key to
    the value its base already gives it: a repeated key is a copy that would drift."""
    import glob

    from equipose.platform.outputs import flatten_config

    bases = {name: flatten_config(OmegaConf.to_container(OmegaConf.load(f"{CONF}/recipe/{name}.yaml")))
             for name in ("cpu", "paper")}
    on_a_base = 0
    for path in sorted(glob.glob(f"{CONF}/experiment/*.yaml")):
        own = OmegaConf.to_container(OmegaConf.load(path))
        for name, base in bases.items():
            if f"/recipe/{name}" in own.get("defaults", []):
                on_a_base += 1
                own_keys = flatten_config({k: v for k, v in own.items() if k != "defaults"})
                repeated = {k: v for k, v in own_keys.items() if k in base and base[k] == v}
                assert not repeated, f"{path} repeats {repeated} of recipe/{name}"
    assert on_a_base >= 10


@pytest.mark.parametrize("former,name", [("cpu_bench", "cpu_early"), ("cpu_bench_symsol1", "cpu_early_symsol1"),
                                         ("cpu_bench_fewshot_steps", "cpu_early_fewshot_steps")])
def test_the_early_recipes_former_names_still_run_them_as_the_published_records_did(former, name, tmp_path):
    """results/early/'s records and commands name the early recipes by their former names: those
    names compose the same job (their recorded name, and the logger's run named after it, aside)."""
    old = OmegaConf.to_container(compose_cfg("train", [f"experiment={former}"], tmp_path, tmp_path), resolve=True)
    new = OmegaConf.to_container(compose_cfg("train", [f"experiment={name}"], tmp_path, tmp_path), resolve=True)
    assert (old.pop("name"), new.pop("name")) == (former, name)
    for key in ("hydra", "logger"):
        old.pop(key), new.pop(key)
    assert old == new


@pytest.mark.parametrize("group,schema", [("loss", "LossSchema"), ("readout", "ReadoutSchema")])
def test_group_files_set_no_key_to_the_schemas_default(group, schema):
    """A file of a typed group sets only what differs from its schema's defaults (the schema owns
    them: one place to read and to change a default)."""
    import dataclasses
    import glob

    from equipose.platform import schema as schemas

    defaults = {f.name: (f.default.value if hasattr(f.default, "value") else f.default)
                for f in dataclasses.fields(getattr(schemas, schema)) if f.default is not dataclasses.MISSING}
    for path in sorted(glob.glob(f"{CONF}/{group}/*.yaml")):
        own = OmegaConf.to_container(OmegaConf.load(path))
        repeated = {k: v for k, v in own.items() if k != "name" and k in defaults and defaults[k] == v}
        assert not repeated, f"{path} repeats the {schema} defaults {repeated}"


def _group_file(group: str, name: str) -> dict:
    """conf/<group>/<name>.yaml flattened, with the files of the same group its defaults list
    merged under it (a dataset file on another dataset file's settings)."""
    from equipose.platform.outputs import flatten_config

    own = OmegaConf.to_container(OmegaConf.load(f"{CONF}/{group}/{name}.yaml"))
    merged: dict = {}
    for base in own.get("defaults", []):
        if isinstance(base, str) and base != "_self_" and not base.startswith("/"):
            merged.update(_group_file(group, base))
    merged.update(flatten_config({k: v for k, v in own.items() if k != "defaults"}))
    return merged


def test_group_files_on_another_file_of_their_group_pin_only_what_differs():
    """A dataset file built on another (modelnet10_synth and meshes on modelnet10, symsol2 on
    symsol1, the few-shot set on modelnet10) sets no key to the value its base gives it."""
    import glob

    from equipose.platform.outputs import flatten_config

    on_a_base = 0
    for path in sorted(glob.glob(f"{CONF}/*/*.yaml")):
        group = path.split("/")[-2]
        own = OmegaConf.to_container(OmegaConf.load(path))
        bases = [b for b in own.get("defaults", []) if isinstance(b, str) and b != "_self_"
                 and os.path.isfile(f"{CONF}/{group}/{b}.yaml")]
        for base in bases:
            on_a_base += 1
            inherited = _group_file(group, base)
            own_keys = flatten_config({k: v for k, v in own.items() if k != "defaults"})
            repeated = {k: v for k, v in own_keys.items() if k in inherited and inherited[k] == v}
            assert not repeated, f"{path} repeats {repeated} of {group}/{base}"
    assert on_a_base >= 4


def test_experiments_pin_nothing_their_dataset_choice_gives():
    """An experiment that picks a dataset (``override /dataset: X``) sets no ``dataset.*`` key to
    the value dataset/X (with its bases) already gives it."""
    import glob

    from equipose.platform.outputs import flatten_config

    checked = 0
    for path in sorted(glob.glob(f"{CONF}/experiment/*.yaml")):
        own = OmegaConf.to_container(OmegaConf.load(path))
        choice = next((next(iter(d.values())) for d in own.get("defaults", [])
                       if isinstance(d, dict) and next(iter(d)) == "override /dataset"), None)
        if choice is None or "dataset" not in own:
            continue
        checked += 1
        given = {f"dataset.{k}": v for k, v in _group_file("dataset", choice).items()}
        pinned = flatten_config({"dataset": own["dataset"]})
        repeated = {k: v for k, v in pinned.items() if k in given and given[k] == v}
        assert not repeated, f"{path} repeats {repeated} of dataset/{choice}"
    assert checked >= 6


@pytest.mark.parametrize("override, message", [
    ("+foo=bar", r"unknown top-level key\(s\) \['foo'\] \(added with '\+'\?\): nothing reads them"),
    ("model.so3_kernel_max_beta=-1", r"`model.so3_kernel_max_beta` must be an angle in \(0, π\]"),
    ("model.so3_kernel_max_beta=4", r"`model.so3_kernel_max_beta` must be an angle in \(0, π\]"),
    ("trainer.max_epochs=0", r"`trainer.max_epochs=0` trains nothing"),
])
def test_values_nothing_reads_or_that_train_nothing_are_refused_in_one_line(override, message, tmp_path):
    from equipose.platform.schema import check_values

    from .conftest import compose_cfg

    cfg = compose_cfg("train", [override], tmp_path, tmp_path)
    with pytest.raises(ValueError, match=message) as err:
        check_values(cfg)
    assert "\n" not in str(err.value)
    check_values(compose_cfg("train", ["model.so3_kernel_max_beta=0.5", "trainer.max_epochs=1"], tmp_path, tmp_path))
