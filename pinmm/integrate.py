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

Contact events. Under unilateral contact (:mod:`pinmm.system.contact`) the load of each wheel on
the road and the height of each airborne wheel above it are watched the same way: a lift-off
(load falls to 0) or a touchdown (the wheel comes down to the road) is located by the same
re-integration and root-finding, the run restarts there in the new contact mode (an airborne
wheel with damping adds its height to the state), and no step straddles a switch.

Stop reasons (``status``): "finished", "impasse", "left workspace", "arm singular",
"singular" (the Schur complement numerically singular without an impasse crossing),
"integrator failed".
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853, ode
from scipy.optimize import brentq

from .errors import ReachError, SimulationError, SingularityError
from .formulations.forward import FORWARD_INTEGRATORS
from .formulations.servo import SINGULAR_RCOND, ServoProblem, Singular

__all__ = ["INTEGRATORS", "Trajectory", "integrate_servo", "stop_reason", "IMPASSE_TOL",
           "impasse_message"]

#: scipy integrators accepted by ``simulate(..., integrator=...)`` (the forward
#: formulation's, one table for both).
INTEGRATORS = FORWARD_INTEGRATORS
#: Default threshold of the servo margin det S / det S(0) at which a run stops (impasse).
IMPASSE_TOL = 1e-2
#: Tolerances of the re-integration that locates an event.
_LOCATE_RTOL, _LOCATE_ATOL = 1e-10, 1e-12


@dataclass
class Trajectory:
    """Sampled states of one integration.

    Attributes:
        t: sample times (N,) [s]; S: states (N, 9) (y [m], psi [rad], dy [m/s], dpsi [rad/s],
        three work integrals [J], the heights Z1, Z2 [m] of airborne wheels with damping, nan
        otherwise); airborne: (N, 2) bool, the contact mode of each sample; status, message:
        why it ended; stop_time: the located time [s] of a stopping event (None if it ran to
        the end); margin_at_stop: the servo margin there; events: the located contact events
        [(t [s], wheel (0 rear, 1 front), "lift-off" | "touchdown")]."""

    t: np.ndarray
    S: np.ndarray
    airborne: np.ndarray
    status: str
    message: str
    stop_time: float | None = None
    margin_at_stop: float | None = None
    events: list = field(default_factory=list)


def impasse_message(prob: ServoProblem, t: float, s, margin: float, tol: float) -> str:
    """The message of an impasse stop at time t [s] in state s.

    prob: the ServoProblem; t: the stop time [s]; s: the state there; margin: the servo margin
    there [-]; tol: the impasse threshold impasse_tol [-].
    """
    th1, th2 = prob.arm_pose(t, float(s[0]), float(s[1]))
    d, reach_margin, inner, outer = prob.reach(t, float(s[0]), float(s[1]))
    return (f"impasse at t = {t:.6g} s: the servo margin det S / det S(0) fell to {margin:.3g} "
            f"(threshold impasse_tol = {tol:g}) with theta2 = {th2:.4g} rad and the target "
            f"{d:.6g} m from the arm base, {reach_margin:.3g} m inside the reach "
            f"[{inner:.6g}, {outer:.6g}] m. The vehicle's effective inertia under the "
            "servo-constrained arm vanishes there: no finite joint torques keep the end "
            "effector on the line, and no solution continues past this point")


def stop_reason(exc: Exception, t: float, prob: ServoProblem | None = None) -> tuple[str, str]:
    """(status, message) for an exception that ended a run near time t [s].

    exc: the exception (Singular, SingularityError or ReachError); t: the time [s]; prob: the
    ServoProblem (for the reach in the message), or None.
    """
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


def _reason(prob, exc: Exception, t: float) -> tuple[str, str]:
    """The formulation's own stop reason (``prob.stop_reason``) or the servo one."""
    own = getattr(prob, "stop_reason", None)
    return own(exc, t) if callable(own) else stop_reason(exc, t, prob)


def _initial(prob, s0: np.ndarray) -> np.ndarray:
    """Set the initial contact mode (a wheel whose load is <= 0 at t = 0 starts airborne at the
    road height) and the margin's reference; return the full initial state."""
    if prob.contact.unilateral:
        loads, _ = prob.wheel_state(0.0, s0)
        for i in (0, 1):
            if loads[i] <= 0.0:
                s0 = _switch(prob, i, "lift-off", 0.0, s0)
    try:
        if prob.has_impasse:
            prob.set_reference(0.0, s0)
    except Singular as exc:
        raise SimulationError(f"the coupled equations are singular at the initial state "
                              f"(reciprocal condition {exc.rcond:.3g} <= {SINGULAR_RCOND:g})") \
            from None
    return s0


def _switch(prob: ServoProblem, wheel: int, kind: str, t: float, s: np.ndarray) -> np.ndarray:
    """Change the contact mode of ``wheel`` at time t and map the state: a lifting wheel with
    damping starts at the road height, a landing one leaves the state."""
    contact = prob.contact
    before = contact.state_wheels()
    contact.airborne[wheel] = kind == "lift-off"
    after = contact.state_wheels()
    n = prob.n_base
    Z = dict(zip(before, s[n:]))
    if kind == "lift-off":
        Z[wheel] = prob.forces.suspension[wheel].road_input(prob.p.v * t, prob.p.v)[0]
    return np.concatenate([s[:n], [Z[i] for i in after]])


def _event_values(prob: ServoProblem, t: float, s, tol: float) -> list:
    """[(kind, wheel, value)] of the armed event functions at (t, s): each fires where its
    value falls from > 0 to <= 0."""
    out = []
    if prob.has_impasse:
        try:
            out.append(("impasse", None, prob.margin(t, s) - tol))
        except Singular as exc:
            out.append(("impasse", None, exc.margin - tol))
    if prob.contact.unilateral:
        loads, gaps = prob.wheel_state(t, s)
        for i in (0, 1):
            if prob.contact.airborne[i]:
                out.append(("touchdown", i, gaps[i]))
            else:
                out.append(("lift-off", i, loads[i]))
    return out


def _locate(prob: ServoProblem, t0: float, s0: np.ndarray, t1: float, tol: float,
            grid: np.ndarray):
    """Integrate [t0, t1] again from s0 (DOP853, tight tolerances) and find the first event
    crossing. Returns (kind, wheel, t_event, s_event, value + tol for the impasse, grid times
    in (t0, t_event), their states) or None when there is none (or the re-integration cannot
    get there)."""
    if not t1 > t0 or not (prob.has_impasse or prob.contact.unilateral):
        return None
    samples_t, samples_s = [], []
    try:
        solver = DOP853(prob.rhs, t0, s0, t1, rtol=_LOCATE_RTOL, atol=_LOCATE_ATOL)
        t_prev = t0
        g_prev = _event_values(prob, t0, s0, tol)
        while solver.status == "running":
            solver.step()
            if solver.status == "failed":
                return None
            t_new = solver.t
            g_new = _event_values(prob, t_new, solver.y, tol)
            dense = solver.dense_output()
            first = None
            for j, ((kind, wheel, a), (_, _, b)) in enumerate(zip(g_prev, g_new)):
                if a > 0.0 and b <= 0.0:
                    def g(tau, j=j):
                        return _event_values(prob, tau, dense(tau), tol)[j][2]
                    te = brentq(g, t_prev, t_new, xtol=1e-12, rtol=4 * np.finfo(float).eps)
                    if first is None or te < first[2]:
                        first = (kind, wheel, te)
            if first is not None:
                kind, wheel, te = first
                se = dense(te)
                for ti in grid[(grid > t_prev) & (grid < te)]:
                    samples_t.append(float(ti))
                    samples_s.append(dense(ti))
                value = None
                if kind == "impasse":
                    value = _event_values(prob, te, se, tol)[0][2] + tol
                return kind, wheel, te, se, value, samples_t, samples_s
            for ti in grid[(grid > t_prev) & (grid <= t_new)]:
                samples_t.append(float(ti))
                samples_s.append(dense(ti))
            t_prev, g_prev = t_new, g_new
    except (ReachError, Singular, ValueError, prob.Fault):
        return None
    return None


class _Run:
    """Bookkeeping of one integration: the samples, the last accurate state (a sample or the
    start of a contact segment) from which events are located, the contact events."""

    def __init__(self, prob: ServoProblem, t_grid: np.ndarray, tol: float, progress):
        self.prob, self.grid, self.tol, self.progress = prob, t_grid, tol, progress
        self.out_t: list[float] = []
        self.out_s: list[np.ndarray] = []
        self.out_mode: list[tuple] = []
        self.base: tuple[float, np.ndarray] = (0.0, np.zeros(prob.n_base))
        self.events: list = []

    def add(self, t: float, s, count: bool = True) -> None:
        s = np.asarray(s, dtype=float)
        n = self.prob.n_base
        padded = np.full(n + 2, math.nan)
        padded[:n] = s[:n]
        for i, z in zip(self.prob.contact.state_wheels(), s[n:]):
            padded[n + i] = z
        self.out_t.append(float(t))
        self.out_s.append(padded)
        self.out_mode.append(tuple(self.prob.contact.airborne))
        self.base = (float(t), s.copy())
        if count and self.progress is not None:
            self.progress.update(1)

    def look(self, t_end: float):
        """Locate the first event between the base and ``t_end`` (samples before it added)."""
        t0, s0 = self.base
        loc = _locate(self.prob, t0, s0, t_end, self.tol, self.grid)
        if loc is None:
            return None
        kind, wheel, te, se, value, ts, ss = loc
        for ti, si in zip(ts, ss):
            self.add(ti, si)
        return kind, wheel, te, se, value

    def trajectory(self, status, message, t_stop=None, margin=None) -> Trajectory:
        return Trajectory(np.array(self.out_t),
                          np.array(self.out_s).reshape(-1, self.prob.n_base + 2),
                          np.array(self.out_mode, dtype=bool).reshape(-1, 2), status, message,
                          t_stop, margin, list(self.events))


def integrate_servo(prob: ServoProblem, s0, t_grid: np.ndarray, integrator: str = "LSODA",
                    rtol: float = 1e-9, atol=1e-12, impasse_tol: float = IMPASSE_TOL,
                    progress=None) -> Trajectory:
    """Integrate the servo problem from s0 (7,) at t_grid[0] = 0, sampling at ``t_grid`` [s].

    Args:
        prob: the :class:`ServoProblem` (its ``contact`` decides whether wheels may lift off).
        s0: initial state (y, psi, dy, dpsi, 0, 0, 0).
        t_grid: sampling times [s], increasing, from 0.
        integrator: a key of ``INTEGRATORS``.
        rtol, atol: tolerances (atol a scalar or a (7,) vector; an airborne wheel's height
            gets the vehicle's atol[0] [m]).
        impasse_tol: the servo-margin threshold of the impasse event (0 < tol < 1).
        progress: an object with ``update(n)`` (e.g. a tqdm bar), or None.
    """
    s = _initial(prob, np.asarray(s0, dtype=float))
    atol7 = np.broadcast_to(np.asarray(atol, dtype=float), (prob.n_base,)).copy()
    run = _Run(prob, t_grid, impasse_tol, progress)
    run.add(0.0, s, count=False)
    bounded = np.all(np.isfinite(getattr(prob.forces.road, "extent", (-np.inf, np.inf))))
    use_ode = integrator == "LSODA" and not bounded
    k = 1
    t = 0.0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        while True:
            atols = np.concatenate([atol7, np.full(s.size - prob.n_base, atol7[0])])
            if use_ode:
                end = _lsoda(prob, run, t, s, k, rtol, atols)
            else:
                end = _stepper(prob, run, t, s, k, INTEGRATORS[integrator], rtol, atols)
            if end[0] != "switch":
                traj = run.trajectory(*end[1:])
                break
            _, kind, wheel, t, se = end
            run.events.append((t, wheel, kind))
            s = _switch(prob, wheel, kind, t, se)
            run.base = (t, s.copy())
            k = int(np.searchsorted(t_grid, t, side="right"))
            if k >= t_grid.size:
                traj = run.trajectory("finished", "")
                break
    if caught:  # never a third-party warning as the only explanation: it goes in the message
        said = "; ".join(sorted({str(w.message).strip() for w in caught}))
        traj.message = (traj.message + "; " if traj.message else "") + f"scipy warned: {said}"
    return traj


def _event_end(run: _Run, hit):
    """The end of a segment at a located event: a switch or the impasse stop."""
    kind, wheel, te, se, value = hit
    if kind == "impasse":
        return ("stop", "impasse", impasse_message(run.prob, te, se, value, run.tol), te, value)
    return ("switch", kind, wheel, te, se)


def _watch_fired(prob: ServoProblem, tol: float) -> bool:
    fired = prob.min_margin <= tol
    if prob.contact.unilateral:
        for i in (0, 1):
            fired |= (prob.min_gap[i] <= 0.0) if prob.contact.airborne[i] else \
                (prob.min_load[i] <= 0.0)
    return fired


def _lsoda(prob: ServoProblem, run: _Run, t0: float, s0, k: int, rtol, atol):
    grid, tol = run.grid, run.tol
    solver = ode(prob.rhs).set_integrator("lsoda", rtol=rtol, atol=atol, nsteps=1_000_000)
    solver.set_initial_value(s0, t0)
    prob.reset_monitors()
    for k in range(k, grid.size):
        failure = None
        try:
            state = solver.integrate(grid[k])
            if not solver.successful():
                failure = f"LSODA return code {solver.get_return_code()}"
        except (ReachError, Singular, prob.Fault) as exc:
            failure = exc
        if failure is not None or _watch_fired(prob, tol):
            # a failure may come from a stage past an event: look up to t_end
            hit = run.look(float(grid[k] if failure is None else grid[-1]))
            if hit is not None:
                return _event_end(run, hit)
            if isinstance(failure, Exception):
                return ("stop", *_reason(prob, failure, grid[k - 1]))
            if failure is not None:
                return ("stop", *_integrator_failure(prob, solver.t, solver.y, failure, "LSODA"))
            prob.reset_monitors()  # a stage crossed, the trajectory did not
        run.add(grid[k], state)
    return ("stop", "finished", "")


def _stepper(prob: ServoProblem, run: _Run, t0: float, s0, k: int, stepper, rtol, atol):
    grid, tol = run.grid, run.tol
    solver = stepper(prob.rhs, t0, s0, float(grid[-1]), rtol=rtol, atol=atol)
    name = stepper.__name__
    prob.reset_monitors()
    while k < grid.size:
        failure = None
        try:
            err = solver.step()
            if solver.status == "failed":
                failure = err
        except (ReachError, Singular, prob.Fault) as exc:
            failure = exc
        if failure is not None or _watch_fired(prob, tol):
            horizon = grid[-1] if failure is not None else min(grid[-1], max(solver.t, grid[k]))
            hit = run.look(float(horizon))
            if hit is not None:
                return _event_end(run, hit)
            if isinstance(failure, Exception):
                return ("stop", *_reason(prob, failure, solver.t))
            if failure is not None:
                return ("stop", *_integrator_failure(prob, solver.t, solver.y, failure, name))
            prob.reset_monitors()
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
    return ("stop", "finished", "")
