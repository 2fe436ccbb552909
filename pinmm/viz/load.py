"""Read a saved run back: :func:`load_result` turns the JSON written by
:meth:`pinmm.SimulationResult.to_json` into a :class:`pinmm.SimulationResult`, validating every
field first (self-contained: to be replaced by ``SimulationResult.from_json``)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["load_result"]

#: Arrays written by SimulationResult.to_json that load_result needs.
_REQUIRED_ARRAYS = ("t", "x", "y", "psi", "theta1", "theta2", "ee_X", "ee_Y")
#: Arrays it reads when present (all (N,), finite).
_OPTIONAL_ARRAYS = tuple(f"{d}{n}" for d in ("d", "dd")
                         for n in ("x", "y", "psi", "theta1", "theta2")) + (
    "tau1", "tau2", "traction", "fx", "fy", "F1", "F2", "N1", "N2", "ee_error")
_METHODS = ("exact", "paper")


def _is_number(v) -> bool:
    """A JSON number representable as a float (an integer too large for one is not; NaN and
    inf are numbers here and are reported by the finiteness checks)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        float(v)
    except OverflowError:
        return False
    return True


def load_result(path):
    """Read a result saved by :meth:`pinmm.SimulationResult.to_json` back into a
    :class:`pinmm.SimulationResult`.

    The JSON holds the sampled arrays (SI units: t [s], x, y [m], psi, theta1, theta2 [rad],
    ee_X, ee_Y [m] in {S}, ...) and the inputs (parameters, task, options); ``work`` and
    ``energy`` are not saved and come back as NaN arrays, ``y0`` and the tolerances as saved.

    The file is validated before use: the keys ``inputs`` (with ``params`` and ``task``) and
    ``arrays`` (with t, x, y, psi, theta1, theta2, ee_X, ee_Y) are required; every array must
    be numeric, finite and of the shape (N,) of ``t`` (N >= 1), ``t`` strictly increasing;
    ``inputs.params`` must be valid :class:`pinmm.Params` fields; ``inputs.task`` a straight
    line {alpha, beta (finite), v_f (None or >= 0 m/s), name}; ``elbow`` +1 or -1;
    ``interaction`` true or false; ``method`` "exact" or "paper"; ``dt`` > 0 s, ``t_end``,
    ``rtol``, ``atol``, ``y0`` (4 values) finite.

    Raises:
        InputError: the file is missing or not a file, is not JSON, or a field is missing or
            invalid (the message names the path and the field, e.g. ``arrays.psi`` or
            ``inputs.elbow``, with the offending value and the rule).
    """
    from ..errors import ParameterError
    from ..params import Params
    from ..results import SimulationResult
    from ..tasks import StraightLine

    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"path = {path!r} is invalid: must be a file path (str or "
                         "os.PathLike)") from None
    where = repr(str(path))
    if not path.exists():
        raise InputError(f"result file not found: {where}")
    if not path.is_file():
        raise InputError(f"result path {where} is not a file (a directory?)")
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read the result file {where} as JSON: {exc}") from None

    def bad(field_name: str, why: str) -> InputError:
        return InputError(f"{where}: {field_name} {why}")

    if not isinstance(d, dict) or not isinstance(d.get("inputs"), dict) or \
            not isinstance(d.get("arrays"), dict):
        raise InputError(f"{where} is not a pinmm result: expected the keys 'inputs' and "
                         "'arrays' (objects) written by SimulationResult.to_json")
    inputs, arrays = d["inputs"], d["arrays"]
    # ------------------------------------------------------------------ arrays
    missing = [k for k in _REQUIRED_ARRAYS if k not in arrays]
    if missing:
        raise bad("arrays", f"lack {missing} (required: {list(_REQUIRED_ARRAYS)})")
    loaded: dict[str, np.ndarray] = {}
    for name in _REQUIRED_ARRAYS + _OPTIONAL_ARRAYS:
        if name not in arrays:
            continue
        raw = arrays[name]
        if not isinstance(raw, list) or not all(_is_number(x) for x in raw):
            raise bad(f"arrays.{name}", f"= {_short(raw)} is invalid: must be a flat list of "
                                        "numbers")
        a = np.asarray(raw, dtype=float)
        bad_idx = np.flatnonzero(~np.isfinite(a))
        if bad_idx.size:
            i = int(bad_idx[0])
            raise bad(f"arrays.{name}", f"has {bad_idx.size} non-finite value(s) ({name}[{i}] "
                                        f"= {float(a[i])!r}): every sample must be finite")
        loaded[name] = a
    t = loaded["t"]
    N = t.size
    if N < 1:
        raise bad("arrays.t", "is empty: a result needs at least one sample")
    for name, a in loaded.items():
        if a.shape != (N,):
            raise bad(f"arrays.{name}", f"has shape {a.shape}, expected ({N},) like arrays.t")
    if N > 1 and not np.all(np.diff(t) > 0):
        i = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise bad("arrays.t", f"must be strictly increasing [s]: t[{i}] = {t[i]!r}, "
                              f"t[{i + 1}] = {t[i + 1]!r}")
    # ------------------------------------------------------------------ inputs
    for key in ("params", "task"):
        if key not in inputs:
            raise bad("inputs", f"lack {key!r} (required: ['params', 'task'])")
    if not isinstance(inputs["params"], dict):
        raise bad("inputs.params", f"= {_short(inputs['params'])} is invalid: must be an "
                                   "object of Params fields")
    try:
        params = Params(**inputs["params"])
    except (TypeError, ParameterError) as exc:
        raise bad("inputs.params", f"is invalid: {exc}") from None
    task_d = inputs["task"]
    if not isinstance(task_d, dict) or "alpha" not in task_d or "beta" not in task_d:
        raise bad("inputs.task", f"= {_short(task_d)} is invalid: expected a straight line "
                                 "{'alpha', 'beta', 'v_f', 'name'} (results of other task "
                                 "objects cannot be loaded)")
    for key in ("alpha", "beta"):
        v = task_d[key]
        if not _is_number(v) or not math.isfinite(v):
            raise bad(f"inputs.task.{key}", f"= {v!r} is invalid: must be a finite number "
                                            f"({'[m/m]' if key == 'alpha' else '[m]'})")
    v_f = task_d.get("v_f")
    if v_f is not None and (not _is_number(v_f) or not math.isfinite(v_f) or v_f < 0):
        raise bad("inputs.task.v_f", f"= {v_f!r} is invalid: must be null or a finite speed "
                                     ">= 0 m/s")
    name = task_d.get("name", "")
    if not isinstance(name, str):
        raise bad("inputs.task.name", f"= {name!r} is invalid: must be a string")
    task = StraightLine(task_d["alpha"], task_d["beta"], v_f, name)
    elbow = inputs.get("elbow", 1)
    if not _is_number(elbow) or elbow not in (1, -1):
        raise bad("inputs.elbow", f"= {elbow!r} is invalid: must be +1 or -1")
    interaction = inputs.get("interaction", True)
    if not isinstance(interaction, bool):
        raise bad("inputs.interaction", f"= {interaction!r} is invalid: must be true or false")
    method = inputs.get("method", "exact")
    if method not in _METHODS:
        raise bad("inputs.method", f"= {method!r} is invalid: must be one of {list(_METHODS)}")

    def scalar(key, default, rule, unit):
        v = inputs.get(key, default)
        ok = _is_number(v) and math.isfinite(v) and (
            rule == "finite" or (rule == "> 0" and v > 0) or (rule == ">= 0" and v >= 0))
        if not ok:
            raise bad(f"inputs.{key}", f"= {v!r} is invalid: must be a finite number "
                                       f"{'' if rule == 'finite' else rule + ' '}[{unit}]")
        return float(v)

    dt = scalar("dt", float(np.median(np.diff(t))) if N > 1 else 0.01, "> 0", "s")
    t_end = scalar("t_end", float(t[-1]), ">= 0", "s")
    rtol = scalar("rtol", 1e-9, "> 0", "-")
    atol = scalar("atol", 1e-12, "> 0", "-")
    y0 = inputs.get("y0", [0.0] * 4)
    if not isinstance(y0, list) or len(y0) != 4 or not all(
            _is_number(x) and math.isfinite(x) for x in y0):
        raise bad("inputs.y0", f"= {_short(y0)} is invalid: must be 4 finite numbers "
                               "(y [m], psi [rad], dy [m/s], dpsi [rad/s])")
    for key in ("status", "message"):
        if key in d and not isinstance(d[key], str):
            raise bad(key, f"= {_short(d[key])} is invalid: must be a string")
    lift_off = d.get("lift_off")
    if lift_off is not None and (not _is_number(lift_off) or not math.isfinite(lift_off)):
        raise bad("lift_off", f"= {lift_off!r} is invalid: must be null or a time [s]")
    nfev = d.get("nfev", 0) or 0
    if not isinstance(nfev, int) or isinstance(nfev, bool) or nfev < 0:
        raise bad("nfev", f"= {nfev!r} is invalid: must be an integer >= 0")
    wall = d.get("wall_time", 0.0) or 0.0
    if not _is_number(wall) or not math.isfinite(wall) or wall < 0:
        raise bad("wall_time", f"= {wall!r} is invalid: must be a finite time >= 0 s")

    zeros, nans = np.zeros(N), np.full(N, np.nan)

    def arr(key, default=None):
        return loaded.get(key, default)

    names = ("x", "y", "psi", "theta1", "theta2")
    q = np.column_stack([arr(n) for n in names])
    qd = np.column_stack([arr("d" + n, zeros) for n in names])
    qdd = np.column_stack([arr("dd" + n, zeros) for n in names])
    desired = np.array([task.desired(ti)[0] for ti in t]).reshape(N, 2)
    ee = np.column_stack([arr("ee_X"), arr("ee_Y")])
    F = np.column_stack([arr("F1", nans), arr("F2", nans)])
    loads = np.column_stack([arr("N1", nans), arr("N2", nans)])
    # (``extra`` only where SimulationResult still has that field: it is being reshaped)
    extra = ({"extra": {"loaded_from": str(path), "not_saved": ["work", "energy"]}}
             if "extra" in getattr(SimulationResult, "__dataclass_fields__", {}) else {})
    return SimulationResult(
        t=t, q=q, qd=qd, qdd=qdd, tau1=arr("tau1", nans), tau2=arr("tau2", nans),
        traction=arr("traction", nans), fx=arr("fx", nans), fy=arr("fy", nans),
        suspension_forces=F, wheel_loads=loads, ee=ee, desired=desired,
        ee_error=arr("ee_error", np.linalg.norm(ee - desired, axis=1)), work=nans.copy(),
        energy=nans.copy(), params=params, task=task, interaction=interaction,
        elbow=int(elbow), method=method, dt=dt, t_end=t_end, rtol=rtol, atol=atol,
        y0=np.asarray(y0, dtype=float), status=str(d.get("status", "finished")),
        message=str(d.get("message", "")), lift_off=lift_off, nfev=nfev,
        wall_time=float(wall), **extra)


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."
