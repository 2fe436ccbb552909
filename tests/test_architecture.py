"""The package's shape: imports go one way (README, "Architecture"), no cycles, the paper's
closed forms stay an independent check, no module reaches into another's privates."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "pinmm"

#: Layer of each top-level module or subpackage (README, "Architecture"); a module may import
#: only from its own layer or lower ones.
LAYERS = {
    "errors": 1, "params": 1, "_checks": 1, "signals": 1,
    "road": 2, "system": 2,
    "tasks": 3, "kinematics": 3,
    "results": 4, "formulations": 4, "control": 4,
    "integrate": 5, "paper_scheme": 5,
    "simulate": 6,
    "linear": 7, "studies": 7,
    "plots": 8, "viz": 8,
    "apps": 9,
    "cli": 10, "__main__": 10, "__init__": 11,
    "paper": 1,
}


def _unit(path: Path) -> str:
    rel = path.relative_to(PKG)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path) -> set[str]:
    """Top-level pinmm units imported by ``path`` (relative and absolute imports)."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(PKG)
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                if node.module and node.module.startswith("pinmm."):
                    out.add(node.module.split(".")[1])
                elif node.module == "pinmm":
                    out.update(a.name for a in node.names)
                continue
            depth = len(rel.parts) - 1  # folders below pinmm/
            up = node.level - 1
            if up > depth:
                continue
            base = list(rel.parts[:depth - up]) if up <= depth else []
            parts = base + (node.module.split(".") if node.module else [])
            if parts:
                out.add(parts[0].removesuffix(".py"))
            else:  # "from .. import x": x is a unit, or a name of the package root
                for a in node.names:
                    out.add(a.name if (PKG / a.name).exists() or (PKG / f"{a.name}.py").exists()
                            else "__init__")
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("pinmm."):
                    out.add(a.name.split(".")[1])
    return out


MODULES = sorted(p for p in PKG.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_go_down_the_layers(path):
    unit = _unit(path)
    assert unit in LAYERS, f"{unit} has no layer in the README's architecture table"
    for dep in _imports(path) - {unit}:
        assert dep in LAYERS, (path, dep)
        assert LAYERS[dep] <= LAYERS[unit] or unit == "__init__", \
            f"{path.relative_to(PKG)} (layer {LAYERS[unit]}) imports {dep} (layer {LAYERS[dep]})"


def test_the_paper_is_an_independent_check():
    for path in MODULES:
        if _unit(path) != "paper":
            assert "paper" not in _imports(path), f"{path} imports pinmm.paper"
    assert _imports(PKG / "paper.py") <= {"params", "errors"}


def test_no_module_reads_another_modules_privates():
    """The known ones from before the restructure: model._fid, ._weight, ._suspension, ._fext,
    prob._twin, and reassigning mm.road."""
    pattern = re.compile(r"\b(?!self\b)(mm|model|prob|problem|lm)\.(_fid|_jid|_weight|_suspension|"
                         r"_fext|_twin)\b|\bmm\.road\s*=")
    for path in MODULES:
        for i, line in enumerate(path.read_text().splitlines(), 1):
            assert not pattern.search(line), f"{path.relative_to(PKG)}:{i}: {line.strip()}"
