"""The forward-dynamics formulation: the arm driven by a controller's torques (MODEL.md, "The
arm under a controller").

State s = (y, psi, theta1, theta2, dy, dpsi, dtheta1, dtheta2, W_ext, W_trac, W_act) [m, rad,
rad, rad, m/s, rad/s, rad/s, rad/s, J, J, J]: the free coordinates, their rates and the work
of the external force elements, the traction and the actuators since t = 0. x is prescribed,
x = v t (xdd = 0), and the traction f [N] is the unknown of the x row.

At each evaluation (with dynamic interaction):

1. the desired joint motion at the MEASURED vehicle pose: theta_d by the inverse kinematics
   (:mod:`pinmm.kinematics`, the run's elbow branch), dtheta_d from J(q_d) qd_d = v_des with
   q_d = [x, y, psi, theta_d], qd_d = [v, dy, dpsi, dtheta_d], and ddtheta_d as an affine
   function of (ydd, psidd) (from dJ/dt qd_d, Pinocchio's classical acceleration);
2. the force elements' generalized force Q (suspension and the user's elements,
   :mod:`pinmm.system.forces`; the vertical point forces on the vehicle summed as scalars);
3. the controller's torques tau = controller(t, state) (:mod:`pinmm.control`; a built-in
   whose ``__call__`` is :class:`pinmm.control.Controller`'s is asked for its
   ``torque_list``, the same torques as floats), clipped to the torque limits;
4. the accelerations from **Pinocchio's ABA plus one column of M^-1**: the equations of
   motion M qdd + h = Q + f e_f + S^T tau (e_f = [1, 0, b sin psi, 0, 0]) make qdd affine in
   f, qdd = ABA(q, qd, Q + S^T tau + m_B g e_y) + f M^-1 e_f, with M^-1 e_f from
   ``pin.computeMinverse`` (its upper triangle), and f = -qdd_0[0] / (M^-1 e_f)[0] keeps
   xdd = 0. The m_B g e_y term is the weight compensation of the vehicle (its spring preload,
   MODEL.md "Bodies"), as in ``MobileManipulator.forward_dynamics``. Tested against a direct
   solve of the 5x5 system [M[:, 1:], -e_f] [ydd, psidd, theta_dd, f] = Q + S^T tau - h.

Without interaction the vehicle moves as it would alone (m_B ydd = Q_y, I_G psidd = Q_psi of
the force elements, no weight compensation), and the arm's theta rows are integrated on that
prescribed base motion: M_aa theta_dd = Q_a + tau - (theta rows of RNEA(q, qd, [0, ydd,
psidd, 0, 0])). The traction then does no work in the work integral (the vehicle is not
driven by the arm), so the energy balance holds with interaction only; the sampled traction
is what the x row would need.

Torque limits clip each torque to [-tau_max,i, tau_max,i]: the right-hand side stays
continuous but its derivative jumps where a limit switches on or off. By default the kinks
are left to the error control (the integrators shorten their steps across them; the
work-energy balance under saturation holds to 1e-6 relative, tests). With
``run_forward(..., locate_switches=True)`` each switch is an event of :mod:`pinmm.integrate`
(|tau_commanded,i| = tau_max,i, Brent's method on the step's interpolant) and the integrator
restarts there, so no step straddles a kink. The switch functions cost a controller
evaluation each, so they are checked at the ends of each step only (a limit that switches on
and off again inside one step is not seen); a limit active at t = 0 is recorded as a switch
at t = 0. The mode's saturation flags only arm these events: the torques are clipped by value.
Switches that make no progress stop the run (the driver's chattering guard). On Example 1 with
saturating limits this did not measurably change the accuracy against a tight reference (the
saturated closed loop amplifies every local error ~1000x over 6 s, whichever way the kinks are
handled) and costs one extra controller evaluation per step, hence opt-in.

The entry point :func:`run_forward` integrates from the servo run's initial state (the arm on
the line at t = 0, rates consistent with the line velocity) and samples every output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._checks import as_vector
from ..control import (ControlState, Controller, check_controller, check_torque_limits,
                       describe_controller)
from ..errors import InputError, ReachError
from ..system.events import Event, EventFunction, Mode
from ..system.forces import call_force
from ..system.model import MobileManipulator
from ..tasks import StraightLine
from .base import IN_CONTACT, Formulation
from .kernels import solve
from .vehicle import vehicle_alone_accelerations

__all__ = ["ForwardProblem", "ForwardRun", "ControllerFault", "start_run", "assemble_run",
           "STATE_NAMES", "ROW", "result_fields", "state_names", "forward_row_layout"]

_COUNT = {2: "two", 3: "three"}
_LOCAL = pin.Convention.LOCAL


def _torques_named(n: int, kind: str = "") -> str:
    """'two torques (tau1, tau2) [N m]' for n = 2 (``kind`` before "torques")."""
    return (f"{_COUNT.get(n, n)} {kind}torques "
            f"({', '.join(f'tau{i}' for i in range(1, n + 1))}) [N m]")


def state_names(n: int) -> tuple:
    """Names of the state entries for n arm joints, in order: y, psi, theta1 .. theta<n>,
    dy, dpsi, dtheta1 .. dtheta<n>, W_ext, W_trac, W_act."""
    th = tuple(f"theta{i}" for i in range(1, n + 1))
    return ("y", "psi", *th, "dy", "dpsi", *(f"d{a}" for a in th), "W_ext", "W_trac", "W_act")


def forward_row_layout(n: int) -> dict:
    """Layout of the flat sample row of :meth:`ForwardProblem.evaluate` for n arm joints
    (42 floats for n = 2): q, qd, qdd (3 + n each), tau (applied), tau_commanded, saturated
    (1.0 / 0.0) (n each), traction f, suspension forces F (F1, F2), wrench (fx, fy of the base
    on link 1 at {0}, in {0}), ee, desired (2 each), theta_d, dtheta_d (n each), energy, power
    (external forces, traction, actuators) [W], wheel heights Z (2) [m], airborne flags (2),
    and for n = 3 the tool angle phi [rad] in {S} of the measured pose."""
    k = 3 + n
    o = 3 * k + 3 * n
    L = {"q": slice(0, k), "qd": slice(k, 2 * k), "qdd": slice(2 * k, 3 * k),
         "tau": slice(3 * k, 3 * k + n), "tau_commanded": slice(3 * k + n, 3 * k + 2 * n),
         "saturated": slice(3 * k + 2 * n, o), "f": o, "F": slice(o + 1, o + 3),
         "wrench": slice(o + 3, o + 5), "ee": slice(o + 5, o + 7),
         "desired": slice(o + 7, o + 9), "theta_d": slice(o + 9, o + 9 + n),
         "dtheta_d": slice(o + 9 + n, o + 9 + 2 * n)}
    o += 9 + 2 * n
    L.update({"energy": o, "power": slice(o + 1, o + 4), "Z": slice(o + 4, o + 6),
              "airborne": slice(o + 6, o + 8)})
    if n == 3:
        L["phi"] = o + 8
    L["size"] = o + 8 + (n == 3)
    return L


#: Names of the state entries of the paper's arm, in order.
STATE_NAMES = state_names(2)
#: Layout of the flat sample row of the paper's arm (42 floats, :func:`forward_row_layout`).
ROW = {k: v for k, v in forward_row_layout(2).items() if k != "size"}


class ControllerFault(Exception):
    """The controller failed or returned something other than two finite torques at time t
    [s]; ``what`` says how (internal signal of the integration loop; :func:`run_forward`
    turns it into the status ``controller_error``)."""

    def __init__(self, t: float, what: str):
        super().__init__(f"the controller failed at t = {t:.9g} s: {what}")
        self.t, self.what = t, what


def _plan(controller) -> tuple:
    """How the right-hand side asks ``controller``: (the controller, the built-ins' float path
    (its ``torque_list``: the torques as floats, no array made or checked) or None, whether it
    reads the desired joint accelerations (its ``reads_desired_accelerations``, True without
    the attribute; else they are computed on its first read of them,
    :class:`pinmm.control.ControlState`))."""
    fast = (controller.torque_list if isinstance(controller, Controller)
            and type(controller).__call__ is Controller.__call__ else None)
    return controller, fast, bool(getattr(controller, "reads_desired_accelerations", True))


def _torques(t: float, value, n: int = 2, floats: bool = False) -> tuple:
    """[tau_1 .. tau_n] floats from a controller's return value, or ControllerFault; with
    ``floats`` the value is a sequence of floats (the built-ins' float path), taken as it is
    when it has n finite entries."""
    out = value if floats and len(value) == n else (
        value.tolist() if type(value) is np.ndarray and value.shape == (n,)
        and value.dtype == np.float64 else None)
    if out is not None:
        total = sum(out)  # finite only when each is (an overflow goes the careful way)
        if total - total == 0.0:
            return out
    what = _torques_named(n)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ControllerFault(t, f"it returned {value!r}, not {what}") from None
    if arr.shape != (n,):
        raise ControllerFault(t, f"it returned {value!r} (shape {arr.shape}), not {what}")
    out = arr.tolist()
    if not all(math.isfinite(ti) for ti in out):
        raise ControllerFault(t, f"it returned non-finite torques "
                                 f"({', '.join(repr(ti) for ti in out)}) [N m]")
    return out


class ForwardProblem(Formulation):
    """The right-hand side of the arm under a controller, for one model, task, controller and
    option set.

    Args:
        model: a :class:`pinmm.MobileManipulator` (its force elements push on the system).
        task: the end-effector task (``desired(t)`` -> position [m], velocity [m/s],
            acceleration [m/s^2] in {S}); a :class:`StraightLine` (v_f None means
            params.v_f).
        controller: a callable ``controller(t, state) -> (tau1, tau2)`` [N m]
            (:mod:`pinmm.control`).
        interaction: couple the arm's reactions into the vehicle (True) or not.
        elbow: +1 (theta2 > 0) or -1, the branch of theta_d.
        torque_limits: (tau1_max, tau2_max) [N m] (> 0) or None.
        forces: a :class:`pinmm.system.forces.ForceSet` instead of ``model.forces``.
        contact: "unilateral" (the default, as in ``simulate``: the wheels may leave the road,
            :mod:`pinmm.system.contact`) or "bilateral".
        locate_switches: with torque limits, watch |tau_commanded,i| = tau_max,i as events
            (the driver locates each switch and restarts there).

    Attributes:
        nfev: right-hand-side evaluations by the integrator (not the output sampling).
    """

    #: Size of the state without the airborne wheels' heights for the paper's arm (8
    #: mechanical, 3 works; 2 (2 + n) + 3 for n arm joints, set per problem).
    n_base = 11
    #: The formulation's own exception that stops a run.
    faults = (ControllerFault,)
    _vehicle_slots = (0, 1, 4, 5)

    def __init__(self, model: MobileManipulator, task, controller, interaction: bool = True,
                 elbow: int = 1, torque_limits=None, forces=None, contact: str = "unilateral",
                 locate_switches: bool = False):
        if isinstance(task, StraightLine) and isinstance(model, MobileManipulator):
            task = task.resolved(model.params)
        if isinstance(model, MobileManipulator):
            n = model.nv - 3
            self.n_base = 2 * (2 + n) + 3
            self._vehicle_slots = (0, 1, 2 + n, 3 + n)
        super().__init__(model, task, interaction, elbow, forces, contact,
                         data=model.model.createData() if isinstance(model, MobileManipulator)
                         else None)
        if not isinstance(locate_switches, (bool, np.bool_)):
            raise InputError(f"locate_switches = {locate_switches!r} is invalid: must be True "
                             "or False")
        n = self.n
        self.controller = check_controller(controller)
        self._plan = _plan(self.controller)  # made again if the controller is replaced
        check_joints = getattr(self.controller, "check_joints", None)
        if isinstance(self.controller, Controller) and callable(check_joints):
            check_joints(n)  # the built-ins' gains: one value or n
        self.torque_limits = check_torque_limits(torque_limits, n)
        self._lim = None if self.torque_limits is None else tuple(self.torque_limits.tolist())
        self.locate_switches = bool(locate_switches) and self._lim is not None
        self._pf = self.forces.vehicle_point_forces(include_weight=False)
        self._counts = (True,) * len(self._pf)  # every one's power is external work
        self._point_forces = self.contact.point_force_sum(self._pf, self._counts)
        #: names of the state entries; the layout of the sample rows (:func:`forward_row_layout`)
        self.state_names = state_names(n)
        self.row_layout = forward_row_layout(n)
        k = 3 + n
        kin = 2 * k
        tg = kin + 5 * n
        #: slices of the evaluation buffer: q, qd, theta_d, dtheta_d, ddtheta_d0, its
        #: Jacobian, the target, Q, e_f
        self._buf = (slice(0, k), slice(k, 2 * k), slice(kin, kin + n),
                     slice(kin + n, kin + 2 * n), slice(kin + 2 * n, kin + 3 * n),
                     slice(kin + 3 * n, tg), tg, slice(tg + 6, tg + 6 + k),
                     slice(tg + 6 + k, tg + 6 + 2 * k))
        self._tail = (0.0,) * n + (1.0, 0.0)  # Q's arm entries, e_f's x, y entries
        self._zeros_n = (0.0,) * n
        self._unfilled = (math.nan,) * (3 * n)  # the desired accelerations before a read
        self._unclipped = (False,) * n  # the saturation flags without limits

    # -- kinematics ---------------------------------------------------------------------
    def desired_joints(self, t: float, y: float, psi: float, dy: float, dpsi: float,
                       near=None):
        """The desired joint motion at the measured vehicle state (y [m], psi [rad], dy [m/s],
        dpsi [rad/s]) at time t [s]: (theta_d [rad], dtheta_d [rad/s], ddtheta_d0 [rad/s^2],
        ddtheta_d_jacobian (n, 2)), each as numpy arrays (see
        :class:`pinmm.control.ControlState`); ``near``: None or the measured joint angles
        (n) [rad], which a URDF arm's theta_d is brought within pi of. Raises ReachError /
        SingularityError when the target is out of reach from that pose."""
        n = self.n
        k = self._desired(float(t), float(y), float(psi), float(dy), float(dpsi),
                          self.line_target(float(t)), near)
        return (np.array(k[0:n]), np.array(k[n:2 * n]), np.array(k[2 * n:3 * n]),
                np.array(k[3 * n:]).reshape(n, 2))

    def _desired(self, t, y, psi, dy, dpsi, target, near=None) -> tuple:
        """The float kernel of :meth:`desired_joints`: theta_d (n), dtheta_d (n), ddtheta_d0
        (n), then the rows of its Jacobian -H = -G J_v (2 each), one flat tuple."""
        theta, _, _, thd, G, J, e = self.arm_motion(t, y, psi, dy, dpsi, target, near)
        return (*theta, *thd, *self._k.desired_motion(G, J, e))

    def _desired_accelerations(self, q, dy, dpsi, thd, G, J, target) -> tuple:
        """The entries of :meth:`_desired` after theta_d, dtheta_d (ddtheta_d0 (n floats), the
        rows of its Jacobian) from the desired arm pose q with the vehicle rates dy, dpsi,
        the arm rates thd and G, J of ``arm_motion(..., accelerations=False)``, for the line
        target ``target`` (what :meth:`_desired` computes, later)."""
        return self._k.desired_motion(G, J, self.task_acceleration(q, dy, dpsi, thd,
                                                                   target)[1])

    def initial_state(self, y0=None) -> np.ndarray:
        """s0 (2 (2 + n) + 3,) from the vehicle's y0 = (y, psi, dy, dpsi) [m, rad, m/s, rad/s]
        (zeros by default): the arm on the line at t = 0 with rates consistent with the line
        velocity (J qd = v_des), the work integrals zero."""
        y0 = np.zeros(4) if y0 is None else as_vector(y0, "y0", 4)
        try:
            th, thd, _, _ = self.desired_joints(0.0, *y0.tolist())
        except ReachError as exc:
            raise type(exc)(f"the task is unreachable at the start: {exc}") from None
        return np.array([y0[0], y0[1], *th, y0[2], y0[3], *thd, 0.0, 0.0, 0.0])

    # -- dynamics -----------------------------------------------------------------------
    def coupled_accelerations(self, q, qd, Q, tau):
        """(qdd (3 + n,), f [N]) of M qdd + h = Q + f e_f + S^T tau with xdd = 0, by ABA and
        the column M^-1 e_f of ``pin.computeMinverse`` (see the module docstring), at the
        state q (3 + n,) [m, rad], qd [m/s, rad/s]; ``Q`` the force elements' generalized
        force (3 + n,) [N, N, N m, ...] (weight compensation excluded), ``tau`` (n) [N m]."""
        k = 3 + self.n
        q, qd = as_vector(q, "q", k), as_vector(qd, "qd", k)
        *a, f = self._coupled(q, qd, as_vector(Q, "Q", k).tolist(),
                              [float(x) for x in tau], self._b * math.sin(float(q[2])))
        return np.array([0.0, *a]), f

    def _coupled(self, q, qd, Q, tau, bs):
        """The float kernel of :meth:`coupled_accelerations`: (ydd, psidd, theta_1dd ..
        theta_ndd, f); ``Q`` a sequence of floats, ``tau`` n floats, ``bs`` = b sin(psi)."""
        m, d = self._m, self._d
        k = self._k
        a = pin.aba(m, d, q, qd, np.array(k.generalized_input(Q, self._weight, tau)),
                    _LOCAL).tolist()  # the default convention given: the overload found first
        # M^-1 (upper triangle valid): the column M^-1 e_f keeps xdd = 0
        return k.traction_elimination(a, pin.computeMinverse(m, d, q)[:3].tolist(), bs)

    def direct_accelerations(self, t: float, q, qd, tau):
        """(qdd (3 + n,), f [N]) by a direct solve of the square system [M[:, 1:], -e_f]
        [ydd, psidd, theta_dd, f] = Q + S^T tau - h at time t [s] and state q (3 + n,)
        [m, rad], qd [m/s, rad/s] with the torques tau (n) [N m], built from the model's
        public methods (the independent check of :meth:`coupled_accelerations`)."""
        mm = self.mm
        k = 3 + self.n
        q, qd = as_vector(q, "q", k), as_vector(qd, "qd", k)
        M = mm.mass_matrix(q)
        h = mm.bias_forces(q, qd)
        Q = self.forces.generalized_force(t, q, qd, include_weight=False)
        A = np.zeros((k, k))
        A[:, :k - 1] = M[:, 1:]
        A[:, k - 1] = -self.forces.traction.direction(float(q[2]))
        r = Q - h
        r[3:] += np.asarray(tau, dtype=float)
        z = np.linalg.solve(A, r)
        return np.concatenate([[0.0], z[:k - 1]]), float(z[k - 1])

    def _clip(self, c: tuple):
        """(applied torques, saturated flags): the commanded torques c (n) clipped to the
        limits."""
        lim = self._lim
        if lim is None:
            return c, self._unclipped
        tau, sat = [], []
        for ci, L in zip(c, lim):
            s = abs(ci) > L
            tau.append(math.copysign(L, ci) if s else ci)
            sat.append(s)
        return tuple(tau), tuple(sat)

    def evaluate(self, t: float, s, full: bool = False, mode: Mode = IN_CONTACT):
        """ds/dt at (t [s], s) in ``mode``; with ``full`` also a dict of every output at that
        instant (keys and layout: :attr:`row_layout`, arrays for the vector entries;
        ``full="row"`` gives the flat tuple instead). Raises ReachError / SingularityError
        (theta_d out of reach from the measured pose) or :class:`ControllerFault`."""
        if not full:
            self.nfev += 1
        p = self.p
        n = self.n
        vals = s.tolist()[:4 + 2 * n] if type(s) is np.ndarray else [float(v) for v in
                                                                      s[:4 + 2 * n]]
        y, psi = vals[0], vals[1]
        th = vals[2:2 + n]
        dy, dpsi = vals[2 + n], vals[3 + n]
        dth = vals[4 + n:]
        v = p.v
        t = float(t)
        x = v * t
        target = self.line_target(t)
        near = None if self.paper_arm else th
        if self._plan[0] is not self.controller:
            self._plan = _plan(self.controller)
        ctrl, fast, reads = self._plan
        if reads:
            kin, fill = self._desired(t, y, psi, dy, dpsi, target, near), None
        else:  # computed on the controller's first read of them
            theta_d, q_d, dtheta_d, G, J = self.arm_motion(t, y, psi, dy, dpsi, target, near,
                                                           False)
            kin = (*theta_d, *dtheta_d) + self._unfilled

            def fill():
                return self._desired_accelerations(q_d, dy, dpsi, dtheta_d, G, J, target)
        # vertical point forces on the vehicle (suspension, the user's), summed as scalars
        cp, sp = math.cos(psi), math.sin(psi)
        contact = self.contact
        airborne = mode.airborne
        Fv, Mv, P_ext, Fp, dZ = self._point_forces(airborne, t, s, self.n_base, x, y, psi, v,
                                                   dy, dpsi, cp)
        bs = self._b * sp
        # the measured state, the desired motion, the line target, Q and e_f in one buffer
        floats = (x, y, psi, *th, v, dy, dpsi, *dth, *kin, *target, 0.0, Fv, Mv * cp,
                  *self._tail, bs, *self._zeros_n)
        buf = np.array(floats)
        sq, sqd, _, _, _, _, _, sQ, _ = at = self._buf
        if self._gf:
            q, qd, Q = buf[sq], buf[sqd], buf[sQ]
            for el in self._gf:  # the user's general elements
                Qg = call_force(el, t, q, qd)
                Q += Qg
                P_ext += float(np.dot(Qg, qd))
            floats = tuple(buf.tolist())  # the controller's floats with Q updated
        base_acc = None if self.interaction else np.array(vehicle_alone_accelerations(
            p, floats[sQ]))
        state = ControlState.of_buffer(t, buf, floats, at, self.interaction, base_acc, self.mm,
                                       fill)
        q, qd = state.q, state.qd
        try:
            out = ctrl(t, state) if fast is None else fast(t, state)
        except (ControllerFault, KeyboardInterrupt):
            raise
        except Exception as exc:  # noqa: BLE001 - a user's controller failing stops the run
            raise ControllerFault(t, f"it raised {type(exc).__name__}: {exc}") from exc
        c = _torques(t, out, n, fast is not None)
        tau, sat = self._clip(c)
        m, d = self._m, self._d
        if self.interaction:
            *a, f = self._coupled(q, qd, floats[sQ], tau, bs)
            P_f = self._traction.power(psi, v, dpsi, f)
        else:
            ydd, psidd = float(base_acc[0]), float(base_acc[1])
            Mu = pin.crba(m, d, q, _LOCAL).tolist()  # upper triangle valid
            r = pin.rnea(m, d, q, qd, np.array([0.0, ydd, psidd, *self._zeros_n])).tolist()
            Ql = floats[sQ]
            rhs = tuple(Ql[3 + i] + tau[i] - r[3 + i] for i in range(n))
            a = [ydd, psidd, *solve([row[3:] for row in Mu[3:]], rhs)]
            f = math.nan
            P_f = 0.0
        P_a = self._k.power(tau, dth)
        ds = np.array([dy, dpsi, *dth, *a, P_ext, P_f, P_a, *dZ])
        if not full:
            return ds
        core = (x, y, psi, *th, v, dy, dpsi, *dth, 0.0, *a, *tau, *c,
                *(float(si) for si in sat), f, Fp[0], Fp[1], target[0], target[1]) + \
            kin[0:2 * n] + (P_ext, P_f, P_a, floats[sQ.start])
        if full == "core":  # the sampling (:meth:`sample`) completes the rows on arrays
            return ds, core
        Z = contact.heights(airborne, t, s, self.n_base, x, y, psi, v, dy, dpsi)
        row = tuple(self._rows(np.array([core]), np.array([Z]),
                               np.array([airborne], dtype=float))[0].tolist())
        if full == "row":
            return ds, row
        return ds, {k: (row[sl] if type(sl) is int else np.array(row[sl]))
                    for k, sl in self.row_layout.items() if k != "size"}

    def sample(self, t: np.ndarray, S: np.ndarray, airborne: np.ndarray):
        """Every output at the samples of a run: the right-hand side's quantities sample by
        sample (the controller is called on each), the rest on arrays.

        Args:
            t: sample times (N,) [s].
            S: states (N, n_base + 2): the entries of the layout, then the heights Z1, Z2 [m]
                of the airborne wheels with damping (nan otherwise).
            airborne: (N, 2) bool, the contact mode of each sample.

        Returns:
            (rows, fault): rows (K, size) in :attr:`row_layout` for the first K samples, and
            the exception (ControllerFault or ReachError) of sample K, or None (K = N).
        """
        n, cores, fault = self.n_base, [], None
        modes = {}  # per contact mode: the state's columns, the Mode
        for ti, si, air in zip(t.tolist(), S, airborne.tolist()):
            air = tuple(air)
            at = modes.get(air)
            if at is None:
                at = modes[air] = (np.array(list(range(n)) + [
                    n + w for w in self.contact.state_wheels(air)]), Mode(air))
            try:
                cores.append(self.evaluate(ti, si[at[0]], "core", at[1])[1])
            except (ControllerFault, ReachError) as exc:
                fault = exc
                break
        K = len(cores)
        k = 3 + self.n
        C = np.array(cores, dtype=float).reshape(K, 3 * k + 3 * self.n + 3 + 2 + 2 * self.n + 4)
        Z = np.empty((K, 2))
        for air, sel, sm in self.mode_groups(S[:K], airborne[:K]):
            Z1, Z2 = self.contact.heights(air, t[sel], sm, n, C[sel, 0], C[sel, 1], C[sel, 2],
                                          self.p.v, C[sel, k + 1], C[sel, k + 2])
            Z[sel, 0], Z[sel, 1] = Z1, Z2
        return self._rows(C, Z, airborne[:K].astype(float)), fault

    def _rows(self, C: np.ndarray, Z: np.ndarray, airborne: np.ndarray) -> np.ndarray:
        """The rows (K, size) of :attr:`row_layout` from the right-hand side's quantities C
        (``evaluate(..., "core")``: q, qd, qdd, tau, tau_commanded, saturated, f, F, the
        target, theta_d, dtheta_d, the powers, Q_x), the wheel heights Z (K, 2) [m] and the
        airborne flags (K, 2) (1.0 / 0.0): the generalized forces M qdd + h by a batched
        RNEA (the traction without interaction, the interaction wrench), the end effector,
        the tool angle (n = 3) and the energy from Pinocchio's kinematics."""
        K = C.shape[0]
        m, d = self._m, self._d
        n, k, L = self.n, 3 + self.n, self.row_layout
        cF = L["F"].stop  # q .. F are the core's first entries
        q, qd, qdd = C[:, 0:k], C[:, k:2 * k], C[:, 2 * k:3 * k]
        gen = self.rnea_samples(q, qd, qdd)
        R = np.empty((K, L["size"]))
        R[:, 0:cF] = C[:, 0:cF]
        if not self.interaction:  # what the x row would need
            R[:, L["f"]] = gen[0] - C[:, -1]
        R[:, L["wrench"].start], R[:, L["wrench"].start + 1], _ = self.base_wrench(
            gen, qdd[:, 1], qdd[:, 2], q[:, 2], qd[:, 2])
        KP = np.empty((K, 2))
        ee = L["ee"]
        for i in range(K):  # the measured pose
            pin.forwardKinematics(m, d, q[i], qd[i])
            R[i, ee] = pin.updateFramePlacement(m, d, self._fee).translation[:2]
            KP[i] = pin.computeKineticEnergy(m, d), pin.computePotentialEnergy(m, d)
            if n == 3:
                R[i, L["phi"]] = self.tool_angle_of_kinematics()
        R[:, L["desired"]] = C[:, cF:cF + 2]
        R[:, L["theta_d"].start:L["dtheta_d"].stop] = C[:, cF + 2:cF + 2 + 2 * n]
        R[:, L["energy"]] = self.energy_of(KP[:, 0], KP[:, 1], q[:, 1])
        R[:, L["power"]] = C[:, cF + 2 + 2 * n:cF + 5 + 2 * n]
        R[:, L["Z"]] = Z
        R[:, L["airborne"]] = airborne
        return R

    def stop_reason(self, exc: Exception, t: float) -> tuple:
        """(status, message, stop time [s]) of an exception that stopped a run near t [s]: a
        ControllerFault is "controller_error" at the fault's own time; the arm's as in the
        base class, at t. Args: exc: the exception; t: the time [s]."""
        if isinstance(exc, ControllerFault):
            return "controller_error", str(exc), exc.t
        return super().stop_reason(exc, t)

    def _fault_time(self, exc: Exception, t: float):
        """The ``stop_time`` recorded for a stop near t [s] (exc: the exception or None): t."""
        return t

    # -- torque-limit switches (the driver's protocol) -----------------------------------
    def initial_mode(self, mode: Mode, s) -> Mode:
        """The mode at t = 0 from its contact part ``mode`` and the state s there: when the
        switches are located, also which torques the limits clip."""
        if not self.locate_switches:
            return mode
        sat = self.saturation_margin(0.0, s, mode) > 0.0
        return Mode(mode.airborne, tuple(bool(b) for b in sat))

    def events(self, mode: Mode) -> list:
        """The event functions watched in ``mode``: the contact's, and with
        ``locate_switches`` per joint the torque limit switching on (tau_max - |tau_commanded|
        falls to 0) or off (the reverse)."""
        out = super().events(mode)
        if self.locate_switches:
            for j, on in enumerate(mode.saturated):
                sign = 1.0 if on else -1.0

                def g(t, s, j=j, sign=sign):
                    return sign * self.saturation_margin(t, s, mode)[j:j + 1]
                out.append(EventFunction((Event("released" if on else "saturated", j + 1),), g))
        return out

    def switch(self, mode: Mode, event, t: float, s):
        """(mode, state) after the switching ``event`` at time t [s] in state s."""
        if event.kind in ("saturated", "released"):
            return mode.with_saturated(event.index - 1, event.kind == "saturated"), s
        return super().switch(mode, event, t, s)

    def saturation_margin(self, t: float, s, mode: Mode = IN_CONTACT) -> np.ndarray:
        """|tau_commanded| - tau_max (n,) [N m] at time t [s] and state s in ``mode``: positive
        where the limit clips the controller's torque (the event function of the switch
        location); -inf without limits."""
        if self._lim is None:
            return np.full(self.n, -np.inf)
        core = self.evaluate(t, s, full="core", mode=mode)[1]
        L = self.row_layout["tau_commanded"]
        return np.abs(np.array(core[L])) - self.torque_limits


@dataclass
class ForwardRun:
    """The sampled outputs of one run under a controller (N samples).

    Attributes:
        t: (N,) [s]. q, qd, qdd: (N, 5) [m, rad and rates] (x prescribed: qdd[:, 0] = 0).
        tau: (N, 2) applied torques (after the limits) [N m]; tau_commanded: (N, 2) the
        controller's [N m]; saturated: (N, 2) bool, True where a limit clipped the torque.
        traction: (N,) rear-axle traction f [N]. suspension_forces: (N, 2) F1, F2 [N] (preload
        excluded); wheel_loads: (N, 2) N1, N2 [N] (preload included). fx, fy: (N,) the force of
        the base on link 1 at {0}, in {0} [N] (the interaction torque is tau1). ee, desired:
        (N, 2) end effector and its target in {S} [m]; theta_d: (N, 2) desired joint angles
        [rad]; error_line: (N, 2) ee - desired along and across the line (across = +90 deg from
        the direction of travel) [m]; ee_error: (N,) its norm [m]. work: (N,) work of the
        external forces + traction + actuators since t = 0 [J]; work_parts: (N, 3) those three
        [J]; energy: (N,) kinetic + link gravity energy (vehicle weight excluded) [J].
        status: "finished", "controller_error", "left workspace", "arm singular",
        "integrator failed" or "incomplete"; message; stop_time: the time [s] of a fault (or
        None); nfev: RHS evaluations; wall_time [s]; controller: its description;
        controller_dict: its ``to_dict()`` (None for a plain callable); torque_limits:
        (tau1_max, tau2_max) [N m] or None; interaction, elbow, integrator, rtol, atol, y0;
        switches: the located torque-limit switches, each (t [s], joint 1 or 2,
        "saturated" | "released") (empty unless ``locate_switches``); wheel_heights: (N, 2)
        Z1, Z2 [m] in {S} (the road's while in contact); in_contact: (N, 2) bool;
        contact_events: the located lift-offs and touchdowns, each (t [s], wheel (0 rear,
        1 front), "lift-off" | "touchdown"), a wheel airborne at t = 0 as a lift-off at 0.
        tool_angle: (N,) the tool angle phi [rad] in {S} of the measured pose (an arm of 3
        joints), else None. For n arm joints q, qd, qdd are (N, 3 + n) and tau,
        tau_commanded, saturated, theta_d (N, n).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tau_commanded: np.ndarray
    saturated: np.ndarray
    traction: np.ndarray
    suspension_forces: np.ndarray
    wheel_loads: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    ee: np.ndarray
    desired: np.ndarray
    theta_d: np.ndarray
    error_line: np.ndarray
    ee_error: np.ndarray
    work: np.ndarray
    work_parts: np.ndarray
    energy: np.ndarray
    status: str
    message: str
    stop_time: float | None = None
    nfev: int = 0
    wall_time: float = 0.0
    controller: str = ""
    controller_dict: dict | None = None
    torque_limits: tuple | None = None
    interaction: bool = True
    elbow: int = 1
    integrator: str = "LSODA"
    rtol: float = 1e-9
    atol: float = 1e-12
    y0: np.ndarray = field(default_factory=lambda: np.zeros(4))
    switches: tuple = ()
    wheel_heights: np.ndarray | None = None
    in_contact: np.ndarray | None = None
    contact_events: tuple = ()
    tool_angle: np.ndarray | None = None


def _line_axes(task, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors (N, 2) along the target's direction of travel and across it (+90 deg)."""
    if type(task) is StraightLine:
        c, s = task.direction
        u = np.tile([c, s], (t.size, 1))
    else:
        u = np.array([task.desired(float(ti))[1] for ti in t], dtype=float).reshape(-1, 2)
        n = np.linalg.norm(u, axis=1)
        still = n == 0.0
        u[still] = (1.0, 0.0)  # a target at rest: the world axes
        u /= np.where(still, 1.0, n)[:, None]
    return u, np.column_stack([-u[:, 1], u[:, 0]])


def start_run(model: MobileManipulator, task, controller, interaction: bool = True,
              elbow: int = 1, torque_limits=None, y0=None, contact: str = "unilateral",
              locate_switches: bool = False):
    """(problem, initial state (11,), y0 (4,)) of a run under ``controller``: the arm on the
    line at t = 0 with consistent rates, the controller's first answer checked.

    Args: model, task, controller, interaction, elbow, torque_limits, contact,
    locate_switches: as for :class:`ForwardProblem`; y0: the vehicle's initial (y [m],
    psi [rad], dy [m/s], dpsi [rad/s]) (zeros by default).

    Raises:
        InputError: a controller that fails or returns other than two finite torques at t = 0.
    """
    prob = ForwardProblem(model, task, controller, interaction, elbow, torque_limits,
                          contact=contact, locate_switches=locate_switches)
    y0 = np.zeros(4) if y0 is None else as_vector(y0, "y0", 4)
    s0 = prob.initial_state(y0)
    try:
        prob.evaluate(0.0, s0, full=True)
    except ControllerFault as exc:
        n = prob.n
        raise InputError(f"{exc} (the controller must return {_torques_named(n, 'finite ')})"
                         ) from None
    return prob, s0, y0


def assemble_run(prob: ForwardProblem, grid, traj, wall: float, integrator: str,
                 rtol: float, atol: float, y0) -> ForwardRun:
    """The :class:`ForwardRun` of an integrated trajectory: every output evaluated at each
    sample.

    Args:
        prob: the ForwardProblem; grid: the sampling times [s] asked for; traj: the
            :class:`pinmm.integrate.Trajectory` (sample times [s], states (11 entries, then the
            airborne wheels' heights Z1, Z2 [m] or nan), airborne flags, how it ended, the
            located switches); wall: the integration's wall time [s]; integrator, rtol, atol,
            y0: the options, recorded.
    """
    controller = prob.controller
    contact = prob.contact
    status, message, stop_time = traj.status, traj.message, traj.stop_time
    R, fault = prob.sample(traj.t, traj.S, traj.airborne)
    N = R.shape[0]
    if fault is not None:
        status, message, stop_time = prob.stop_reason(fault, float(traj.t[N]))
    t = traj.t[:N]
    S = traj.S[:N, :prob.n_base]
    L = prob.row_layout
    ee, des = R[:, L["ee"]], R[:, L["desired"]]
    u, n = _line_axes(prob.task, t)
    diff = ee - des
    err_line = np.column_stack([np.sum(diff * u, axis=1), np.sum(diff * n, axis=1)])
    Fs = R[:, L["F"]]
    airborne = R[:, L["airborne"]] != 0.0
    loads = np.column_stack(contact.loads(airborne.T, Fs.T))
    work_parts = S[:, prob.n_base - 3:prob.n_base]
    if status == "finished" and N and grid[-1] - t[-1] > 1e-9 * max(1.0, grid[-1]):
        status, message = "incomplete", f"stopped at t = {t[-1]:.6g} s"
    elif status == "finished":
        message = f"reached t_end = {grid[-1]:g} s" + (f"; {message}" if message else "")
    to_dict = getattr(controller, "to_dict", None)
    return ForwardRun(
        t=t, q=R[:, L["q"]], qd=R[:, L["qd"]], qdd=R[:, L["qdd"]], tau=R[:, L["tau"]],
        tau_commanded=R[:, L["tau_commanded"]], saturated=R[:, L["saturated"]] != 0.0,
        traction=R[:, L["f"]], suspension_forces=Fs,
        wheel_loads=loads, fx=R[:, L["wrench"].start], fy=R[:, L["wrench"].start + 1], ee=ee,
        desired=des, theta_d=R[:, L["theta_d"]], error_line=err_line,
        ee_error=np.linalg.norm(diff, axis=1), work=work_parts.sum(axis=1),
        work_parts=work_parts, energy=R[:, L["energy"]],
        status=status, message=message, stop_time=stop_time, nfev=prob.nfev, wall_time=wall,
        controller=describe_controller(controller),
        controller_dict=to_dict() if callable(to_dict) else None,
        torque_limits=None if prob.torque_limits is None else tuple(prob.torque_limits.tolist()),
        interaction=prob.interaction, elbow=prob.elbow, integrator=integrator, rtol=rtol,
        atol=atol, y0=y0, switches=tuple(sw for sw in traj.switches if sw[0] <= t[-1] + 1e-12)
        if N else (), wheel_heights=R[:, L["Z"]], in_contact=~airborne,
        contact_events=tuple(traj.events),
        tool_angle=R[:, L["phi"]] if "phi" in L else None)


def result_fields(run: ForwardRun) -> dict:
    """The keyword arguments of :class:`pinmm.SimulationResult` that ``run`` provides, under
    the result's field names (t, q, qd, qdd, tau1, tau2, traction, fx, fy,
    suspension_forces, wheel_loads, ee, desired, ee_error, work, energy, status, message,
    stop_time, nfev, wall_time, interaction, elbow, integrator, rtol, atol, y0). The caller
    adds the inputs it owns (params, task, method, dt, t_end, road, deflection, ...) and
    the controller's fields (``run.controller``, ``run.tau_commanded``, ``run.saturated``,
    ``run.error_line``, ``run.theta_d``, ``run.torque_limits``)."""
    return {"t": run.t, "q": run.q, "qd": run.qd, "qdd": run.qdd, "tau1": run.tau[:, 0],
            "tau2": run.tau[:, 1], "traction": run.traction, "fx": run.fx, "fy": run.fy,
            "suspension_forces": run.suspension_forces, "wheel_loads": run.wheel_loads,
            "ee": run.ee, "desired": run.desired, "ee_error": run.ee_error, "work": run.work,
            "energy": run.energy, "status": run.status, "message": run.message,
            "stop_time": run.stop_time, "nfev": run.nfev, "wall_time": run.wall_time,
            "interaction": run.interaction, "elbow": run.elbow, "integrator": run.integrator,
            "rtol": run.rtol, "atol": run.atol, "y0": run.y0}
