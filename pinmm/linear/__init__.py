"""Linearisation about the steady tracking configuration, modes and frequency response.

Operating point (MODEL.md). On a level line (alpha = 0) travelled at the vehicle's speed
(v_f = v) the end effector keeps a fixed horizontal offset from the vehicle, so on a flat road
the servo-constrained system has a static equilibrium: the vehicle deflected by the links'
weight to (y*, psi*), the arm at the inverse-kinematics pose theta*(y*, psi*) with zero joint
rates, and the actuators holding the arm (tau*). It is found by Newton's method on the exact
right-hand side :meth:`pinmm.simulate.TrackingProblem.evaluate` (flat road), to a residual
near machine precision.

Linear model. State x = (y, psi, dy, dpsi) - (y*, psi*, 0, 0) [m, rad, m/s, rad/s]; inputs
u = (U1, U2, dU1, dU2): road height under the rear and front wheel [m] and their rates [m/s];
outputs are deviations from the operating point:

====================  ======================================================  ==========
name                  meaning                                                 unit
====================  ======================================================  ==========
y, psi                heave of the CoM, pitch                                 m, rad
theta1, theta2        joint angles (inverse kinematics theta(y, psi))         rad
tau1, tau2            actuator torques                                        N m
N1, N2                wheel loads, rear and front (= preload + F1, F2)        N
ee_error_X/_Y         end-effector position error in {S} (ee - desired)       m
====================  ======================================================  ==========

The end-effector error is identically zero in the exact servo formulation (the arm pose is the
inverse kinematics of the vehicle pose), so its C and D rows vanish; they are computed, not
set, as J_vehicle + J_arm K (K = d theta / d(y, psi)), and are zero to machine precision
(``LinearModel.ee_residual`` holds their largest entry).

How the Jacobians are obtained:

* rigid-body part: Pinocchio's analytical derivatives -- ``pin.computeRNEADerivatives`` for
  d(M qdd + h)/dq, d/dqd and M, and ``pin.computeForwardKinematicsDerivatives`` +
  ``pin.getPointClassicAccelerationDerivatives`` for the end-effector (classical) acceleration
  of the tracking rows; the frame Jacobian ``pin.computeFrameJacobian`` gives J. The vehicle's
  weight enters as the constant generalized force [0, m_B g, 0, 0, 0] of the upward force at
  the CoM, so it has no derivative;
* suspension (world-vertical F1, F2 at the axle points, generalized force
  [0, F1 + F2, cos psi (-b F1 + (a - b) F2), 0, 0]), traction (f [1, 0, b sin psi, 0, 0]) and
  the servo constraint (theta(y, psi) with dtheta/d(y, psi) = K = -J_arm^-1 J_vehicle, and
  dtheta/dt = K (dy, dpsi) since J_x v = v_des on a level line) in closed form;
* the seven unknowns z = [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f] solve G(z, w) = 0
  (five equations of motion, two tracking rows); by the implicit-function theorem
  dz/dw = -(dG/dz)^-1 dG/dw with dG/dz the 7x7 matrix of MODEL.md and w = (x, u).

Independence of the speed: with v_f = v the rows y, psi, theta of the equations of motion are
Galilean invariant (the forward speed only adds a uniform translation), so A, B, C, D do not
depend on v; ``frequency_response`` therefore linearises once and reuses the model at every
speed (tests/test_linear.py checks the claim).
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._checks import as_vector
from ..errors import InputError, SimulationError
from ..system.model import MobileManipulator
from ..params import Params
from ..results import SweepResult
from ..road import FlatRoad
from ..simulate import TrackingProblem
from ..tasks import StraightLine, example_task

__all__ = ["LinearModel", "Modes", "linearize", "modes", "frequency_response",
           "vehicle_alone_matrices", "STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES",
           "FREQUENCY_RESPONSE_OUTPUTS", "add_modes_arguments", "cli_modes"]

#: State of the linear model (deviations from the operating point): heave y of the CoM and
#: pitch psi of the vehicle in {S} and their rates.
STATE_NAMES = ("y", "psi", "dy", "dpsi")
#: Units of ``STATE_NAMES``.
STATE_UNITS = ("m", "rad", "m/s", "rad/s")
#: Inputs: road height under the rear (1) and front (2) wheel [m] and its time rate [m/s].
INPUT_NAMES = ("U1", "U2", "dU1", "dU2")
#: Units of ``INPUT_NAMES``.
INPUT_UNITS = ("m", "m", "m/s", "m/s")
#: Outputs (deviations from the operating point); the end-effector error is in {S}.
OUTPUT_NAMES = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2", "ee_error_X",
                "ee_error_Y")
#: Units of ``OUTPUT_NAMES``.
OUTPUT_UNITS = ("m", "rad", "rad", "rad", "N m", "N m", "N", "N", "m", "m")
#: Keys of ``frequency_response(...).amplitudes`` (units: m, rad, rad, rad, N m, N m, N, N, m).
FREQUENCY_RESPONSE_OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2",
                              "ee_error")
_FR_UNITS = dict(zip(FREQUENCY_RESPONSE_OUTPUTS,
                     ("m", "rad", "rad", "rad", "N m", "N m", "N", "N", "m")))

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: Newton's method on the static equations: stop when the acceleration residual is below this
#: [m/s^2, rad/s^2] (a few ulps of the terms that cancel).
_NEWTON_TOL = 1e-13
_NEWTON_MAXITER = 30


# ---------------------------------------------------------------------------------- helpers
class _InputRoad:
    """A stub road that imposes given wheel inputs: at the rear wheel position X1 it reports
    height U1 and slope dU1 / v, at the front wheel U2 and dU2 / v (so that dU = slope * v is
    the requested rate). Only meaningful at the instant it was made for (private)."""

    def __init__(self, X1: float, X2: float, v: float, u):
        self.X1, self.X2, self.v = float(X1), float(X2), float(v)
        self.u = np.asarray(u, dtype=float)

    def _pick(self, X, first, second):
        X = np.asarray(X, dtype=float)
        return np.where(np.abs(X - self.X1) <= np.abs(X - self.X2), first, second)

    def height(self, X):
        return self._pick(X, self.u[0], self.u[1])

    def slope(self, X):
        if self.v == 0.0:
            if self.u[2] != 0.0 or self.u[3] != 0.0:
                raise InputError("wheel-input rates dU1, dU2 need a travel speed v > 0 m/s")
            return self._pick(X, 0.0, 0.0)
        return self._pick(X, self.u[2] / self.v, self.u[3] / self.v)


def _serial_twin(model: pin.Model) -> pin.Model:
    """The same multibody system with the composite PX-PY-RZ root split into three simple
    joints (massless x and y carriages, the vehicle on the revolute joint), so that q and v
    keep their layout [x, y, psi, theta1, theta2] (private).

    Why: Pinocchio 4.1's analytical derivatives (``computeRNEADerivatives``,
    ``computeForwardKinematicsDerivatives``) are wrong for a JointModelComposite whose
    motion subspace depends on its own configuration (the translations are world-aligned,
    the output frame is rotated by psi): the psi and rate columns miss the terms of the
    composite's internal rotation (up to 260 N m/rad in dtau/dq at Table I, found by finite
    differences). For a chain of simple joints the derivatives are exact; RNEA, CRBA and
    kinematics of the twin equal those of the composite model (tests/test_linear.py)."""
    twin = pin.Model()
    one = pin.SE3.Identity()
    jx = twin.addJoint(0, pin.JointModelPX(), one, "root_x")
    jy = twin.addJoint(jx, pin.JointModelPY(), one, "root_y")
    ids = {0: 0, 1: twin.addJoint(jy, pin.JointModelRZ(), model.jointPlacements[1], "root")}
    twin.appendBodyToJoint(ids[1], model.inertias[1], one)
    for j in range(2, model.njoints):
        ids[j] = twin.addJoint(ids[model.parents[j]], model.joints[j], model.jointPlacements[j],
                               model.names[j])
        twin.appendBodyToJoint(ids[j], model.inertias[j], one)
    twin.gravity = model.gravity
    if twin.nq != model.nq or twin.nv != model.nv:  # pragma: no cover - structure guard
        raise SimulationError(f"serial twin has nq = {twin.nq}, nv = {twin.nv}; expected "
                              f"{model.nq}, {model.nv}")
    return twin


def _check_elbow(elbow) -> int:
    if isinstance(elbow, bool) or elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    return int(elbow)


def _check_stationary(task, params: Params) -> StraightLine:
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    task = task.resolved(params)
    if abs(task.alpha) > 1e-12:
        raise InputError(
            f"alpha = {task.alpha:g} is invalid for linearisation: the line must be level "
            "(alpha = 0) for the arm pose relative to the vehicle to be stationary")
    tol = 1e-12 * max(1.0, abs(params.v))
    vx = task.v_f * math.cos(math.atan(task.alpha))
    if abs(vx - params.v) > tol:
        raise InputError(
            f"v_f = {task.v_f:g} m/s is invalid for linearisation: the end effector's forward "
            f"speed v_f cos(atan alpha) = {vx:g} m/s must equal the vehicle speed v = "
            f"{params.v:g} m/s (set v_f = v) for the arm pose to be stationary")
    return task


def vehicle_alone_matrices(params: Params | None = None, psi: float = 0.0):
    """A (4x4), B (4x4) of the vehicle alone linearised at pitch ``psi`` [rad] (y arbitrary,
    rates zero, suspension forces zero): m_B ydd = F1 + F2,
    I_G psidd = -b cos(psi) F1 + (a - b) cos(psi) F2 with the small-angle deflections of
    MODEL.md (y, psi: heave of the CoM and pitch in {S}). State (y, psi, dy, dpsi) [m, rad, m/s,
    rad/s], inputs (U1, U2, dU1, dU2) [m, m, m/s, m/s]: road height under the rear / front wheel
    and its rate. Entries are in the units of d(state)/dt per state or input unit, e.g.
    A[2, 0] = -(k1 + k2) / m_B [(m/s^2)/m]. ``params`` defaults to Table I."""
    p = params if params is not None else Params()
    dF = _suspension_jacobian(p, psi, "small_angle")
    cp = math.cos(psi)
    A = np.zeros((4, 4))
    B = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    rows = np.vstack([(dF[0] + dF[1]) / p.m_B, cp * (-p.b * dF[0] + (p.a - p.b) * dF[1]) / p.I_G])
    A[2:] = rows[:, :4]
    B[2:] = rows[:, 4:]
    return A, B


def _suspension_jacobian(p: Params, psi: float, deflection: str) -> np.ndarray:
    """d(F1, F2)/dw (2x8) at zero rates, w = (y, psi, dy, dpsi, U1, U2, dU1, dU2)."""
    lr, lf = p.b, p.a - p.b
    g = 1.0 if deflection == "small_angle" else math.cos(psi)  # d(l psi)/dpsi or d(l sin psi)
    return np.array([
        [-p.k1, p.k1 * lr * g, -p.c1, p.c1 * lr * g, p.k1, 0.0, p.c1, 0.0],
        [-p.k2, -p.k2 * lf * g, -p.c2, -p.c2 * lf * g, 0.0, p.k2, 0.0, p.c2],
    ])


# ---------------------------------------------------------------------------------- model
@dataclass
class LinearModel:
    """The linearised tracking system dx/dt = A x + B u, y_out = C x + D u.

    Attributes:
        A: (4, 4) state matrix, state ``state_names`` = (y, psi, dy, dpsi) [m, rad, m/s,
            rad/s], deviations from (y*, psi*, 0, 0).
        B: (4, 4) input matrix, inputs ``input_names`` = (U1, U2, dU1, dU2) [m, m, m/s, m/s]:
            road height under the rear / front wheel and its time rate.
        C: (10, 4), D: (10, 4) output matrices, outputs ``output_names`` (see the module
            docstring for the units), deviations from the operating point.
        operating_point: dict with ``q`` (5,) [x, y*, psi*, theta1*, theta2*] at t = 0 (x = 0)
            [m, rad], ``qd`` (5,) [v, 0, 0, 0, 0], ``tau`` (tau1*, tau2*) [N m], ``traction``
            f* [N], ``suspension_forces`` (F1*, F2*) [N], ``wheel_loads`` (N1*, N2*) [N],
            ``ee`` end-effector position [m] and ``residual`` (max |(ydd, psidd)| of the exact
            right-hand side there [m/s^2, rad/s^2]), ``newton_iterations``.
        K: (2, 2) d(theta1, theta2)/d(y, psi) of the inverse kinematics [rad/m, rad/rad].
        ee_residual: largest |entry| of the end-effector error rows of C and D [m per unit]
            (zero in exact arithmetic).
        params, task, interaction, elbow, deflection: the inputs (``task`` with v_f resolved).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    operating_point: dict
    K: np.ndarray
    ee_residual: float
    params: Params
    task: StraightLine
    interaction: bool
    elbow: int
    deflection: str = "small_angle"
    state_names: tuple = STATE_NAMES
    input_names: tuple = INPUT_NAMES
    output_names: tuple = OUTPUT_NAMES
    state_units: tuple = STATE_UNITS
    input_units: tuple = INPUT_UNITS
    output_units: tuple = OUTPUT_UNITS
    _problem: TrackingProblem | None = field(default=None, repr=False, compare=False)

    def output_index(self, name: str) -> int:
        """Row of output ``name`` (one of ``output_names``; units ``output_units``) in C and D."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise InputError(f"unknown output {name!r}; valid: {list(self.output_names)}") \
                from None

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    def transfer(self, omega) -> np.ndarray:
        """Frequency response G(j omega) = C (j omega I - A)^-1 B + D, shape (K, 10, 4) for the
        angular frequencies ``omega`` (K,) [rad/s] (batched solve). Entry [k, i, j] is the
        complex gain from input j (``input_units``: m or m/s) to output i (``output_units``),
        e.g. [m/m] from U1 to y."""
        try:
            w = np.atleast_1d(np.asarray(omega, dtype=float))
        except (TypeError, ValueError):
            raise InputError(f"omega must be angular frequencies [rad/s], got {omega!r}") \
                from None
        if w.ndim != 1 or not np.all(np.isfinite(w)):
            raise InputError(f"omega must be a 1-D array of finite angular frequencies "
                             f"[rad/s], got {w.tolist()}")
        Z = 1j * w[:, None, None] * np.eye(4) - self.A
        X = np.linalg.solve(Z, np.broadcast_to(self.B.astype(complex), (w.size, 4, 4)))
        return self.C @ X + self.D

    def nonlinear(self, dx=None, du=None, t: float = 0.0):
        """The exact nonlinear model at the state x* + dx and inputs du (u* = 0).

        Args:
            dx: (4,) state deviation (y, psi, dy, dpsi) [m, rad, m/s, rad/s] (default 0).
            du: (4,) inputs (U1, U2, dU1, dU2) [m, m, m/s, m/s] (default 0).
            t: time [s] at which the road inputs are imposed (through a stub road object).

        Returns (xdot (4,), outputs (10,)) with xdot = d(y, psi, dy, dpsi)/dt [m/s, rad/s,
        m/s^2, rad/s^2] from :meth:`TrackingProblem.evaluate` and the outputs as deviations
        from the operating point in ``output_units`` (end-effector error in {S}) -- the
        functions that A, B, C, D linearise (for finite-difference checks)."""
        dx = np.zeros(4) if dx is None else as_vector(dx, "dx", 4)
        du = np.zeros(4) if du is None else as_vector(du, "du", 4)
        prob = self._problem
        p, mm = self.params, prob.mm
        x = p.v * t
        mm.road = _InputRoad(x - p.b, x + p.a - p.b, p.v, du)
        op = self.operating_point
        s = np.zeros(7)
        s[0], s[1] = op["q"][1] + dx[0], op["q"][2] + dx[1]
        s[2], s[3] = dx[2], dx[3]
        ds, st = prob.evaluate(t, s, full=True)
        ee = mm.end_effector(st.q) - self.task.desired(t)[0]
        N = np.array(st.F) + np.array(p.static_preload)
        out = np.concatenate([st.q[1:5] - op["q"][1:5], st.tau - op["tau"],
                              N - op["wheel_loads"], ee])
        return ds[:4].copy(), out

    def summary(self) -> str:
        """Operating point (y* [m], psi* [rad], theta* [rad], tau* [N m], wheel loads N* [N])
        and the eigenvalues of A [1/s] as text."""
        op = self.operating_point
        lines = [f"LinearModel({'with' if self.interaction else 'without'} interaction, "
                 f"elbow {self.elbow:+d}, task {self.task.describe()})",
                 f"  y* = {op['q'][1]:.6e} m, psi* = {op['q'][2]:.6e} rad, "
                 f"theta* = ({op['q'][3]:.6f}, {op['q'][4]:.6f}) rad",
                 f"  tau* = ({op['tau'][0]:.6f}, {op['tau'][1]:.6f}) N m, "
                 f"N* = ({op['wheel_loads'][0]:.4f}, {op['wheel_loads'][1]:.4f}) N, "
                 f"residual {op['residual']:.1e}",
                 "  eigenvalues: " + ", ".join(f"{z:.6g}" for z in self.eigenvalues)]
        return "\n".join(lines)

    def plot(self, frequencies=None, outputs=("y", "psi", "theta1", "theta2"), axes=None):
        """Magnitude of the road response per unit road amplitude, against frequency.

        The x-axis is the road's excitation frequency f = v / lambda [Hz] (``lambda`` =
        ``params.wavelength``); a secondary axis on top gives the corresponding travel speed
        v = f lambda [m/s]. The input is the harmonic road of :func:`frequency_response` with
        U0 = 1 m and the same wheelbase phasing: U_i = sin(omega t + phi_i), omega = 2 pi f,
        phi1 = -2 pi b / lambda, phi2 = 2 pi (a - b) / lambda, dU_i = omega cos(omega t +
        phi_i). So each curve is ``frequency_response(v, ...).amplitudes[name] / U0`` at
        v = f lambda, in [m/m] (y, ee_error), [deg/m] (angles, drawn in degrees), [N m/m]
        (torques) or [N/m] (wheel loads). The natural frequencies of A are marked by dotted
        vertical lines.

        Args:
            frequencies: excitation frequencies f [Hz], finite and > 0 (default 500 points
                from 0.01 Hz to 2.5 times the highest natural frequency).
            outputs: names among ``FREQUENCY_RESPONSE_OUTPUTS``, one axis each.
            axes: matplotlib Axes to draw on (one per output); default a new figure.

        Returns:
            The axes (array of matplotlib Axes). Drawing needs no display (works with the Agg
            backend); nothing is shown.
        """
        outputs = _check_outputs(outputs)
        nat = Modes.from_matrix(self.A, self.params.wavelength).natural_frequencies
        if frequencies is None:
            top = 2.5 * float(np.nanmax(nat)) if nat.size and np.any(np.isfinite(nat)) else 5.0
            f = np.linspace(0.01, top, 500)
        else:
            f = _check_positive(frequencies, "frequencies", "Hz")
        omega = 2.0 * math.pi * f
        Y = _road_phasors(self, omega, 1.0, self.params)
        amps = _output_amplitudes(self, Y, outputs)
        axes = _make_axes(axes, len(outputs))
        lam = self.params.wavelength
        for ax, name in zip(axes, outputs):
            unit = _FR_UNITS[name]
            a = amps[name]
            if unit == "rad":
                a, unit = np.degrees(a), "deg"
            ax.plot(f, a, label=f"{'with' if self.interaction else 'without'} interaction, "
                                f"elbow {self.elbow:+d}")
            for fn in nat[np.isfinite(nat)]:
                ax.axvline(fn, color="0.5", linestyle=":", linewidth=1.0)
            ax.set_ylabel(f"|{name}| / U0 [{unit}/m]")
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("road excitation frequency f = v / lambda [Hz]")
        sec = axes[0].secondary_xaxis("top", functions=(lambda x: x * lam, lambda x: x / lam))
        sec.set_xlabel(f"travel speed v = f lambda [m/s] (lambda = {lam:g} m)")
        axes[0].legend(loc="best")
        return axes

    def __repr__(self) -> str:
        op = self.operating_point
        return (f"LinearModel(interaction={self.interaction}, elbow={self.elbow:+d}, "
                f"y*={op['q'][1]:.4g} m, psi*={op['q'][2]:.4g} rad, "
                f"states={list(self.state_names)}, inputs={list(self.input_names)}, "
                f"outputs={list(self.output_names)})")


def _derivatives(prob: TrackingProblem, y: float, psi: float, interaction: bool,
                 deflection: str):
    """Linearisation at the static state (y, psi, 0, 0) with zero road inputs (private).

    Returns dz/dw (7, 8) with z = [ydd, psidd, th1dd, th2dd, tau1, tau2, f] and
    w = (y, psi, dy, dpsi, U1, U2, dU1, dU2), plus the pieces used for the outputs and the
    operating point."""
    mm, p = prob.mm, prob.p
    m, d = mm.model, mm.data
    tw, td = prob._twin, prob._twin_data
    mm.road = FlatRoad()
    ds, st = prob.evaluate(0.0, np.array([y, psi, 0.0, 0.0, 0.0, 0.0, 0.0]), full=True)
    q, qd, qdd = st.q, st.qd, st.qdd
    if np.max(np.abs(qd[1:])) > 1e-9 * max(1.0, p.v):  # joint rates zero at a static state
        raise SimulationError(f"the arm rates {qd[3:].tolist()} rad/s are not zero at the "
                              "static state: the task is not stationary")
    f = st.f
    cp, sp = math.cos(psi), math.sin(psi)
    F1, F2 = st.F
    # servo constraint: theta(y, psi) with K = -J_a^-1 J_b, rates K (dy, dpsi)
    J = pin.computeFrameJacobian(m, d, q, prob._fee, _LWA)[:2].copy()
    K = -np.linalg.solve(J[:, 3:5], J[:, 1:3])
    Pq = np.zeros((5, 8))
    Pq[1, 0] = Pq[2, 1] = 1.0
    Pq[3:5, 0:2] = K
    Pv = np.zeros((5, 8))
    Pv[1, 2] = Pv[2, 3] = 1.0
    Pv[3:5, 2:4] = K
    # rigid body: RNEA derivatives (the vehicle-weight compensation is a constant force)
    dtau_dq, dtau_dv, M = (np.array(a, copy=True) for a in
                           pin.computeRNEADerivatives(tw, td, q, qd, qdd))
    M = np.triu(M) + np.triu(M, 1).T
    # tracking rows: classical acceleration of the end-effector point
    pin.computeForwardKinematicsDerivatives(tw, td, q, qd, qdd)
    frame = m.frames[prob._fee]
    # returns (v_dq, a_dq, a_dv, a_da) of the point's classical velocity / acceleration
    _, a_dq, a_dv, a_da = (np.array(a, copy=True) for a in
                           pin.getPointClassicAccelerationDerivatives(
                               tw, td, frame.parentJoint + 2, frame.placement, _LWA))
    a_dq, a_dv, a_da = a_dq[:2], a_dv[:2], a_da[:2]
    # suspension
    dF = _suspension_jacobian(p, psi, deflection)
    dQs = np.zeros((5, 8))
    dQs[1] = dF[0] + dF[1]
    dQs[2] = cp * (-p.b * dF[0] + (p.a - p.b) * dF[1])
    dQs[2, 1] += -sp * (-p.b * F1 + (p.a - p.b) * F2)
    dID = dtau_dq @ Pq + dtau_dv @ Pv           # d(M qdd + h)/dw at fixed qdd
    dacc = a_dq @ Pq + a_dv @ Pv                # d(a_ee)/dw at fixed qdd
    dz = np.zeros((7, 8))
    if interaction:
        dG = np.zeros((7, 8))
        dG[:5] = dID - dQs
        dG[2, 1] -= f * p.b * cp                 # traction f b sin(psi)
        dG[5:] = dacc
        A7 = np.zeros((7, 7))
        A7[:5, :4] = M[:, 1:]
        A7[3, 4] = A7[4, 5] = -1.0
        A7[0, 6] = -1.0
        A7[2, 6] = -p.b * sp
        A7[5:, :4] = a_da[:, 1:]
        dz = -np.linalg.solve(A7, dG)
    else:
        # vehicle alone; the arm follows by kinematics, its torques by inverse dynamics
        dz[0] = dQs[1] / p.m_B
        dz[1] = dQs[2] / p.I_G
        # a_ee linearised: dacc + a_da[:, 1:3] dzb + a_da[:, 3:5] dthdd = 0
        dz[2:4] = -np.linalg.solve(a_da[:, 3:5], dacc + a_da[:, 1:3] @ dz[0:2])
        dgen = dID + M[:, 1:5] @ dz[0:4]
        dz[4:6] = dgen[3:5]
        dz[6] = dgen[0]
    return {"dz": dz, "K": K, "J": J, "Pq": Pq, "dF": dF, "state": st, "ds": ds}


def linearize(task=None, params: Params | None = None, interaction: bool = True,
              elbow: int = 1, deflection: str = "small_angle") -> LinearModel:
    """Linearise the tracking system about its steady configuration on a flat road.

    Frames and units: positions in the world frame {S} (X forward, Y up) [m], angles [rad]
    (psi the vehicle pitch, theta1 link 1 from the vehicle x-axis, theta2 link 2 relative to
    link 1), SI throughout. The linear model's state is x = (y, psi, dy, dpsi) - (y*, psi*, 0,
    0) [m, rad, m/s, rad/s], its inputs u = (U1, U2, dU1, dU2) [m, m, m/s, m/s] (road height
    under the rear / front wheel and its rate), its outputs deviations in ``OUTPUT_UNITS``
    (see the module docstring).

    Args:
        task: a level :class:`StraightLine` Y = alpha X + beta in {S} (alpha = 0 [-], beta
            [m]) with v_f = v [m/s] (v_f None means ``params.v_f``); default Example 1
            (Y = 1.2 m).
        params: parameters (Table I by default, SI units); the road fields U0 [m],
            wavelength [m] are unused (the road is the input).
        interaction: couple the arm's reaction into the vehicle (True) or not (the vehicle
            alone; the arm outputs then follow by kinematics and its torques by the arm's
            inverse dynamics).
        elbow: +1 (theta2 > 0) or -1 inverse-kinematics branch.
        deflection: "small_angle" (MODEL.md's default) or "exact" spring deflections.

    Returns:
        A :class:`LinearModel`: A, B, C, D in the units of the states, inputs and outputs
        above, and the operating point (q* [m, rad], tau* [N m], wheel loads [N]).

    Raises:
        InputError: the task is not stationary (alpha != 0, or v_f cos(atan alpha) != v), or
            an option is invalid.
        ReachError: the line is out of reach at the operating point.
        SimulationError: Newton's method on the static equations did not converge.
    """
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    task = example_task(1) if task is None else task
    task = _check_stationary(task, params)
    elbow = _check_elbow(elbow)
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    interaction = bool(interaction)
    mm = MobileManipulator(params, deflection=deflection, road=FlatRoad())
    prob = TrackingProblem(mm, task, interaction, elbow)
    prob._twin = _serial_twin(mm.model)
    prob._twin_data = prob._twin.createData()
    # Newton on (ydd, psidd)(y, psi) = 0 with the analytical Jacobian
    yp = np.zeros(2)
    for it in range(1, _NEWTON_MAXITER + 1):
        lin = _derivatives(prob, yp[0], yp[1], interaction, deflection)
        res = lin["ds"][2:4]
        if np.max(np.abs(res)) <= _NEWTON_TOL:
            break
        step = np.linalg.solve(lin["dz"][0:2, 0:2], res)
        yp = yp - step
    else:
        raise SimulationError(
            f"Newton's method for the static equilibrium did not converge in "
            f"{_NEWTON_MAXITER} iterations (residual {np.max(np.abs(res)):.3g} m/s^2)")
    dz, K, J, Pq, dF, st = lin["dz"], lin["K"], lin["J"], lin["Pq"], lin["dF"], lin["state"]
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:] = dz[0:2, :4]
    B = np.zeros((4, 4))
    B[2:] = dz[0:2, 4:]
    rows = np.zeros((10, 8))
    rows[0, 0] = rows[1, 1] = 1.0
    rows[2:4] = Pq[3:5]
    rows[4:6] = dz[4:6]
    rows[6:8] = dF
    rows[8:10] = J @ Pq     # end-effector error: J_b + J_a K = 0 up to rounding
    C, D = rows[:, :4].copy(), rows[:, 4:].copy()
    ee_res = float(np.max(np.abs(rows[8:10])))
    op = {"q": st.q.copy(), "qd": st.qd.copy(), "tau": st.tau.copy(), "traction": float(st.f),
          "suspension_forces": np.array(st.F), "wheel_loads":
              np.array(st.F) + np.array(params.static_preload),
          "ee": mm.end_effector(st.q), "residual": float(np.max(np.abs(lin["ds"][2:4]))),
          "newton_iterations": it}
    return LinearModel(A=A, B=B, C=C, D=D, operating_point=op, K=K, ee_residual=ee_res,
                       params=params, task=task, interaction=interaction, elbow=elbow,
                       deflection=deflection, _problem=prob)


# ---------------------------------------------------------------------------------- modes
def _pair_real(real: list, vec: np.ndarray) -> list:
    """Pair real eigenvalues (indices sorted by |lambda|) so that the two members of each pair
    have the most parallel (y, psi) eigenvector parts (private)."""
    if len(real) < 2:
        return []
    if len(real) == 2:
        return [(real[0], real[1])]
    shape = {i: vec[:2, i] / max(np.linalg.norm(vec[:2, i]), 1e-300) for i in real}
    a, b, c, d = real[:4]
    options = [((a, b), (c, d)), ((a, c), (b, d)), ((a, d), (b, c))]
    score = [sum(abs(np.vdot(shape[i], shape[j])) for i, j in opt) for opt in options]
    return list(options[int(np.argmax(score))])


@dataclass
class Modes:
    """Vibration modes of a linear model (eigen-analysis of A).

    Each mode is a pair of eigenvalues of A. For a complex-conjugate pair lambda, conj(lambda)
    (an underdamped mode):

    * ``natural_frequencies`` = |lambda| / 2 pi [Hz] (the undamped natural frequency),
    * ``damped_frequencies`` = |Im lambda| / 2 pi [Hz],
    * ``damping_ratios`` = -Re lambda / |lambda|.

    For a real pair lambda1, lambda2 < 0 (an overdamped mode) the pair is read as
    s^2 + 2 zeta omega s + omega^2 = (s - lambda1)(s - lambda2): natural frequency
    sqrt(lambda1 lambda2) / 2 pi, damped frequency 0, damping ratio
    -(lambda1 + lambda2) / (2 sqrt(lambda1 lambda2)) >= 1 -- the same f_n and zeta as the
    underdamped formulas applied to the mode's characteristic polynomial. Real eigenvalues are
    paired so that the members of each pair have the most parallel (y, psi) eigenvector parts
    (exact for decoupled heave and pitch). Modes are sorted by ascending natural frequency.

    Attributes:
        eigenvalues: (n_modes, 2) complex [1/s], the pair of each mode (upper half-plane
            member first).
        natural_frequencies, damped_frequencies: (n_modes,) [Hz].
        damping_ratios: (n_modes,) [-].
        shapes: (2, n_modes) complex: the (y [m], psi [rad]) part of each mode's eigenvector
            (of the first eigenvalue of the pair: Im > 0, or the smaller |lambda| of a real
            pair), scaled to unit 2-norm with its largest
            entry real and positive.
        dominant: per mode "heave" or "pitch": the coordinate with the larger share of the
            vehicle's kinetic energy in the mode, m_B |y|^2 against I_G |psi|^2.
        critical_speeds: natural frequency times the road wavelength [m/s]: the travel speed
            at which the road excites the mode (v = f lambda).
        wavelength: the road wavelength used [m].
        label: what was analysed, e.g. "vehicle alone".
    """

    eigenvalues: np.ndarray
    natural_frequencies: np.ndarray
    damped_frequencies: np.ndarray
    damping_ratios: np.ndarray
    shapes: np.ndarray
    dominant: tuple
    critical_speeds: np.ndarray
    wavelength: float
    label: str = ""

    @classmethod
    def from_matrix(cls, A, wavelength: float, label: str = "",
                    inertia=(1.0, 1.0)) -> "Modes":
        """Modes of the 4x4 state matrix A (state y, psi, dy, dpsi [m, rad, m/s, rad/s]);
        ``wavelength`` [m] is the road wavelength for the critical speeds [m/s]; ``inertia`` =
        (m_B [kg], I_G [kg m^2]) weighs the shape entries for the ``dominant`` label."""
        try:
            A = np.asarray(A, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"A must be a 4x4 real matrix, got {A!r}") from None
        if A.shape != (4, 4) or not np.all(np.isfinite(A)):
            raise InputError(f"A must be a finite 4x4 state matrix (y, psi, dy, dpsi), got shape "
                             f"{A.shape}")
        lam, vec = np.linalg.eig(A)
        scale = max(1.0, float(np.max(np.abs(lam))))
        used = np.zeros(lam.size, dtype=bool)
        pairs = []
        for i in np.argsort(-lam.imag):
            if used[i] or lam[i].imag <= 1e-12 * scale:
                continue
            # its conjugate
            cand = [j for j in range(lam.size) if not used[j] and j != i]
            j = min(cand, key=lambda j: abs(lam[j] - np.conj(lam[i])))
            used[i] = used[j] = True
            pairs.append((i, j))
        real = [int(i) for i in np.argsort(np.abs(lam)) if not used[i]]
        pairs += _pair_real(real, vec)
        nat, damped, zeta, eig, shp, dom = [], [], [], [], [], []
        for i, j in pairs:
            l1, l2 = lam[i], lam[j]
            if abs(l1.imag) > 1e-12 * scale:
                wn = abs(l1)
                wd = abs(l1.imag)
                z = -l1.real / wn
            else:
                prod = (l1 * l2).real
                wn = math.sqrt(prod) if prod > 0 else math.nan
                wd = 0.0
                z = -(l1 + l2).real / (2 * wn) if wn > 0 else math.nan
            s = vec[:2, i].copy()
            s = s / np.linalg.norm(s)
            k = int(np.argmax(np.abs(s)))
            s = s * np.exp(-1j * np.angle(s[k]))
            energy = np.asarray(inertia, dtype=float) * np.abs(s) ** 2
            nat.append(wn / (2 * math.pi))
            damped.append(wd / (2 * math.pi))
            zeta.append(z)
            eig.append([l1, l2])
            shp.append(s)
            dom.append("heave" if energy[0] >= energy[1] else "pitch")
        order = np.argsort(nat)
        nat = np.array(nat)[order]
        return cls(eigenvalues=np.array(eig, dtype=complex)[order],
                   natural_frequencies=nat,
                   damped_frequencies=np.array(damped)[order],
                   damping_ratios=np.array(zeta)[order],
                   shapes=np.array(shp, dtype=complex)[order].T,
                   dominant=tuple(dom[i] for i in order),
                   critical_speeds=nat * wavelength, wavelength=float(wavelength), label=label)

    def table(self) -> str:
        """A text table: one row per mode (f_n, f_d [Hz], zeta [-], v_crit [m/s], shape
        (y [m], psi [rad]))."""
        head = (f"{self.label or 'modes'} (road wavelength {self.wavelength:g} m)\n"
                f"{'mode':>4} {'dominant':>8} {'f_n [Hz]':>10} {'f_d [Hz]':>10} "
                f"{'zeta [-]':>9} {'v_crit [m/s]':>13} {'shape (y [m], psi [rad])':>30}")
        rows = [head]
        for k in range(self.natural_frequencies.size):
            s = self.shapes[:, k]
            rows.append(f"{k + 1:>4} {self.dominant[k]:>8} {self.natural_frequencies[k]:>10.4f} "
                        f"{self.damped_frequencies[k]:>10.4f} {self.damping_ratios[k]:>9.4f} "
                        f"{self.critical_speeds[k]:>13.4f}   ({s[0]:.3f}, {s[1]:.3f})")
        return "\n".join(rows)

    def __repr__(self) -> str:
        return self.table()

    def to_dict(self) -> dict:
        """JSON-serialisable dict (complex numbers as [re, im]): wavelength [m], frequencies
        [Hz], damping ratios [-], critical speeds [m/s], eigenvalues [1/s], shapes (y [m],
        psi [rad])."""
        c = lambda z: [float(np.real(z)), float(np.imag(z))]  # noqa: E731
        return {"label": self.label, "wavelength": self.wavelength,
                "natural_frequencies_Hz": self.natural_frequencies.tolist(),
                "damped_frequencies_Hz": self.damped_frequencies.tolist(),
                "damping_ratios": self.damping_ratios.tolist(),
                "critical_speeds_m_per_s": self.critical_speeds.tolist(),
                "dominant": list(self.dominant),
                "eigenvalues": [[c(z) for z in pair] for pair in self.eigenvalues],
                "shapes": [[c(z) for z in self.shapes[:, k]]
                           for k in range(self.shapes.shape[1])]}

    def plot(self, axes=None):
        """Bar chart of the mode shapes: for each mode, |y| [m] and |psi| [rad] of its unit
        2-norm (y, psi) shape (``shapes``), the mode labelled with its natural frequency f_n
        [Hz], damping ratio zeta [-] and dominant coordinate.

        Args:
            axes: a matplotlib Axes to draw on (default a new figure).

        Returns:
            The Axes. Drawing needs no display (works with the Agg backend).
        """
        ax = _make_axes(axes, 1)[0]
        n = self.natural_frequencies.size
        k = np.arange(n)
        w = 0.38
        ax.bar(k - w / 2, np.abs(self.shapes[0]), w, label="|y| [m]")
        ax.bar(k + w / 2, np.abs(self.shapes[1]), w, label="|psi| [rad]")
        ax.set_xticks(k)
        ax.set_xticklabels([f"mode {i + 1} ({self.dominant[i]})\n"
                            f"f_n = {self.natural_frequencies[i]:.3f} Hz\n"
                            f"zeta = {self.damping_ratios[i]:.3f}" for i in range(n)])
        ax.set_ylabel("|shape component| (y [m], psi [rad]), unit 2-norm")
        ax.set_ylim(0.0, 1.08)
        ax.set_title(self.label or "modes")
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(loc="best")
        return ax


def modes(task=None, params: Params | None = None, interaction: bool = True,
          elbow: int = 1) -> Modes:
    """Natural frequencies [Hz], damping ratios [-], mode shapes (y [m], psi [rad]) and
    critical speeds [m/s] (natural frequency times ``params.wavelength`` [m]).

    Args:
        task: a level line Y = beta in {S} with v_f = v [m/s] (see :func:`linearize`); None
            analyses the vehicle alone.
        params: parameters (Table I by default, SI units).
        interaction: False analyses the vehicle alone as well (the arm does not act on it).
        elbow: +1 or -1 (coupled system).

    With Table I the vehicle alone has uncoupled heave and pitch modes at 1.592 Hz and
    2.466 Hz (critical speeds 0.477 and 0.740 m/s for the 0.3 m road wavelength):

    >>> m = modes()
    >>> [round(float(f), 3) for f in m.natural_frequencies], m.dominant
    ([1.592, 2.466], ('heave', 'pitch'))
    >>> [round(float(v), 3) for v in m.critical_speeds]
    [0.477, 0.74]
    """
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    if task is None or not interaction:
        A, _ = vehicle_alone_matrices(params)
        return Modes.from_matrix(A, params.wavelength, "vehicle alone",
                                 (params.m_B, params.I_G))
    lm = linearize(task, params, interaction=True, elbow=elbow)
    return Modes.from_matrix(lm.A, params.wavelength,
                             f"with interaction, elbow {lm.elbow:+d}, {lm.task.describe()}",
                             (params.m_B, params.I_G))


# ---------------------------------------------------------------------------------- response
def _ellipse_major(ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
    """Largest |e(t)| over a period of e(t) = Re([ex, ey] exp(j omega t)) (the major semi-axis
    of the ellipse the vector traces)."""
    s = np.abs(ex) ** 2 + np.abs(ey) ** 2
    r = np.abs(ex * ex + ey * ey)
    return np.sqrt(0.5 * (s + r))


def _check_positive(values, name: str, unit: str) -> np.ndarray:
    """``values`` flattened to a float array of finite numbers > 0 (else InputError naming
    ``name``, the offending entries and the limit)."""
    try:
        raw = np.asarray(values)
    except (TypeError, ValueError):  # ragged nesting
        raise InputError(f"{name} = {_short(values)} is invalid: must be an array of numbers "
                         f"[{unit}] (finite and > 0 {unit})") from None
    if raw.dtype.kind not in "iufO":
        raise InputError(f"{name} = {_short(values)} is invalid: must be numbers [{unit}] "
                         f"(finite and > 0 {unit}), got dtype {raw.dtype}")
    try:
        if raw.dtype.kind == "O" and not all(
                isinstance(x, (numbers.Real, np.integer, np.floating))
                and not isinstance(x, (bool, np.bool_)) for x in raw.ravel()):
            raise TypeError
        arr = np.asarray(raw, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} = {_short(values)} is invalid: must be numbers [{unit}] "
                         f"(finite and > 0 {unit})") from None
    if arr.size == 0:
        raise InputError(f"{name} is empty: give at least one value > 0 {unit}")
    bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)))
    if bad.size:
        shown = ", ".join(f"{name}[{i}] = {float(arr[i])!r}" for i in bad[:5])
        more = f" (and {bad.size - 5} more)" if bad.size > 5 else ""
        raise InputError(f"{shown}{more} is invalid: every entry of {name} must be finite and "
                         f"> 0 {unit}")
    return arr


def _short(values, limit: int = 80) -> str:
    text = repr(values)
    return text if len(text) <= limit else text[:limit] + "..."


def _check_outputs(outputs) -> tuple:
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    unknown = [k for k in outputs if k not in FREQUENCY_RESPONSE_OUTPUTS]
    if unknown or not outputs:
        raise InputError(f"unknown outputs {unknown or list(outputs)}; valid: "
                         f"{list(FREQUENCY_RESPONSE_OUTPUTS)}")
    return outputs


def _road_phases(p: Params) -> np.ndarray:
    """Phases (phi1, phi2) [rad] of the road U0 sin(2 pi X / lambda) under the rear wheel
    (X1 = v t - b) and the front wheel (X2 = v t + a - b) relative to U0 sin(omega t)."""
    return np.array([-2.0 * math.pi * p.b / p.wavelength,
                     2.0 * math.pi * (p.a - p.b) / p.wavelength])


def _road_input(omega: np.ndarray, U0: float, p: Params) -> np.ndarray:
    """Complex input phasors u (K, 4) = U0 [e^{j phi1}, e^{j phi2}, j omega e^{j phi1},
    j omega e^{j phi2}] [m, m, m/s, m/s] at the angular frequencies ``omega`` (K,) [rad/s]
    (private; see :func:`frequency_response`)."""
    e = np.exp(1j * _road_phases(p))
    return U0 * np.concatenate([np.broadcast_to(e, (omega.size, 2)),
                                1j * omega[:, None] * e[None, :]], axis=1)


def _road_phasors(lm: LinearModel, omega: np.ndarray, U0: float, p: Params) -> np.ndarray:
    """Output phasors Y (K, 10) of ``lm`` for the harmonic road of amplitude U0 [m] at the
    angular frequencies ``omega`` [rad/s], wheelbase phasing from ``p`` (private)."""
    u = _road_input(omega, U0, p)
    Z = 1j * omega[:, None, None] * np.eye(4) - lm.A
    X = np.linalg.solve(Z, (lm.B @ u[:, :, None]))[:, :, 0]  # (K, 4) state phasors
    return X @ lm.C.T + u @ lm.D.T                            # (K, 10) output phasors


def _output_amplitudes(lm: LinearModel, Y: np.ndarray, outputs) -> dict:
    amps = {}
    for k in outputs:
        if k == "ee_error":
            i, j = lm.output_index("ee_error_X"), lm.output_index("ee_error_Y")
            amps[k] = _ellipse_major(Y[:, i], Y[:, j])
        else:
            amps[k] = np.abs(Y[:, lm.output_index(k)])
    return amps


def _make_axes(axes, n: int):
    """``n`` matplotlib Axes: new ones (a figure of n rows) or the given ones (private)."""
    if axes is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(n, 1, sharex=True, figsize=(7, 2.2 * n + 0.8), squeeze=False)
        return ax[:, 0]
    arr = np.atleast_1d(np.asarray(axes, dtype=object)).ravel()
    if arr.size != n or not all(hasattr(a, "plot") for a in arr):
        raise InputError(f"axes must be {n} matplotlib Axes (one per output), got "
                         f"{_short(axes)}")
    return arr


def _check_same_model(lm: LinearModel, task: StraightLine, params: Params,
                      interaction, elbow) -> None:
    """InputError unless ``lm`` was linearised for these inputs (v, v_f excepted)."""
    if not isinstance(lm, LinearModel):
        raise InputError(f"linear_model must be a pinmm.LinearModel (from linearize), got "
                         f"{type(lm).__name__}")
    like = dataclasses.replace(params, v=lm.params.v, v_f=lm.params.v_f)
    if like != lm.params:
        diff = [f"{n}: linear_model.params.{n} = {getattr(lm.params, n)!r}, params.{n} = "
                f"{getattr(params, n)!r}" for n in Params.field_names()
                if getattr(lm.params, n) != getattr(like, n)]
        raise InputError("linear_model does not match params (they must be equal apart from "
                         "v and v_f): " + "; ".join(diff) + "; build it with "
                         "linearize(task, params) or drop linear_model")
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    if bool(interaction) != lm.interaction:
        raise InputError(f"interaction = {interaction!r} does not match linear_model."
                         f"interaction = {lm.interaction!r}")
    elbow = _check_elbow(elbow)
    if elbow != lm.elbow:
        raise InputError(f"elbow = {elbow:+d} does not match linear_model.elbow = "
                         f"{lm.elbow:+d}")
    if (task.alpha, task.beta) != (lm.task.alpha, lm.task.beta):
        raise InputError(f"task {task.describe()} does not match linear_model.task "
                         f"{lm.task.describe()} (alpha and beta must be equal)")
    if lm.deflection != "small_angle":
        raise InputError(f"linear_model.deflection = {lm.deflection!r}: frequency_response uses "
                         "the default small-angle spring deflection; pass a model from "
                         "linearize(..., deflection='small_angle') or drop linear_model")


def frequency_response(speeds, task=None, params: Params | None = None,
                       interaction: bool = True, elbow: int = 1, outputs=None,
                       linear_model: LinearModel | None = None) -> SweepResult:
    """Steady-state amplitudes against travel speed from the linear model (v_f = v).

    The road U(X) = U0 sin(2 pi X / lambda) is met by the rear wheel at X1 = v t - b and by the
    front wheel at X2 = v t + a - b, so U_i = U0 sin(omega t + phi_i) with
    omega = 2 pi v / lambda [rad/s], phi1 = -2 pi b / lambda, phi2 = 2 pi (a - b) / lambda
    (the front input leads by 2 pi a / lambda, a wheelbase delay a / v), and
    dU_i = U0 omega cos(omega t + phi_i). The complex input vector is
    u = U0 [e^{j phi1}, e^{j phi2}, j omega e^{j phi1}, j omega e^{j phi2}] and each output's
    amplitude is |G(j omega) u| (for "ee_error" the largest norm of the error vector over a
    period). The linear model does not depend on v when v_f = v, so it is built once.

    Frames and units: heave y and pitch psi of the vehicle and the end-effector error are in
    the world frame {S} (X forward, Y up); phases are relative to the road under the CoM,
    U0 sin(omega t) at X = v t.

    Args:
        speeds: travel speeds v [m/s] (finite, > 0), any shape (flattened).
        task: a level line Y = beta in {S} (alpha = 0, beta [m]); its v_f is replaced by each
            v. Default Example 1.
        params: parameters (Table I by default); U0 [m] and wavelength [m] define the road, a,
            b [m] the wheelbase phasing; v and v_f [m/s] are set per speed.
        interaction, elbow: as for :func:`linearize`.
        outputs: names among ``FREQUENCY_RESPONSE_OUTPUTS`` (default all).
        linear_model: a prebuilt :class:`LinearModel` to reuse. It must have been linearised
            for the same inputs: ``linear_model.params`` equal to ``params`` apart from v and
            v_f (on which the model does not depend), the same line (alpha, beta),
            ``interaction`` and ``elbow`` -- else InputError.

    Returns:
        :class:`pinmm.results.SweepResult` with ``method="linear"``, amplitudes in m, rad, N m,
        N (half peak-to-peak of the steady sinusoid), ``extra`` holding the complex phasors
        (``"phasors"``), the angular frequencies (``"omega"`` [rad/s]), the operating point and
        the time spent linearising (``"linearize_time"`` [s]) and the input phases
        (``"input_phases"`` phi1, phi2 [rad]).

    Raises:
        InputError: a speed is not a finite number > 0 m/s, an output is unknown, or
            ``linear_model`` does not match the other inputs.
    """
    start = time.perf_counter()
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    sp = _check_positive(speeds, "speeds", "m/s")
    outputs = FREQUENCY_RESPONSE_OUTPUTS if outputs is None else _check_outputs(outputs)
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    if linear_model is None:
        v0 = params.v
        linear_model = linearize(task.with_speed(v0), params.replace(v=v0, v_f=v0),
                                 interaction=interaction, elbow=elbow)
    else:
        _check_same_model(linear_model, task, params, interaction, elbow)
    lin_time = time.perf_counter() - start
    lm = linear_model
    p = params
    omega = 2.0 * math.pi * sp / p.wavelength
    phi = _road_phases(p)
    Y = _road_phasors(lm, omega, p.U0, p)
    amps = _output_amplitudes(lm, Y, outputs)
    wall = time.perf_counter() - start
    return SweepResult(speeds=sp, amplitudes=amps, interaction=lm.interaction, method="linear",
                       params=params, task=lm.task, elbow=lm.elbow, window=None,
                       status=["linear"] * sp.size, wall_time=wall,
                       extra={"phasors": {n: Y[:, i] for i, n in enumerate(lm.output_names)},
                              "omega": omega, "operating_point": lm.operating_point,
                              "linearize_time": lin_time, "input_phases": phi.tolist()})


# ---------------------------------------------------------------------------------- CLI
def add_modes_arguments(parser) -> None:
    """Add the options of ``pinmm modes`` to an argparse (sub)parser: ``--example``,
    ``--elbow``, ``--set NAME=VALUE`` (SI units, e.g. k1 [N/m]) and ``--json FILE``."""
    parser.add_argument("--example", type=int, choices=(1, 2), default=1,
                        help="the paper's example task (1: Y = 1.2 m; 2 is not level and "
                             "cannot be linearised) [default 1]")
    parser.add_argument("--elbow", type=int, choices=(1, -1), default=1,
                        help="inverse-kinematics branch: +1 (theta2 > 0) or -1 [default +1]")
    parser.add_argument("--set", dest="assignments", action="append", default=[],
                        metavar="NAME=VALUE",
                        help="override a parameter of Table I (repeatable), e.g. --set k1=1500")
    parser.add_argument("--json", dest="json_path", default=None, metavar="FILE",
                        help="also write the modes as JSON to FILE")


def cli_modes(args) -> int:
    """Run ``pinmm modes``: print the natural frequencies [Hz], damping ratios and critical
    speeds [m/s] of the vehicle alone and of the coupled system. The tracking speed is set
    to the travel speed (v_f = v; the modes do not depend on v). Returns the exit code 0;
    pinmm errors (e.g. Example 2, which is not level) propagate as :class:`InputError`."""
    params = Params.from_assignments(list(getattr(args, "assignments", []) or []))
    task = example_task(args.example).with_speed(params.v)
    alone = modes(None, params)
    coupled = modes(task, params, interaction=True, elbow=args.elbow)
    print(alone.table())
    print()
    print(coupled.table())
    if getattr(args, "json_path", None):
        from pathlib import Path
        path = Path(args.json_path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"params": params.to_dict(), "example": args.example,
                                    "elbow": args.elbow, "vehicle_alone": alone.to_dict(),
                                    "coupled": coupled.to_dict()}, indent=2))
        print(f"\nwrote {path}")
    return 0
