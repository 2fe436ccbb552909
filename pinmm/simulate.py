"""Simulate the vehicle crossing the road while the end effector tracks a line.

This module validates the options, builds the :class:`pinmm.MobileManipulator` and the
formulation (:mod:`pinmm.formulations.servo`: the servo constraint of MODEL.md, with or without
dynamic interaction), integrates it (:mod:`pinmm.integrate`, error-controlled, with the impasse
event; or :mod:`pinmm.paper_scheme`, the paper's Section V) and samples every output into a
:class:`pinmm.SimulationResult`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ._checks import as_scalar, as_vector, check_size
from .errors import InputError, NotSupportedError, ReachError
from .formulations.forward import ForwardRun, assemble_run, result_fields, start_run
from .formulations.servo import ServoProblem, Singular
from .integrate import IMPASSE_TOL, INTEGRATORS, integrate
from .paper_scheme import run_paper
from .params import Params
from .results import SimulationResult
from .results.records import (WHEELS, ArmRecord, ContactRecord, ControllerRecord, PaperRecord,
                              ServoRecord)
from .road import check_run
from .system.contact import check_contact
from .system.model import MobileManipulator
from .tasks import StraightLine

__all__ = ["simulate", "run_forward", "sampling_grid", "METHODS", "MAX_SAMPLES", "DEFAULT_INTEGRATORS",
           "BYTES_PER_SAMPLE"]

METHODS = ("exact", "paper")
#: Default cap on the number of output samples of one run (``max_samples``).
MAX_SAMPLES = 1_000_000
#: Memory per output sample while a run is assembled (the flat rows and the result's arrays),
#: measured for the servo formulation [bytes].
BYTES_PER_SAMPLE = 1400


def _check_options(t_end, elbow, method, dt, rtol, atol, interaction):
    t_end = as_scalar(t_end, "t_end")
    if t_end <= 0:
        raise InputError(f"t_end = {t_end} [s] is invalid: must be > 0")
    if elbow not in (1, -1) or isinstance(elbow, bool):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    if method not in METHODS:
        raise InputError(f"method = {method!r} is invalid: must be one of {METHODS}")
    dt = as_scalar(dt, "dt")
    if dt <= 0:
        raise InputError(f"dt = {dt} [s] is invalid: must be > 0")
    if dt > t_end:
        raise InputError(f"dt = {dt} [s] is invalid: must be <= t_end = {t_end} s")
    rtol, atol = as_scalar(rtol, "rtol"), as_scalar(atol, "atol")
    if not 0 < rtol < 1:
        raise InputError(f"rtol = {rtol} is invalid: must lie in (0, 1)")
    if not atol > 0:
        raise InputError(f"atol = {atol} is invalid: must be > 0")
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    return t_end, int(elbow), dt, rtol, atol


def _check_count(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} = {value!r} is invalid: must be an integer >= {minimum}")
    return int(value)


def _check_resolvable(model: MobileManipulator, task, dt: float, t_end: float) -> None:
    """Refuse a road that excites the vehicle faster than the sampling can represent, and a
    profile that does not cover the wheels' travel (:func:`pinmm.road.check_run`)."""
    check_run(model.road, model.params, dt, t_end)


#: The integrator of ``simulate(..., integrator=None)``: per kind of run (see its docstring).
DEFAULT_INTEGRATORS = {"servo": "LSODA", "controller": "AdamsNewton"}


def simulate(task, params: Params | None = None, t_end: float = 10.0, interaction: bool = True,
             elbow: int = 1, method: str = "exact", dt: float = 0.01, y0=None,
             rtol: float = 1e-9, atol: float = 1e-12, *, model: MobileManipulator | None = None,
             road=None, deflection: str = "small_angle", forces=None, contact: str | None = None,
             epsilon: float = 0.01,
             max_iterations: int = 100, integrator: str | None = None,
             work_atol: float | None = None, impasse_tol: float = IMPASSE_TOL,
             max_samples: int = MAX_SAMPLES, progress: bool = True, controller=None,
             torque_limits=None, locate_switches: bool = False) -> SimulationResult:
    """Simulate the vehicle crossing the road while the end effector tracks ``task``.

    Args:
        task: a :class:`StraightLine` (its ``v_f`` None means ``params.v_f``).
        params: parameters (Table I by default); the vehicle travels at x = params.v t.
        t_end: duration [s] (> 0). When dt does not divide t_end, the exact method adds a last
            sample at t_end; the paper's fixed-step method ends on the last whole step and its
            message says where.
        interaction: with (True) or without (False) the arm's dynamic reaction on the vehicle.
        elbow: +1 (theta2 > 0) or -1 (theta2 < 0) inverse-kinematics branch.
        method: "exact" (servo constraint, error-controlled integration) or "paper" (Section V).
        dt: output sampling interval [s]; for "paper" also its fixed step.
        y0: initial (y [m], psi [rad], dy [m/s], dpsi [rad/s]); zeros by default.
        rtol, atol: integrator tolerances ("exact"); ``atol`` is absolute on the vehicle state
            (y [m], psi [rad], dy [m/s], dpsi [rad/s]).
        work_atol: absolute tolerance [J] on the three work integrals carried along for the
            energy balance (default: ``atol``).
        model: a prebuilt :class:`MobileManipulator` (must use ``params``); overrides ``road``,
            ``deflection`` and ``forces``. A model carrying a URDF arm (``arm=``, n = 2 or 3
            joints, MODEL.md "Real arms from a URDF") runs under the servo constraint and
            under a controller with either contact model; its inverse kinematics is
            :func:`pinmm.kinematics.chain_inverse_kinematics` (``elbow`` the sign of the angle
            from link vector r_1 to r_2), an arm of 3 joints also holds the task's tool angle
            (``StraightLine(..., tool_angle=...)``). ``method="paper"`` refuses it
            (:class:`pinmm.NotSupportedError`).
        road: road profile (default HarmonicRoad(U0, wavelength)).
        deflection: "small_angle" (default) or "exact" spring deflections.
        forces: the user's force elements (see :mod:`pinmm.system.forces`), added to the
            suspension, the weight compensation and the traction.
        contact: "unilateral" (the default of the exact method: a wheel leaves the road when
            its load falls to 0 and lands again, located events; :mod:`pinmm.system.contact`)
            or "bilateral" (the paper's wheels glued to the road, the only model of the paper's
            method; a run whose loads go negative ends with status "contact_violated").
        epsilon: convergence threshold of the "paper" iteration (the paper's 0.01).
        max_iterations: cap on the "paper" iterations per step.
        integrator: the scipy integrator of the exact method: "LSODA", "DOP853", "RK45",
            "Radau", "BDF", "Adams" (VODE's non-stiff method) or "AdamsNewton" (the same with
            Newton's iteration on its corrector). None (default): LSODA under the servo
            constraint and AdamsNewton under a controller (:data:`DEFAULT_INTEGRATORS`):
            LSODA takes the closed loop for stiff and spends most steps in its BDF method,
            while the closed loops' eigenvalues are moderate (|lambda| <= 35 1/s under
            computed torque, a real mode near -150 1/s under PD + gravity, which holds the
            functional iteration of "Adams" to short steps); on Example 1 (10 s) AdamsNewton
            reaches the same error (max over y, psi, theta1, theta2 against DOP853 at rtol
            1e-12: 8.4e-11 under ComputedTorque(400, 40, base="kinematic"), 2.1e-10 under
            PDGravity(400, 40); Adams 2.1e-10 and 2.0e-10, LSODA 2.6e-10 and 2.9e-10) with
            1805 and 2821 right-hand-side calls (Adams 2922 and 5989, LSODA 5139 and 6172).
        impasse_tol: the run stops (status "impasse") where the servo margin
            det S / det S(0) falls to this value, 0 < impasse_tol < 1 (with interaction).
        max_samples: refuse a run of more output samples than this (the message gives the
            estimated size); raise it for longer runs.
        progress: show a progress bar on stderr for runs that take more than 3 s.
        controller: None keeps the servo constraint (perfect tracking, the paper's model);
            a callable ``controller(t, state) -> (tau1, .., tau_n)`` [N m] (:mod:`pinmm.control`:
            ``ComputedTorque``, ``PDGravity``, or the user's) drives the arm by torques
            through Pinocchio's ABA (:mod:`pinmm.formulations.forward`); the end-effector
            error is then an output. Either contact model works under a controller
            (unilateral, the default, locates lift-offs and touchdowns).
        torque_limits: (tau1_max, tau2_max) [N m] (one per arm joint) clipping the
            controller's torques (with a controller only).
        locate_switches: locate where a torque limit switches on or off and restart the
            integrator there (with torque_limits).

    Returns:
        A :class:`SimulationResult`, its optional parts in records (None where a part does
        not apply): ``contact`` under unilateral contact, ``controller`` under a controller,
        ``servo`` (the servo margin) under the servo constraint with interaction, ``paper``
        for the paper's method, ``arm`` for a URDF arm of 3 joints (its third torque, tool
        angle and tool-angle error; q, qd, qdd then have 6 columns). If the target leaves the workspace, the arm becomes
        singular, the servo-constrained system reaches an impasse or the integrator fails,
        the run stops cleanly: the result keeps the samples before the stop, none after it,
        and ``status`` / ``message`` say why.
    """
    if model is not None and not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    if model is not None and model.arm is not None and method == "paper":
        raise NotSupportedError(
            f"method = 'paper' does not support a URDF arm ({model.arm!r}): the paper's Section "
            "V scheme is written for its two-link arm; use method = 'exact' (issue 19)")
    if params is None:
        params = model.params if model is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    t_end, elbow, dt, rtol, atol = _check_options(t_end, elbow, method, dt, rtol, atol,
                                                  interaction)
    epsilon = as_scalar(epsilon, "epsilon")
    if not epsilon > 0:
        raise InputError(f"epsilon = {epsilon} is invalid: must be > 0 (the paper uses 0.01)")
    max_iterations = _check_count(max_iterations, "max_iterations")
    max_samples = _check_count(max_samples, "max_samples")
    if work_atol is None:
        work_atol = atol
    work_atol = as_scalar(work_atol, "work_atol")
    if not work_atol > 0:
        raise InputError(f"work_atol = {work_atol} [J] is invalid: must be > 0")
    impasse_tol = as_scalar(impasse_tol, "impasse_tol")
    if not 0.0 < impasse_tol < 1.0:
        raise InputError(f"impasse_tol = {impasse_tol} is invalid: must lie in (0, 1), a "
                         "fraction of the servo margin's initial value 1 (at 0 the "
                         "accelerations are infinite: no integrator can reach it)")
    if controller is None and torque_limits is not None:
        raise InputError("torque_limits need a controller: with the servo constraint the "
                         "torques are whatever keeps the end effector on the line")
    if controller is not None:
        if method != "exact":
            raise InputError(f"method = {method!r} is invalid with a controller: the paper's "
                             "Section V scheme is the servo constraint only (use 'exact')")
    if contact is None:
        contact = "unilateral" if method == "exact" else "bilateral"
    contact = check_contact(contact)
    if method == "paper" and contact == "unilateral":
        raise InputError("contact = 'unilateral' is not available with method = 'paper': the "
                         "paper's Section V scheme assumes bilateral contact (use method = "
                         "'exact' for wheels that may leave the road)")
    if integrator is None:
        integrator = DEFAULT_INTEGRATORS["servo" if controller is None else "controller"]
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise InputError(f"integrator = {integrator!r} is invalid: must be one of "
                         f"{list(INTEGRATORS)} or None (the default of the run's kind, "
                         f"{DEFAULT_INTEGRATORS})")
    if not hasattr(task, "desired"):
        raise InputError(f"task must have a desired(t) method (e.g. pinmm.StraightLine), got "
                         f"{task!r}")
    if isinstance(task, StraightLine):
        task = task.resolved(params)
    y0 = np.zeros(4) if y0 is None else as_vector(y0, "y0", 4)
    # the size of the run, before anything is computed
    n_steps = t_end / dt
    if not math.isfinite(n_steps):
        raise InputError(f"t_end / dt = {t_end:g} / {dt:g} s overflows: the run would have "
                         f"more samples than floating point can count (max_samples = "
                         f"{max_samples})")
    check_size(n_steps + 1, max_samples, "samples", limit_name="max_samples",
               cli="--max-samples N", subject="the run",
               detail=f"t_end / dt = {t_end:g} / {dt:g} s", bytes_each=BYTES_PER_SAMPLE,
               alternative=" or dt")
    if model is None:
        model = MobileManipulator(params, deflection=deflection, road=road, forces=forces)
    elif model.params != params:
        raise InputError("model.params differ from params: pass one or the other")
    _check_resolvable(model, task, dt, t_end)
    if controller is not None:
        return _simulate_forward(model, task, controller, params, t_end, dt, interaction, elbow,
                                 torque_limits, rtol, atol, work_atol, integrator, y0,
                                 locate_switches, contact, progress, impasse_tol)
    prob = ServoProblem(model, task, interaction, elbow, contact=contact,
                        impasse_tol=impasse_tol)
    # the initial arm pose must exist
    try:
        prob.arm_pose(0.0, y0[0], y0[1])
    except ReachError as exc:
        raise ReachError(f"the task is unreachable at the start: {exc}") from None
    if method == "exact":
        t_grid = sampling_grid(t_end, dt)  # ends on t_end exactly
    else:  # the paper's fixed steps end on the last whole step
        t_grid = np.arange(int(math.floor(n_steps + 1e-9)) + 1) * dt
    bar = _progress_bar(t_grid.size - 1, progress, method)
    start = time.perf_counter()
    try:
        if method == "exact":
            s0 = np.concatenate([y0, np.zeros(3)])
            atols = np.array([atol] * 4 + [work_atol] * 3)
            traj = integrate(prob, s0, t_grid, integrator, rtol, atols, bar)
            samples = (traj.t, traj.S, traj.airborne)
            status, message, stop_time, arms, nonconv = (traj.status, traj.message,
                                                         traj.stop_time, None, None)
            events = traj.events
        else:
            run = run_paper(prob, y0, t_grid, epsilon, max_iterations, impasse_tol)
            samples = (run.t, run.S, np.zeros((run.t.size, 2), dtype=bool))
            events = []
            status, message, stop_time, arms, nonconv = (run.status, run.message,
                                                         run.stop_time, run.arms,
                                                         run.nonconverged)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    return _assemble(prob, samples, status, message, method, dt, t_end, rtol, atol, y0, wall,
                     arms=arms, nonconverged=nonconv, stop_time=stop_time, work_atol=work_atol,
                     integrator=integrator if method == "exact" else "",
                     epsilon=epsilon if method == "paper" else None, impasse_tol=impasse_tol,
                     events=events)


def sampling_grid(t_end: float, dt: float) -> np.ndarray:
    """Sampling times [s] of the exact method: every dt [s], and t_end [s] itself when dt
    does not divide it."""
    n = int(math.floor(t_end / dt + 1e-9))
    t_grid = np.arange(n + 1) * dt
    if t_end - t_grid[-1] > 1e-9 * max(1.0, t_end):
        t_grid = np.append(t_grid, t_end)
    return t_grid


def _check_grid(t_grid) -> np.ndarray:
    try:
        g = np.asarray(t_grid, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"t_grid must be an increasing array of times [s] from 0, got "
                         f"{t_grid!r}") from None
    if g.ndim != 1 or g.size < 2 or not np.all(np.isfinite(g)) or g[0] != 0.0 \
            or not np.all(np.diff(g) > 0):
        raise InputError(f"t_grid must be a finite, strictly increasing array of at least two "
                         f"times [s] starting at 0, got {t_grid!r}")
    return g


def run_forward(model: MobileManipulator, task, controller, *, t_grid, interaction: bool = True,
                elbow: int = 1, torque_limits=None, rtol: float = 1e-9, atol: float = 1e-12,
                work_atol: float | None = None,
                integrator: str = DEFAULT_INTEGRATORS["controller"],
                y0=None, locate_switches: bool = False, contact: str = "unilateral",
                progress=None) -> ForwardRun:
    """Integrate the arm under ``controller`` and sample every output at ``t_grid``.

    Args:
        model: the :class:`pinmm.MobileManipulator` (road, deflection, force elements).
        task: the end-effector task (a :class:`StraightLine`, v_f None means params.v_f).
        controller: ``controller(t, state) -> (tau1, tau2)`` [N m] (:mod:`pinmm.control`).
        t_grid: sampling times [s], strictly increasing from 0.
        interaction: with (True) or without (False) the arm's reaction on the vehicle.
        elbow: +1 (theta2 > 0) or -1: the branch of the desired joint angles and of the
            initial arm pose.
        torque_limits: (tau1_max, tau2_max) [N m], each finite and > 0, or None.
        rtol, atol: integrator tolerances; ``atol`` absolute on the 8 mechanical states [m,
            rad, m/s, rad/s]. work_atol: absolute tolerance on the work integrals [J]
            (default ``atol``).
        integrator: a key of :data:`pinmm.integrate.INTEGRATORS` (scipy's steppers; default
            AdamsNewton: see :func:`simulate`).
        y0: the vehicle's initial (y [m], psi [rad], dy [m/s], dpsi [rad/s]); zeros by
            default. The arm starts on the line with rates consistent with the line velocity.
        locate_switches: with ``torque_limits``, locate the times where a limit switches on
            or off (events of :mod:`pinmm.integrate`) and restart the integrator there, so
            that no step straddles the kink (``ForwardRun.switches`` lists them).
        contact: "unilateral" (default: located lift-offs and touchdowns) or "bilateral".
        progress: an object with ``update(n)`` (a tqdm bar), or None.

    Returns:
        A :class:`ForwardRun`. A controller that fails, returns other than two torques or a
        non-finite torque after t = 0 stops the run with status ``controller_error`` (the
        message names the time and what it returned); a target out of reach from the measured
        pose stops it with ``left workspace`` / ``arm singular``; the samples before the stop
        are kept.

    Raises:
        InputError: invalid options; a controller that is not callable, or that fails at
            t = 0 (nothing to keep: the message says what it returned).
        ReachError: the task is unreachable at the start.
    """
    grid = _check_grid(t_grid)
    rtol, atol = as_scalar(rtol, "rtol"), as_scalar(atol, "atol")
    if not 0 < rtol < 1:
        raise InputError(f"rtol = {rtol} is invalid: must lie in (0, 1)")
    if not atol > 0:
        raise InputError(f"atol = {atol} is invalid: must be > 0")
    work_atol = atol if work_atol is None else as_scalar(work_atol, "work_atol")
    if not work_atol > 0:
        raise InputError(f"work_atol = {work_atol} [J] is invalid: must be > 0")
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise InputError(f"integrator = {integrator!r} is invalid: must be one of "
                         f"{list(INTEGRATORS)}")
    prob, s0, y0 = start_run(model, task, controller, interaction, elbow, torque_limits, y0,
                             contact=check_contact(contact), locate_switches=locate_switches)
    atols = np.array([atol] * (prob.n_base - 3) + [work_atol] * 3)
    start = time.perf_counter()
    traj = integrate(prob, s0, grid, integrator, rtol, atols, progress)
    return assemble_run(prob, grid, traj, time.perf_counter() - start, integrator, rtol, atol,
                        y0)


def _simulate_forward(model, task, controller, params, t_end, dt, interaction, elbow,
                      torque_limits, rtol, atol, work_atol, integrator, y0, locate_switches,
                      contact, progress, impasse_tol):
    """A run under a controller: :func:`run_forward` (the driver of :mod:`pinmm.integrate`,
    which locates the lift-offs, touchdowns and, if asked, the torque-limit switches)."""
    grid = sampling_grid(t_end, dt)
    bar = _progress_bar(grid.size - 1, progress, "exact")
    try:
        run = run_forward(model, task, controller, t_grid=grid,
                          interaction=interaction, elbow=elbow, torque_limits=torque_limits,
                          rtol=rtol, atol=atol, work_atol=work_atol, integrator=integrator,
                          y0=y0, locate_switches=locate_switches, contact=contact,
                          progress=bar)
    finally:
        if bar is not None:
            bar.close()
    end = _run_end(run.t, run.stop_time)
    events = [e for e in run.contact_events if e[0] <= end]
    fields = result_fields(run)
    status, message = fields.pop("status"), fields.pop("message")
    loads = fields["wheel_loads"]
    lift, status, message = _lift_off(contact, events, run.t, loads, status, message)
    return SimulationResult(
        **fields, params=params, task=task, method="exact", dt=dt, t_end=t_end,
        status=status, message=message, lift_off=lift, road=model.road,
        deflection=model.deflection, work_atol=work_atol, impasse_tol=impasse_tol,
        forces=tuple(model.forces.user),
        contact=(ContactRecord.from_events(run.in_contact, run.wheel_heights, events, end)
                 if contact == "unilateral" else None),
        controller=ControllerRecord(
            run.controller, run.controller_dict or {}, run.torque_limits, run.tau_commanded,
            run.saturated, run.theta_d, run.error_line, run.switches),
        arm=_arm_record(model, task, run.tau, run.tool_angle))


def _arm_record(model: MobileManipulator, task, tau: np.ndarray, tool_angle):
    """The :class:`ArmRecord` of a run of a URDF arm of 3 joints (None otherwise): the joint
    names, phi_d, the torques on theta3 (column 2 of tau (N, 3)) and the tool angle (N,)."""
    if tool_angle is None:
        return None
    from .formulations.base import task_tool_angle
    return ArmRecord.from_run(model.arm.joints, task_tool_angle(task, model), tau[:, 2],
                              tool_angle)


def _lift_off(contact: str, events, t, loads, status: str, message: str):
    """(lift_off [s] or None, status, message): the first lift-off (unilateral: the first
    located one, t = 0 for a wheel airborne at the start; bilateral: the first sample where a
    load is <= 0, and the status "contact_violated" for a finished run whose loads went
    negative)."""
    if contact == "unilateral":
        lifts = [e[0] for e in events if e[2] == "lift-off"]
        return (min(lifts) if lifts else None), status, message
    lift = _first_crossing(t, np.min(loads, axis=1)) if t.size else None
    if status == "finished" and t.size and np.min(loads) < 0.0:
        i, w = np.unravel_index(int(np.argmin(loads)), loads.shape)
        status = "contact_violated"
        message = (f"{message}; the wheel loads went negative (bilateral contact: the spring "
                   f"pulled the vehicle down), first at t = {lift:.6g} s, down to "
                   f"{loads[i, w]:.4g} N ({WHEELS[w]} wheel) at t = {t[i]:.6g} s: with "
                   "contact = 'unilateral' the wheel would leave the road")
    return lift, status, message


def _progress_bar(total: int, enabled: bool, method: str):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, delay=3.0, unit="sample", desc=f"simulate ({method})",
                leave=False, mininterval=0.5)


def _assemble(prob: ServoProblem, samples, status, message, method, dt, t_end, rtol, atol, y0,
              wall, *, arms, nonconverged, stop_time, work_atol, integrator, epsilon,
              impasse_tol, events):
    t, S, modes = samples
    p, mm = prob.p, prob.mm
    N, k = t.size, 3 + prob.n
    q = np.zeros((N, k)); qd = np.zeros((N, k)); qdd = np.zeros((N, k))
    tau = np.zeros((N, prob.n)); f = np.zeros(N); phi = None; Fs = np.zeros((N, 2)); wrench = np.zeros((N, 3))
    ee = np.zeros((N, 2)); des = np.zeros((N, 2)); work = np.zeros(N); energy = np.zeros(N)
    det = np.full(N, math.nan)
    heights = np.zeros((N, 2))
    if method == "exact":
        R, fault = prob.sample(t, S, modes)
        rows = R
        if fault is not None:  # an interpolated sample past the edge
            status, message, _ = prob.stop_reason(fault, float(t[len(R)]))
        if len(rows):
            L = prob.row_layout
            if "phi" in L:
                phi = R[:, L["phi"]]
            q, qd, qdd, tau = R[:, L["q"]], R[:, L["qd"]], R[:, L["qdd"]], R[:, L["tau"]]
            f, Fs, det = R[:, L["f"]], R[:, L["F"]], R[:, L["det"]]
            wrench, ee, energy = R[:, L["wrench"]], R[:, L["ee"]], R[:, L["energy"]]
            heights = R[:, L["Z"]]
            work = S[:len(rows), 4] + S[:len(rows), 5] + S[:len(rows), 6]
            des = _desired(prob.task, t[:len(rows)])
        N = len(rows)
    if method == "paper":  # the paper's arm estimates; forces from the model's public API
        for i in range(N):
            heights[i] = [e.road_input(p.v * t[i], p.v)[0] for e in mm.forces.suspension]
            th, thd, thdd = arms[i]
            q[i] = [p.v * t[i], S[i, 0], S[i, 1], th[0], th[1]]
            qd[i] = [p.v, S[i, 2], S[i, 3], thd[0], thd[1]]
            # vehicle accelerations consistent with the paper's arm estimate
            if i > 0:
                qdd[i, 1:3] = (S[i, 2:4] - S[i - 1, 2:4]) / dt
            qdd[i, 3:] = thdd
            Fs[i] = mm.suspension_forces(q[i], qd[i])
            gen = mm.inverse_dynamics(q[i], qd[i], qdd[i]) - \
                mm.external_generalized_forces(q[i], qd[i], t[i])
            tau[i], f[i] = gen[3:], gen[0]
            wrench[i] = mm.interaction_wrench(q[i], qd[i], qdd[i])
            ee[i] = mm.end_effector(q[i])
            energy[i] = mm.kinetic_energy(q[i], qd[i]) + mm.gravity_potential_energy(q[i])
            if prob.interaction:
                det[i] = _det_at(prob, t[i], S[i])
        des = _desired(prob.task, t[:N])
    if N < t.size:
        t, S = t[:N], S[:N]
        q, qd, qdd, tau, f, Fs, wrench = q[:N], qd[:N], qdd[:N], tau[:N], f[:N], Fs[:N], wrench[:N]
        ee, des, work, energy, det = ee[:N], des[:N], work[:N], energy[:N], det[:N]
        heights, modes = heights[:N], modes[:N]
    if method == "paper":
        # power integrated by the trapezoidal rule (the paper's scheme has no work integral)
        Pw = np.array([float(mm.external_generalized_forces(q[i], qd[i], t[i]) @ qd[i])
                       + mm.forces.traction.power(q[i, 2], qd[i, 0], qd[i, 2], f[i])
                       + tau[i] @ qd[i, 3:] for i in range(N)])
        work = np.concatenate([[0.0], np.cumsum(0.5 * dt * (Pw[1:] + Pw[:-1]))])
    loads = np.column_stack(prob.contact.loads(modes.T, Fs.T)) if N else np.zeros((0, 2))
    end = _run_end(t, stop_time)
    events = [e for e in events if e[0] <= end]
    err = np.linalg.norm(ee - des, axis=1)
    if status == "finished" and N:
        if t[-1] < t_end - 1e-9 * max(1.0, t_end):
            if method == "paper" and t[-1] >= t_end - dt * (1 + 1e-9):
                message = (f"ended at t = {t[-1]:.6g} s, the last whole step of dt = {dt:g} s "
                           f"before t_end = {t_end:g} s (the paper's method has a fixed step)")
            else:
                status, message = "incomplete", f"stopped at t = {t[-1]:.6g} s"
        else:
            message = f"reached t_end = {t_end:g} s" + (f"; {message}" if message else "")
    lift, status, message = _lift_off(prob.contact.model, events, t, loads, status, message)
    if method == "paper" and nonconverged:
        message += (f"; the Section V iteration did not reach epsilon within the iteration "
                    f"cap in {nonconverged} of {N - 1} steps")
    return SimulationResult(
        t=t, q=q, qd=qd, qdd=qdd, tau1=tau[:, 0], tau2=tau[:, 1], traction=f,
        fx=wrench[:, 0], fy=wrench[:, 1], suspension_forces=Fs, wheel_loads=loads, ee=ee,
        desired=des, ee_error=err, work=work, energy=energy, params=p, task=prob.task,
        interaction=prob.interaction, elbow=prob.elbow, method=method, dt=dt, t_end=t_end,
        rtol=rtol, atol=atol, y0=np.asarray(y0, dtype=float), status=status, message=message,
        lift_off=lift, nfev=prob.nfev, wall_time=wall, road=mm.road, deflection=mm.deflection,
        integrator=integrator, work_atol=work_atol, stop_time=stop_time,
        impasse_tol=impasse_tol, forces=tuple(mm.forces.user),
        contact=(ContactRecord.from_events(~modes, heights, events, end)
                 if prob.contact.model == "unilateral" else None),
        servo=ServoRecord(det / prob.det0) if prob.interaction else None,
        paper=None if epsilon is None else PaperRecord(epsilon, nonconverged),
        arm=None if phi is None else _arm_record(mm, prob.task, tau, phi[:N]))


def _run_end(t: np.ndarray, stop_time) -> float:
    """The end [s] of a run sampled at t [s]: its located stop (past the last sample) or its
    last sample; the events and the airborne time count up to it."""
    last = float(t[-1]) if t.size else 0.0
    return last if stop_time is None else max(last, float(stop_time))


def _det_at(prob: ServoProblem, t: float, s4) -> float:
    try:
        prob.evaluate(t, np.concatenate([s4, np.zeros(3)]), full=True)
    except Singular as exc:
        return exc.margin * prob.det0
    except ReachError:
        return math.nan
    return prob.last_det


def _desired(task, t: np.ndarray) -> np.ndarray:
    """Desired end-effector positions (N, 2) [m] in {S} at the times t [s]."""
    if type(task) is StraightLine:  # the straight line, vectorised
        c, sn = task.direction
        Xd = task.v_f * t * c
        return np.column_stack([Xd, task.alpha * Xd + task.beta])
    return np.array([task.desired(ti)[0] for ti in t]).reshape(-1, 2)


def _first_crossing(t: np.ndarray, w: np.ndarray) -> float | None:
    """First time [s] where w falls to <= 0 (linear interpolation between samples)."""
    low = np.nonzero(w <= 0.0)[0]
    if not low.size:
        return None
    i = int(low[0])
    if i == 0:
        return 0.0
    return float(t[i - 1] + (t[i] - t[i - 1]) * w[i - 1] / (w[i - 1] - w[i]))
