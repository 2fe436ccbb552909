"""Integrators, events and stop reasons for the servo formulation.

Integrators: scipy's error-controlled LSODA (default), run through ``scipy.integrate.ode`` so
that LSODA interpolates the state at the sampling times itself, or the steppers of
``scipy.integrate.solve_ivp`` ("DOP853", "RK45", "Radau", "BDF"). On a road of finite extent
(a measured profile) LSODA runs as solve_ivp's stepper, which never evaluates past t_end
(``scipy.integrate.ode``'s LSODA steps beyond the last sampling time and interpolates back).

The impasse event. The servo margin m(t) = det S(t) / det S(0) (the normalised determinant of
the vehicle's effective inertia under the servo-constrained arm, :mod:`pinmm.formulations.servo`)
is watched on every right-hand-side call. When any call sees m <= ``impasse_tol`` (or the
integrator fails, or the arm leaves its workspace), the interval since the last sample is
integrated again with DOP853 at rtol 1e-10 and the first crossing m(t) = impasse_tol is located
by Brent's method on that step's interpolant. The run stops there with status ``impasse``; the
samples before the stop are kept, none after it. A sign change of m cannot be missed: m is
continuous and starts at 1, so it crosses impasse_tol > 0 first. (The threshold must be > 0:
as m -> 0 the accelerations grow like 1/m, so no integrator can follow the solution to m = 0
itself.)

Stop reasons (``status``): "finished", "impasse", "left workspace", "arm singular",
"singular" (the Schur complement numerically singular without an impasse crossing),
"integrator failed".
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.integrate import BDF, DOP853, LSODA, RK45, Radau, ode
from scipy.optimize import brentq

from .errors import ReachError, SimulationError, SingularityError
from .formulations.servo import SINGULAR_RCOND, ServoProblem, Singular

__all__ = ["INTEGRATORS", "Trajectory", "integrate_servo", "stop_reason", "IMPASSE_TOL",
           "impasse_message"]

#: scipy integrators accepted by ``simulate(..., integrator=...)``.
INTEGRATORS = {"LSODA": LSODA, "DOP853": DOP853, "RK45": RK45, "Radau": Radau, "BDF": BDF}
#: Default threshold of the servo margin det S / det S(0) at which a run stops (impasse).
IMPASSE_TOL = 1e-2
#: Tolerances of the re-integration that locates an event.
_LOCATE_RTOL, _LOCATE_ATOL = 1e-10, 1e-12


@dataclass
class Trajectory:
    """Sampled states of one integration.

    Attributes:
        t: sample times (N,) [s]; S: states (N, 7) (y [m], psi [rad], dy [m/s], dpsi [rad/s],
        three work integrals [J]); status, message: why it ended; stop_time: the located time
        [s] of a stopping event (None if it ran to the end); margin_at_stop: the servo margin
        there."""

    t: np.ndarray
    S: np.ndarray
    status: str
    message: str
    stop_time: float | None = None
    margin_at_stop: float | None = None


def impasse_message(prob: ServoProblem, t: float, s, margin: float, tol: float) -> str:
    """The message of an impasse stop at time t [s] in state s."""
    th1, th2 = prob.arm_pose(t, float(s[0]), float(s[1]))
    d, reach_margin, inner, outer = prob.reach(t, float(s[0]), float(s[1]))
    return (f"impasse at t = {t:.6g} s: the servo margin det S / det S(0) fell to {margin:.3g} "
            f"(threshold impasse_tol = {tol:g}) with theta2 = {th2:.4g} rad and the target "
            f"{d:.6g} m from the arm base, {reach_margin:.3g} m inside the reach "
            f"[{inner:.6g}, {outer:.6g}] m. The vehicle's effective inertia under the "
            "servo-constrained arm vanishes there: no finite joint torques keep the end "
            "effector on the line, and no solution continues past this point")


def stop_reason(exc: Exception, t: float, prob: ServoProblem | None = None) -> tuple[str, str]:
    """(status, message) for an exception that ended a run near time t [s]."""
    if isinstance(exc, Singular):
        msg = (f"the coupled equations became singular at t = {exc.t:.6g} s (reciprocal "
               f"condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g} of the 7x7 system's reduced "
               "form)")
        if prob is not None:
            d, margin, inner, outer = prob.reach(exc.t, exc.y, exc.psi)
            msg += (f"; the end-effector target is {d:.6g} m from the arm base, {margin:.3g} m "
                    f"inside the edge of the reach [{inner:.6g}, {outer:.6g}] m")
        return "singular", msg
    if isinstance(exc, SingularityError):
        return "arm singular", f"stopped near t = {t:.6g} s: {exc}"
    if isinstance(exc, ReachError):
        return "left workspace", f"stopped near t = {t:.6g} s: {exc}"
    raise exc


def _integrator_failure(prob: ServoProblem, t: float, s, err: str, name: str) -> tuple[str, str]:
    """Classify an integrator failure (after the impasse test found no crossing): near the
    edge of the arm's workspace the servo accelerations grow without bound (like
    (reach - d)^-3/2), which is what stops the stepper."""
    d, margin, inner, outer = prob.reach(t, float(s[0]), float(s[1]))
    if margin < 1e-2 * outer:
        return ("left workspace",
                f"stopped at t = {t:.6g} s: the end-effector target is {d:.6g} m from the arm "
                f"base, {margin:.3g} m from the edge of the reach [{inner:.6g}, {outer:.6g}] m; "
                "the arm accelerations needed to stay on the line grow without bound there "
                f"({name}: {err})")
    return "integrator failed", f"{name} failed at t = {t:.6g} s: {err}"


def _initial(prob: ServoProblem, s0: np.ndarray) -> None:
    try:
        prob.set_reference(0.0, s0)
    except Singular as exc:
        raise SimulationError(f"the coupled equations are singular at the initial state "
                              f"(reciprocal condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g})") \
            from None


def _locate(prob: ServoProblem, t0: float, s0: np.ndarray, t1: float, tol: float,
            grid: np.ndarray):
    """Integrate [t0, t1] again from s0 (DOP853, tight tolerances) and find the first time
    where the servo margin crosses ``tol``. Returns (t_stop, s_stop, margin, grid times in
    (t0, t_stop), their states) or None when there is no crossing (or the re-integration
    cannot get there)."""
    if not prob.interaction or not t1 > t0:
        return None
    try:
        solver = DOP853(prob.rhs, t0, s0, t1, rtol=_LOCATE_RTOL, atol=_LOCATE_ATOL)
        t_prev = t0
        samples_t, samples_s = [], []
        while solver.status == "running":
            solver.step()
            if solver.status == "failed":
                return None
            t_new = solver.t
            g_new = prob.margin(t_new, solver.y) - tol
            dense = solver.dense_output()
            if g_new <= 0.0:
                def g(tau):
                    return prob.margin(tau, dense(tau)) - tol
                t_stop = brentq(g, t_prev, t_new, xtol=1e-12, rtol=4 * np.finfo(float).eps)
                s_stop = dense(t_stop)
                inside = grid[(grid > t_prev) & (grid < t_stop)]
                for ti in inside:
                    samples_t.append(float(ti))
                    samples_s.append(dense(ti))
                return t_stop, s_stop, prob.margin(t_stop, s_stop), samples_t, samples_s
            inside = grid[(grid > t_prev) & (grid <= t_new)]
            for ti in inside:
                samples_t.append(float(ti))
                samples_s.append(dense(ti))
            t_prev = t_new
    except (ReachError, Singular, ValueError):
        return None
    return None


class _Run:
    """Shared bookkeeping of the two integration loops."""

    def __init__(self, prob: ServoProblem, t_grid: np.ndarray, tol: float, progress):
        self.prob, self.grid, self.tol, self.progress = prob, t_grid, tol, progress
        self.out_t: list[float] = [float(t_grid[0])]
        self.out_s: list[np.ndarray] = []

    def add(self, t: float, s) -> None:
        self.out_t.append(float(t))
        self.out_s.append(np.array(s, dtype=float))
        if self.progress is not None:
            self.progress.update(1)

    def impasse_since_last(self, t_end: float):
        """Look for an impasse between the last sample and ``t_end``; on a crossing, add the
        samples before it and return the Trajectory's (status, message, t_stop, margin)."""
        t0, s0 = self.out_t[-1], self.out_s[-1]
        loc = _locate(self.prob, t0, s0, t_end, self.tol, self.grid)
        if loc is None:
            return None
        t_stop, s_stop, margin, ts, ss = loc
        for ti, si in zip(ts, ss):
            self.add(ti, si)
        return ("impasse", impasse_message(self.prob, t_stop, s_stop, margin, self.tol),
                t_stop, margin)

    def trajectory(self, status, message, t_stop=None, margin=None) -> Trajectory:
        return Trajectory(np.array(self.out_t), np.array(self.out_s), status, message, t_stop,
                          margin)


def integrate_servo(prob: ServoProblem, s0, t_grid: np.ndarray, integrator: str = "LSODA",
                    rtol: float = 1e-9, atol=1e-12, impasse_tol: float = IMPASSE_TOL,
                    progress=None) -> Trajectory:
    """Integrate the servo problem from s0 (7,) at t_grid[0] = 0, sampling at ``t_grid`` [s].

    Args:
        prob: the :class:`ServoProblem`.
        s0: initial state (y, psi, dy, dpsi, 0, 0, 0).
        t_grid: sampling times [s], increasing, from 0.
        integrator: a key of ``INTEGRATORS``.
        rtol, atol: tolerances (atol a scalar or a (7,) vector).
        impasse_tol: the servo-margin threshold of the impasse event (0 < tol < 1).
        progress: an object with ``update(n)`` (e.g. a tqdm bar), or None.
    """
    s0 = np.asarray(s0, dtype=float)
    _initial(prob, s0)
    run = _Run(prob, t_grid, impasse_tol, progress)
    run.out_s.append(s0.copy())
    prob.min_margin = math.inf
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bounded = np.all(np.isfinite(getattr(prob.forces.road, "extent", (-np.inf, np.inf))))
        if integrator == "LSODA" and not bounded:
            traj = _lsoda(prob, run, rtol, atol)
        else:
            traj = _stepper(prob, run, INTEGRATORS[integrator], rtol, atol)
    if caught:  # never a third-party warning as the only explanation: it goes in the message
        said = "; ".join(sorted({str(w.message).strip() for w in caught}))
        traj.message = (traj.message + "; " if traj.message else "") + f"scipy warned: {said}"
    return traj


def _lsoda(prob: ServoProblem, run: _Run, rtol, atol) -> Trajectory:
    grid, tol = run.grid, run.tol
    solver = ode(prob.rhs).set_integrator("lsoda", rtol=rtol, atol=atol, nsteps=1_000_000)
    solver.set_initial_value(run.out_s[0], 0.0)
    for k in range(1, grid.size):
        failure = None
        try:
            state = solver.integrate(grid[k])
            if not solver.successful():
                failure = f"LSODA return code {solver.get_return_code()}"
        except (ReachError, Singular) as exc:
            failure = exc
        if failure is not None or prob.min_margin <= tol:
            # a failure may come from a stage past an impasse: look up to t_end
            hit = run.impasse_since_last(float(grid[k] if failure is None else grid[-1]))
            if hit is not None:
                return run.trajectory(*hit)
            if isinstance(failure, Exception):
                return run.trajectory(*stop_reason(failure, grid[k - 1], prob))
            if failure is not None:
                return run.trajectory(*_integrator_failure(prob, solver.t, solver.y, failure,
                                                           "LSODA"))
            prob.min_margin = math.inf  # a stage dipped, the trajectory did not
        run.add(grid[k], state)
    return run.trajectory("finished", "")


def _stepper(prob: ServoProblem, run: _Run, stepper, rtol, atol) -> Trajectory:
    grid, tol = run.grid, run.tol
    solver = stepper(prob.rhs, 0.0, run.out_s[0], float(grid[-1]), rtol=rtol, atol=atol)
    k = 1
    name = stepper.__name__
    while k < grid.size:
        failure = None
        try:
            err = solver.step()
            if solver.status == "failed":
                failure = err
        except (ReachError, Singular) as exc:
            failure = exc
        if failure is not None or prob.min_margin <= tol:
            horizon = grid[-1] if failure is not None else min(grid[-1], max(solver.t, grid[k]))
            hit = run.impasse_since_last(float(horizon))
            if hit is not None:
                return run.trajectory(*hit)
            if isinstance(failure, Exception):
                return run.trajectory(*stop_reason(failure, solver.t, prob))
            if failure is not None:
                return run.trajectory(*_integrator_failure(prob, solver.t, solver.y, failure,
                                                           name))
            prob.min_margin = math.inf
        t_hi = solver.t
        if grid[k] <= t_hi + 1e-12:  # samples in this step: one vectorised dense evaluation
            j = k
            while j < grid.size and grid[j] <= t_hi + 1e-12:
                j += 1
            ts = np.minimum(grid[k:j], t_hi)
            for ti, si in zip(grid[k:j], solver.dense_output()(ts).T):
                run.add(ti, si)
            k = j
        if solver.status == "finished":
            break
    return run.trajectory("finished", "")
