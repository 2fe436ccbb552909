"""Controllers that drive the arm's two actuators (MODEL.md, "The arm under a controller").

The protocol: a controller is any callable ``controller(t, state) -> (tau1, tau2)`` [N m],
called by the forward-dynamics formulation (:mod:`pinmm.formulations.forward`) at every
right-hand-side evaluation with the time t [s] and a :class:`ControlState` (the measured
state, the line target, the desired joint motion and the model). The torques it returns are
clipped to the torque limits, if any, and applied to theta1, theta2 (tau1 reacts on the
vehicle).

A controller must be a function of (t, state) only: it is called at the integrator's trial
stages (including rejected steps and finite-difference Jacobians), not once per time step,
and again when the outputs are sampled. A controller with internal dynamics (an integral
term, a filter) belongs in the state and is not supported by this protocol.

Built-ins, exactly as MODEL.md defines them (gains per joint, or one value for both):

* :class:`ComputedTorque` ``base="coupled"``: ddtheta* = ddtheta_d + kd (dtheta_d - dtheta)
  + kp (theta_d - theta) with ddtheta_d from the actual vehicle accelerations; tau1, tau2,
  ydd, psidd and the traction f solve the coupled equations of motion with theta_dd =
  ddtheta*. On the line (theta = theta_d) this is the servo solution.
* :class:`ComputedTorque` ``base="kinematic"``: ddtheta_d as if ydd = psidd = 0, and tau =
  the theta rows of RNEA(q, qd, [0, 0, 0, ddtheta*]) at the measured q, qd (the vehicle's
  motion is a disturbance the controller does not know).
* :class:`PDGravity`: tau = kp (theta_d - theta) + kd (dtheta_d - dtheta) + g_theta(q), with
  g_theta the theta rows of RNEA(q, 0, 0).

Computed-torque gains: kp [1/s^2], kd [1/s]; PD gains: kp [N m/rad], kd [N m s/rad].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import InputError

__all__ = ["ControlState", "Controller", "ComputedTorque", "PDGravity", "BASES",
           "check_controller", "check_torque_limits", "controller_from_dict",
           "describe_controller"]

_ZERO5 = np.zeros(5)
_ZERO5.flags.writeable = False
#: The ``base`` options of :class:`ComputedTorque`.
BASES = ("coupled", "kinematic")


class ControlState:
    """What a controller may read at one instant (all arrays are float arrays; do not modify).

    Attributes:
        t: time [s].
        q, qd: the measured coordinates (5,) [m, m, rad, rad, rad] and rates [m/s, m/s,
            rad/s, rad/s, rad/s] (q = [x, y, psi, theta1, theta2], MODEL.md).
        target: the line target (position [m], velocity [m/s], acceleration [m/s^2]), each
            (2,) in {S}.
        theta_d: desired joint angles (2,) [rad]: the inverse kinematics of the target at the
            MEASURED vehicle pose (x, y, psi), on the run's elbow branch.
        dtheta_d: desired joint rates (2,) [rad/s]: the end-effector velocity equals the
            target's for the measured vehicle velocity (J(q_d) [v, dy, dpsi, dtheta_d] =
            target velocity, q_d = [x, y, psi, theta_d]).
        ddtheta_d0: the desired joint accelerations (2,) [rad/s^2] if the vehicle's
            accelerations ydd, psidd were zero.
        ddtheta_d_jacobian: (2, 2) d(ddtheta_d)/d(ydd, psidd) [rad/m, -]: the desired joint
            accelerations for vehicle accelerations (ydd, psidd) are
            ``ddtheta_d0 + ddtheta_d_jacobian @ (ydd, psidd)`` (see :meth:`ddtheta_d`).
        Q: the generalized force (5,) [N, N, N m, N m, N m] of the force elements at (t, q,
            qd): suspension and the user's (the weight compensation and the traction
            excluded, as in ``MobileManipulator.external_generalized_forces``).
        traction_direction: e_f (5,) = [1, 0, b sin psi, 0, 0]: the traction f [N] enters the
            equations of motion as f e_f.
        interaction: True when the arm's reactions act on the vehicle; False when the vehicle
            moves as it would alone.
        base_acceleration: without interaction, the vehicle-alone (ydd [m/s^2], psidd
            [rad/s^2]) (they do not depend on the torques); None with interaction.
        model: the :class:`pinmm.MobileManipulator` (its ``model`` is the Pinocchio model,
            gravity -g Y; the vehicle's weight is compensated by its spring preload, so
            ``model.inverse_dynamics`` / ``bias_forces`` exclude m_B g).
    """

    __slots__ = ("t", "q", "qd", "target", "theta_d", "dtheta_d", "ddtheta_d0",
                 "ddtheta_d_jacobian", "Q", "traction_direction", "interaction",
                 "base_acceleration", "model")

    def __init__(self, t, q, qd, target, theta_d, dtheta_d, ddtheta_d0, ddtheta_d_jacobian, Q,
                 traction_direction, interaction, base_acceleration, model):
        self.t, self.q, self.qd, self.target = t, q, qd, target
        self.theta_d, self.dtheta_d = theta_d, dtheta_d
        self.ddtheta_d0, self.ddtheta_d_jacobian = ddtheta_d0, ddtheta_d_jacobian
        self.Q, self.traction_direction = Q, traction_direction
        self.interaction, self.base_acceleration, self.model = (interaction, base_acceleration,
                                                                 model)

    @property
    def theta(self) -> np.ndarray:
        """Measured joint angles (theta1, theta2) [rad]."""
        return self.q[3:]

    @property
    def dtheta(self) -> np.ndarray:
        """Measured joint rates [rad/s]."""
        return self.qd[3:]

    def ddtheta_d(self, ydd: float = 0.0, psidd: float = 0.0) -> np.ndarray:
        """Desired joint accelerations (2,) [rad/s^2] for the vehicle accelerations ydd
        [m/s^2], psidd [rad/s^2] (the second time derivative of theta_d along the motion)."""
        return self.ddtheta_d0 + self.ddtheta_d_jacobian @ np.array([ydd, psidd])

    def __repr__(self) -> str:
        return (f"ControlState(t={self.t:g} s, theta={self.q[3:].tolist()} rad, "
                f"theta_d={self.theta_d.tolist()} rad)")


def _gains(value, name: str, unit: str) -> np.ndarray:
    """One value or one per joint, finite and >= 0, as a (2,) array."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} [{unit}] is invalid: must be a number or two "
                         "numbers (one per joint)") from None
    if arr.ndim == 0:
        arr = np.array([float(arr)] * 2)
    if arr.shape != (2,):
        raise InputError(f"{name} = {value!r} [{unit}] is invalid: must be a number or two "
                         f"numbers (one per joint), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{name} = {arr.tolist()} [{unit}] is invalid: each gain must be "
                         "finite and >= 0")
    arr.flags.writeable = False  # the controllers keep float copies for their hot path
    return arr


class _Pin:
    """A Pinocchio data object per model, owned by one controller (so a controller never
    disturbs the formulation's data)."""

    def __init__(self):
        self._key = None
        self._data = None

    def data(self, model) -> pin.Data:
        if self._key is not model.model:
            self._key, self._data = model.model, model.model.createData()
        return self._data


class Controller:
    """Base of the built-in controllers: ``describe()``, ``to_dict()``, ``__repr__``."""

    kind = "controller"

    def __call__(self, t: float, state: ControlState):  # pragma: no cover - abstract
        raise NotImplementedError

    def to_dict(self) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError

    def describe(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return self.describe()

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other.to_dict() == self.to_dict()

    def __hash__(self) -> int:
        return hash(repr(self.to_dict()))

    def __getstate__(self):  # the Pinocchio data is rebuilt on first use
        d = dict(self.__dict__)
        d["_pin"] = _Pin()
        return d


def _fmt(g: np.ndarray) -> str:
    return f"{g[0]:g}" if g[0] == g[1] else f"({g[0]:g}, {g[1]:g})"


class ComputedTorque(Controller):
    """Computed-torque control of the joint error (MODEL.md).

    ddtheta* = ddtheta_d + kd (dtheta_d - dtheta) + kp (theta_d - theta), then:

    * ``base="coupled"``: ddtheta_d uses the actual vehicle accelerations, and tau1, tau2,
      ydd, psidd, f solve the coupled equations of motion M qdd + h = Q + f e_f + S^T tau
      with xdd = 0 and theta_dd = ddtheta* (a 3x3 solve for ydd, psidd, f, then tau from
      the theta rows). Without interaction the vehicle-alone accelerations are used. On the
      line this is exactly the servo solution.
    * ``base="kinematic"``: ddtheta_d as if ydd = psidd = 0; tau = the theta rows of
      RNEA(q, qd, [0, 0, 0, ddtheta*]) at the measured q, qd (gravity and velocity terms
      included; the vehicle's acceleration unknown to the controller).

    Args:
        kp: stiffness gain [1/s^2], one value or one per joint (>= 0).
        kd: damping gain [1/s], one value or one per joint (>= 0).
        base: "coupled" or "kinematic".
    """

    kind = "computed_torque"

    def __init__(self, kp, kd, base: str = "coupled"):
        self.kp = _gains(kp, "kp", "1/s^2")
        self.kd = _gains(kd, "kd", "1/s")
        self._kp, self._kd = tuple(self.kp.tolist()), tuple(self.kd.tolist())
        if not isinstance(base, str) or base not in BASES:
            raise InputError(f"base = {base!r} is invalid: must be one of {BASES}")
        self.base = base
        self._pin = _Pin()

    def reference_acceleration(self, state: ControlState, ydd: float = 0.0,
                               psidd: float = 0.0) -> np.ndarray:
        """ddtheta* (2,) [rad/s^2] at the :class:`ControlState` ``state`` for the vehicle
        accelerations ydd [m/s^2], psidd [rad/s^2]."""
        return np.array(self._reference(state, ydd, psidd))

    def _reference(self, state: ControlState, ydd: float = 0.0, psidd: float = 0.0):
        """ddtheta* as two floats (the hot path of :meth:`__call__`)."""
        _, _, _, th1, th2 = state.q.tolist()
        _, _, _, w1, w2 = state.qd.tolist()
        d1, d2 = state.theta_d.tolist()
        v1, v2 = state.dtheta_d.tolist()
        a1, a2 = state.ddtheta_d0.tolist()
        if ydd != 0.0 or psidd != 0.0:
            (D00, D01), (D10, D11) = state.ddtheta_d_jacobian.tolist()
            a1 += D00 * ydd + D01 * psidd
            a2 += D10 * ydd + D11 * psidd
        kp1, kp2 = self._kp
        kd1, kd2 = self._kd
        return (a1 + kd1 * (v1 - w1) + kp1 * (d1 - th1), a2 + kd2 * (v2 - w2) + kp2 * (d2 - th2))

    def __call__(self, t: float, state: ControlState):
        mdl = state.model
        m, d = mdl.model, self._pin.data(mdl)
        q, qd = state.q, state.qd
        c0, c1 = self._reference(state)
        if self.base == "kinematic":
            return pin.rnea(m, d, q, qd, np.array([0.0, 0.0, 0.0, c0, c1]))[3:].copy()
        # coupled: theta_dd = c + D a_b, with c the ddtheta* for a_b = 0
        (D00, D01), (D10, D11) = state.ddtheta_d_jacobian.tolist()
        Q0, Q1, Q2, Q3, Q4 = state.Q.tolist()
        if not state.interaction:
            yd, pd = (float(a) for a in state.base_acceleration)
            qdd = np.array([0.0, yd, pd, c0 + D00 * yd + D01 * pd, c1 + D10 * yd + D11 * pd])
            r = pin.rnea(m, d, q, qd, qdd)
            return np.array([r[3] - Q3, r[4] - Q4])
        (M00, M01, M02, M03, M04), (_, M11, M12, M13, M14), (_, _, M22, M23, M24), \
            (_, _, _, M33, M34), (_, _, _, _, M44) = pin.crba(m, d, q).tolist()  # upper
        h0, h1, h2, h3, h4 = pin.rnea(m, d, q, qd, _ZERO5).tolist()
        h1 -= mdl.forces.weight.weight  # the vehicle's weight is compensated (MODEL.md)
        bs = float(state.traction_direction[2])
        # rows x, y, psi of M qdd + h = Q + f e_f with qdd = [0, yd, pd, c + D (yd, pd)]:
        # A_i0 yd + A_i1 pd - e_f,i f = r_i; f eliminated by row psi - b sin(psi) row x
        A00, A01 = M01 + M03 * D00 + M04 * D10, M02 + M03 * D01 + M04 * D11
        A10, A11 = M11 + M13 * D00 + M14 * D10, M12 + M13 * D01 + M14 * D11
        A20, A21 = M12 + M23 * D00 + M24 * D10, M22 + M23 * D01 + M24 * D11
        r0 = Q0 - h0 - M03 * c0 - M04 * c1
        r1 = Q1 - h1 - M13 * c0 - M14 * c1
        r2 = Q2 - h2 - M23 * c0 - M24 * c1
        B00, B01, s1 = A20 - bs * A00, A21 - bs * A01, r2 - bs * r0
        det = A10 * B01 - A11 * B00
        yd = (r1 * B01 - A11 * s1) / det
        pd = (A10 * s1 - B00 * r1) / det
        a1, a2 = c0 + D00 * yd + D01 * pd, c1 + D10 * yd + D11 * pd
        return np.array([M13 * yd + M23 * pd + M33 * a1 + M34 * a2 + h3 - Q3,
                         M14 * yd + M24 * pd + M34 * a1 + M44 * a2 + h4 - Q4])

    def to_dict(self) -> dict:
        return {"kind": self.kind, "kp": self.kp.tolist(), "kd": self.kd.tolist(),
                "base": self.base}

    def describe(self) -> str:
        """e.g. 'computed torque (coupled base), kp = 100 1/s^2, kd = 20 1/s'."""
        return (f"computed torque ({self.base} base), kp = {_fmt(self.kp)} 1/s^2, "
                f"kd = {_fmt(self.kd)} 1/s")


class PDGravity(Controller):
    """PD control with gravity compensation (MODEL.md):
    tau = kp (theta_d - theta) + kd (dtheta_d - dtheta) + g_theta(q), g_theta the theta rows
    of RNEA(q, 0, 0) (the links' weight at the measured pose).

    Args:
        kp: stiffness [N m/rad], one value or one per joint (>= 0).
        kd: damping [N m s/rad], one value or one per joint (>= 0).
    """

    kind = "pd_gravity"

    def __init__(self, kp, kd):
        self.kp = _gains(kp, "kp", "N m/rad")
        self.kd = _gains(kd, "kd", "N m s/rad")
        self._kp, self._kd = tuple(self.kp.tolist()), tuple(self.kd.tolist())
        self._pin = _Pin()

    def __call__(self, t: float, state: ControlState):
        mdl = state.model
        q, qd = state.q, state.qd
        _, _, _, g1, g2 = pin.computeGeneralizedGravity(mdl.model, self._pin.data(mdl),
                                                        q).tolist()
        _, _, _, th1, th2 = q.tolist()
        _, _, _, w1, w2 = qd.tolist()
        d1, d2 = state.theta_d.tolist()
        v1, v2 = state.dtheta_d.tolist()
        kp1, kp2 = self._kp
        kd1, kd2 = self._kd
        return np.array([kp1 * (d1 - th1) + kd1 * (v1 - w1) + g1,
                         kp2 * (d2 - th2) + kd2 * (v2 - w2) + g2])

    def to_dict(self) -> dict:
        return {"kind": self.kind, "kp": self.kp.tolist(), "kd": self.kd.tolist()}

    def describe(self) -> str:
        """e.g. 'PD + gravity, kp = 500 N m/rad, kd = 50 N m s/rad'."""
        return f"PD + gravity, kp = {_fmt(self.kp)} N m/rad, kd = {_fmt(self.kd)} N m s/rad"


def controller_from_dict(d: dict) -> Controller:
    """The built-in controller of ``to_dict()`` output ``d``."""
    if not isinstance(d, dict) or "kind" not in d:
        raise InputError(f"a controller description must be a dict with a 'kind', got {d!r}")
    kind = d["kind"]
    if kind == ComputedTorque.kind:
        return ComputedTorque(d.get("kp"), d.get("kd"), d.get("base", "coupled"))
    if kind == PDGravity.kind:
        return PDGravity(d.get("kp"), d.get("kd"))
    raise InputError(f"unknown controller kind {kind!r}: must be {ComputedTorque.kind!r} or "
                     f"{PDGravity.kind!r}")


def check_controller(controller):
    """Return ``controller`` if it is callable as ``controller(t, state)``; else InputError."""
    if not callable(controller):
        raise InputError(f"controller must be a callable controller(t, state) -> (tau1, tau2) "
                         f"[N m] (e.g. pinmm.control.ComputedTorque(kp, kd)), got "
                         f"{controller!r}")
    return controller


def check_torque_limits(limits) -> np.ndarray | None:
    """``torque_limits`` as a (2,) array (tau1_max, tau2_max) [N m], each finite and > 0, or
    None (no limits); else InputError naming the value."""
    if limits is None:
        return None
    try:
        arr = np.asarray(limits, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"torque_limits = {limits!r} [N m] is invalid: must be "
                         "(tau1_max, tau2_max)") from None
    if arr.shape != (2,):
        raise InputError(f"torque_limits = {limits!r} [N m] is invalid: must be two numbers "
                         f"(tau1_max, tau2_max), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise InputError(f"torque_limits = {arr.tolist()} [N m] is invalid: each limit must "
                         "be finite and > 0 (pass None for no limit)")
    return arr


def describe_controller(controller) -> str:
    """A one-line description: ``controller.describe()`` if it has one, else its repr."""
    describe = getattr(controller, "describe", None)
    if callable(describe):
        return str(describe())
    return repr(controller)

