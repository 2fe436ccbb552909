"""The package's shape: imports go one way (README, "Architecture"), no cycles, the paper's
closed forms stay an independent check, no module reaches into another's privates."""

from __future__ import annotations

import ast
import functools
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "pinmm"

#: Layer of each top-level module or subpackage (README, "Architecture"); a module may import
#: only from its own layer or lower ones.
LAYERS = {
    "errors": 1, "params": 1, "_checks": 1, "_lazy": 1, "_codegen": 1, "signals": 1, "paths": 1,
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


@functools.lru_cache(maxsize=None)
def _imports(path: Path) -> frozenset[str]:
    """Top-level pinmm units imported by ``path`` (relative and absolute imports); parsed
    once per test run (the layer test and the paper's test read every module)."""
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
    return frozenset(out)


MODULES = sorted(p for p in PKG.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_imports_go_down_the_layers(path):
    unit = _unit(path)
    assert unit in LAYERS, f"{unit} has no layer in the README's architecture table"
    for dep in _imports(path) - {unit}:
        assert dep in LAYERS, (path, dep)
        # the applications may use the top level's names (the public API); the top level
        # never imports them (test_the_top_level_does_not_import_the_applications)
        assert LAYERS[dep] <= LAYERS[unit] or unit == "__init__" or \
            (unit == "apps" and dep == "__init__"), \
            f"{path.relative_to(PKG)} (layer {LAYERS[unit]}) imports {dep} (layer {LAYERS[dep]})"


def test_the_top_level_does_not_import_the_applications():
    assert _imports(PKG / "__init__.py").isdisjoint({"apps", "cli", "__main__"})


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


# ------------------------------------------------------------- the applications' surface
APPS = PKG / "apps"


def public_surface() -> dict[str, frozenset]:
    """The public API: module name -> the names it offers. ``pinmm`` offers its ``__all__``
    and its public units (a top-level module or subpackage whose name has no leading
    underscore); each public unit ``pinmm.X`` offers its ``__all__``. Nothing deeper
    (``pinmm.X.Y``) and nothing private is on the surface."""
    import importlib
    import pinmm
    units = sorted({p.relative_to(PKG).parts[0].removesuffix(".py")
                    for p in PKG.iterdir() if p.suffix == ".py" or (p / "__init__.py").exists()}
                   - {"__init__", "__main__", "apps", "cli"})
    units = [u for u in units if not u.startswith("_")]
    surface = {"pinmm": frozenset(pinmm.__all__) | frozenset(units)}
    for u in units:
        mod = importlib.import_module(f"pinmm.{u}")
        surface[f"pinmm.{u}"] = frozenset(getattr(mod, "__all__", ()))
    return surface


def off_surface_imports(source: str, package: str, surface: dict) -> list[str]:
    """The imports of ``source`` (the text of a module of the package ``package``, e.g.
    "pinmm.apps.report") that leave the public surface: a private name (leading
    underscore) imported from anywhere, or a pinmm module or name outside ``surface``.
    Imports between the applications' own modules (pinmm.apps...) are theirs."""
    bad = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            targets = [(a.name, None) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([base] if base else []))
            targets = [(base, a.name) for a in node.names]
        else:
            continue
        for mod, name in targets:
            if any(part.startswith("_") for part in mod.split(".")[1:]) or \
                    (name or "").startswith("_"):
                bad.append(f"{mod}:{name} (private)")
            elif mod == "pinmm.apps" or mod.startswith("pinmm.apps."):
                continue
            elif mod == "pinmm" or mod.startswith("pinmm."):
                if name is None:
                    ok = mod in surface
                else:
                    ok = mod in surface and name in surface[mod]
                if not ok:
                    bad.append(f"{mod}:{name} (not on the public surface)")
    return bad


def _package(path: Path) -> str:
    """The package a module file sits in (dotted), e.g. pinmm/apps/report/runs.py ->
    pinmm.apps.report (an ``__init__.py`` is in its own package)."""
    return ".".join(path.parent.relative_to(PKG.parent).parts)


APP_MODULES = sorted(APPS.rglob("*.py"))


@pytest.mark.parametrize("path", APP_MODULES, ids=lambda p: str(p.relative_to(PKG)))
def test_the_applications_use_the_public_api_only(path):
    bad = off_surface_imports(path.read_text(), _package(path), public_surface())
    assert not bad, f"{path.relative_to(PKG)} imports {bad}"


def test_the_surface_check_finds_private_and_deep_imports():
    surface = public_surface()
    assert "simulate" in surface["pinmm"] and "SIGNALS" in surface["pinmm.signals"]
    assert "pinmm._checks" not in surface and "pinmm.system.model" not in surface
    mod = "pinmm.apps.report"
    assert off_surface_imports("from ...simulate import simulate\n"
                               "from ... import MobileManipulator\n"
                               "from .text import fmt\nimport numpy\n", mod, surface) == []
    found = off_surface_imports(
        "from ..._checks import output_path\n"            # a private module
        "from ...signals import _COORD_UNITS\n"           # a private name
        "from ...system.model import MobileManipulator\n"  # deeper than a unit
        "from ...studies import run_forever\n"             # not in studies.__all__
        "import pinmm.integrate.driver\n", mod, surface)
    assert found == ["pinmm._checks:output_path (private)",
                     "pinmm.signals:_COORD_UNITS (private)",
                     "pinmm.system.model:MobileManipulator (not on the public surface)",
                     "pinmm.studies:run_forever (not on the public surface)",
                     "pinmm.integrate.driver:None (not on the public surface)"]


def _fresh_python(code: str) -> str:
    repo = PKG.parent
    env = dict(os.environ, PYTHONPATH=str(repo) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, env=env, cwd=repo, check=False)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_import_pinmm_loads_the_exception_tree_only():
    """``import pinmm`` and ``import pinmm.viz.guard`` (what meshcat's server subprocess runs)
    load neither Pinocchio, scipy nor yourdfpy: the public names come on first use."""
    heavy = "('pinocchio', 'scipy', 'yourdfpy', 'matplotlib', 'pandas', 'numpy')"
    for module in ("pinmm", "pinmm.viz.guard"):
        loaded = _fresh_python(f"import sys, {module}; "
                               f"print([m for m in {heavy} if m in sys.modules])")
        assert loaded == "[]", (module, loaded)


def test_the_public_names_resolve_whatever_is_imported_first():
    """``pinmm.simulate`` stays the function when the module of the same name is imported
    first (the import system binds a submodule on its package), and every name of __all__
    and every subpackage resolves."""
    out = _fresh_python(
        "from pinmm.simulate import run_forward\n"
        "import pinmm, pinmm.simulate as s, types\n"
        "assert callable(pinmm.simulate) and not isinstance(pinmm.simulate, types.ModuleType)\n"
        "assert pinmm.simulate is s and pinmm.simulate.__module__ == 'pinmm.simulate'\n"
        "assert all(getattr(pinmm, n) is not None for n in pinmm.__all__)\n"
        "assert isinstance(pinmm.road, types.ModuleType) and pinmm.road.ISO8608Road\n"
        "assert sorted(set(pinmm.__all__) - set(dir(pinmm))) == []\n"
        "try:\n    pinmm.no_such_name\nexcept AttributeError as e:\n    print(e)\n")
    assert out == "module 'pinmm' has no attribute 'no_such_name'"


def test_the_system_offers_its_lru_map_lazily():
    """pinmm.system's public name is the LRU map of the model cache (the design page keeps its
    runs in one), imported on first use: ``import pinmm.system`` loads no Pinocchio. A miss
    stores nothing; a put past maxsize drops the least recently used."""
    assert public_surface()["pinmm.system"] == {"LRU"}
    out = _fresh_python("import sys, pinmm.system as s\n"
                        "print('pinocchio' in sys.modules, s.LRU.__module__)")
    assert out == "False pinmm.system.cache"
    from pinmm.system import LRU
    from pinmm.system.cache import ModelCache
    assert issubclass(ModelCache, LRU)
    lru = LRU(2)
    lru.put("a", 1)
    assert lru.get("b") is None and lru.get("c", 0) == 0 and len(lru) == 1
    lru.put("b", 2)
    assert lru.get("a") == 1  # now the most recently used
    lru.put("c", 3)
    assert (lru.get("b"), lru.get("a"), lru.get("c")) == (None, 1, 3)


def test_the_records_are_named_by_pinmm_results_not_the_top_level():
    """A run's optional parts (SimulationResult.contact, .controller, .servo, .paper) are
    reached as attributes; their classes are named in pinmm.results, not re-exported at the
    top (users do not need to name them)."""
    surface = public_surface()
    records = {"ContactRecord", "ControllerRecord", "ServoRecord", "PaperRecord"}
    assert records <= surface["pinmm.results"]
    assert not records & surface["pinmm"]
