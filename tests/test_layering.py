"""Layering (docs/architecture.md, 'Layers'): layers import downward only.

``params -> beam -> fem -> model -> statespace -> analysis/loops/tuning -> plots -> cli``:
no layer below ``statespace`` imports python-control, only ``reactionboom/plots/`` imports
matplotlib, and nothing imports ``cli`` (except the cli package itself and ``__main__``).
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import reactionboom

PACKAGE = Path(reactionboom.__file__).resolve().parent
MODULES = sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)

LOW_LAYERS = [
    "reactionboom",
    "reactionboom.errors",
    "reactionboom.units",
    "reactionboom.params",
    "reactionboom.config",
    "reactionboom.beam",
    "reactionboom.fem",
    "reactionboom.gyroscopic",
    "reactionboom.model",
    "reactionboom.spectrum",
    "reactionboom.poles",
]


def module_name(path: Path) -> str:
    parts = ("reactionboom", *path.relative_to(PACKAGE).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> set[str]:
    """Absolute names of every module ``path`` imports, anywhere in it (functions included)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                parent = ".".join([*base, node.module] if node.module else base)
            else:
                parent = node.module
            out.add(parent)
            out.update(f"{parent}.{alias.name}" for alias in node.names)  # "from . import cli"
    return out


def test_module_discovery():
    names = {module_name(p) for p in MODULES}
    assert {"reactionboom.params", "reactionboom.cli", "reactionboom.cli._params", "reactionboom.__main__"} <= names


def test_import_resolution_of_relative_forms():
    main = PACKAGE / "__main__.py"
    assert "reactionboom.cli" in imported_modules(main)  # "from .cli import main"
    assert "reactionboom.config.document" in imported_modules(PACKAGE / "cli" / "_design.py")  # relative


@pytest.mark.parametrize("module", LOW_LAYERS)
def test_low_layers_do_not_import_control_or_matplotlib(module):
    code = (
        "import json, sys\n"
        f"import {module}\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('control', 'matplotlib'))))\n"
    )
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=60)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == []


def test_the_probe_can_see_an_import():
    # the subprocess check is not vacuous: importing matplotlib is seen in sys.modules
    code = "import sys, matplotlib; print('matplotlib' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == "True"


def _is(name: str, top: str) -> bool:
    return name == top or name.startswith(top + ".")


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_only_plots_import_matplotlib(path):
    in_plots = path.relative_to(PACKAGE).parts[0] == "plots"
    text = path.read_text(encoding="utf-8")
    statically = any(_is(m, "matplotlib") for m in imported_modules(path))
    textually = "import matplotlib" in text or "from matplotlib" in text
    if not in_plots:
        assert not statically and not textually, f"{module_name(path)} imports matplotlib"


@pytest.mark.parametrize("path", MODULES, ids=[module_name(p) for p in MODULES])
def test_nothing_imports_cli(path):
    name = module_name(path)
    if _is(name, "reactionboom.cli") or name == "reactionboom.__main__":
        return
    offenders = sorted(m for m in imported_modules(path) if _is(m, "reactionboom.cli"))
    assert not offenders, f"{name} imports {offenders}"


BELOW_STATESPACE = ("errors", "units", "params", "law", "config/reading", "config/satellite", "config/loop_tables",
                    "config/spec", "config/document", "config/uncertainty", "beam", "fem", "gyroscopic", "model",
                    "convergence", "spectrum",
                    "poles")


@pytest.mark.parametrize("stem", BELOW_STATESPACE)
def test_layers_below_statespace_do_not_import_control_statically(stem):
    path = PACKAGE / f"{stem}.py"
    package = PACKAGE / stem
    if package.is_dir():  # a module that became a package: every module in it
        paths = sorted(package.rglob("*.py"))
    elif path.exists():
        paths = [path]
    else:
        raise AssertionError(f"reactionboom/{stem}: no such module or package (update BELOW_STATESPACE)")
    imported = set().union(*(imported_modules(p) for p in paths))
    assert not any(_is(m, "control") for m in imported)
    assert not any(_is(m, "reactionboom.statespace") or _is(m, "reactionboom.plots") for m in imported)


def test_params_is_the_bottom_layer():
    # params/units/errors import nothing of reactionboom above them (docs/architecture.md, 'Layers')
    allowed = {"reactionboom", "reactionboom.errors", "reactionboom.units", "reactionboom.params"}
    known = {module_name(p) for p in MODULES}
    for stem in ("errors", "units", "params"):
        inner = {m for m in imported_modules(PACKAGE / f"{stem}.py") if m in known}
        assert inner <= allowed, (stem, inner)
