"""Linearisation about the steady tracking configuration, modes and frequency response.

Operating point (MODEL.md). On a level line (alpha = 0) travelled at the vehicle's speed
(v_f = v) the end effector keeps a fixed horizontal offset from the vehicle, so on a flat road
the servo-constrained system has a static equilibrium: the vehicle deflected by the links'
weight to (y*, psi*), the arm at the inverse-kinematics pose theta*(y*, psi*) with zero joint
rates, and the actuators holding the arm (tau*). It is found by Newton's method on the exact
right-hand side :meth:`pinmm.formulations.servo.ServoProblem.evaluate` (flat road), to a residual
near machine precision.

The state, inputs and outputs are those of :mod:`pinmm.linear`.

How the Jacobians are obtained:

* rigid-body part: Pinocchio's analytical derivatives -- ``pin.computeRNEADerivatives`` for
  d(M qdd + h)/dq, d/dqd and M, and ``pin.computeForwardKinematicsDerivatives`` +
  ``pin.getPointClassicAccelerationDerivatives`` for the end-effector (classical) acceleration
  of the tracking rows; the frame Jacobian ``pin.computeFrameJacobian`` gives J. The vehicle's
  weight enters as the constant generalized force [0, m_B g, 0, 0, 0] of the upward force at
  the CoM, so it has no derivative;
* the force elements (:mod:`pinmm.system.forces`: the suspension spring-dampers and the
  user's) through their ``jacobians`` (analytical for the built-ins, central differences for
  an element that gives none) and, for the road-driven spring-dampers, their road-input
  Jacobians; the traction (f [1, 0, b sin psi, 0, 0]) and the servo constraint (theta(y, psi)
  with dtheta/d(y, psi) = K = -J_arm^-1 J_vehicle, and dtheta/dt = K (dy, dpsi) since
  J_x v = v_des on a level line) in closed form;
* the seven unknowns z = [ydd, psidd, theta1dd, theta2dd, tau1, tau2, f] solve G(z, w) = 0
  (five equations of motion, two tracking rows); by the implicit-function theorem
  dz/dw = -(dG/dz)^-1 dG/dw with dG/dz the 7x7 matrix of MODEL.md and w = (x, u).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._checks import as_vector, params_or_default
from ..errors import InputError, NotSupportedError, SimulationError, SingularityError
from ..formulations.kernels import arm_accelerations, arm_inverse
from ..formulations.servo import ServoProblem, servo_matrix
from ..formulations.vehicle import vehicle_alone_accelerations, vehicle_alone_state_matrices
from ..params import Params
from ..road import FlatRoad
from ..system.forces import ForceSet, SpringDamper
from ..system.model import MobileManipulator
from ..tasks import StraightLine, example_task
from ..results import ResultIO, inputs_to_dict, make_axes, task_dict
from ..signals import quantity, units
from ._common import (_NEWTON_MAXITER, _NEWTON_TOL, INPUT_NAMES, INPUT_UNITS,
                      OUTPUT_NAMES, OUTPUT_UNITS, STATE_NAMES, STATE_UNITS, _array_dict,
                      _check_elbow, _matrix, _saved_inputs, _system_table,
                      _check_outputs, _check_positive, _check_stationary,
                      _output_amplitudes, _road_phasors, output_names, params_of)
from .modal import Modes
from .statespace import to_statespace

__all__ = ["LinearModel", "linearize", "vehicle_alone_matrices", "MIN_INERTIA_RATIO",
           "model_with_params", "check_renamed_impasse_tol"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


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


def vehicle_alone_matrices(params: Params | None = None, psi: float = 0.0, forces=None):
    """A (4x4), B (4x4) of the vehicle alone linearised at pitch ``psi`` [rad] (y arbitrary,
    rates zero, flat road): m_B ydd = Q_y, I_G psidd = Q_psi of the force elements (the
    suspension with the small-angle deflections of MODEL.md, and the user's ``forces``).
    State (y, psi, dy, dpsi) [m, rad, m/s, rad/s], inputs (U1, U2, dU1, dU2) [m, m, m/s, m/s]:
    road height under the rear / front wheel and its rate. Entries are in the units of
    d(state)/dt per state or input unit, e.g. A[2, 0] = -(k1 + k2) / m_B [(m/s^2)/m].
    ``params`` defaults to Table I."""
    p = params_or_default(params)
    fs = ForceSet(p, FlatRoad(), "small_angle", forces).with_road(FlatRoad())
    q = np.array([0.0, 0.0, psi, 0.0, 0.0])
    qd = np.array([p.v, 0.0, 0.0, 0.0, 0.0])
    A = vehicle_alone_state_matrices(fs, 0.0, q, qd)[0]
    dQu = _input_jacobian(fs, p, psi)
    B = np.zeros((4, 4))
    B[2], B[3] = vehicle_alone_accelerations(p, dQu)
    return A, B


def _wheel_of(element, p: Params) -> int:
    """0 (rear) or 1 (front): the wheel whose road input a SpringDamper reads."""
    for i, xb in enumerate((-p.b, p.a - p.b)):
        if abs(element.x_body - xb) <= 1e-12 * max(1.0, p.a):
            return i
    raise InputError(f"{element!r} reads the road at x_body = {element.x_body:g} m, not under a "
                     f"wheel (x_body = -b = {-p.b:g} m or a - b = {p.a - p.b:g} m): the linear "
                     "model's inputs are the road under the two wheels only")


def _input_jacobian(forces: ForceSet, p: Params, psi: float, size: int = 5) -> np.ndarray:
    """dQ/du (size x 4; size = 3 + n), u = (U1, U2, dU1, dU2): the road-driven
    spring-dampers' inputs."""
    dQu = np.zeros((size, 4))
    for e in forces.elements:
        if isinstance(e, SpringDamper):
            w = _wheel_of(e, p)
            dF = e.input_jacobian()
            # the force F enters Q as F d(point velocity)/d(dy, dpsi)
            gy, gpsi = e.point_velocity(psi, 1.0, 0.0), e.point_velocity(psi, 0.0, 1.0)
            for col, val in ((w, dF[0]), (w + 2, dF[1])):
                dQu[1, col] += gy * val
                dQu[2, col] += gpsi * val
    return dQu


# ---------------------------------------------------------------------------------- model
@dataclass
class LinearModel(ResultIO):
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
        K: (n, 2) d(theta_1 .. theta_n)/d(y, psi) of the inverse kinematics [rad/m, rad/rad]
            (n = 2 for the paper's arm; 2 or 3 for a URDF arm).
        ee_residual: largest |entry| of the end-effector (and, n = 3, tool-angle) error rows
            of C and D [m or rad per unit] (zero in exact arithmetic).
        arm: the :class:`pinmm.Arm` of a URDF arm (None for the paper's arm); for n = 3 the
            operating point's ``q`` and ``tau`` have 6 and 3 entries and the outputs
            (:func:`pinmm.linear.output_names`) 13 rows.
        params, task, interaction, elbow, deflection, forces: the inputs (``task`` with v_f
            resolved; ``forces`` the user's force elements).
        state_names, input_names, output_names: the names of the states, inputs and outputs;
        state_units, input_units, output_units: their units (see the module docstring).

    The table (:meth:`table`, :meth:`to_csv`, :meth:`to_pandas`) is the system matrix
    [A B; C D]: one ``row`` per state derivative (``d(y)/dt``, ...) and output, one column per
    state and input (an entry is in the row's unit per the column's unit).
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
    forces: tuple = ()
    arm: object = field(default=None, repr=False, compare=False)
    _problem: ServoProblem | None = field(default=None, repr=False, compare=False)

    kind = "linear_model"
    index = "row"

    def table(self) -> dict:
        """The system matrix [A B; C D] by rows (see the class docstring)."""
        rows = [f"d({n})/dt" for n in self.state_names] + list(self.output_names)
        return _system_table(rows, self.state_names + self.input_names,
                             np.block([[self.A, self.B], [self.C, self.D]]))

    def column_units(self) -> dict:
        """name -> SI unit of each column of :meth:`table` (the row's unit is that of its
        state's rate or output)."""
        return {"row": "", **dict(zip(self.state_names + self.input_names,
                                      self.state_units + self.input_units))}

    def to_dict(self) -> dict:
        """A JSON-serialisable dict: the matrices, the operating point, K, the inputs (the
        user's force elements by their ``to_dict()``)."""
        return {"kind": self.kind, "A": self.A.tolist(), "B": self.B.tolist(),
                "C": self.C.tolist(), "D": self.D.tolist(),
                "operating_point": _array_dict(self.operating_point), "K": self.K.tolist(),
                "ee_residual": self.ee_residual, "params": self.params.to_dict(),
                "task": task_dict(self.task),
                "interaction": self.interaction, "elbow": self.elbow,
                "deflection": self.deflection,
                "forces": inputs_to_dict(forces=self.forces)["forces"],
                "outputs": list(self.output_names),
                "arm": self.arm_text,
                "units": {"state": list(self.state_units), "input": list(self.input_units),
                          "output": list(self.output_units)}}

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "LinearModel":
        """The linear model that :meth:`to_dict` gave ``d`` (:meth:`nonlinear` linearises
        again on first use).

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (named in the message).
        """
        cls._check_kind(d, where)
        op = d.get("operating_point")
        if not isinstance(op, dict):
            raise InputError(f"{where}: operating_point is missing")
        op = {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v)
              for k, v in op.items()}
        names = tuple(d.get("outputs") or OUTPUT_NAMES)
        if names not in (output_names(2), output_names(3)):
            raise InputError(f"{where}: outputs = {list(names)} are invalid: must be "
                             f"{list(output_names(2))} or {list(output_names(3))}")
        n = 2 if names == OUTPUT_NAMES else 3
        lm = cls(A=_matrix(d, "A", (4, 4), where), B=_matrix(d, "B", (4, 4), where),
                 C=_matrix(d, "C", (len(names), 4), where),
                 D=_matrix(d, "D", (len(names), 4), where),
                 operating_point=op, K=_matrix(d, "K", (n, 2), where),
                 ee_residual=float(d.get("ee_residual", 0.0)), output_names=names,
                 output_units=units(names), **_saved_inputs(d, where))
        lm._arm_text = d.get("arm")
        return lm

    @classmethod
    def _from_columns(cls, cols: dict, where: str, *, params: Params | None = None,
                      task=None, interaction: bool = True, elbow: int = 1,
                      deflection: str = "small_angle") -> "LinearModel":
        """The matrices of the CSV columns ``cols``; the inputs given (Table I, Example 1 by
        default). A CSV holds no operating point: it is empty and K is NaN."""
        params = Params() if params is None else params
        task = (example_task(1) if task is None else task).resolved(params)
        names = STATE_NAMES + INPUT_NAMES
        missing = [n for n in names if n not in cols]
        rows = len(cols[names[0]]) if not missing else 0
        if missing or rows not in (14, 17):
            raise InputError(f"{where}: expected the 14 rows of [A B; C D] (17 for an arm of 3 "
                             f"joints) and the columns {list(names)}; lacking {missing}")
        n = 2 if rows == 14 else 3
        out = output_names(n)
        M = np.column_stack([np.asarray(cols[c], dtype=float) for c in names])
        return cls(A=M[:4, :4], B=M[:4, 4:], C=M[4:, :4], D=M[4:, 4:], operating_point={},
                   K=np.full((n, 2), np.nan),
                   ee_residual=float(np.max(np.abs(M[8 + 2 * n:, :]))),
                   params=params, task=task, interaction=bool(interaction),
                   elbow=_check_elbow(elbow), deflection=deflection, output_names=out,
                   output_units=units(out))

    def output_index(self, name: str) -> int:
        """Row of output ``name`` (one of ``output_names``; units ``output_units``) in C and D."""
        try:
            return self.output_names.index(name)
        except ValueError:
            raise InputError(f"unknown output {name!r}; valid: {list(self.output_names)}") \
                from None

    def problem(self, what: str) -> ServoProblem:
        """The servo problem this model linearises (for ``what``, named in the error): its
        own, or for a paper's-arm model read from a file, that of its inputs linearised again.

        Raises:
            NotSupportedError: a URDF arm's model read from a file (the file does not hold
                the arm; issue 19).
        """
        if self._problem is None:  # read from a file: linearise its inputs again
            if self.urdf_arm:
                raise NotSupportedError(
                    f"{what} of a URDF arm's linear model read from a file: the file does not "
                    "hold the arm (issue 19); linearise again with "
                    "pinmm.linearize(..., model=MobileManipulator(params, arm=...))")
            self._problem = linearize(self.task, self.params, self.interaction, self.elbow,
                                      self.deflection, list(self.forces) or None)._problem
        return self._problem

    @property
    def arm_text(self) -> str | None:
        """The URDF arm's description (``repr`` of the arm linearised here, or the one a file
        read by :meth:`from_dict` names, written again by :meth:`to_dict`); None for the
        paper's arm."""
        return repr(self.arm) if self.arm is not None else getattr(self, "_arm_text", None)

    @property
    def urdf_arm(self) -> bool:
        """True for a URDF arm's model (linearised here, or read from a file that names it)."""
        return bool(self.arm_text or self.joint_count != 2)

    @property
    def joint_count(self) -> int:
        """n, the arm's joints (2 for the paper's arm; 2 or 3 for a URDF arm)."""
        return 3 if "theta3" in self.output_names else 2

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

    def to_control(self):
        """This model as a python-control ``control.StateSpace`` (continuous time; needs the
        optional extra ``pinmm[control]``): the same A, B, C, D, with the states
        ``state_names`` (y, psi, dy, dpsi [m, rad, m/s, rad/s]), inputs ``input_names`` (U1,
        U2, dU1, dU2 [m, m, m/s, m/s]) and outputs ``output_names`` (units
        ``output_units``). Its poles are :attr:`eigenvalues` and its frequency response is
        :meth:`transfer`.

        Raises:
            MissingDependencyError: python-control is not installed.
        """
        return to_statespace(self.A, self.B, self.C, self.D, self.state_names,
                             self.input_names, self.output_names, "pinmm_linear_model")

    def nonlinear(self, dx=None, du=None, t: float = 0.0):
        """The exact nonlinear model at the state x* + dx and inputs du (u* = 0).

        Args:
            dx: (4,) state deviation (y, psi, dy, dpsi) [m, rad, m/s, rad/s] (default 0).
            du: (4,) inputs (U1, U2, dU1, dU2) [m, m, m/s, m/s] (default 0).
            t: time [s] at which the road inputs are imposed (through a stub road object).

        Returns (xdot (4,), outputs (10,; 13 for a 3-joint arm)) with xdot = d(y, psi, dy,
        dpsi)/dt [m/s, rad/s, m/s^2, rad/s^2] from :meth:`ServoProblem.evaluate` and the outputs as deviations
        from the operating point in ``output_units`` (end-effector error in {S}) -- the
        functions that A, B, C, D linearise (for finite-difference checks)."""
        dx = np.zeros(4) if dx is None else as_vector(dx, "dx", 4)
        du = np.zeros(4) if du is None else as_vector(du, "du", 4)
        base = self.problem("LinearModel.nonlinear()")
        p, mm = self.params, base.mm
        x = p.v * t
        road = _InputRoad(x - p.b, x + p.a - p.b, p.v, du)
        prob = ServoProblem(mm, base.task, base.interaction, base.elbow,
                            forces=base.forces.with_road(road))
        prob.det0 = base.det0
        op = self.operating_point
        s = np.zeros(7)
        s[0], s[1] = op["q"][1] + dx[0], op["q"][2] + dx[1]
        s[2], s[3] = dx[2], dx[3]
        ds, st = prob.evaluate(t, s, full=True)
        ee = mm.end_effector(st.q) - self.task.desired(t)[0]
        if base.n == 3:  # the tool-angle error phi - phi_d, wrapped to (-pi, pi]
            dphi = mm.tool_angle(st.q) - base.tool_angle
            ee = np.append(ee, math.remainder(dphi, 2.0 * math.pi))
        N = np.array(prob.contact.loads((False, False), st.F))
        out = np.concatenate([st.q[1:] - op["q"][1:], st.tau - op["tau"],
                              N - op["wheel_loads"], ee])
        return ds[:4].copy(), out

    def summary(self) -> str:
        """Operating point (y* [m], psi* [rad], theta* [rad], tau* [N m], wheel loads N* [N])
        and the eigenvalues of A [1/s] as text."""
        op = self.operating_point
        lines = [f"LinearModel({'with' if self.interaction else 'without'} interaction, "
                 f"elbow {self.elbow:+d}, task {self.task.describe()})",
                 f"  y* = {op['q'][1]:.6e} m, psi* = {op['q'][2]:.6e} rad, "
                 f"theta* = ({', '.join(f'{v:.6f}' for v in op['q'][3:])}) rad",
                 f"  tau* = ({', '.join(f'{v:.6f}' for v in op['tau'])}) N m, "
                 f"N* = ({op['wheel_loads'][0]:.4f}, {op['wheel_loads'][1]:.4f}) N, "
                 f"residual {op['residual']:.1e}",
                 "  eigenvalues: " + ", ".join(f"{z:.6g}" for z in self.eigenvalues)]
        return "\n".join(lines)

    def plot(self, outputs=None, axes=None, frequencies=None):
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
            outputs: names among ``FREQUENCY_RESPONSE_OUTPUTS`` (and theta3, tau3,
                tool_angle_error for a 3-joint arm), one axis each (default y,
                psi, theta1, theta2).
            axes: matplotlib Axes to draw on (one per output); default a new figure.
            frequencies: excitation frequencies f [Hz], finite and > 0 (default 500 points
                from 0.01 Hz to 2.5 times the highest natural frequency).

        Returns:
            The axes (array of matplotlib Axes). Drawing needs no display (works with the Agg
            backend); nothing is shown.
        """
        outputs = _check_outputs(("y", "psi", "theta1", "theta2") if outputs is None
                                 else outputs, self.joint_count)
        nat = Modes.from_matrix(self.A, self.params.wavelength).natural_frequencies
        if frequencies is None:
            top = 2.5 * float(np.nanmax(nat)) if nat.size and np.any(np.isfinite(nat)) else 5.0
            f = np.linspace(0.01, top, 500)
        else:
            f = _check_positive(frequencies, "frequencies", "Hz")
        omega = 2.0 * math.pi * f
        Y = _road_phasors(self, omega, 1.0, self.params)
        amps = _output_amplitudes(self, Y, outputs)
        axes = make_axes(axes, len(outputs))
        lam = self.params.wavelength
        for ax, name in zip(axes, outputs):
            sig = quantity(name)
            a, unit = sig.display_scale * amps[name], sig.display_unit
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


def _derivatives(prob: ServoProblem, twin, y: float, psi: float, interaction: bool):
    """Linearisation at the static state (y, psi, 0, 0) with zero road inputs (private).

    Returns dz/dw (3 + 2 n, 8) with z = [ydd, psidd, theta_1dd .. theta_ndd, tau_1 .. tau_n,
    f] and w = (y, psi, dy, dpsi, U1, U2, dU1, dU2), plus the pieces used for the outputs and
    the operating point. The task rows are X, Y of the end effector and, for n = 3, the tool
    angle (the frame Jacobian's angular-z row in LOCAL_WORLD_ALIGNED, constant for parallel
    axes: its acceleration is that row times qdd, with no q or qd derivative)."""
    mm, p = prob.mm, prob.p
    m, d = mm.model, mm.data
    tw, td = twin
    n = prob.n
    k = 3 + n
    ds, st = prob.evaluate(0.0, np.array([y, psi, 0.0, 0.0, 0.0, 0.0, 0.0]), full=True)
    q, qd, qdd = st.q, st.qd, st.qdd
    if np.max(np.abs(qd[1:])) > 1e-9 * max(1.0, p.v):  # joint rates zero at a static state
        raise SimulationError(f"the arm rates {qd[3:].tolist()} rad/s are not zero at the "
                              "static state: the task is not stationary")
    f = st.f
    cp = math.cos(psi)
    fee = mm.frame_id("end_effector")
    # servo constraint: theta(y, psi) with K = -J_a^-1 J_b, rates K (dy, dpsi)
    # (a full solve, not the kernels' vehicle_columns: the coupled operating point, and the
    # report's numbers computed from it, stay the same to the bit)
    J = np.array(prob.task_rows(pin.computeFrameJacobian(m, d, q, fee, _LWA)))
    K = -np.linalg.solve(J[:, 3:], J[:, 1:3])
    Pq = np.zeros((k, 8))
    Pq[1, 0] = Pq[2, 1] = 1.0
    Pq[3:, 0:2] = K
    Pv = np.zeros((k, 8))
    Pv[1, 2] = Pv[2, 3] = 1.0
    Pv[3:, 2:4] = K
    # rigid body: RNEA derivatives (the vehicle-weight compensation is a constant force)
    dtau_dq, dtau_dv, M = (np.array(a, copy=True) for a in
                           pin.computeRNEADerivatives(tw, td, q, qd, qdd))
    M = np.triu(M) + np.triu(M, 1).T
    # tracking rows: classical acceleration of the end-effector point
    pin.computeForwardKinematicsDerivatives(tw, td, q, qd, qdd)
    frame = m.frames[fee]
    # returns (v_dq, a_dq, a_dv, a_da) of the point's classical velocity / acceleration
    _, a_dq, a_dv, a_da = (np.array(a, copy=True) for a in
                           pin.getPointClassicAccelerationDerivatives(
                               tw, td, frame.parentJoint + 2, frame.placement, _LWA))
    a_dq, a_dv, a_da = a_dq[:2], a_dv[:2], a_da[:2]
    if n == 3:  # the tool angle: phi_dd = J_phi qdd
        a_dq = np.vstack([a_dq, np.zeros(k)])
        a_dv = np.vstack([a_dv, np.zeros(k)])
        a_da = np.vstack([a_da, J[2]])
    # the force elements (suspension, user's): state and road-input Jacobians
    Jq, Jv = prob.forces.jacobians(0.0, q, qd, include_weight=False)
    dQs = np.zeros((k, 8))
    dQs[:, :4] = Jq @ Pq[:, :4] + Jv @ Pv[:, :4]
    dQs[:, 4:] = _input_jacobian(prob.forces, p, psi, k)
    dF = np.array([np.concatenate([e.state_jacobian(psi), e.input_jacobian()[[0]] * (w == 0),
                                   e.input_jacobian()[[0]] * (w == 1),
                                   e.input_jacobian()[[1]] * (w == 0),
                                   e.input_jacobian()[[1]] * (w == 1)])
                   for w, e in enumerate(prob.forces.suspension)])
    dID = dtau_dq @ Pq + dtau_dv @ Pv           # d(M qdd + h)/dw at fixed qdd
    dacc = a_dq @ Pq + a_dv @ Pv                # d(task acceleration)/dw at fixed qdd
    dz = np.zeros((k + n, 8))
    if interaction:
        dG = np.zeros((k + n, 8))
        dG[:k] = dID - dQs
        dG[2, 1] -= f * p.b * cp                 # traction f b sin(psi)
        dG[k:] = dacc
        # the servo system (MODEL.md) solved whole: its Schur form (the kernels' servo_solve)
        # moves the operating point by rounding, and with it the report's ill-conditioned
        # numbers computed from it (a double closed-loop eigenvalue, the lift-off bracket)
        A7 = servo_matrix(M, a_da, prob.forces.traction.direction(psi))
        dz = -np.linalg.solve(A7, dG)
    else:
        # vehicle alone; the arm follows by kinematics, its torques by inverse dynamics
        dz[0], dz[1] = vehicle_alone_accelerations(p, dQs)
        # task acceleration linearised: dacc + a_da[:, 1:3] dzb + a_da[:, 3:] dthdd = 0
        Ja = a_da.tolist()
        dz[2:k - 1] = arm_accelerations(arm_inverse(Ja), tuple(-dacc), Ja, dz[0], dz[1])
        dgen = dID + M[:, 1:] @ dz[0:k - 1] - dQs
        dz[k - 1:k - 1 + n] = dgen[3:]
        dz[k + n - 1] = dgen[0]
    return {"dz": dz, "K": K, "J": J, "Pq": Pq, "dF": dF, "state": st, "ds": ds}


def _check_impasse(mm: MobileManipulator, st, tol: float) -> None:
    """SingularityError when det S / det M_vv at the operating point is <= ``tol``."""
    M = mm.mass_matrix(st.q)
    ref = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    ratio = st.det / ref
    if not ratio > tol:
        raise SingularityError(
            f"the operating point is at an impasse of the servo-constrained system: det S / "
            f"det M_vv = {ratio:.3g} <= min_inertia_ratio = {tol:g} (theta2 = {st.q[4]:.4g} "
            "rad). The "
            "vehicle's effective inertia under the servo-constrained arm (nearly) vanishes, so "
            "no finite torques keep the end effector on the line and the linearisation is "
            "meaningless there")


#: Default of ``linearize(..., min_inertia_ratio=)``: det S / det M_vv [-].
MIN_INERTIA_RATIO = 1e-2


def check_renamed_impasse_tol(impasse_tol) -> None:
    """InputError when the removed keyword ``impasse_tol`` of the linearisation is given.

    impasse_tol: the value passed (None when it was not).
    """
    if impasse_tol is not None:
        raise InputError(
            f"impasse_tol = {impasse_tol!r} is no longer a keyword of the linearisation: it "
            "meant det S / det M_vv there but det S / det S(0) in pinmm.simulate. Pass "
            f"min_inertia_ratio (det S / det M_vv, in (0, 1), default {MIN_INERTIA_RATIO:g}) "
            "instead")


def linearize(task=None, params: Params | None = None, interaction: bool = True,
              elbow: int = 1, deflection: str = "small_angle", forces=None,
              min_inertia_ratio: float = MIN_INERTIA_RATIO, *, impasse_tol=None,
              controller=None, torque_limits=None,
              model: MobileManipulator | None = None) -> LinearModel:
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
        forces: the user's force elements (see :mod:`pinmm.system.forces`); their Jacobians
            are analytical where they give them, else by central differences. Road-driven
            :class:`~pinmm.system.forces.SpringDamper` elements must sit under a wheel and
            are put on the flat road of the operating point.
        min_inertia_ratio: refuse an operating point whose servo system is this close to an
            impasse: det S / det M_vv [-] at or below it, det M_vv the determinant of the
            (y, psi) block of the mass matrix (the vehicle's inertia with the arm locked). Not
            the ``impasse_tol`` of :func:`pinmm.simulate` (det S / det S(0)).
        impasse_tol: removed (it meant ``min_inertia_ratio`` here): passing it raises
            InputError naming ``min_inertia_ratio``.
        controller, torque_limits: removed (the arm under a controller, with its torque
            limits [N m], is linearised by :func:`pinmm.linear.linearize_closed_loop`):
            passing either raises InputError saying so.
        model: a prebuilt :class:`MobileManipulator` (must use ``params``; None builds the
            paper's arm from ``params``, ``deflection`` and ``forces``). It overrides
            ``deflection`` and ``forces`` (its own are used, on a flat road). A URDF arm
            (``MobileManipulator(params, arm=pinmm.Arm.from_urdf(...))``, MODEL.md "Real arms
            from a URDF") of n = 2 or 3 joints is linearised the same way: the unknowns are
            [ydd, psidd, theta_1dd .. theta_ndd, tau_1 .. tau_n, f] (3 + 2 n), the task rows
            X, Y and for n = 3 the tool angle (held at the task's phi_d), K = d theta /
            d(y, psi) is n x 2 and the outputs are :func:`pinmm.linear.output_names` (n):
            for n = 3 also theta3, tau3 and the tool-angle error.

    Returns:
        A :class:`LinearModel`: A, B, C, D in the units of the states, inputs and outputs
        above, and the operating point (q* [m, rad], tau* [N m], wheel loads [N]).

    Raises:
        InputError: the task is not stationary (alpha != 0, or v_f cos(atan alpha) != v), or
            an option is invalid.
        ReachError: the line is out of reach at the operating point.
        SimulationError: Newton's method on the static equations did not converge.
    """
    check_renamed_impasse_tol(impasse_tol)
    if controller is not None or torque_limits is not None:
        raise InputError(f"linearize(controller={controller!r}, torque_limits="
                         f"{torque_limits!r}) is now pinmm.linear.linearize_closed_loop("
                         "controller, task, params, ..., torque_limits=...): linearize is the "
                         "servo-constrained arm's linearisation only")
    params = params_of(params, model)
    task = example_task(1) if task is None else task
    task = _check_stationary(task, params)
    elbow = _check_elbow(elbow)
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    interaction = bool(interaction)
    mm = _flat_model(params, model, deflection, forces)
    deflection = mm.deflection
    # the user's road-driven elements on the flat road of the operating point too
    prob = ServoProblem(mm, task, interaction, elbow, forces=mm.forces.with_road(FlatRoad()))
    n = prob.n
    tw = _serial_twin(mm.model)
    twin = (tw, tw.createData())
    # Newton on (ydd, psidd)(y, psi) = 0 with the analytical Jacobian
    yp = np.zeros(2)
    try:
        min_inertia_ratio = float(min_inertia_ratio)
    except (TypeError, ValueError):
        min_inertia_ratio = math.nan
    if not 0.0 < min_inertia_ratio < 1.0:
        raise InputError(f"min_inertia_ratio = {min_inertia_ratio} [-] is invalid: must lie in "
                         "(0, 1) (det S / det M_vv)")
    for it in range(1, _NEWTON_MAXITER + 1):
        lin = _derivatives(prob, twin, yp[0], yp[1], interaction)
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
    if interaction:
        _check_impasse(mm, st, min_inertia_ratio)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:] = dz[0:2, :4]
    B = np.zeros((4, 4))
    B[2:] = dz[0:2, 4:]
    names = output_names(n)
    rows = np.zeros((len(names), 8))
    rows[0, 0] = rows[1, 1] = 1.0
    rows[2:2 + n] = Pq[3:]
    rows[2 + n:2 + 2 * n] = dz[2 + n:2 + 2 * n]
    rows[2 + 2 * n:4 + 2 * n] = dF
    # end-effector error (and the tool angle's for n = 3): J_b + J_a K = 0 up to rounding
    rows[4 + 2 * n:] = J @ Pq
    C, D = rows[:, :4].copy(), rows[:, 4:].copy()
    ee_res = float(np.max(np.abs(rows[4 + 2 * n:])))
    op = {"q": st.q.copy(), "qd": st.qd.copy(), "tau": st.tau.copy(), "traction": float(st.f),
          "suspension_forces": np.array(st.F), "wheel_loads":
              np.array(prob.contact.loads((False, False), st.F)),
          "ee": mm.end_effector(st.q), "residual": float(np.max(np.abs(lin["ds"][2:4]))),
          "newton_iterations": it}
    return LinearModel(A=A, B=B, C=C, D=D, operating_point=op, K=K, ee_residual=ee_res,
                       params=params, task=task, interaction=interaction, elbow=elbow,
                       deflection=deflection, forces=tuple(mm.forces.user),
                       output_names=names, output_units=units(names), arm=mm.arm,
                       _problem=prob)


def model_with_params(model: MobileManipulator, params: Params) -> MobileManipulator:
    """``model`` (its arm, URDF, deflection and the user's force elements) built again with
    ``params`` (``model`` itself when they are its own), on a flat road."""
    if not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    if model.params == params:
        return model
    return model.with_road(FlatRoad(), params)


def _flat_model(params: Params, model, deflection: str, forces) -> MobileManipulator:
    """The system on a flat road: ``model`` (checked to use ``params``) or the paper's arm
    built from ``params``, ``deflection`` and ``forces`` (private)."""
    if model is None:
        return MobileManipulator(params, deflection=deflection, road=FlatRoad(), forces=forces)
    if not isinstance(model, MobileManipulator):
        raise InputError(f"model must be a pinmm.MobileManipulator, got {model!r}")
    if model.params != params:
        raise InputError("model.params differ from params: build the model with the params "
                         "that are linearised (MobileManipulator(params, arm=...)), or pass "
                         "params=model.params")
    # a model already on a flat road (model_with_params' for one) is not built again
    return model if type(model.road) is FlatRoad else model.with_road(FlatRoad())


