"""Command line: ``python -m equipose.bench <suite> [--json] [suite options]``."""

from __future__ import annotations

import argparse
import json
import sys

import torch

from . import api as api_bench
from . import data as data_bench
from . import gpu_check
from . import levers as levers_bench
from . import model as model_bench
from . import predict as predict_bench
from . import reductions as reductions_bench
from . import so3 as so3_bench
from . import sweep as sweep_bench
from . import train as train_bench
from .timing import LoadWatch, spread_warnings, warning_lines, watching

SUITES = {"api": api_bench, "so3": so3_bench, "model": model_bench, "data": data_bench, "predict": predict_bench, "train": train_bench, "levers": levers_bench,
          "sweep": sweep_bench, "gpu-check": gpu_check, "reductions": reductions_bench}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m equipose.bench", description=__doc__)
    sub = parser.add_subparsers(dest="suite", required=True, metavar="suite")
    for name, module in SUITES.items():
        p = sub.add_parser(name, help=module.__doc__.strip().splitlines()[0])
        p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
        module.add_arguments(p)
    args = parser.parse_args(argv)
    module = SUITES[args.suite]
    # the load of the machine before and during the run (the bench's own threads taken off)
    watch = LoadWatch(own_threads=getattr(module, "own_threads", torch.get_num_threads))  # a suite may fill every core
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        with watching(watch):
            result = module.run(args)
    except ValueError as err:  # a request this machine cannot serve (no CUDA, no data): one message
        print(f"[equipose] error: {err}", file=sys.stderr)
        return 1
    except (HydraException, OmegaConfBaseException) as err:  # an experiment or override that does not compose
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        cause = f" ({str(err.__cause__).strip().splitlines()[0]})" if err.__cause__ and str(err.__cause__).strip() else ""
        print(f"[equipose] error: the configuration does not compose: {first}{cause}", file=sys.stderr)
        return 1
    lines = []
    if args.suite != "gpu-check":  # gpu-check runs the other benches, each with its own warnings
        spread, load = spread_warnings(result), watch.warnings()
        result["warnings"] = spread + load  # one entry per unsteady figure, then the load's
        lines = warning_lines(spread, load)
    if args.json:
        print(json.dumps(result, indent=None))
        for w in lines:
            print(f"[equipose] warning: {w}", file=sys.stderr)
    else:
        print(module.format_report(result))
        for w in lines:
            print(f"warning: {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
