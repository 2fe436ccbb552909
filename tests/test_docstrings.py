"""Every public function and method documents each of its arguments (as python-control's
docstring tests do): an argument added without its line in the docstring fails here."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import pinmm

SKIP_MODULES = {"pinmm.paper", "pinmm.__main__"}  # the paper's equations: symbols, not options


def _public_callables():
    seen = set()
    for info in pkgutil.walk_packages(pinmm.__path__, "pinmm."):
        if info.name in SKIP_MODULES or any(p.startswith("_") for p in info.name.split(".")[1:]):
            continue
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name, None)
            if obj is None or id(obj) in seen or getattr(obj, "__module__", None) != mod.__name__:
                continue  # checked in its home module (a re-export is skipped here)
            seen.add(id(obj))
            if inspect.isclass(obj):
                for mname, meth in vars(obj).items():
                    if mname.startswith("_") and mname != "__init__":
                        continue
                    fn = meth.__func__ if isinstance(meth, (classmethod, staticmethod)) else meth
                    if inspect.isfunction(fn):
                        doc = inspect.getdoc(fn) if mname != "__init__" else inspect.getdoc(obj)
                        yield f"{mod.__name__}.{name}.{mname}", fn, doc
            elif inspect.isfunction(obj):
                yield f"{mod.__name__}.{name}", obj, inspect.getdoc(obj)


CALLABLES = sorted(_public_callables(), key=lambda c: c[0])


def _undocumented(fn, doc: str | None) -> list[str]:
    params = [p for p in inspect.signature(fn).parameters.values()
              if p.name not in ("self", "cls") and not p.name.startswith("_")
              and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    if not params:
        return []
    doc = doc or ""
    return [p.name for p in params if not re.search(rf"(?<![\w.]){re.escape(p.name)}(?!\w)", doc)]


@pytest.mark.parametrize("name, fn, doc", CALLABLES, ids=[c[0] for c in CALLABLES])
def test_every_argument_is_documented(name, fn, doc):
    missing = _undocumented(fn, doc)
    assert not missing, f"{name}: arguments {missing} are not in its docstring"


def test_the_check_finds_an_undocumented_argument():
    def documented(a, b=1):
        """Args: a: one. b: two."""

    def not_documented(a, zeta=1):
        """Args: a: one."""

    assert _undocumented(documented, documented.__doc__) == []
    assert _undocumented(not_documented, not_documented.__doc__) == ["zeta"]
