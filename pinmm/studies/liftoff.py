"""The lift-off map: the smallest road amplitude U0 at which a wheel leaves the ground, against
travel speed (MODEL.md, "Wheel contact"; v_f = v as in the paper's sweep).

Two estimates:

* ``method="linear"``: the linear model's wheel loads oscillate about the operating point's
  N_i* with amplitude U0 |G_i(v)| (:func:`pinmm.frequency_response`, proportional to U0), so
  wheel i first reaches zero load at U0 = N_i* / |G_i(v)|; the map is the smaller of the two.
* ``method="time"``: for each speed, bisection on U0 of the nonlinear time-domain run with
  bilateral contact (the wheel glued to the road, so the load may go negative and its minimum
  is a continuous function of U0): the smallest U0 whose minimum wheel load over the steady
  window (as :func:`pinmm.sweep`) reaches zero. The bracket starts from the linear estimate.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .._checks import as_scalar
from ..errors import InputError
from ..linear import frequency_response
from ..params import Params
from ..simulate import simulate
from ..tasks import StraightLine, example_task
from .sweep import steady_window

__all__ = ["LiftOffMap", "lift_off_map"]


@dataclass
class LiftOffMap:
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

    def plot(self, ax=None, **style):
        """U0 [m] against v [m/s] on a log axis; returns the Axes."""
        if ax is None:
            import matplotlib.pyplot as plt
            _, ax = plt.subplots(figsize=(7, 3.6))
        label = style.pop("label", f"{self.method}, "
                          f"{'with' if self.interaction else 'without'} interaction")
        ok = np.isfinite(self.U0)
        ax.semilogy(self.speeds[ok], self.U0[ok], label=label, **style)
        ax.set_xlabel("travel speed v [m/s] (v_f = v)")
        ax.set_ylabel("lift-off road amplitude U0 [m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best")
        return ax


def _check(speeds, task, params):
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {params!r}")
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    try:
        sp = np.asarray(speeds, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"speeds must be numbers [m/s], got {speeds!r}") from None
    if sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise InputError(f"speeds must be finite and > 0 m/s, got {sp.tolist()}")
    return sp, task, params


def _linear(sp, task, params, interaction, elbow):
    unit = params.replace(U0=1.0)
    fr = frequency_response(sp, task, unit, interaction=interaction, elbow=elbow,
                            outputs=("N1", "N2"))
    from ..linear import linearize
    lm = linearize(task.with_speed(params.v), params.replace(v_f=params.v), interaction,
                   elbow)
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
    lo, hi = 0.5 * U_lin, 2.0 * U_lin          # brackets from the linear estimate
    lo_ok = np.zeros(sp.size, dtype=bool)      # lo known to keep the wheels down
    hi_ok = np.zeros(sp.size, dtype=bool)      # hi known to lift a wheel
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

    try:
        for _ in range(8):  # widen the brackets until they hold (rarely needed)
            need = ~(lo_ok & hi_ok)
            if not need.any():
                break
            idx = np.flatnonzero(need)
            test = np.where(~lo_ok[idx], lo[idx], hi[idx])
            for j, u, (m, w, st) in zip(idx, test, evaluate(idx, test)):
                if st != "finished":
                    status[j] = (f"no lift-off amplitude: at U0 = {u:.4g} m the run stopped "
                                 f"before a wheel left the ground ({st})")
                    lo_ok[j] = hi_ok[j] = True
                    continue
                if not lo_ok[j]:
                    if m > 0:
                        lo_ok[j] = True
                    else:
                        hi[j], hi_ok[j], lo[j] = lo[j], True, 0.5 * lo[j]
                else:
                    if m <= 0:
                        hi_ok[j] = True
                        wheel_t[j] = w
                    else:
                        lo[j], hi[j] = hi[j], 2.0 * hi[j]
        while True:
            idx = np.flatnonzero(((hi - lo) > rel_tol * hi) &
                                 np.array([s == "finished" for s in status]))
            if not idx.size:
                break
            mid = 0.5 * (lo[idx] + hi[idx])
            for j, u, (m, w, st) in zip(idx, mid, evaluate(idx, mid)):
                if st != "finished":
                    status[j] = (f"no lift-off amplitude: at U0 = {u:.4g} m the run stopped "
                                 f"before a wheel left the ground ({st})")
                elif m <= 0:
                    hi[j], wheel_t[j] = u, w
                else:
                    lo[j] = u
    finally:
        if own and executor is not None:
            executor.shutdown()
    U = np.where([s == "finished" for s in status], 0.5 * (lo + hi), np.nan)
    return LiftOffMap(sp, U, wheel_t, bool(interaction), "time", params, task, rel_tol=rel_tol,
                      runs=runs, wall_time=time.perf_counter() - start, status=status)
