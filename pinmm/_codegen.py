"""Straight-line functions compiled from formula bodies (one source text per formula).

The modules that write a formula once and need it both as a public function and fused into a
right-hand side's one call (:mod:`pinmm.kinematics`, :mod:`pinmm.system.forces`,
:mod:`pinmm.system.contact`, :mod:`pinmm.formulations.kernels`) give each formula as a body:
a list of source lines in the names of the module's notation. :func:`function` wraps bodies
into a function's source and :func:`compile_functions` compiles them, so that every function
made from one body runs the same floating-point operations in the same order.
"""

from __future__ import annotations

import linecache
import math

import numpy as np

__all__ = ["function", "compile_functions"]

#: What a body may name besides its arguments: math's functions for floats, ``np`` for arrays.
_SCOPE = {"math": math, "np": np, "sin": math.sin, "cos": math.cos, "acos": math.acos,
          "atan2": math.atan2, "copysign": math.copysign}


def function(head: str, body: list, result: str) -> str:
    """The source ``def head:`` with the ``body`` lines and ``return result``."""
    return "\n".join([f"def {head}:"] + [f"    {line}" for line in body]
                     + [f"    return {result}"]) + "\n"


def compile_functions(sources: dict, docs: dict, module: str, scope: dict | None = None,
                      name_of=None) -> dict:
    """The functions of ``sources`` (name -> source text) compiled in one scope (math's
    functions, ``np`` and ``scope``), each with its docstring from ``docs`` (name -> text)
    and named ``name_of(name)`` (default: the name) in ``module`` (a module-level name there,
    so that pickle finds it once the module binds it)."""
    ns = dict(_SCOPE, **(scope or {}))
    text = "\n\n".join(sources.values())
    filename = f"<{module}: {', '.join(sources)}>"
    # the source in linecache: a traceback through a compiled body shows its lines
    linecache.cache[filename] = (len(text), None, text.splitlines(True), filename)
    exec(compile(text, filename, "exec"), ns)  # noqa: S102
    out = {}
    for name in sources:
        fn = ns[name]
        fn.__doc__, fn.__module__ = docs[name], module
        fn.__name__ = fn.__qualname__ = name if name_of is None else name_of(name)
        out[name] = fn
    return out
