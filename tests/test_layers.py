"""The package's four layers are never crossed backwards: ``equipose.so3`` (pure math) imports
no other part of equipose, ``equipose.nn`` (modules) only ``so3``, ``equipose.data`` (formats →
tensors) only ``so3`` and ``nn``; none of the three imports Lightning, Hydra or OmegaConf. The
platform (Lightning, Hydra, metrics, the CLIs, the report, the benchmarks, the renderer) sits
above them. And the report and the SO(3) benchmark's child process, which need no training,
import without Lightning."""

import ast
import os
import subprocess
import sys

import pytest

PACKAGE = os.path.join(os.path.dirname(__file__), "..", "equipose")
LOWER = {"so3": set(), "nn": {"so3"}, "data": {"so3", "nn"}}
PLATFORM_LIBRARIES = {"lightning", "pytorch_lightning", "hydra", "omegaconf", "torchmetrics", "wandb"}


def imports(path: str, module: str) -> set:
    """Every module ``path`` imports (top level or inside a function), relative imports resolved
    against ``module`` (its dotted name)."""
    tree = ast.parse(open(path).read(), path)
    package = module.split(".") if path.endswith("__init__.py") else module.split(".")[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
                out.add(name)
                if not node.module:  # from . import x: x may be a submodule
                    out |= {f"{name}.{a.name}" for a in node.names}
            else:
                out.add(node.module)
    return out


def modules(layer: str):
    for root, _, files in os.walk(os.path.join(PACKAGE, layer)):
        for f in sorted(files):
            if f.endswith(".py"):
                path = os.path.join(root, f)
                rel = os.path.relpath(path, os.path.join(PACKAGE, ".."))[:-3].replace(os.sep, ".")
                yield path, rel.removesuffix(".__init__")


@pytest.mark.parametrize("layer", sorted(LOWER))
def test_a_lower_layer_imports_no_higher_one_and_no_platform_library(layer):
    crossings = []
    for path, module in modules(layer):
        for name in imports(path, module):
            parts = name.split(".")
            if parts[0] == "equipose" and len(parts) > 1 and parts[1] != layer and parts[1] not in LOWER[layer]:
                crossings.append(f"{module} imports {name}")
            if parts[0] in PLATFORM_LIBRARIES:
                crossings.append(f"{module} imports {name} (a platform library)")
    assert not crossings, f"equipose.{layer} may import only {sorted(LOWER[layer]) or 'nothing of equipose'}: {crossings}"


def test_the_import_scan_sees_relative_and_nested_imports(tmp_path):
    """The scan above would miss nothing it is meant to catch: a relative import two levels up
    and an import inside a function both resolve to their equipose modules."""
    f = tmp_path / "heads.py"
    f.write_text("from ..platform.module import PoseModule\n\ndef g():\n    import lightning\n    from . import losses\n")
    assert imports(str(f), "equipose.nn.heads") >= {"equipose.platform.module", "lightning", "equipose.nn.losses"}


@pytest.mark.parametrize("module", ["equipose.report", "equipose.bench.so3"])
def test_the_report_and_the_so3_benchmark_import_without_lightning(module):
    code = f"import sys, {module}; print(sorted(m for m in sys.modules if m.split('.')[0] in ('lightning', 'pytorch_lightning')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"importing {module} imports Lightning: {out.strip()[:300]}"
