"""Controllers that drive the arm's actuators (MODEL.md, "The arm under a controller"): the
paper's two, or the n = 2 or 3 joints of a URDF arm.

The protocol: a controller is any callable ``controller(t, state) -> (tau1, .., tau_n)`` [N m],
called by the forward-dynamics formulation (:mod:`pinmm.formulations.forward`) at every
right-hand-side evaluation with the time t [s] and a :class:`ControlState` (the measured
state, the line target, the desired joint motion and the model). The torques it returns are
clipped to the torque limits, if any, and applied to theta1 .. theta_n (tau1 reacts on the
vehicle).

A controller that never reads the desired joint accelerations (``ddtheta_d0``,
``ddtheta_d_jacobian``, ``ddtheta_d()``) may say so with a class attribute
``reads_desired_accelerations = False`` (the built-in :class:`PDGravity` does): the
formulation then computes them only if the controller reads them after all (on first read,
the same values). Without the attribute a controller counts as one that reads them.

A controller must be a function of (t, state) only: it is called at the integrator's trial
stages (including rejected steps and finite-difference Jacobians), not once per time step,
and again when the outputs are sampled. A controller with internal dynamics (an integral
term, a filter) belongs in the state and is not supported by this protocol.

Built-ins, exactly as MODEL.md defines them (gains per joint, or one value for all; equal
values for every joint count as one value, so a gain applies to any number of joints):

* :class:`ComputedTorque` ``base="coupled"``: ddtheta* = ddtheta_d + kd (dtheta_d - dtheta)
  + kp (theta_d - theta) with ddtheta_d from the actual vehicle accelerations; the torques,
  ydd, psidd and the traction f solve the coupled equations of motion with theta_dd =
  ddtheta*. On the line (theta = theta_d) this is the servo solution.
* :class:`ComputedTorque` ``base="kinematic"``: ddtheta_d as if ydd = psidd = 0, and tau =
  the theta rows of RNEA(q, qd, [0, 0, 0, ddtheta*]) at the measured q, qd (the vehicle's
  motion is a disturbance the controller does not know).
* :class:`PDGravity`: tau = kp (theta_d - theta) + kd (dtheta_d - dtheta) + g_theta(q), with
  g_theta the theta rows of RNEA(q, 0, 0).

Gravity, velocity and inertia terms come from Pinocchio's RNEA and CRBA, whatever the arm.
Computed-torque gains: kp [1/s^2], kd [1/s]; PD gains: kp [N m/rad], kd [N m s/rad].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import InputError
from .formulations.kernels import arm_forces, kernels_for

_LOCAL = pin.Convention.LOCAL  # Pinocchio's default, given: its overload is found first

__all__ = ["ControlState", "Controller", "ComputedTorque", "PDGravity", "BASES",
           "check_controller", "check_torque_limits", "controller_from_dict",
           "describe_controller"]

#: The ``base`` options of :class:`ComputedTorque`.
BASES = ("coupled", "kinematic")


class ControlState:
    """What a controller may read at one instant (all arrays are float arrays; do not modify).

    Attributes:
        t: time [s].
        q, qd: the measured coordinates (3 + n,) [m, m, rad, rad ..] and rates [m/s, m/s,
            rad/s, rad/s ..] (q = [x, y, psi, theta1 .. theta_n], MODEL.md; n = 2 for the
            paper's arm).
        target: the line target (position [m], velocity [m/s], acceleration [m/s^2]), each
            (2,) in {S}.
        theta_d: desired joint angles (n,) [rad]: the inverse kinematics of the target at the
            MEASURED vehicle pose (x, y, psi), on the run's elbow branch (and for n = 3 the
            run's tool angle).
        dtheta_d: desired joint rates (n,) [rad/s]: the end-effector velocity equals the
            target's for the measured vehicle velocity (J(q_d) [v, dy, dpsi, dtheta_d] =
            target velocity, q_d = [x, y, psi, theta_d]).
        ddtheta_d0: the desired joint accelerations (n,) [rad/s^2] if the vehicle's
            accelerations ydd, psidd were zero (for a controller whose
            ``reads_desired_accelerations`` is False, computed on the first read of it or of
            ddtheta_d_jacobian).
        ddtheta_d_jacobian: (n, 2) d(ddtheta_d)/d(ydd, psidd) [rad/m, -]: the desired joint
            accelerations for vehicle accelerations (ydd, psidd) are
            ``ddtheta_d0 + ddtheta_d_jacobian @ (ydd, psidd)`` (see :meth:`ddtheta_d`).
        Q: the generalized force (3 + n,) [N, N, N m, N m ..] of the force elements at (t, q,
            qd): suspension and the user's (the weight compensation and the traction
            excluded, as in ``MobileManipulator.external_generalized_forces``).
        traction_direction: e_f (3 + n,) = [1, 0, b sin psi, 0 ..]: the traction f [N] enters the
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
                 "base_acceleration", "model", "_buf", "_floats", "_at", "_fill")

    def __init__(self, t, q, qd, target, theta_d, dtheta_d, ddtheta_d0, ddtheta_d_jacobian, Q,
                 traction_direction, interaction, base_acceleration, model):
        self.t, self.q, self.qd, self.target = t, q, qd, target
        self.theta_d, self.dtheta_d = theta_d, dtheta_d
        self.ddtheta_d0, self.ddtheta_d_jacobian = ddtheta_d0, ddtheta_d_jacobian
        self.Q, self.traction_direction = Q, traction_direction
        self.interaction, self.base_acceleration, self.model = (interaction, base_acceleration,
                                                                 model)
        self._buf = self._floats = self._at = self._fill = None

    @classmethod
    def of_buffer(cls, t, buf, floats, at, interaction, base_acceleration, model, fill=None):
        """The state at time t [s] of one right-hand-side evaluation (``interaction``,
        ``base_acceleration``, ``model``: the attributes) whose arrays are views of ``buf`` (a
        float array), those other than q and qd made on first use: ``floats`` its entries as
        a tuple (read by the built-in controllers without making the arrays), ``at`` the
        slices of q, qd, theta_d,
        dtheta_d, ddtheta_d0, ddtheta_d_jacobian (n x 2, row by row), the target's first
        index (position, velocity, acceleration follow, 2 each), Q and traction_direction.
        ``floats`` must hold ``buf``'s entries as they are when the controller is called.
        ``fill``: None, or a callable returning the entries of ddtheta_d0 and its Jacobian
        (3 n floats, in the buffer's order) when ``buf`` does not hold them yet: it is called
        on their first read, and its values go into ``buf`` and ``floats``."""
        st = cls.__new__(cls)
        st.t, st._buf, st._floats, st._at, st._fill = t, buf, floats, at, fill
        st.q, st.qd = buf[at[0]], buf[at[1]]
        st.interaction, st.base_acceleration, st.model = interaction, base_acceleration, model
        return st

    def __getattr__(self, name):  # the views of a state of_buffer, made on first use
        i = _VIEWS.get(name)
        buf = self._buf if i is not None else None
        if buf is None:
            raise AttributeError(f"'ControlState' object has no attribute {name!r}")
        if i in _LAZY and self._fill is not None:
            self._complete()
        at = self._at[i]
        if name == "target":
            value = (buf[at:at + 2], buf[at + 2:at + 4], buf[at + 4:at + 6])
        elif name == "ddtheta_d_jacobian":
            value = buf[at].reshape(-1, 2)
        else:
            value = buf[at]
        setattr(self, name, value)
        return value

    def values(self, name: str):
        """The entries of the array attribute ``name`` (q, qd, theta_d, dtheta_d, ddtheta_d0,
        ddtheta_d_jacobian row by row, Q, traction_direction) as a sequence of floats (without making the array
        where the state holds them as floats)."""
        i = _VALUES.get(name)
        if i is None:
            raise InputError(f"values({name!r}): must be one of {tuple(_VALUES)}")
        floats = self._floats
        if floats is None:
            return np.asarray(getattr(self, name), dtype=float).ravel().tolist()
        if i in _LAZY and self._fill is not None:
            floats = self._complete()
        return floats[self._at[i]]

    def joint_values(self) -> tuple:
        """(theta_d, q, dtheta_d, qd), each as :meth:`values` gives it (a sequence of floats),
        read in one call (the built-in controllers' hot path)."""
        fl = self._floats
        if fl is None:
            values = self.values
            return values("theta_d"), values("q"), values("dtheta_d"), values("qd")
        at = self._at  # none of them is filled late (_LAZY)
        return fl[at[2]], fl[at[0]], fl[at[3]], fl[at[1]]

    def _complete(self) -> tuple:
        """Fill the desired accelerations (ddtheta_d0, its Jacobian) into the buffer and the
        floats from ``fill`` (on their first read); returns the floats."""
        values = self._fill()
        at = self._at
        a, b = at[_LAZY[0]].start, at[_LAZY[1]].stop
        self._buf[a:b] = values
        floats = self._floats = self._floats[:a] + tuple(values) + self._floats[b:]
        self._fill = None  # last: a reader in between fills again rather than reads nan
        return floats

    @property
    def theta(self) -> np.ndarray:
        """Measured joint angles (theta1 .. theta_n) [rad]."""
        return self.q[3:]

    @property
    def dtheta(self) -> np.ndarray:
        """Measured joint rates [rad/s]."""
        return self.qd[3:]

    def ddtheta_d(self, ydd: float = 0.0, psidd: float = 0.0) -> np.ndarray:
        """Desired joint accelerations (n,) [rad/s^2] for the vehicle accelerations ydd
        [m/s^2], psidd [rad/s^2] (the second time derivative of theta_d along the motion)."""
        return self.ddtheta_d0 + self.ddtheta_d_jacobian @ np.array([ydd, psidd])

    def __repr__(self) -> str:
        return (f"ControlState(t={self.t:g} s, theta={self.q[3:].tolist()} rad, "
                f"theta_d={self.theta_d.tolist()} rad)")


#: Index in ``ControlState._at`` of each array attribute made on first use.
_VIEWS = {"q": 0, "qd": 1, "theta_d": 2, "dtheta_d": 3, "ddtheta_d0": 4, "ddtheta_d_jacobian": 5,
          "target": 6, "Q": 7, "traction_direction": 8}
#: The attributes :meth:`ControlState.values` gives as floats (the target, a tuple of pairs, is
#: read as the attribute).
_VALUES = {k: i for k, i in _VIEWS.items() if k != "target"}
#: The indices of the desired accelerations (ddtheta_d0, its Jacobian), adjacent in the buffer
#: and filled on first read when the controller declared it does not read them.
_LAZY = (4, 5)


def _gains(value, name: str, unit: str) -> np.ndarray:
    """One value or one per joint (2 or 3), finite and >= 0, as an array: one value as (2,)
    (the paper's two joints; equal entries apply to any number of joints, :func:`_per_joint`)."""
    rule = "must be a number or one number per joint (2 or 3)"
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} [{unit}] is invalid: {rule}") from None
    if arr.ndim == 0:
        arr = np.array([float(arr)] * 2)
    if arr.shape not in ((2,), (3,)):
        raise InputError(f"{name} = {value!r} [{unit}] is invalid: {rule}, got shape "
                         f"{arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise InputError(f"{name} = {arr.tolist()} [{unit}] is invalid: each gain must be "
                         "finite and >= 0")
    arr.flags.writeable = False  # the controllers keep float copies for their hot path
    return arr


def _per_joint(gain: np.ndarray, name: str, unit: str, n: int) -> tuple:
    """The gain for each of the n joints (floats): its entries, or one value for all when
    they are equal; else InputError naming the counts."""
    g = gain.tolist()
    if len(g) == n:
        return tuple(g)
    if all(v == g[0] for v in g):
        return (g[0],) * n
    raise InputError(f"{name} = {g} [{unit}] has {len(g)} values but the arm has {n} joints: "
                     f"give one value or {n} values (one per joint)")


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

    #: Whether the control law reads the desired joint accelerations (ddtheta_d0,
    #: ddtheta_d_jacobian): when False the formulation computes them only on a first read.
    reads_desired_accelerations = True

    #: (attribute, unit) of the per-joint gains
    _gain_units = ()

    def __call__(self, t: float, state: ControlState) -> np.ndarray:
        """The torques (tau1 .. tau_n) (n,) [N m] at time t [s] in the :class:`ControlState`
        ``state`` (those of :meth:`torque_list`)."""
        return np.array(self.torque_list(t, state))

    def torque_list(self, t: float, state: ControlState):  # pragma: no cover - abstract
        """The torques at time t [s] in the :class:`ControlState` ``state`` as a sequence of
        n floats [N m] (the forward formulation calls this directly when ``__call__`` is this
        class's)."""
        raise NotImplementedError

    def gains(self, n: int) -> dict:
        """{name: the gain of each of n joints (tuple of floats)}; InputError when a gain has
        another number of values (neither one value nor n)."""
        return {name: _per_joint(getattr(self, name), name, unit, n)
                for name, unit in self._gain_units}

    def check_joints(self, n: int) -> None:
        """InputError unless every gain fits an arm of n joints (one value or n values)."""
        self.gains(n)

    def _joint_gains(self, n: int) -> tuple:
        """(kp, kd, the kernels of n joints) for an arm of n joints, cached per n."""
        out = self._gain_cache.get(n)
        if out is None:
            g = self.gains(n)
            out = self._gain_cache[n] = (g["kp"], g["kd"], kernels_for(n))
        return out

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
        d["_gain_cache"] = {}
        return d


def _fmt(g: np.ndarray) -> str:
    v = g.tolist()
    return f"{v[0]:g}" if all(x == v[0] for x in v) else f"({', '.join(f'{x:g}' for x in v)})"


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
    _gain_units = (("kp", "1/s^2"), ("kd", "1/s"))

    def __init__(self, kp, kd, base: str = "coupled"):
        self.kp = _gains(kp, "kp", "1/s^2")
        self.kd = _gains(kd, "kd", "1/s")
        if not isinstance(base, str) or base not in BASES:
            raise InputError(f"base = {base!r} is invalid: must be one of {BASES}")
        self.base = base
        self._pin = _Pin()
        self._gain_cache = {}

    def reference_acceleration(self, state: ControlState, ydd: float = 0.0,
                               psidd: float = 0.0) -> np.ndarray:
        """ddtheta* (n,) [rad/s^2] at the :class:`ControlState` ``state`` for the vehicle
        accelerations ydd [m/s^2], psidd [rad/s^2]."""
        return np.array(self._reference(state, ydd, psidd))

    def _reference(self, state: ControlState, ydd: float = 0.0, psidd: float = 0.0):
        """ddtheta* as n floats (the hot path of :meth:`__call__`)."""
        a = state.values("ddtheta_d0")
        if ydd != 0.0 or psidd != 0.0:
            D = state.values("ddtheta_d_jacobian")
            a = [ai + D0 * ydd + D1 * psidd for ai, D0, D1 in zip(a, D[0::2], D[1::2])]
        kp, kd, k = self._joint_gains(len(a))
        return k.computed_torque_reference(a, kp, kd, *state.joint_values())

    def torque_list(self, t: float, state: ControlState):
        """The torques of :meth:`__call__` at time t [s] in the :class:`ControlState`
        ``state``, as a sequence of n floats [N m] (the forward formulation's hot path)."""
        mdl = state.model
        m, d = mdl.model, self._pin.data(mdl)
        q, qd = state.q, state.qd
        c = self._reference(state)
        n = len(c)
        if self.base == "kinematic":
            return pin.rnea(m, d, q, qd, np.array([0.0, 0.0, 0.0, *c]))[3:].tolist()
        # coupled: theta_dd = c + D a_b, with c the ddtheta* for a_b = 0
        D = state.values("ddtheta_d_jacobian")  # row by row
        Q = state.values("Q")
        if state.interaction:
            Mu = pin.crba(m, d, q, _LOCAL).tolist()  # upper triangle valid
            h = pin.rnea(m, d, q, qd, np.zeros(q.shape[0])).tolist()
            h[1] -= mdl.forces.weight.weight  # the vehicle's weight is compensated (MODEL.md)
            # rows x, y, psi of M qdd + h = Q + f e_f, qdd = [0, yd, pd, c + D (yd, pd)]
            yd, pd = self._joint_gains(n)[2].coupled_base(
                Mu, D, c, Q, h, float(state.values("traction_direction")[2]))
        else:
            yd, pd = (float(a) for a in state.base_acceleration)
        acc = [ci + D0 * yd + D1 * pd for ci, D0, D1 in zip(c, D[0::2], D[1::2])]
        if state.interaction:
            return arm_forces(Mu, yd, pd, acc, [hi - Qi for hi, Qi in zip(h, Q)])
        r = pin.rnea(m, d, q, qd, np.array([0.0, yd, pd, *acc])).tolist()
        return [ri - Qi for ri, Qi in zip(r[3:], Q[3:])]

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
    reads_desired_accelerations = False
    _gain_units = (("kp", "N m/rad"), ("kd", "N m s/rad"))

    def __init__(self, kp, kd):
        self.kp = _gains(kp, "kp", "N m/rad")
        self.kd = _gains(kd, "kd", "N m s/rad")
        self._pin = _Pin()
        self._gain_cache = {}

    def torque_list(self, t: float, state: ControlState):
        """The torques of :meth:`__call__` at time t [s] in the :class:`ControlState`
        ``state``, as a list of n floats [N m] (the forward formulation's hot path)."""
        mdl = state.model
        g = pin.computeGeneralizedGravity(mdl.model, self._pin.data(mdl), state.q).tolist()
        kp, kd, k = self._joint_gains(len(g) - 3)
        return k.pd_gravity(g, kp, kd, *state.joint_values())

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
        raise InputError(f"controller must be a callable controller(t, state) -> (tau1, .., "
                         f"tau_n) "
                         f"[N m] (e.g. pinmm.control.ComputedTorque(kp, kd)), got "
                         f"{controller!r}")
    return controller


def check_torque_limits(limits, n: int = 2) -> np.ndarray | None:
    """``torque_limits`` as an (n,) array (tau1_max .. tau<n>_max) [N m] for an arm of n
    joints, each finite and > 0, or None (no limits); else InputError naming the value."""
    if limits is None:
        return None
    names = ", ".join(f"tau{i}_max" for i in range(1, n + 1))
    try:
        arr = np.asarray(limits, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"torque_limits = {limits!r} [N m] is invalid: must be "
                         f"({names})") from None
    if arr.shape != (n,):
        count = {2: "two", 3: "three"}.get(n, str(n))
        raise InputError(f"torque_limits = {limits!r} [N m] is invalid: must be {count} "
                         f"numbers ({names}), one per arm joint, got shape {arr.shape}")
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

