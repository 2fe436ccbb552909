"""The servo formulation vectorised over runs (the batched twin of
:class:`pinmm.formulations.servo.ServoProblem`, same equations, same state layout).

Per evaluation, for the m runs given:

* inverse kinematics of the line target (the formula of :mod:`pinmm.kinematics`, in numpy);
* the end-effector position, Jacobian J (2, 5) in {S} and dJ/dt qd from the planar chain whose
  joint placements (arm base (c, e) in {B}, joint 2, end-effector frame) and link centres of
  mass are read from the Pinocchio model built from the URDF (:class:`ChainGeometry`; tested
  against ``pin.computeFrameJacobian`` and ``pin.getFrameClassicalAcceleration``);
* the mass matrix of that chain (:meth:`ChainGeometry.mass_rows`: the bodies' CoM Jacobians
  and central inertias, tested against ``pin.crba``; its CoM kinematics give the kinetic
  energy too) and, with dynamic interaction, b = h - Q from Pinocchio's batched RNEA
  (``pin.rneaInParallel`` on a ``pin.ModelPool``, at qdd = 0, minus the suspension and the
  weight compensation); then the servo formulation's own kernels
  (:mod:`pinmm.formulations.kernels` on arrays: ``schur_complement``, ``schur_determinant``,
  ``servo_solve``), so that the Schur complement, the traction elimination, the arm
  accelerations, the traction f and the torques are the formulas of
  :class:`pinmm.formulations.servo.ServoProblem`, written once; without interaction the
  vehicle alone (:func:`pinmm.formulations.vehicle.vehicle_alone_accelerations`) and
  ``arm_accelerations``; at the samples, M qdd + h by RNEA, the base wrench and the energy
  by the formulation's own methods (:meth:`Formulation.base_wrench`,
  :meth:`Formulation.energy_of`; the kinetic energy 1/2 qd^T M qd of the chain's mass rows);
* the suspension (harmonic road or ISO 8608 road per run, small-angle or exact deflection).

A run is flagged (it must leave the batch) when its target leaves the reach, a wheel load falls
to <= 0, the servo margin det S / det S(0) falls to the impasse threshold, the Schur complement
becomes numerically singular, or anything is not finite.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..formulations.base import Formulation
from ..formulations.kernels import kernels_for
from ..formulations.servo import SINGULAR_RCOND, schur_determinant
from ..formulations.vehicle import vehicle_alone_accelerations
from ..kinematics import (ARRAYS, arm_base, elbow_angles, reach_squares,
                          target_in_arm_frame)
from ..road import HarmonicRoad, ISO8608Road
from ..road.iso8608 import serial_product
from ..system.forces import spring_force
from ..system.model import MobileManipulator

__all__ = ["ChainGeometry", "BatchServo", "Unsupported", "road_kind"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The contact mode of a batched run: both wheels on the road (a lift-off leaves the batch).
_ON_ROAD = (False, False)


class Unsupported(Exception):
    """The batch cannot take this model or option (the job goes through pinmm.simulate)."""


def road_kind(road) -> str | None:
    """"harmonic", "iso8608" or None (a road the batch does not vectorise)."""
    if type(road) is HarmonicRoad:
        return "harmonic"
    if type(road) is ISO8608Road:
        return "iso8608"
    return None


def _columns(arrays) -> np.ndarray:
    """(m, n): the n arrays (m,) as columns (np.column_stack's values, a transposed view)."""
    return np.array(arrays).T


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the arrays a and b have one shape and equal entries (np.array_equal, faster on
    the small arrays of one evaluation)."""
    return a.shape == b.shape and bool((a == b).all())


def _turn(P, O) -> tuple:
    """k x (P - O) in {S}: the velocity [m/rad] of the point P per unit rate of a rotation
    about Z through O (P, O: (X, Y) pairs of floats or arrays)."""
    return -(P[1] - O[1]), P[0] - O[0]


class ChainGeometry:
    """The planar arm chain of a Pinocchio model: joint 1 at ``base`` (c, e) [m] in {B}, joint 2
    at ``l1`` [m] along link 1, the end effector at ``l2`` [m] along link 2, the link centres of
    mass at ``com1``, ``com2`` [m] along their links, masses ``m1``, ``m2``, ``m_B`` [kg],
    central inertias about Z ``I_G``, ``I1``, ``I2`` [kg m^2] and the gravity ``g`` [m/s^2]
    (along -Y), all read from ``mm.model`` (the URDF's geometry and inertias).

    Raises :class:`Unsupported` when the chain is not the planar one pinmm generates (joint
    placements with rotations or off-axis offsets)."""

    def __init__(self, mm: MobileManipulator):
        m = mm.model
        j1, j2 = mm.joint_id("theta1"), mm.joint_id("theta2")
        root = mm.joint_id("root")
        fee = mm.frame_id("end_effector")
        if m.nq != 5 or m.nv != 5 or m.parents[j1] != root or m.parents[j2] != j1 \
                or m.frames[fee].parentJoint != j2:
            raise Unsupported("the batch needs the chain root -> theta1 -> theta2 -> end effector")
        P1, P2, Pe = m.jointPlacements[j1], m.jointPlacements[j2], m.frames[fee].placement
        for name, pl in (("joint 1", P1), ("joint 2", P2), ("end effector", Pe)):
            if not np.allclose(pl.rotation, np.eye(3), rtol=0, atol=1e-15):
                raise Unsupported(f"the {name} placement is rotated")
        if abs(P2.translation[1]) > 1e-15 or abs(Pe.translation[1]) > 1e-15 \
                or np.any(np.abs([P1.translation[2], P2.translation[2], Pe.translation[2]]) > 0):
            raise Unsupported("the arm links are not along their x axes in the plane")
        I0, I1, I2 = m.inertias[root], m.inertias[j1], m.inertias[j2]
        if np.any(np.abs(I0.lever) > 0) or abs(I1.lever[1]) > 0 or abs(I2.lever[1]) > 0:
            raise Unsupported("centres of mass off the link axes")
        gv = np.asarray(m.gravity.linear)
        if gv[0] != 0.0 or gv[2] != 0.0:
            raise Unsupported("gravity not along -Y")
        self.base = (float(P1.translation[0]), float(P1.translation[1]))
        self.l1 = float(P2.translation[0])
        self.l2 = float(Pe.translation[0])
        self.com1, self.com2 = float(I1.lever[0]), float(I2.lever[0])
        self.m_B, self.m1, self.m2 = float(I0.mass), float(I1.mass), float(I2.mass)
        self.I_G = float(I0.inertia[2, 2])
        self.I1, self.I2 = float(I1.inertia[2, 2]), float(I2.inertia[2, 2])
        self.g = float(-gv[1])

    def points(self, x, y, psi, th1, th2):
        """Joint 1 (p0), joint 2 (p2) and end effector (ee) in {S} [m], each (X, Y) arrays,
        and the absolute angles (psi + theta1, psi + theta1 + theta2) [rad]."""
        c, e = self.base
        p0 = arm_base(np.cos(psi), np.sin(psi), c, e, x, y)
        a1 = psi + th1
        a2 = a1 + th2
        c1, s1, c2, s2 = np.cos(a1), np.sin(a1), np.cos(a2), np.sin(a2)
        p2 = (p0[0] + self.l1 * c1, p0[1] + self.l1 * s1)
        ee = (p2[0] + self.l2 * c2, p2[1] + self.l2 * s2)
        return p0, p2, ee, (c1, s1, c2, s2)

    @staticmethod
    def jacobian_columns(x, y, p0, p2, ee) -> tuple:
        """(J02, J12, J03, J13, J04, J14): the psi, theta1 and theta2 columns of the end
        effector's Jacobian in {S} [m/rad] from the CoM (x, y) and the points p0, p2, ee of
        :meth:`points` (the x and y columns are the unit vectors)."""
        return (*_turn(ee, (x, y)), *_turn(ee, p0), *_turn(ee, p2))

    def link_centres(self, x, y, p0, p2, angles) -> tuple:
        """Per link (1, 2): its centre of mass (X, Y) in {S} [m] and the psi, theta1 (and,
        for link 2, theta2) columns of its velocity Jacobian [m/rad], each an (X, Y) pair
        (the x and y columns are the unit vectors), from the CoM (x, y), the points p0, p2
        and the angles of :meth:`points`."""
        ca1, sa1, ca2, sa2 = angles
        c1 = (p0[0] + self.com1 * ca1, p0[1] + self.com1 * sa1)
        c2 = (p2[0] + self.com2 * ca2, p2[1] + self.com2 * sa2)
        return ((c1, (_turn(c1, (x, y)), _turn(c1, p0))),
                (c2, (_turn(c2, (x, y)), _turn(c2, p0), _turn(c2, p2))))

    def mass_rows(self, links) -> tuple:
        """The mass matrix M (5 x 5) [kg, kg m, kg m^2] as rows of entries (m,), the form
        :mod:`pinmm.formulations.kernels` reads, from the links of :meth:`link_centres` at m
        configurations: M = sum over the bodies of m J_c^T J_c + I J_w^T J_w, J_c the velocity
        Jacobian of the body's centre of mass in {S} (the vehicle's: the root's, [I 0]), J_w
        that of its angular rate ([0, 0, 1, 0, 0], [0, 0, 1, 1, 0], [0, 0, 1, 1, 1]) and I
        its central inertia about Z (tested against ``pin.crba``)."""
        (_, J1), (c2, J2) = links  # link 1 does not move with theta2 (two columns)
        m1, m2 = self.m1, self.m2
        shape = np.shape(c2[0])
        total, zero = np.full(shape, self.m_B + m1 + m2), np.zeros(shape)

        def moment(axis: int, k: int):  # sum of m times the CoM columns' component
            return m2 * J2[k][axis] if k == 2 else m1 * J1[k][axis] + m2 * J2[k][axis]

        def dot(a, b):
            return a[0] * b[0] + a[1] * b[1]

        # rows psi, theta1, theta2: the central inertias of the bodies that turn with both
        # coordinates (the vehicle with psi; link 1 with psi, theta1; link 2 with all three)
        # and the products of the CoM columns
        I12 = self.I1 + self.I2
        inertia = ((self.I_G + I12, I12, self.I2), (I12, I12, self.I2),
                   (self.I2, self.I2, self.I2))
        rot = [[None] * 3 for _ in range(3)]
        for k in range(3):
            for j in range(k, 3):
                value = inertia[k][j] + m2 * dot(J2[k], J2[j]) if j == 2 else \
                    inertia[k][j] + m1 * dot(J1[k], J1[j]) + m2 * dot(J2[k], J2[j])
                rot[k][j] = rot[j][k] = value
        mx, my = [moment(0, k) for k in range(3)], [moment(1, k) for k in range(3)]
        return ((total, zero, *mx), (zero, total, *my),
                *((mx[k], my[k], *rot[k]) for k in range(3)))

    @staticmethod
    def bias_from_points(x, y, p0, p2, ee, w0, w1, w2) -> tuple:
        """(ax, ay) [m/s^2]: dJ/dt qd in {S} from the points of :meth:`points` and the
        absolute angular rates w0 = dpsi, w1 = w0 + dtheta1, w2 = w1 + dtheta2 [rad/s]."""
        ax = -(w0 * w0 * (p0[0] - x) + w1 * w1 * (p2[0] - p0[0]) + w2 * w2 * (ee[0] - p2[0]))
        ay = -(w0 * w0 * (p0[1] - y) + w1 * w1 * (p2[1] - p0[1]) + w2 * w2 * (ee[1] - p2[1]))
        return ax, ay

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J (m, 2, 5) of the end effector in {S} for configurations q (m, 5) [m/m, m/rad]."""
        x, y, psi, th1, th2 = q.T
        p0, p2, ee, _ = self.points(x, y, psi, th1, th2)
        J = np.zeros((q.shape[0], 2, 5))
        J[:, 0, 0] = 1.0
        J[:, 1, 1] = 1.0
        J[:, 0, 2], J[:, 1, 2], J[:, 0, 3], J[:, 1, 3], J[:, 0, 4], J[:, 1, 4] = \
            self.jacobian_columns(x, y, p0, p2, ee)
        return J

    def bias_acceleration(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """dJ/dt qd (m, 2) [m/s^2] in {S}: the end effector's classical acceleration for qdd =
        0 (q, qd (m, 5))."""
        x, y, psi, th1, th2 = q.T
        p0, p2, ee, _ = self.points(x, y, psi, th1, th2)
        w0 = qd[:, 2]
        w1 = w0 + qd[:, 3]
        return np.column_stack(self.bias_from_points(x, y, p0, p2, ee, w0, w1, w1 + qd[:, 4]))


def _rnea(pool, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Pinocchio's RNEA for the columns of q, v, a (5, m) on one thread: (5, m)."""
    return np.reshape(pin.rneaInParallel(1, pool, q, v, a), (5, q.shape[1]))


class _IsoRoads:
    """ISO 8608 roads of the runs (same band and harmonic count, each its own phases),
    height and slope evaluated for all runs at once: sum_k A_k cos(2 pi n_k X_r + phi_rk) by
    the factorisation exp(i 2 pi n_k X) = exp(i 2 pi (n_0 + dn B a) X) exp(i 2 pi dn b X),
    k = a B + b (as :mod:`pinmm.road.iso8608` does per road)."""

    def __init__(self, roads):
        r0 = roads[0]
        for r in roads:
            if (r.n_min, r.n_max, r.n_harmonics) != (r0.n_min, r0.n_max, r0.n_harmonics):
                raise Unsupported("ISO 8608 roads of one batch must share band and harmonics")
        n = np.asarray(r0.frequencies, dtype=float)
        N = n.size
        B = math.isqrt(N - 1) + 1
        Na = -(-N // B)
        w = 2.0 * np.pi * n
        C = np.array([np.asarray(r.amplitudes) * np.exp(1j * np.asarray(r.phases))
                      for r in roads])  # (R, N)

        def blocks(coef):  # (R, N) -> (R, B, Na): k = a B + b at [b, a]
            pad = np.zeros((coef.shape[0], Na * B), dtype=complex)
            pad[:, :N] = coef
            return pad.reshape(-1, Na, B).transpose(0, 2, 1)

        # runs on the same road (equal harmonics) share one set of matrices: road_of[r]
        first: dict = {}
        self.road_of = np.array([first.setdefault(c.tobytes(), len(first)) for c in C])
        C = C[np.unique(self.road_of, return_index=True)[1]]
        Ch, Cs, Cc = blocks(C), blocks(1j * w * C), blocks(-(w * w) * C)
        self.mats = np.ascontiguousarray(np.concatenate([Ch, Cs, Cc], axis=2))  # (D, B, 3 Na)
        self.B, self.Na = B, Na
        self._groups = None
        self.iw = 1j * np.concatenate([2.0 * np.pi * r0.dn * np.arange(B),
                                       2.0 * np.pi * (r0.dn * B * np.arange(Na) + n[0])])

    def height_slope(self, ids: np.ndarray, X: np.ndarray):
        """(U, dU/dX, d^2U/dX^2) (m, 2) [m, m/m, 1/m] at the positions X (m, 2) [m] of the
        runs ``ids``.

        The road depends only on the position: each distinct (road, X) row is evaluated once
        (runs of one speed on one road share it; :meth:`BatchServo.road` keeps the values of
        the last time)."""
        road = self.road_of[ids]
        first, inverse = self._grouping(road, X)
        return tuple(a[inverse] for a in self._sums(road[first], X[first]))

    def _grouping(self, road: np.ndarray, X: np.ndarray):
        """(first, inverse): the rows ``first`` of the distinct (road, X) rows and, per row,
        the index of its group in ``first``. The last grouping is kept and reused while every
        row still equals its group's first row (the runs of one speed on one road stay
        together from step to step); otherwise the rows are sorted again."""
        kept = self._groups
        if kept is not None and _same(kept[0], road):
            first, inverse = kept[1], kept[2]
            if _same(X[first][inverse], X):
                return first, inverse
        order = np.lexsort((X[:, 1], X[:, 0], road))
        rs, Xs = road[order], X[order]
        new = np.ones(road.size, dtype=bool)  # the first of each distinct (road, X) row
        new[1:] = (rs[1:] != rs[:-1]) | (Xs[1:, 0] != Xs[:-1, 0]) | (Xs[1:, 1] != Xs[:-1, 1])
        inverse = np.empty(road.size, dtype=np.intp)
        inverse[order] = np.cumsum(new) - 1
        first = order[new]
        self._groups = (road.copy(), first, inverse)
        return first, inverse

    def _sums(self, roads: np.ndarray, X: np.ndarray):
        """(U, dU/dX, d^2U/dX^2) (m, 2) at the positions X (m, 2) [m] on the roads
        ``roads`` (indices into the distinct roads): one matrix product per distinct road
        (usually one) over all its rows and both wheels, then the three sums over a as one
        batched product with za."""
        m, B, Na = X.shape[0], self.B, self.Na
        e = np.exp(np.multiply.outer(X.reshape(-1), self.iw))  # (2 m, B + Na)
        zb, za = e[:, :B], e[:, B:]
        if self.mats.shape[0] == 1:
            P = serial_product(zb, self.mats[0])  # (2 m, 3 Na)
        else:
            P = np.empty((2 * m, 3 * Na), dtype=complex)
            rows = np.repeat(roads, 2)
            for d in np.unique(rows):
                sel = rows == d
                P[sel] = serial_product(zb[sel], self.mats[d])
        out = np.matmul(P.reshape(2 * m, 3, Na), za[:, :, None])[:, :, 0].real  # (2 m, 3)
        out = out.reshape(m, 2, 3)
        return out[:, :, 0], out[:, :, 1], out[:, :, 2]


class _Sub:
    """Per-run parameter arrays of a subset of the runs."""


class BatchServo:
    """The servo right-hand side for R runs that share the Pinocchio model ``mm`` (the URDF and
    its rigid-body parameters).

    Args:
        mm: the :class:`pinmm.MobileManipulator` of the runs' rigid bodies.
        runs: per run a dict with ``params`` (:class:`pinmm.Params`), ``task`` (a resolved
            :class:`pinmm.StraightLine`), ``elbow`` (+1 / -1), ``road`` (harmonic or ISO 8608).
        interaction: with or without the arm's reaction on the vehicle.
        deflection: "small_angle" or "exact", the deflection law of ``mm``'s suspension (its
            :meth:`SpringDamper.deflection_of` and ``deflection_acceleration`` are used).
        impasse_tol: the servo-margin threshold at which a run leaves the batch.
    """

    def __init__(self, mm: MobileManipulator, runs: list, interaction: bool, deflection: str,
                 impasse_tol: float):
        self.geo = geo = ChainGeometry(mm)
        self._k = kernels_for(2)  # the paper's two joints
        self._ones = (np.ones(0), np.zeros(0))
        self._traction = mm.forces.traction
        # the (rear, front) suspension elements: their body points x_body [m], deflection law
        # and preloads are the rigid-body parameters the runs of a batch share
        self._springs = mm.forces.suspension
        self._xb = tuple(e.x_body for e in self._springs)
        #: the shared rigid-body parameters (m_B, I_G, b, ...) and the weight compensation
        self._params = mm.params
        self._weight = mm.forces.weight.weight
        #: the formulation of the runs' shared rigid bodies: its base wrench and energy
        self._form = Formulation(mm, runs[0]["task"], interaction, contact="bilateral")
        self.interaction = bool(interaction)
        if any(e.deflection != deflection for e in self._springs):
            raise InputError(f"deflection = {deflection!r} is invalid: the batch's suspension "
                             f"uses {self._springs[0].deflection!r}")
        self.impasse_tol = float(impasse_tol)
        self.pool = pin.ModelPool(mm.model, 1)
        R = len(runs)
        self.R = R
        get = lambda f: np.array([f(r) for r in runs], dtype=float)  # noqa: E731
        self.v = get(lambda r: r["params"].v)
        cphi = get(lambda r: r["task"].direction[0])
        sphi = get(lambda r: r["task"].direction[1])
        vf = get(lambda r: r["task"].v_f)
        self.vfc, self.vfs = vf * cphi, vf * sphi
        self.alpha = get(lambda r: r["task"].alpha)
        self.beta = get(lambda r: r["task"].beta)
        self.elbow = get(lambda r: r["elbow"])
        self.k1, self.c1 = get(lambda r: r["params"].k1), get(lambda r: r["params"].c1)
        self.k2, self.c2 = get(lambda r: r["params"].k2), get(lambda r: r["params"].c2)
        kinds = {road_kind(r["road"]) for r in runs}
        if len(kinds) != 1 or None in kinds:
            raise Unsupported("one batch takes one road kind (harmonic or ISO 8608)")
        self.road_kind = kinds.pop()
        if self.road_kind == "harmonic":
            self.kw = get(lambda r: r["road"].wavenumber)
            self.U0 = get(lambda r: r["road"].U0)
            self.ph = get(lambda r: r["road"].phase)
        else:
            self.iso = _IsoRoads([r["road"] for r in runs])
        self.lo2, self.hi2 = reach_squares(geo.l1, geo.l2)
        self.det0 = np.ones(R)
        self._names = ("v", "vfc", "vfs", "alpha", "beta", "elbow", "k1", "c1", "k2", "c2",
                       "det0") + \
            (("kw", "U0", "ph") if self.road_kind == "harmonic" else ())
        self._cache = (None, None)
        #: (runs' parameters, positions [m], road values) of the last road evaluation
        self._road_last = None

    def _unit(self, m: int):
        """(ones (m,), zeros (m,)): the Jacobian's constant entries J00 = J11 = 1, J01 = J10 = 0
        (kept between calls of one size)."""
        if self._ones[0].size != m:
            self._ones = (np.ones(m), np.zeros(m))
        return self._ones

    def _sub(self, ids: np.ndarray) -> _Sub:
        key, sub = self._cache
        if key is not None and _same(key, ids):
            return sub
        sub = _Sub()
        for name in self._names:
            setattr(sub, name, getattr(self, name)[ids])
        self._cache = (ids.copy(), sub)
        return sub

    def set_reference(self, s0: np.ndarray) -> np.ndarray:
        """Evaluate at t = 0 and keep each run's Schur determinant as its margin reference;
        returns the runs flagged at the start."""
        ids = np.arange(self.R)
        self.det0 = np.ones(self.R)
        self._cache = (None, None)
        _, bad, extra = self.evaluate(np.zeros(self.R), s0, ids, full=True, check_margin=False)
        if self.interaction:
            self.det0 = np.where(np.isfinite(extra["det"]), extra["det"], 1.0)
        self._cache = (None, None)
        return bad

    def road(self, P: _Sub, ids: np.ndarray, x: np.ndarray, v: np.ndarray):
        """(U (2, m) [m], dU/dt (2, m) [m/s], d^2U/dt^2 (2, m) [m/s^2]) under the rear and
        front axles at the positions x (m,) [m] and speeds v (m,) [m/s] (those of the runs'
        parameters ``P``). The road depends on the time only: a call for the runs of the last
        one at the same positions (the corrector's evaluation at the predictor's time, the
        sample's after it) returns the last values (arrays the caller does not change)."""
        last = self._road_last
        if last is not None and last[0] is P and _same(last[1], x):
            return last[2]
        if self.road_kind == "harmonic":
            a = P.kw * np.stack([x + xb for xb in self._xb]) + P.ph
            U = P.U0 * np.sin(a)
            out = U, (P.U0 * P.kw * v) * np.cos(a), -(P.kw * v) ** 2 * U
        else:
            U, S, K = self.iso.height_slope(ids, _columns([x + xb for xb in self._xb]))
            out = U.T, S.T * v, K.T * (v * v)
        self._road_last = (P, x.copy(), out)
        return out

    def __call__(self, t, s, ids):
        """(ds (m, 7), bad (m,), watched (m, 4)) at the times t (m,) [s] and states s (m, 7) of
        the runs ``ids``: :meth:`evaluate`'s derivative and flags, and the wheel loads N1, N2
        [N] with their rates [N/s] (the integrator's dip test between steps)."""
        ds, bad, extra = self.evaluate(t, s, ids)
        return ds, bad, extra["watched"]

    def full(self, t, s, ids):
        """(ds, bad, extra): :meth:`evaluate` with the outputs of a sample (t (m,) [s], s
        (m, 7), ids: the runs)."""
        return self.evaluate(t, s, ids, full=True)

    def evaluate(self, t: np.ndarray, s: np.ndarray, ids: np.ndarray, full: bool = False,
                 check_margin: bool = True):
        """(ds (m, 7), bad (m,), extra) at the times t (m,) [s] and states s (m, 7) of the
        runs ``ids``; ``extra`` (with ``full``) holds q, qd, qdd (m, 5), tau (m, 2), f, F
        (m, 2), loads (m, 2) (the wheel loads N1, N2 [N], preload + F), det, ee (m, 2),
        wrench (m, 3) (:meth:`Formulation.base_wrench`), energy
        (:meth:`Formulation.energy_of`), heights (m, 2)."""
        P = self._sub(ids)
        geo = self.geo
        with np.errstate(all="ignore"):
            return self._evaluate(P, geo, t, s, ids, full, check_margin)

    def _evaluate(self, P, geo, t, s, ids, full, check_margin):
        y, psi, dy, dpsi = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
        v = P.v
        x = v * t
        X = P.vfc * t
        Y = P.alpha * X + P.beta
        vX, vY = P.vfc, P.vfs
        # inverse kinematics: pinmm.kinematics' kernels on the arrays; the runs out of reach
        # (bad) leave the batch, their angles (from a clipped distance) are not used
        c0, e0 = geo.base
        l1, l2 = geo.l1, geo.l2
        cp, sp = np.cos(psi), np.sin(psi)
        rx, ry = target_in_arm_frame(cp, sp, c0, e0, x, y, X, Y)
        dd = rx * rx + ry * ry
        bad = ~((self.lo2 < dd) & (dd < self.hi2))
        th1, th2 = elbow_angles(rx, ry, np.clip(dd, self.lo2, self.hi2), l1, l2, P.elbow,
                                ARRAYS)
        p0, p2, ee, angles = geo.points(x, y, psi, th1, th2)
        links = geo.link_centres(x, y, p0, p2, angles) if self.interaction or full else None
        # the task rows of the Jacobian (J00 = J11 = 1, J01 = J10 = 0) and the formulations'
        # kernels (pinmm.formulations.kernels: G = J_a^-1, the arm rates, H = G J_v, ...)
        J02, J12, J03, J13, J04, J14 = geo.jacobian_columns(x, y, p0, p2, ee)
        one, zero = self._unit(t.size)
        J = ((one, zero, J02, J03, J04), (zero, one, J12, J13, J14))
        k = self._k
        G = k.arm_inverse(J)
        thd1, thd2 = k.arm_rates(G, J, (v, dy, dpsi), (vX, vY))
        w1 = dpsi + thd1
        w2 = w1 + thd2
        aex, aey = geo.bias_from_points(x, y, p0, p2, ee, dpsi, w1, w2)
        e = (-aex, -aey)  # the line's acceleration is zero
        # suspension
        (U1, U2), (dU1, dU2), ddU = self.road(P, ids, x, v)
        rear, front = self._springs
        xb1, xb2 = self._xb
        s1, ds1 = rear.deflection_of(psi, dpsi)
        s2, ds2 = front.deflection_of(psi, dpsi)
        F1 = spring_force(P.k1, P.c1, U1, dU1, y, s1, dy, ds1)
        F2 = spring_force(P.k2, P.c2, U2, dU2, y, s2, dy, ds2)
        N1, N2 = self._form.contact.loads(_ON_ROAD, (F1, F2))  # the wheel loads [N]
        bad |= ~((N1 > 0.0) & (N2 > 0.0))
        Mv = xb1 * F1 + xb2 * F2
        P_ext = (F1 * rear.point_velocity(psi, dy, dpsi)
                 + F2 * front.point_velocity(psi, dy, dpsi))
        m = t.size
        q = np.array([x, y, psi, th1, th2])  # (5, m)
        qd = np.array([v, dy, dpsi, thd1, thd2])
        detS = None
        if self.interaction:
            # the mass matrix of the chain and b = h - Q (RNEA at qdd = 0 minus the suspension
            # and the weight compensation); then the formulation's kernels
            Mu = geo.mass_rows(links)
            b = _rnea(self.pool, q, qd, np.zeros((5, m)))
            b[1] -= F1 + F2 + self._weight
            b[2] -= Mv * cp
            bs = self._traction.b * sp
            schur = k.schur_complement(Mu, bs, G, J)
            detS, rcond = schur_determinant(schur[2])
            bad |= ~(rcond > SINGULAR_RCOND)
            if check_margin:
                bad |= ~(detS / P.det0 > self.impasse_tol)
            ydd, psidd, (th1dd, th2dd), f, (tau1, tau2) = k.servo_solve(
                Mu, bs, schur, detS, G, e, b)
        else:
            ydd, psidd = vehicle_alone_accelerations(self._params, (0.0, F1 + F2, Mv * cp))
            th1dd, th2dd = k.arm_accelerations(G, e, J, ydd, psidd)
            f = tau1 = tau2 = np.zeros(m)
        P_f = self._traction.power(psi, v, dpsi, f)
        P_a = k.power((tau1, tau2), (thd1, thd2))
        ds = _columns([dy, dpsi, ydd, psidd, P_ext, P_f, P_a])
        bad |= ~np.isfinite(ds).all(axis=1)
        # the loads' rates dN_i/dt: the suspension law on the time derivatives
        dd1 = rear.deflection_acceleration(psi, dpsi, psidd)
        dd2 = front.deflection_acceleration(psi, dpsi, psidd)
        watched = _columns([
            N1, N2,
            spring_force(P.k1, P.c1, dU1, ddU[0], dy, ds1, ydd, dd1),
            spring_force(P.k2, P.c2, dU2, ddU[1], dy, ds2, ydd, dd2)])
        if not full:
            return ds, bad, {"watched": watched}
        qdd = np.empty((5, m))
        qdd[0], qdd[1], qdd[2], qdd[3], qdd[4] = 0.0, ydd, psidd, th1dd, th2dd
        gen = _rnea(self.pool, q, qd, qdd)  # M qdd + h (the vehicle's weight included)
        if not self.interaction:  # what the actuators and the traction would need
            f, tau1, tau2 = gen[0], gen[3], gen[4]
        # the force of the base on link 1 and its moment (the formulation's base wrench);
        # the kinetic energy 1/2 qd^T M qd from the chain's mass rows, the gravity potential
        # of the bodies' centres of mass (the vehicle's at (x, y)), the energy as the
        # formulation counts it (the vehicle's weight taken out)
        wrench = self._form.base_wrench(gen, ydd, psidd, psi, dpsi)
        Mu = geo.mass_rows(links) if not self.interaction else Mu
        rates = (v, dy, dpsi, thd1, thd2)
        kinetic = sum(r * sum(Mu[i][j] * c for j, c in enumerate(rates))
                      for i, r in enumerate(rates))
        (c1, _), (c2, _) = links
        potential = geo.g * (geo.m_B * y + geo.m1 * c1[1] + geo.m2 * c2[1])
        energy = self._form.energy_of(0.5 * kinetic, potential, y)
        extra = {"q": q.T, "qd": qd.T, "qdd": qdd.T, "tau": np.column_stack([tau1, tau2]),
                 "f": f, "F": np.column_stack([F1, F2]),
                 "det": detS if detS is not None else np.full(m, np.nan),
                 "ee": np.column_stack(ee),
                 "wrench": np.column_stack(wrench), "loads": np.column_stack([N1, N2]),
                 "energy": energy, "heights": np.column_stack([U1, U2]), "watched": watched}
        return ds, bad, extra
