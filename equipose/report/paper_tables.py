"""Every published table, defined once: how its jobs are run (``run``, a
:class:`~equipose.report.runs.Table`: its sweep and each regime's experiment, what ``make
reproduce`` runs), its claims, and the reference rows transcribed from the paper (Lee & Cho,
NeurIPS 2024) for reports to print beside ours. Each table names the override that labels its rows (``key``), its columns as
``{header: metrics.json test key}`` and its reference rows as ``{label: values}``, the values
in the order of ``ref_columns`` (the paper's own columns; the others print "n/a"); ``aliases``
(optional) names the paper's row of a row of ours labelled otherwise, for the figure and for the
claims, which name the paper's rows (:func:`~equipose.report.verdicts.decide`); ``per_seed`` makes one
row per seed; ``curve`` draws the figure as lines over the row key (the few-shot views) instead
of bars, one line per value of the ``series`` override (the method), which names the rows too;
``wall`` adds a column of minutes per run; ``environment`` (fields of a job's recorded
environment) makes one row per environment, followed by their ``μ ± σ`` (the key is then
``environment``), and ``command`` states how the table's jobs are run where their folder is not a
sweep; ``claims`` are the table's claims
(:mod:`equipose.report.claims`: what the verdicts of ``results/README.md`` are computed from);
``yardstick`` (the evaluation tables, one checkpoint and no seed spread) names the row
``(table, label)`` whose standard deviation over seeds stands in for the spread of a row of one
seed. The default
columns are the ModelNet10-SO(3) ones — Acc@3/5/10/15/30° and the median rotation error,
class means as the paper reports them — and, for rendered sets that record which classes are
rotationally symmetric, Acc@30° and the median over the other classes ("asymmetric"). Unless a
caption says otherwise the setting is the paper's ablation one: ModelNet10-SO(3), 20 training
views per CAD model, ResNet-50.

Table and figure numbers are the paper's: Tables 1–6 and Figs. 1–5 of the main text; the
appendix tables are named by their subject ("appendix table"). Not transcribed: the few-shot
experiment (the main text's Fig. 5 and its finer-threshold twin in the appendix) is published as a
plot only, without numbers; ``fewshot`` lays our sweep out by
views per CAD model with no reference rows, and ``fewshot_steps`` the same sweep at equal
optimizer steps (``experiment=cpu_early_fewshot_steps``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields

from .claims import best, better, level, worst
from .runs import CACHE_WIGNER, PASCAL3D_SYNTH, REAL_MESHES_64, SYMSOL_64, Table, capped_dispatch

__all__ = ["PaperTable", "PAPER_TABLES", "table_columns", "reference_rows", "paper_label", "table_claims", "COLUMNS", "SHORT",
           "FINE", "ASYMMETRIC"]

COLUMNS = {"Acc@3": "acc3", "Acc@5": "acc5", "Acc@10": "acc10", "Acc@15": "acc15", "Acc@30": "acc30",
           "median": "median_deg", "asymmetric Acc@30": "asymmetric/acc30", "asymmetric median": "asymmetric/median_deg"}
SHORT = ("acc15", "acc30", "median_deg")  # the columns of most of the paper's tables
SYMSOL1_COLUMNS = {"avg": "loglik", **{shape: f"per_class/{shape}/loglik" for shape in ("cone", "cyl", "tet", "cube", "icosa")}}
FINE = ("acc3", "acc5", "acc10", "acc15", "acc30", "median_deg")  # its finer-threshold tables
ASYMMETRIC = "asymmetric/median_deg"  # the headline metric of ours: the median over the classes without rotational symmetry
YARDSTICK = ("seeds", "μ ± σ")  # the recipe's seed spread: the yardstick of the evaluation tables' one checkpoint
# the tier's own tables of one recipe (convergence, spread): accuracy, the median, and the share of half-turn flips
TIER_COLUMNS = {"Acc@15": "acc15", "Acc@30": "acc30", "median": "median_deg", "asymmetric Acc@15": "asymmetric/acc15",
                "asymmetric Acc@30": "asymmetric/acc30", "asymmetric median": ASYMMETRIC, "asymmetric ≥150°": "asymmetric/flip150"}

@dataclass(frozen=True)
class PaperTable(Mapping):
    """One published table (the module docstring says what each field means).

    Read as a mapping of the fields it was given (``spec["caption"]``, ``spec.get("claims", [])``,
    ``"run" in spec``), so that a field it does not set reads as absent; built with
    :meth:`of`, which refuses an unknown field by name.
    """

    caption: str
    key: str | None
    rows: dict = field(default_factory=dict)
    run: Table | None = None
    claims: tuple = ()
    columns: dict | None = None
    ref_columns: tuple | None = None
    aliases: dict | None = None
    per_seed: bool = False
    curve: bool = False
    series: str | None = None
    wall: bool = False
    environment: tuple | None = None
    command: str | None = None
    yardstick: tuple | None = None
    paired: bool | None = None  # rows read from the same runs (default: the evaluation tables)
    given: frozenset = field(default=frozenset(), repr=False, compare=False)

    @classmethod
    def of(cls, **spec) -> PaperTable:
        names = {f.name for f in fields(cls)} - {"given"}
        unknown = sorted(set(spec) - names)
        if unknown:
            raise TypeError(f"unknown PaperTable field(s) {unknown}; known: {sorted(names)}.")
        return cls(**spec, given=frozenset(spec))

    def __getitem__(self, name: str):
        if name not in self.given:
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self):
        return iter(sorted(self.given))

    def __len__(self) -> int:
        return len(self.given)

    def replace(self, **changes) -> PaperTable:
        """A copy with ``changes`` (fields given too)."""
        return PaperTable.of(**{**dict(self), **changes})


_SPECS = {
    "parametrization": {
        "run": Table("parametrization", early_more_seeds=(("model/head=wigner,rotmat", "seed=3,4"),)),
        "caption": "Table 3: output parametrizations",
        "key": "model/head",
        "claims": [best("wigner", ASYMMETRIC), best("wigner", "acc15"), best("wigner", "acc30"), worst("euler", ASYMMETRIC)],
        "rows": {"wigner": (0.6807, 0.6956, 22.27), "euler": (0.0010, 0.0072, 132.56), "quaternion": (0.0510, 0.1629, 75.95),
                 "axis_angle": (0.0124, 0.0815, 88.66), "rotmat": (0.3909, 0.5682, 37.54)},
    },
    "loss": {
        # on the tier the rows of its claims get seeds 3 and 4 (mse's are Table 1's ours runs of those
        # seeds, shared): at three seeds the default's slow seed 0 puts every interval across zero
        "run": Table("loss", more_seeds=(("loss=mse,l1,huber,cosine,geodesic", "seed=3,4"),)),
        "caption": "Table 4: loss functions",
        "key": "loss",
        # the paper's text: "While Huber and L1 losses are alternatives, they do not perform as well as MSE" (on
        # Acc@15/30; Huber has the lower median, 19.26° against 22.27°); cosine and geodesic far behind
        "claims": [better("mse", "l1", "acc15"), better("mse", "huber", "acc15"), level("mse", "l1", ASYMMETRIC),
                   better("mse", "cosine", ASYMMETRIC), better("mse", "geodesic", ASYMMETRIC)],
        "rows": {"mse": (0.6807, 0.6956, 22.27), "l1": (0.6796, 0.6933, 22.12), "huber": (0.6710, 0.6873, 19.26),
                 "cosine": (0.4414, 0.4978, 64.29), "geodesic": (0.0009, 0.0071, 132.65)},
    },
    "equivariant": {
        "run": Table("equivariant"),
        "caption": "Table 5 (first group): without the SO(3)-equivariant layers",
        "key": "model.equivariant",
        "claims": [better("true", "false", ASYMMETRIC), better("true", "false", "acc15")],
        "rows": {"true": (0.6807, 0.6956, 22.27), "false": (0.1056, 0.1308, 149.25)},
    },
    "grid_type": {
        "run": Table("grid_type", CACHE_WIGNER, (), evaluation=True),
        "caption": "Table 5 (second group): SO(3) grid at inference",
        "key": "readout.grid",
        "yardstick": YARDSTICK,
        "claims": [level("healpix", "random", ASYMMETRIC), level("healpix", "fibonacci", ASYMMETRIC)],
        "rows": {"healpix": (0.6807, 0.6956, 22.27), "random": (0.6797, 0.6946, 22.16), "fibonacci": (0.6785, 0.6932, 22.15)},
    },
    "lmax": {
        # the early recipe's per-degree loss weights have L + 1 = 7 entries: every L of its table uses
        # uniform weights; the tier's (the paper's reading, 1/(2l+1)²) are defined for every L
        "run": Table("lmax", ("lmax=1,2,4,6,8",), ("lmax=1,2,3,4,5,6,7,8", "seed=0,1,2"),
                     early_extra=("lmax=1,2,4,6,8", "loss.weights=uniform")),
        "caption": "Appendix table: maximum frequency L",
        "key": "lmax",
        "claims": [better("2", "1", "acc15"), better("4", "2", "acc15"), level("6", "8", "acc15")],
        "rows": {"1": (0.3637, 0.5598, 38.76), "2": (0.5850, 0.6839, 29.00), "3": (0.6302, 0.6972, 26.34),
                 "4": (0.6670, 0.6998, 23.63), "5": (0.6816, 0.7014, 22.23), "6": (0.6807, 0.6956, 22.27),
                 "7": (0.6731, 0.6870, 21.69), "8": (0.6724, 0.6848, 21.46), "9": (0.6761, 0.6884, 25.34),
                 "10": (0.6701, 0.6817, 21.89), "11": (0.6625, 0.6736, 21.51), "12": (0.5815, 0.5956, 55.23),
                 "13": (0.5390, 0.5586, 55.53), "14": (0.5228, 0.5427, 58.38)},
    },
    "grid_level": {
        "run": Table("grid_level", ("readout.level=range(0,6)", *CACHE_WIGNER), (), evaluation=True),
        "caption": "Appendix table: SO(3) HEALPix grid level at inference (full ModelNet10-SO(3), ResNet-50)",
        "key": "readout.level",
        "yardstick": YARDSTICK,
        "claims": [better("1", "0", ASYMMETRIC), better("2", "1", ASYMMETRIC), better("5", "2", ASYMMETRIC)],
        "ref_columns": FINE,
        "rows": {"0": (0.000, 0.002, 0.016, 0.055, 0.415, 45.9), "1": (0.002, 0.014, 0.122, 0.396, 0.765, 27.1),
                 "2": (0.026, 0.116, 0.615, 0.750, 0.767, 19.7), "3": (0.150, 0.464, 0.734, 0.757, 0.766, 17.1),
                 "4": (0.343, 0.611, 0.742, 0.758, 0.766, 15.8), "5": (0.424, 0.641, 0.746, 0.760, 0.767, 14.7),
                 "6": (0.443, 0.646, 0.746, 0.759, 0.768, 15.0)},
    },
    "grid_level_hierarchical": {
        # the coarse-to-fine readout past the paper's levels, on the same checkpoints as grid_level:
        # level 7 (151 M rotations, 0.47°) costs a few hundred scores an image
        "run": Table("grid_level_hierarchical", (), (), evaluation=True, early_experiment=None, former_defaults=False),
        "caption": ("SO(3) HEALPix grid level at inference with the hierarchical readout to level 7 (not a paper table; the "
                    "paper's rows: its flat grid levels 0–6, full ModelNet10-SO(3), ResNet-50)"),
        "key": "readout.level",
        "yardstick": YARDSTICK,
        "claims": [better("6", "5", "acc3", paper=("6", "5"), note="the paper's finer-threshold finding"),
                   better("7", "6", "acc3", paper=None, note="not a paper claim: past the paper's finest level"),
                   better("7", "5", "acc5", paper=None, note="not a paper claim: past the paper's finest level")],
        "ref_columns": FINE,
        "rows": {"0": (0.000, 0.002, 0.016, 0.055, 0.415, 45.9), "1": (0.002, 0.014, 0.122, 0.396, 0.765, 27.1),
                 "2": (0.026, 0.116, 0.615, 0.750, 0.767, 19.7), "3": (0.150, 0.464, 0.734, 0.757, 0.766, 17.1),
                 "4": (0.343, 0.611, 0.742, 0.758, 0.766, 15.8), "5": (0.424, 0.641, 0.746, 0.760, 0.767, 14.7),
                 "6": (0.443, 0.646, 0.746, 0.759, 0.768, 15.0)},
    },
    "readout": {
        "run": Table("readout", CACHE_WIGNER, (), evaluation=True),
        "caption": "Appendix table: argmax against gradient ascent at inference (full ModelNet10-SO(3))",
        "key": "readout.method",
        "yardstick": YARDSTICK,
        "claims": [better("refine", "flat", ASYMMETRIC)],
        "rows": {"flat": (0.7576, 0.7651, 12.79), "refine": (0.7591, 0.7660, 12.43)},
    },
    "backbone": {
        "caption": "Appendix table: ResNet-50 against a ViT backbone",
        "key": "model/backbone",
        "rows": {"resnet50": (0.6807, 0.6956, 22.27), "vit_b_16": (0.6384, 0.6525, 40.66)},
    },
    "mapper": {
        # the early recipe's spherical mapper (every hemisphere point) against the MLP
        "run": Table("mapper", early_extra=("model/mapper=spherical_dense,mlp",),  # the early recipe's mapper against the MLP
                     early_more_seeds=(("model/mapper=spherical_dense,mlp", "seed=3,4"),),
                     # on the tier its claims straddle zero at three seeds: seeds 3 and 4 (spherical's are
                     # Table 1's ours runs of those seeds, shared)
                     more_seeds=(("model/mapper=spherical,mlp", "seed=3,4"),)),
        "caption": "Appendix table: spherical against MLP mapper (paper rows: its 20-shot group, then its full-set group)",
        "key": "model/mapper",
        # the claims name the paper's rows: the early recipe's spherical_dense row meets them through
        # the aliases below, the tier's spherical row (20 random points, the paper's) is itself
        "claims": [better("spherical", "mlp", ASYMMETRIC), better("spherical", "mlp", "acc15")],
        # the 20-shot group (the ablations' setting) first: a row of ours meets its first match
        "rows": {"spherical": (0.6807, 0.6956, 22.27), "mlp": (0.6446, 0.6567, 44.52),
                 "spherical (full set)": (0.7590, 0.7800, 15.11), "mlp (full set)": (0.7396, 0.7457, 14.98)},
        "aliases": {"spherical_dense": "spherical"},  # the CPU recipe's spherical mapper (every hemisphere point)
    },
    "methods": {
        "run": Table("methods", early_more_seeds=(("method=ours,fisher", "seed=3,4"),)),
        "caption": ("Table 1 and the finer-threshold table (ModelNet10-SO(3)): ours and the peers on one backbone, data and "
                    "schedule (the paper's rows: each on its own backbone, named)"),
        "key": "method",
        "ref_columns": FINE,
        # fisher and laplace report ResNet-101 only: ours against them is the paper's ResNet-101 row
        "claims": [better("ours", "i2s", ASYMMETRIC), better("ours", "ipdf", ASYMMETRIC),
                   better("ours", "fisher", ASYMMETRIC, paper=("ours (ResNet-101)", "fisher — Mohlin et al. (ResNet-101)")),
                   better("ours", "laplace", ASYMMETRIC, paper=("ours (ResNet-101)", "laplace — Yin et al. (ResNet-101)")),
                   better("ours", "fisher", "acc15", paper=("ours (ResNet-101)", "fisher — Mohlin et al. (ResNet-101)")),
                   better("ours", "i2s", "acc3")],
        "rows": {"ours (ResNet-50)": (0.422, 0.640, 0.744, 0.759, 0.767, 15.1),
                 "i2s — Klee et al. (ResNet-50)": (0.310, 0.561, 0.705, 0.728, 0.736, 15.7),
                 "ipdf — Murphy et al. (ResNet-50)": (0.294, 0.534, 0.680, 0.719, 0.735, 21.5),
                 "fisher — Mohlin et al. (ResNet-101)": (0.164, 0.389, 0.615, 0.693, 0.757, 17.1),
                 "laplace — Yin et al. (ResNet-101)": (0.447, 0.611, 0.715, 0.742, 0.772, 12.7),
                 "ours (ResNet-101)": (0.513, 0.688, 0.763, 0.773, 0.780, 11.9)},
    },
    "degree_fit": {
        # the per-degree diagnostic of the Wigner-D methods of Table 1 (their methods-sweep jobs), from their test records
        "caption": ("The per-degree diagnostic of Table 1's Wigner-D methods: for each degree l, the projection of Ψ̂_l on the "
                    "truth's Ψ_l (fit, 1 = learned exactly; scale-dependent) and their cosine (scale-free), class means over the "
                    "classes without rotational symmetry (not a paper table)"),
        "key": "method",
        "columns": {**{f"fit l{l}": f"asymmetric/degree_fit_l{l}" for l in range(1, 7)},
                    **{f"cos l{l}": f"asymmetric/degree_cosine_l{l}" for l in range(1, 7)},
                    "asymmetric median": ASYMMETRIC},
        "claims": [],
        "rows": {},
    },
    "pascal_methods": {
        # on the CPU tier: the PASCAL3D+ stand-in (python -m equipose.render pascal3d-synth), ours and image2sphere
        "run": Table("methods", cpu_extra=("method=ours,i2s",), cpu_experiment="cpu_tier_pascal", early_experiment=None,
                     gpu_experiment="pascal_resnet101", prepare=PASCAL3D_SYNTH),
        "caption": ("Table 2 and its finer-threshold table (PASCAL3D+, ResNet-101); on the CPU tier measured on the "
                    "PASCAL3D+ stand-in — procedural models of the 12 classes rendered in the release's layout "
                    "(pascal3d-synth), not PASCAL3D+ — ours and image2sphere only"),
        "key": "method",
        "ref_columns": FINE,
        "claims": [better("ours", "i2s", "median_deg"), better("ours", "i2s", "acc15")],
        "rows": {"ours": (0.153, 0.310, 0.595, 0.754, 0.892, 8.6),
                 "i2s — Klee et al.": (0.134, 0.270, 0.580, 0.716, 0.867, 9.6),
                 "ipdf — Murphy et al.": (0.102, 0.242, 0.524, 0.672, 0.838, 10.2),
                 "fisher — Mohlin et al.": (0.089, 0.215, 0.484, 0.650, 0.827, 11.5),
                 "laplace — Yin et al.": (0.134, 0.292, 0.574, 0.714, 0.874, 9.3)},
    },
    "seeds": {
        # its own five seeds
        "run": Table("seeds", gpu_extra=()),
        "caption": "5-trial table (ModelNet10-SO(3) 20 views per model, ResNet-50): one row per seed",
        "key": "seed",
        "per_seed": True,
        "ref_columns": FINE,
        "rows": {"trial 1": (0.2299, 0.4632, 0.6490, 0.6807, 0.6956, 22.27), "trial 2": (0.2336, 0.4687, 0.6503, 0.6793, 0.6944, 21.97),
                 "trial 3": (0.2292, 0.4691, 0.6522, 0.6827, 0.6963, 21.00), "trial 4": (0.2252, 0.4593, 0.6465, 0.6802, 0.6949, 28.06),
                 "trial 5": (0.2375, 0.4699, 0.6535, 0.6847, 0.6978, 18.93), "μ": (0.2311, 0.4660, 0.6503, 0.6815, 0.6958, 22.49),
                 "σ": (0.0047, 0.0046, 0.0027, 0.0022, 0.0013, 3.92)},
    },
    "cross_dataset": {
        "caption": "Cross-dataset table (one checkpoint evaluated on each dataset; paper rows: training → evaluation set)",
        "key": "dataset",
        "rows": {"ModelNet → ModelNet": (0.7590, 0.7668, 15.08), "ModelNet → PASCAL3D+": (0.0004, 0.0019, 112.98),
                 "PASCAL3D+ → ModelNet": (0.0015, 0.0086, 130.44), "PASCAL3D+ → PASCAL3D+": (0.7495, 0.8965, 8.92)},
    },
    "fewshot": {
        "run": Table("fewshot", ("dataset.datamodule.views_per_model=3,5,10,20,50", "method=ours,i2s"),
                     ("method=ours,i2s", "seed=0,1,2"), gpu_experiment="modelnet10_fewshot"),
        "caption": "Fig. 5: few-shot training views per CAD model (the paper gives a plot, no numbers)",
        "key": "dataset.datamodule.views_per_model",
        "claims": [better(f"{v} (ours)", f"{v} (i2s)", ASYMMETRIC, paper=None, note="plot only (Fig. 5)")
                   for v in (3, 5, 10, 20, 50)],
        "series": "method",
        "curve": True,
        "rows": {},
    },
    "fewshot_steps": {
        # every row trains the 50-view recipe's steps
        "run": Table("fewshot", ("dataset.datamodule.views_per_model=3,10,50", "method=ours,i2s"),
                     ("method=ours,i2s", "seed=0,1,2"), cpu_experiment=None,
                     # the early regime only: at the paper's scale equal steps has no recipe of its own
                     # (modelnet10_fewshot trains equal epochs, the fewshot table's)
                     early_experiment="cpu_early_fewshot_steps", gpu_experiment=None),
        "caption": "Fig. 5's few-shot views per CAD model at equal optimizer steps (every row trains the 50-view recipe's 1 689 steps; not a paper table)",
        "key": "dataset.datamodule.views_per_model",
        "claims": [better(f"{v} (ours)", f"{v} (i2s)", ASYMMETRIC, paper=None, note="not a paper claim") for v in (3, 10, 50)],
        "series": "method",
        "curve": True,
        "rows": {},
    },
    "convergence": {
        "run": Table("convergence", early_experiment=None, gpu_extra=()),
        "caption": "The CPU tier's convergence: the same recipe trained for more epochs, each with its own cosine schedule (not a paper table)",
        "key": "trainer.max_epochs",
        "columns": TIER_COLUMNS,
        "claims": [],
        "rows": {},
        "wall": True,
    },
    "convergence_methods": {
        # Table 1's two leading methods on the new defaults at the tier's budget and at 3× it: the
        # 14-epoch jobs are the harmonic methods table's (shared), the 42-epoch ones their own
        "run": Table("convergence", ("method=ours,i2s", "trainer.max_epochs=14,42", "seed=0,1,2"), early_experiment=None,
                     gpu_extra=(), former_defaults=False,
                     # Table 1's seeds 3 and 4 at the tier's budget (shared): its verdict there at five seeds
                     more_seeds=(("method=ours,i2s", "trainer.max_epochs=14", "seed=3,4"),)),
        "caption": ("Table 1's ours and image2sphere on the new defaults (the harmonic S² filter, the readout's degree weights) "
                    "at the tier's 14 epochs and at 3 × 14 = 42, each with its own cosine schedule: Table 1's verdict at both "
                    "budgets (the tier's convergence rule asks whether tripling moves the median by more than 2°; not a paper table)"),
        "key": "trainer.max_epochs",
        "series": "method",
        "columns": TIER_COLUMNS,
        "claims": [better(f"{e} (ours)", f"{e} (i2s)", ASYMMETRIC, paper=None, note="Table 1's claim at this budget")
                   for e in (14, 42)],
        "rows": {},
        "wall": True,
    },
    "weight_schedule": {
        # the schedule's candidate against the default it would replace: the default's rows are
        # Table 1's ours runs on the new defaults (shared from results/records)
        # (on the paper's recipe: the sweep at its three seeds)
        "run": Table("weight_schedule", ("seed=0,1,2",), early_experiment=None, former_defaults=False),
        "caption": ("The coarse-to-fine degree weights: eq. 1 with the readout's weights (uniform) throughout (null) against a "
                    "schedule from the unit blocks (paper, 1/(2l+1)²) to them over the first half of training (paper): the "
                    "candidate default of the readings that trade early speed for late sharpness (not a paper table)"),
        "key": "loss.weights_from",
        "columns": TIER_COLUMNS,
        "claims": [better("paper", "null", ASYMMETRIC, paper=None, note="not a paper claim: the candidate against the default"),
                   better("paper", "null", "asymmetric/acc15", paper=None,
                          note="not a paper claim: the candidate against the default")],
        "rows": {},
        "wall": True,
    },
    "spread": {
        # one job per environment (its own SIMD, AVX2, no SIMD past SSE4.2, 2 threads), each its own process
        "run": Table("spread", ("seed=0", "trainer.max_epochs=3"), early_experiment=None, gpu_experiment=None,
                     environments=(((), 1), (tuple(capped_dispatch("avx2").items()), 1), ("baseline", 1), ((), 2))),
        "caption": "One tier job (seed 0, 3 epochs) in the environments of other CPUs: this machine's SIMD, capped at AVX2, at SSE4.2 (no vector extension past it, numpy at its baseline too), and at 2 threads (not a paper table)",
        "key": "environment",
        "environment": ("torch_cpu_capability", "numpy_simd", "torch_threads"),
        "command": "python -m equipose.reproduce spread",
        "columns": TIER_COLUMNS,
        "claims": [],
        "rows": {},
        "wall": True,
    },
    "real_meshes": {
        # the experiment's own sweep: its three seeds
        "run": Table(None, cpu_experiment="cpu_tier_real_meshes", early_experiment=None, gpu_experiment=None,
                     prepare=REAL_MESHES_64),
        "caption": "The CPU tier on ten real third-party meshes it was not designed on (pybullet's wheel, rendered in the ModelNet10-SO(3) layout, 700 training and 100 test views each; none has a rotational symmetry; not a paper table)",
        "key": "experiment",
        "columns": {"Acc@3": "acc3", "Acc@5": "acc5", "Acc@10": "acc10", "Acc@15": "acc15", "Acc@30": "acc30",
                    "median": "median_deg", "≥150°": "flip150"},
        "claims": [],
        "rows": {},
        "wall": True,
    },
    "converged_weights": {
        # the default weights' check at 3 × the tier's budget, on the tier: the weights table's three
        # leading readings at 42 epochs; uniform's rows are convergence_methods' 42-epoch ours runs (shared)
        "run": Table("converged_weights", early_experiment=None, gpu_experiment=None, former_defaults=False),
        "caption": ("The degree weights on the tier at 3 × its budget, 42 epochs: the readout's weights (uniform, the "
                    "default) against the unit blocks (paper, 1/(2l+1)²) and the plain D^l matrices (wigner_d, 1/(2l+1)), "
                    "all on image2sphere's harmonic S² filter — the default's check at the longer budget (not a paper table)"),
        "key": "loss.weights",
        "columns": {"Acc@3": "acc3", "Acc@5": "acc5", "Acc@10": "acc10", "Acc@15": "acc15", "Acc@30": "acc30",
                    "median": "median_deg", "asymmetric Acc@15": "asymmetric/acc15", "asymmetric median": ASYMMETRIC,
                    "asymmetric ≥150°": "asymmetric/flip150"},
        "claims": [best("uniform", ASYMMETRIC, paper=None, note="not a paper claim: the default's reading against the others"),
                   best("uniform", "asymmetric/acc15", paper=None,
                        note="not a paper claim: the default's reading against the others"),
                   # the real-mesh table's pair on the tier: the default's weights against the former default's
                   better("uniform", "paper", ASYMMETRIC, paper=None,
                          note="not a paper claim: the default's weights against the former default's"),
                   better("uniform", "paper", "asymmetric/acc15", paper=None,
                          note="not a paper claim: the default's weights against the former default's")],
        "rows": {},
        "wall": True,
    },
    "real_meshes_weights": {
        # the default weights' check at 3 × the tier's budget on data they were not chosen on: the
        # readout's weights against the unit blocks on the harmonic filter, 14 and 42 epochs;
        # uniform at 14 epochs is the real_meshes table's run on the new defaults (shared)
        "run": Table("real_meshes_weights", cpu_experiment="cpu_tier_real_meshes", early_experiment=None,
                     gpu_experiment=None, prepare=REAL_MESHES_64, former_defaults=False),
        "caption": ("The degree weights on the ten real meshes at the tier's 14 epochs and at 3 × 14 = 42: the readout's "
                    "weights (uniform, the default) against the unit blocks (paper, 1/(2l+1)²), both on image2sphere's "
                    "harmonic S² filter, each budget its own cosine schedule — the default's check on data it was not chosen on (not a paper table)"),
        "key": "trainer.max_epochs",
        "series": "loss.weights",
        "columns": {"Acc@3": "acc3", "Acc@5": "acc5", "Acc@10": "acc10", "Acc@15": "acc15", "Acc@30": "acc30",
                    "median": "median_deg", "≥150°": "flip150"},
        "claims": [better(f"{e} (uniform)", f"{e} (paper)", metric, paper=None,
                          note="not a paper claim: the default's weights against the former default's")
                   for e in (14, 42) for metric in ("median_deg", "acc15")],
        "rows": {},
        "wall": True,
    },
    "weights": {
        # seeds 3 and 4 of the readings of eq. 1 (the default's, uniform, shared from Table 1's runs):
        # the readings within their spread over three seeds on the new defaults
        "run": Table("weights", early_experiment=None, more_seeds=(("loss.weights=paper,wigner_d,uniform", "seed=3,4"),)),
        "caption": "The degree weights w_l of eq. 1: the paper's reading (1/(2l+1)²) and the others (not a paper table: the paper gives no values)",
        "key": "loss.weights",
        "columns": {"Acc@3": "acc3", "Acc@5": "acc5", "Acc@10": "acc10", "Acc@15": "acc15", "Acc@30": "acc30",
                    "median": "median_deg", "asymmetric Acc@15": "asymmetric/acc15", "asymmetric median": ASYMMETRIC,
                    "asymmetric ≥150°": "asymmetric/flip150"},
        "claims": [better("paper", "degree1_heavy", "acc15", paper=None, note="not a paper claim: the earlier recipe's list"),
                   better("paper", "degree1_heavy", ASYMMETRIC, paper=None, note="not a paper claim: the earlier recipe's list"),
                   best("paper", ASYMMETRIC, paper=None, note="not a paper claim: the former default's reading against the others"),
                   best("paper", "acc15", paper=None, note="not a paper claim: the former default's reading against the others"),
                   # the new defaults' reading (the readout's weights), against the others
                   best("uniform", ASYMMETRIC, paper=None, note="not a paper claim: the new default's reading against the others"),
                   best("uniform", "acc15", paper=None, note="not a paper claim: the new default's reading against the others")],
        "rows": {},
    },
    "levers": {
        # the early recipe's levers (conf/lever)
        "run": Table("levers", cpu_experiment=None, gpu_experiment=None),
        "caption": "Training-recipe levers (conf/lever) in the early-training setting, equal epochs, with each run's wall time (not a paper table)",
        "key": "lever",
        "claims": [better("batch8", "none", "acc15", paper=None, note="not a paper claim"),
                   better("ema", "none", ASYMMETRIC, paper=None, note="not a paper claim")],
        "rows": {},
        "wall": True,
    },
    "symsol1": {
        "run": Table("symsol_loss", cpu_experiment="cpu_tier_symsol1", early_experiment="cpu_early_symsol1",
                     gpu_experiment="symsol1", prepare=SYMSOL_64, early_more_seeds=(("loss=dist,joint", "seed=3,4"),),
                     # tier: dist and joint level within their spread over 3 seeds (+0.02 ± 0.22)
                     more_seeds=(("loss=dist,joint", "seed=3,4"),)),
        "caption": "Table 6 (SYMSOL I): average log-likelihood per loss (mse = the Wigner-D loss)",
        "key": "loss",
        "claims": [better("joint", "dist", "loglik"), better("dist", "mse", "loglik")],
        "columns": SYMSOL1_COLUMNS,
        "rows": {"mse": (2.54, 2.42, 2.68, 2.93, 2.67, 1.99), "dist": (3.41, 3.75, 3.10, 4.78, 3.27, 2.15),
                 "joint": (4.11, 4.43, 3.76, 5.59, 3.93, 2.85)},
    },
    "symsol1_methods": {
        "run": Table("methods", cpu_experiment="cpu_tier_symsol1", early_experiment="cpu_early_symsol1",
                     gpu_experiment="symsol1", prepare=SYMSOL_64),
        "caption": "SYMSOL I: average log-likelihood per method (paper rows: its Table 6; the peers' own SYMSOL numbers are not in it)",
        "key": "method",
        "claims": [better("i2s", "ours", "loglik"), best("ipdf", "loglik", paper=None, note="not a paper claim")],
        "columns": SYMSOL1_COLUMNS,
        "rows": {"ours (Wigner-D loss)": (2.54, 2.42, 2.68, 2.93, 2.67, 1.99), "i2s (distribution loss)": (3.41, 3.75, 3.10, 4.78, 3.27, 2.15),
                 "ours + distribution loss (joint)": (4.11, 4.43, 3.76, 5.59, 3.93, 2.85)},
    },
    "symsol2": {
        "caption": "Table 6 (SYMSOL II): average log-likelihood per loss (mse = the Wigner-D loss)",
        "key": "loss",
        "columns": {"avg": "loglik", "sphereX": "per_class/sphereX/loglik", "cylO": "per_class/cylO/loglik",
                    "tetX": "per_class/tetX/loglik"},
        "rows": {"mse": (-8.88, 4.51, -7.64, -23.52), "dist": (4.84, 3.74, 5.18, 5.61), "joint": (6.20, 6.66, 5.85, 6.11)},
    },
}
PAPER_TABLES = {name: PaperTable.of(**spec) for name, spec in _SPECS.items()}


def table_columns(table: str | None) -> dict:
    """``{header: metrics.json test key}`` of a paper table (the default columns without one)."""
    if table is None:
        return dict(COLUMNS)
    if table not in PAPER_TABLES:
        raise ValueError(f"unknown table {table!r}; choose one of {sorted(PAPER_TABLES)}.")
    return dict(PAPER_TABLES[table].get("columns", COLUMNS))


def reference_rows(table: str | None) -> dict:
    """``{label: {metrics.json test key: value}}``: a table's paper rows by column."""
    if table is None:
        return {}
    ref = PAPER_TABLES[table]
    keys = ref.get("ref_columns") or (tuple(ref["columns"].values()) if "columns" in ref else SHORT)
    return {label: dict(zip(keys, values)) for label, values in ref["rows"].items()}


def paper_label(table: str, label: str) -> str | None:
    """The paper row of one of our rows: the row of the same label, or whose label starts with it
    and a space (``ours`` → ``ours (ResNet-50)``), after the table's ``aliases``; None without one."""
    ref = PAPER_TABLES[table]
    label = ref.get("aliases", {}).get(label, label)
    for ref_label in ref["rows"]:
        if ref_label == label or ref_label.startswith(label + " "):
            return ref_label
    return None


def table_claims(table: str) -> list:
    """The table's claims (:class:`~equipose.report.claims.Claim`), their paper rows resolved:
    a claim that leaves ``paper`` empty gets the paper rows matching its rows (:func:`paper_label`;
    "best of" every row: the paper's every other row), or ``None`` where the paper has no such row."""
    import dataclasses

    out = []
    for claim in PAPER_TABLES[table].get("claims", []):
        if claim.paper == ():
            labels = tuple(paper_label(table, r) for r in claim.rows)
            if claim.kind in ("best", "worst") and len(claim.rows) == 1 and labels[0]:  # among every other row
                labels = (labels[0], *(r for r in PAPER_TABLES[table]["rows"] if r != labels[0]))
            claim = dataclasses.replace(claim, paper=labels if all(labels) and len(labels) > 1 else None)
        out.append(claim)
    return out
