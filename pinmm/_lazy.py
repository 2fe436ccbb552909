"""Packages whose public names are imported on first use (PEP 562).

``import pinmm`` (and ``import pinmm.viz.guard``, which the meshcat server subprocess runs)
then costs the exception tree only, not Pinocchio, scipy, yourdfpy and the integrators (about
1.5 CPU-s): every subprocess pinmm starts (meshcat's server, the CLI, a worker) pays only for
what it uses.
"""

from __future__ import annotations

import importlib
import sys
import types

__all__ = ["lazy_package"]


class _LazyPackage(types.ModuleType):
    """A package module that imports ``_lazy_names[name]`` (a submodule, relative to the
    package) on the first access of ``name``, and keeps a public function that shares its name
    with a submodule (``pinmm.simulate``) when the import system binds that submodule on the
    package."""

    def __getattr__(self, name: str):
        where = self.__dict__["_lazy_names"].get(name)
        if where is None:
            try:  # a submodule reached as an attribute (pinmm.road, pinmm.linear, ...)
                return importlib.import_module(f"{self.__name__}.{name}")
            except ModuleNotFoundError as exc:
                if exc.name != f"{self.__name__}.{name}":
                    raise
            raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(where, self.__name__), name)
        self.__dict__[name] = value
        return value

    def __setattr__(self, name: str, value) -> None:
        if isinstance(value, types.ModuleType) and name in self.__dict__["_lazy_names"]:
            # the submodule pinmm.simulate being bound as the package's attribute: the public
            # name stays the function (resolved now, from that very module)
            value = getattr(value, name)
        super().__setattr__(name, value)

    def __dir__(self):
        return sorted(set(self.__dict__) | set(self.__dict__["_lazy_names"]))


def lazy_package(name: str, names: dict[str, str]) -> None:
    """Make the package ``name`` (call with ``__name__``) load each of ``names`` (public name ->
    relative module, e.g. ``{"simulate": ".simulate"}``) on first use."""
    module = sys.modules[name]
    module.__dict__["_lazy_names"] = dict(names)
    module.__class__ = _LazyPackage
