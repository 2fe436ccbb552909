"""The lift-off map: the smallest road amplitude U0 at which a wheel leaves the ground, against
travel speed (MODEL.md, "Wheel contact"; v_f = v as in the paper's sweep).

Two estimates:

* ``method="linear"``: the linear model's wheel loads oscillate about the operating point's
  N_i* with amplitude U0 |G_i(v)| (:func:`pinmm.frequency_response`, proportional to U0), so
  wheel i first reaches zero load at U0 = N_i* / |G_i(v)|; the map is the smaller of the two.
* ``method="time"``: for each speed, root-finding on U0 of the nonlinear time-domain runs with
  bilateral contact (the wheel glued to the road, so the load may go negative and its minimum
  is a continuous function of U0): the smallest U0 whose minimum wheel load over the steady
  window (as :func:`pinmm.sweep`) reaches zero, bracketed to a relative width ``rel_tol``.
  The bracket starts at 0.9 and 1.1 times the linear estimate; then two runs rel_tol apart
  around the secant's root close it (a bisection step when the secant misses), about six
  runs per speed.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .._checks import as_scalar, params_or_default, positive_values
from ..errors import InputError
from ..linear import frequency_response, linearize
from ..params import Params
from ..results import ResultIO, read_params_task, task_dict
from ..simulate import simulate
from ..tasks import StraightLine, example_task
from .sweep import steady_window

__all__ = ["LiftOffMap", "lift_off_map"]


@dataclass
class LiftOffMap(ResultIO):
    """The smallest road amplitude U0 [m] at which a wheel leaves the ground, per speed.

    Attributes:
        speeds: travel speeds v [m/s] (v_f = v), shape (K,).
        U0: the lift-off amplitude [m] per speed, (K,); NaN where ``status`` is not
            "finished": there the run stops (the arm leaves its workspace, an impasse)
            at a smaller amplitude than any that lifts a wheel, and ``status`` says so.
        wheel: which wheel lifts first, "rear" or "front", per speed.
        interaction, method ("linear" or "time"), params, task: the inputs.
        rel_tol: the bisection's relative width on U0 (time method).
        runs: number of time-domain runs (time method).
        wall_time: [s].
        status: per speed, "finished" or why there is no lift-off amplitude.

    The table (:meth:`table`, :meth:`to_csv`, :meth:`to_pandas`): ``v`` [m/s], ``U0`` [m],
    ``wheel``, ``status``.
    """

    speeds: np.ndarray
    U0: np.ndarray
    wheel: list
    interaction: bool
    method: str
    params: Params
    task: StraightLine
    rel_tol: float | None = None
    runs: int = 0
    wall_time: float = 0.0
    status: list = field(default_factory=list)

    kind = "lift_off_map"
    index = "v"
    plot_outputs = ("U0",)
    plot_log = ("U0",)

    def table(self) -> dict:
        """``v`` [m/s], ``U0`` [m] (NaN where there is none), ``wheel``, ``status``."""
        return {"v": np.asarray(self.speeds, dtype=float),
                "U0": np.asarray(self.U0, dtype=float), "wheel": list(self.wheel),
                "status": list(self.status)}

    def to_dict(self) -> dict:
        """A JSON-serialisable dict of the inputs and the table (NaN amplitudes as null)."""
        return {"kind": self.kind, "speeds": self.speeds.tolist(),
                "U0": [None if not math.isfinite(u) else float(u) for u in self.U0],
                "wheel": list(self.wheel), "status": list(self.status),
                "interaction": self.interaction, "method": self.method,
                "params": self.params.to_dict(),
                "task": task_dict(self.task),
                "rel_tol": self.rel_tol, "runs": self.runs, "wall_time": self.wall_time,
                "units": self.column_units()}

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "LiftOffMap":
        """The map that :meth:`to_dict` gave ``d``.

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (named in the message).
        """
        cls._check_kind(d, where)
        params, task = read_params_task(d, where)
        sp = np.asarray(d.get("speeds"), dtype=float)
        U0 = np.array([math.nan if u is None else u for u in d.get("U0", [])], dtype=float)
        if sp.ndim != 1 or U0.shape != sp.shape:
            raise InputError(f"{where}: speeds and U0 must be lists of the same length")
        return cls(sp, U0, list(d.get("wheel", [])), bool(d.get("interaction", True)),
                   str(d.get("method", "linear")), params, task, rel_tol=d.get("rel_tol"),
                   runs=int(d.get("runs", 0)), wall_time=float(d.get("wall_time", 0.0)),
                   status=list(d.get("status", [])))

    @classmethod
    def _from_columns(cls, cols: dict, where: str, *, params: Params | None = None,
                      task=None, interaction: bool = True,
                      method: str = "linear") -> "LiftOffMap":
        """The map of the CSV columns ``cols`` (v, U0, wheel, status), the inputs given."""
        missing = [k for k in ("v", "U0", "wheel", "status") if k not in cols]
        if missing:
            raise InputError(f"{where}: lacks the columns {missing}")
        return cls(np.asarray(cols["v"], dtype=float), np.asarray(cols["U0"], dtype=float),
                   list(cols["wheel"]), bool(interaction), method, params_or_default(params),
                   example_task(1) if task is None else task, status=list(cols["status"]))

    def _default_label(self) -> str:
        return f"{self.method}, {'with' if self.interaction else 'without'} interaction"

    def plot(self, outputs=None, axes=None, **style):
        """U0 [m] against v [m/s] on a log axis (speeds without a lift-off amplitude left
        out); returns the axes.

        Args:
            outputs: ("U0",) (the default; the map's only quantity).
            axes: one matplotlib Axes (default a new figure).
            style: matplotlib line options (``label=`` sets the legend).
        """
        return super().plot(outputs, axes, **style)


def _check(speeds, task, params):
    params = params_or_default(params)
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    return positive_values(speeds, "speeds", "m/s"), task, params


def _linear(sp, task, params, interaction, elbow):
    unit = params.replace(U0=1.0)  # the linear model itself does not depend on U0
    lm = linearize(task.with_speed(params.v), unit.replace(v_f=params.v), interaction, elbow)
    fr = frequency_response(sp, task, unit, interaction=interaction, elbow=elbow,
                            outputs=("N1", "N2"), linear_model=lm)
    N0 = lm.operating_point["wheel_loads"]
    ratios = np.column_stack([N0[0] / fr.amplitudes["N1"], N0[1] / fr.amplitudes["N2"]])
    first = np.argmin(ratios, axis=1)
    return ratios[np.arange(sp.size), first], ["rear" if i == 0 else "front" for i in first]


def _min_load(args) -> tuple[float, str, str]:
    """Smallest wheel load [N] over the steady window of one bilateral run (and which wheel)."""
    task, params, interaction, elbow, t_settle, dt = args
    window = steady_window(params.v, params.wavelength)
    r = simulate(task, params, t_end=t_settle + window + dt, interaction=interaction,
                 elbow=elbow, dt=dt, contact="bilateral", progress=False)
    if r.status not in ("finished", "contact_violated"):
        return math.nan, "", f"{r.status}: {r.message}"
    start = int(np.searchsorted(r.t, r.t[-1] - window - 1e-12))
    loads = r.wheel_loads[start:]
    i, w = np.unravel_index(int(np.argmin(loads)), loads.shape)
    return float(loads[i, w]), ("rear", "front")[w], "finished"


def lift_off_map(speeds, task=None, params: Params | None = None, interaction: bool = True,
                 elbow: int = 1, method: str = "linear", *, rel_tol: float = 5e-3,
                 t_settle: float = 5.0, dt: float = 0.01, executor: Executor | None = None,
                 max_workers: int | None = None) -> LiftOffMap:
    """The smallest road amplitude U0 [m] at which a wheel leaves the ground, per speed.

    Args:
        speeds: travel speeds v [m/s] (> 0); v_f = v.
        task: a level line (default Example 1).
        params: parameters (Table I by default); U0 is the unknown, wavelength [m] the road's.
        interaction: with or without the arm's reaction on the vehicle.
        elbow: +1 or -1.
        method: "linear" (instantaneous) or "time" (bisection of nonlinear runs).
        rel_tol: relative width of the final U0 bracket (time method).
        t_settle: settling time [s] before the steady window (time method).
        dt: sampling interval [s] of the runs (time method).
        executor: a ``concurrent.futures.Executor`` for the runs (default a process pool).
        max_workers: size of the default pool.

    Returns:
        A :class:`LiftOffMap`.
    """
    start = time.perf_counter()
    sp, task, params = _check(speeds, task, params)
    if method not in ("linear", "time"):
        raise InputError(f"method = {method!r} is invalid: must be 'linear' or 'time'")
    rel_tol = as_scalar(rel_tol, "rel_tol")
    if not 0 < rel_tol < 1:
        raise InputError(f"rel_tol = {rel_tol} is invalid: must lie in (0, 1)")
    U_lin, wheel = _linear(sp, task, params, interaction, elbow)
    if method == "linear":
        return LiftOffMap(sp, U_lin, wheel, bool(interaction), "linear", params, task,
                          wall_time=time.perf_counter() - start,
                          status=["finished"] * sp.size)
    # The smallest steady load is nearly linear in U0 (the suspension is linear): bracket the
    # root around the linear estimate, then place two runs a bracket width rel_tol apart
    # around the secant's root; a bisection step whenever the secant misses.
    lo, hi = 0.9 * U_lin, 1.1 * U_lin
    m_lo = np.full(sp.size, np.nan)            # smallest steady load at lo (> 0 once known)
    m_hi = np.full(sp.size, np.nan)            # at hi (<= 0 once known)
    status = ["finished"] * sp.size
    wheel_t = list(wheel)
    runs = 0
    own = executor is None
    if own:
        executor = ProcessPoolExecutor(max_workers=max_workers) if (max_workers or 2) > 1 \
            else None

    def evaluate(idx, U):
        """Smallest steady wheel loads of the runs at speeds sp[idx] with amplitudes U."""
        nonlocal runs
        jobs = [(task.with_speed(float(v)), params.replace(v=float(v), v_f=float(v),
                                                           U0=float(u)),
                 bool(interaction), int(elbow), float(t_settle), float(dt))
                for v, u in zip(sp[idx], U)]
        runs += len(jobs)
        if executor is None:
            return [_min_load(j) for j in jobs]
        return list(executor.map(_min_load, jobs))

    def fail(j, u, st):
        status[j] = (f"no lift-off amplitude: at U0 = {u:.4g} m the run stopped before a "
                     f"wheel left the ground ({st})")

    def alive():
        return np.array([st == "finished" for st in status])

    try:
        for _ in range(12):  # the bracket: widen until lo keeps the wheels down, hi lifts one
            need = alive() & (np.isnan(m_lo) | np.isnan(m_hi) | ~(m_lo > 0) | (m_hi > 0))
            if not need.any():
                break
            idx = np.flatnonzero(need)
            test = np.where(np.isnan(m_lo[idx]) | ~(m_lo[idx] > 0), lo[idx], hi[idx])
            for j, u, res in zip(idx, test, evaluate(idx, test)):
                m = res[0]
                if res[2] != "finished":
                    fail(j, u, res[2])
                elif u == lo[j] and not (m > 0):       # lo lifts a wheel: move down
                    hi[j], m_hi[j], wheel_t[j] = u, m, res[1]
                    lo[j], m_lo[j] = 0.8 * u, np.nan
                elif u == lo[j]:
                    m_lo[j] = m
                elif m > 0:                             # hi keeps the wheels down: move up
                    lo[j], m_lo[j] = u, m
                    hi[j], m_hi[j] = 1.25 * u, np.nan
                else:
                    m_hi[j], wheel_t[j] = m, res[1]
        for _ in range(30):
            idx = np.flatnonzero(alive() & ((hi - lo) > rel_tol * hi))
            if not idx.size:
                break
            root = lo[idx] + m_lo[idx] * (hi[idx] - lo[idx]) / (m_lo[idx] - m_hi[idx])
            half = 0.5 * rel_tol * root
            a, b = root - 0.9 * half, root + 0.9 * half
            ok = (a > lo[idx]) & (b < hi[idx])
            mid = 0.5 * (lo[idx] + hi[idx])
            a, b = np.where(ok, a, mid), np.where(ok, b, mid)
            pts_idx = np.concatenate([idx, idx[ok]])
            pts = np.concatenate([a, b[ok]])
            for j, u, res in zip(pts_idx, pts, evaluate(pts_idx, pts)):
                if status[j] != "finished":
                    continue
                m, w, st = res
                if st != "finished":
                    fail(j, u, st)
                elif m > 0 and u > lo[j]:
                    lo[j], m_lo[j] = u, m
                elif not (m > 0) and u < hi[j]:
                    hi[j], m_hi[j], wheel_t[j] = u, m, w
    finally:
        if own and executor is not None:
            executor.shutdown()
    U = np.where([s == "finished" for s in status], 0.5 * (lo + hi), np.nan)
    return LiftOffMap(sp, U, wheel_t, bool(interaction), "time", params, task, rel_tol=rel_tol,
                      runs=runs, wall_time=time.perf_counter() - start, status=status)
