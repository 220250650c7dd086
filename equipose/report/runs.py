"""How a table's jobs are run, in each regime (:class:`Table`, each table's ``"run"`` in
:data:`~equipose.report.paper_tables.PAPER_TABLES`, beside its paper rows and claims; the
commands are :func:`equipose.reproduce.commands`'s)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Table", "capped_dispatch", "CACHE_WIGNER", "SYMSOL_64", "REAL_MESHES_64"]


@dataclass(frozen=True)
class Table:
    """How one published table is made: its sweep, and per regime its experiment and the
    overrides added to the sweep's. ``cpu_*``: the CPU tier (``cpu_experiment`` None: not run on
    the tier); ``early_*``: the early-training regime (``early_experiment`` None: not run there;
    ``early_extra`` None: ``cpu_extra``); ``gpu_*``: the paper's recipe. ``evaluation``: the sweep
    evaluates the reference checkpoints (``eval.py -m``) — Table 1's ours runs of
    ``reference_seeds``, trained first (or shared) by ``train.py -m experiment=<experiment>
    method=ours seed=...``. ``former_defaults``: the table is published on the tier's former
    defaults too (``results/former/``), not only on today's (``results/``)."""

    # the sweep's name (conf/sweep/<name>.yaml); None: the experiment's own sweep (its seeds)
    sweep: str | None
    cpu_extra: tuple = ()
    gpu_extra: tuple = ("seed=0,1,2",)  # the paper's experiments pin no seeds: three, as on the CPU
    cpu_experiment: str | None = "cpu_tier"
    early_experiment: str | None = "cpu_early"
    early_extra: tuple | None = None
    gpu_experiment: str | None = "modelnet10_ablation"
    evaluation: bool = False
    # an evaluation table's checkpoints: Table 1's ours runs of these seeds (CPU regimes; the
    # paper's recipe: its three), each read under every setting of the sweep (paired by seed)
    reference_seeds: tuple = (0, 1, 2, 3, 4)
    prepare: tuple = ()  # commands run first (CPU regimes), e.g. rendering a dataset
    # sweeps that add seeds to some rows (complete overrides after experiment= and sweep=), where
    # two rows' gap was within their spread over three seeds; the report pools their folders
    more_seeds: tuple = ()
    early_more_seeds: tuple = ()
    # instead of a sweep: one job of the experiment per (environment variables, threads), with
    # ``cpu_extra``, each its own process, in runs/train/multirun/<experiment>-<sweep>/<i>
    environments: tuple = ()
    # published on the tier's former defaults too (the spatial S² filter and the unit-block
    # degree weights: results/former/); False: a table first measured on the
    # new defaults, published in results/ only
    former_defaults: bool = True


def capped_dispatch(level: str) -> dict:
    """The environment variables that make this CPU compute as one whose SIMD stops at ``level``
    (``avx2``, or ``baseline``: no vector extension past SSE4.2) in torch's kernels, oneDNN's
    convolutions and MKL's matrix products (:data:`equipose.platform.provenance.DISPATCH_VARIABLES`),
    and at ``baseline`` numpy's dispatched targets too (``NPY_DISABLE_CPU_FEATURES``)."""
    if level == "avx2":
        return {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_ENABLE_INSTRUCTIONS": "AVX2"}
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
            "NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)}


# the evaluation tables on the CPU: the flat readout keeps the level-5 grid's Wigner matrix
# (4.3 GB) instead of recomputing it for every batch, and level 6 (18.9 M rotations, 34 GB as a
# matrix) is left out
CACHE_WIGNER = ("readout.cache_wigner=true",)
# the SYMSOL I set of the CPU tables, rendered at 64² (reused when already rendered so)
SYMSOL_64 = (("-m", "equipose.render", "symsol", "--out", "data/symsol_64", "--image-size", "64", "--train-views", "1000",
              "--test-views", "60", "--no-progress", "--if-missing"),)
# the PASCAL3D+ stand-in of the tier (experiment=cpu_tier_pascal), rendered once before its parallel jobs
PASCAL3D_SYNTH = (("-m", "equipose.render", "pascal3d-synth", "--out", "data/pascal3d_synth/PASCAL3D+_release1.1",
                   "--synthetic-out", "data/pascal3d_synth/syn_images_cropped_bkg_overlaid", "--no-progress", "--if-missing"),)
# the real-mesh check's set (make real-meshes): ten meshes of pybullet's wheel (the realmeshes
# extra), 700 + 100 views each at 64² (reused when already rendered from the same meshes so)
REAL_MESHES_64 = (("-m", "equipose.render.third_party", "data/pybullet_meshes"),
                  ("-m", "equipose.render", "meshes", "data/pybullet_meshes", "--out", "data/real_meshes_64", "--image-size", "64",
                   "--train-views", "700", "--test-views", "100", "--no-progress", "--if-missing"))
