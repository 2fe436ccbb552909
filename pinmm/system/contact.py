"""Wheel contact: unilateral (the road pushes, never pulls) or bilateral (the paper's).

MODEL.md, "Wheel contact". Each wheel is weightless. In contact, the spring-damper i acts
between the road and the axle point with the force F_i of :class:`SpringDamper` (the wheel on
the road) and the wheel load is N_i = N_s,i + F_i, with N_s,i the static preload share. Under
unilateral contact a wheel lifts off when N_i falls to 0. Airborne, its load is exactly 0 and
the body feels F_i = -N_s,i; the wheel's own height Z_i follows from the massless wheel's force
balance

    N_s,i + k_i (Z_i - Ya_i) + c_i (dZ_i - dYa_i) = 0,
    dZ_i = dYa_i - (N_s,i + k_i (Z_i - Ya_i)) / c_i,

with Ya_i the axle point's heave (the deflection geometry of the spring). At lift-off Z_i = U_i
(and dZ_i = dU_i). The wheel touches down when Z_i comes down to the road height U_i; contact
resumes with Z_i = U_i (the load may jump; no impulse: the wheel is weightless). With c_i = 0
the airborne wheel hangs at the unloaded spring length, Z_i = Ya_i - N_s,i / k_i (no state).
A wheel whose load is <= 0 at t = 0 starts airborne with Z_i = U_i.

One class per contact model: :class:`BilateralContact` (the wheels never leave the road, no
events) and :class:`UnilateralContact` (the lift-off and touchdown event functions: the load
N_i of a wheel on the road, the gap Z_i - U_i of an airborne one). Which wheels are airborne is
the run's :class:`pinmm.system.events.Mode`, handed to every method: a contact object holds the
law, never the mode.
"""

from __future__ import annotations

import functools

import numpy as np

from ..errors import InputError
from .events import Event, EventFunction
from .._codegen import compile_functions
from .forces import (SpringDamper, WeightCompensation, body_deflection, body_harmonic_road,
                     body_point_velocity, body_road_point, body_spring_force)

__all__ = ["BilateralContact", "UnilateralContact", "make_contact", "CONTACT_MODELS",
           "check_contact", "VehicleIndex"]

#: Noise floors of the event functions: a wheel that has just lifted off (gap 0) is armed for
#: touchdown once its gap exceeds GAP_FLOOR [m]; one that has just landed without damping (load
#: 0) for lift-off once its load exceeds LOAD_FLOOR times its static preload.
GAP_FLOOR = 1e-10
LOAD_FLOOR = 1e-9
#: The contact models: "unilateral" (default) and "bilateral" (the paper's assumption).
CONTACT_MODELS = ("unilateral", "bilateral")
_NONE = (False, False)


def check_contact(contact) -> str:
    """``contact`` if it is one of ``CONTACT_MODELS``, else InputError."""
    if not isinstance(contact, str) or contact not in CONTACT_MODELS:
        raise InputError(f"contact = {contact!r} is invalid: must be one of "
                         f"{list(CONTACT_MODELS)} ('unilateral': a wheel leaves the road when "
                         "its load falls to 0; 'bilateral': the paper's wheels glued to the road)")
    return contact


class VehicleIndex:
    """Where a formulation keeps the vehicle's state in its state vector s: the indices of
    y [m], psi [rad], dy [m/s], dpsi [rad/s], the index ``first`` of the first airborne wheel
    height, and the forward speed v [m/s] (x = v t [m]).

    Args: y, psi, dy, dpsi: the indices; first: the number of entries before the wheel
    heights; v: the forward speed [m/s].
    """

    def __init__(self, y: int, psi: int, dy: int, dpsi: int, first: int, v: float):
        self.y, self.psi, self.dy, self.dpsi, self.first, self.v = y, psi, dy, dpsi, first, v


class BilateralContact:
    """The paper's contact: both wheels stay on the road (the spring may pull); no events.

    Args:
        suspension: the (rear, front) :class:`SpringDamper` elements (k_i, c_i, preload N_s,i).
    """

    model = "bilateral"
    unilateral = False

    def __init__(self, suspension: tuple[SpringDamper, SpringDamper]):
        self.suspension = tuple(suspension)
        self.preloads = tuple(e.preload for e in self.suspension)

    # -- the law in a mode ---------------------------------------------------------------
    def state_wheels(self, airborne) -> list[int]:
        """The airborne wheels whose height is a state (c_i > 0), in state order.

        airborne: (rear, front) flags of the mode.
        """
        return [i for i in (0, 1) if airborne[i] and self.suspension[i].c > 0.0]

    def axle_heave(self, i: int, y, psi, dy, dpsi):
        """(Ya_i [m], dYa_i [m/s]): heave of axle point i in the spring's deflection geometry.

        i: the wheel (0 rear, 1 front); y [m], psi [rad], dy [m/s], dpsi [rad/s]: the vehicle's
        heave, pitch and their rates (floats or numpy arrays).
        """
        s, ds = self.suspension[i].deflection_of(psi, dpsi)
        return y + s, dy + ds

    def hanging_height(self, i: int, Ya):
        """Z_i [m] of an airborne wheel without damping: the unloaded spring length.

        i: the wheel (0 rear, 1 front); Ya [m]: the axle point's heave.
        """
        e = self.suspension[i]
        return Ya - e.preload / e.k

    def airborne_rate(self, i: int, Z, Ya, dYa):
        """dZ_i/dt [m/s] of the airborne wheel i at height Z [m] (c_i > 0).

        i: the wheel (0 rear, 1 front); Z [m]: its height in {S}; Ya [m], dYa [m/s]: the axle
        point's heave and its rate.
        """
        e = self.suspension[i]
        return dYa - (e.preload + e.k * (Z - Ya)) / e.c

    def airborne_force(self, i: int) -> float:
        """The force [N] on the body of airborne wheel i's spring-damper: -N_s,i."""
        return -self.suspension[i].preload

    def wheels(self, airborne, t, s, first: int, x, y, psi, v, dy, dpsi):
        """(forces on the body (2,) [N], wheel heights Z (2,) [m], dZ/dt of the state wheels
        [m/s]) in the mode ``airborne``: a wheel in contact feels its spring-damper with the
        wheel on the road (Z = U), an airborne one -N_s,i with its height from the state
        (damped) or the unloaded spring length (undamped).

        Args:
            airborne: (rear, front) flags of the mode.
            t: time [s]; s: the state, whose entries from index ``first`` on are the heights
                [m] of the airborne wheels with damping (in ``state_wheels`` order).
            x, y [m], psi [rad]: the vehicle pose in {S}; v, dy [m/s], dpsi [rad/s]: rates
                (floats, or arrays of one shape with s of shape (n, m)).
        """
        F, Z, dZ = [0.0, 0.0], [0.0, 0.0], []
        j = first
        for i in (0, 1):
            el = self.suspension[i]
            if not airborne[i]:  # the road under the wheel, evaluated once
                U, dU = el.road_input(x, v)
                F[i] = el.force_on_road(U, dU, y, psi, dy, dpsi)
                Z[i] = U
                continue
            F[i] = self.airborne_force(i)
            Ya, dYa = self.axle_heave(i, y, psi, dy, dpsi)
            if el.c > 0.0:
                Z[i] = s[j]
                j += 1
                dZ.append(self.airborne_rate(i, Z[i], Ya, dYa))
            else:
                Z[i] = self.hanging_height(i, Ya)
        return F, Z, dZ

    def loads(self, airborne, F):
        """(N1, N2) [N] per sample: the wheel loads N_i = N_s,i + F_i of the wheels on the road,
        exactly 0 for an airborne one. airborne: the (rear, front) flags, each an (N,) bool
        array; F: the spring-damper forces (F1, F2) [N], each (N,)."""
        return tuple(np.where(airborne[i], 0.0, self.suspension[i].wheel_load(F[i]))
                     for i in (0, 1))

    def sum_point_forces(self, airborne, point_forces, counts, t, s, first: int, x, y, psi, v,
                         dy, dpsi, cp):
        """The vertical point forces on the vehicle summed as scalars, with the wheels' contact
        (the right-hand sides' fast path, :mod:`pinmm.formulations`).

        Args:
            airborne: (rear, front) flags of the mode.
            point_forces: the VehiclePointForce elements, the (rear, front) suspension first.
            counts: per element, whether its power is counted in the external work.
            t, s, first, x, y, psi, v, dy, dpsi: as for :meth:`wheels`; cp: cos(psi).

        Returns:
            (Fv [N], Mv [N m], P_ext [W], forces [N] per element, dZ [m/s] of the state
            wheels): the sum of the forces, their moment about the CoM before the cos(psi)
            factor, the power of the counted ones.
        """
        if airborne[0] or airborne[1]:  # both wheels' forces, in the current mode
            Fp, _, dZ = self.wheels(airborne, t, s, first, x, y, psi, v, dy, dpsi)
            Fp += [el.vertical_force(t, x, y, psi, v, dy, dpsi) for el in point_forces[2:]]
        else:
            Fp = [el.vertical_force(t, x, y, psi, v, dy, dpsi) for el in point_forces]
            dZ = ()
        Fv = Mv = P_ext = 0.0
        for el, count, F in zip(point_forces, counts, Fp):
            Fv += F
            Mv += el.x_body * F
            if count:
                P_ext += F * el.point_velocity_cos(cp, dy, dpsi)
        return Fv, Mv, P_ext, Fp, dZ

    def point_force_sum(self, point_forces, counts):
        """:meth:`sum_point_forces` for the elements ``point_forces`` and ``counts`` bound, on
        floats: f(airborne, t, s, first, x, y, psi, v, dy, dpsi, cp) (the right-hand sides'
        fast path; a picklable callable). For pinmm's own set, the (rear, front)
        :class:`SpringDamper` suspension of this contact, then at most the weight
        compensation (not counted in the external work), the elements are summed without the
        generic loop while both wheels are on the road, by one function compiled from the
        suspension law's bodies (:mod:`pinmm.system.forces`) for the pair's roads and
        deflections (the same operations, to the bit); any other set, or an airborne wheel,
        goes through :meth:`sum_point_forces`.

        Args: point_forces, counts: as for :meth:`sum_point_forces`."""
        pf, counts = tuple(point_forces), tuple(counts)
        rear, front = self.suspension
        rest = pf[2:]
        if (len(pf) < 2 or pf[0] is not rear or pf[1] is not front or counts[:2] != (True, True)
                or type(rear) is not SpringDamper or type(front) is not SpringDamper
                or len(rest) > 1 or any(type(e) is not WeightCompensation or c
                                        for e, c in zip(rest, counts[2:]))):
            return functools.partial(_general_sum, self.sum_point_forces, pf, counts)
        harmonic = (rear.harmonic is not None, front.harmonic is not None)
        consts = []
        for el, h in zip((rear, front), harmonic):
            consts += [el.k, el.c, el.x_body, *(el.harmonic if h else (el.road_input,))]
        if rest:
            consts.append(rest[0].weight)
        name = _own_sum_name(harmonic, tuple(el.deflection == "small_angle" for el in
                                             (rear, front)), bool(rest))
        return functools.partial(globals().get(name) or __getattr__(name),
                                 self.sum_point_forces, pf, counts, tuple(consts))

    def heights(self, airborne, t, s, first: int, x, y, psi, v, dy, dpsi):
        """(Z1, Z2) [m]: the wheels' heights in {S} (the road's in contact). Args (as for
        :meth:`wheels`): airborne, t [s], s (the state), first (index of the first wheel
        height in s), x, y [m], psi [rad], v, dy [m/s], dpsi [rad/s]."""
        return tuple(self.wheels(airborne, t, s, first, x, y, psi, v, dy, dpsi)[1])

    # -- events ----------------------------------------------------------------------------
    def initial_mode(self, t: float, s, idx: VehicleIndex) -> tuple:
        """The airborne flags at the start (t [s], state s in the layout ``idx``): none."""
        return _NONE

    def events(self, airborne, idx: VehicleIndex) -> list:
        """The event functions of the mode ``airborne`` in the layout ``idx``: none."""
        return []

    def switch(self, airborne, wheel: int, kind: str, t: float, s, idx: VehicleIndex):
        """Not reached: the bilateral contact has no events (airborne, wheel, kind, t, s, idx
        as for :meth:`UnilateralContact.switch`)."""
        raise AssertionError("bilateral contact has no switches")


class UnilateralContact(BilateralContact):
    """The road pushes, never pulls (MODEL.md, "Wheel contact"): a wheel lifts off when its
    load falls to 0 and touches down when it comes back down to the road.

    Args:
        suspension: the (rear, front) :class:`SpringDamper` elements.
    """

    model = "unilateral"
    unilateral = True

    def initial_mode(self, t: float, s, idx: VehicleIndex) -> tuple:
        """The airborne flags at the start: a wheel whose load is <= 0 there starts airborne.
        t [s]; s the state in the layout ``idx``."""
        loads = self.event_values(_NONE, t, s, idx)
        return tuple(bool(loads[i] <= 0.0) for i in (0, 1))

    def event_values(self, airborne, t, s, idx: VehicleIndex) -> np.ndarray:
        """[N1 or gap1, N2 or gap2] (two floats) or a (2, m) array: per wheel the value of its
        event function in the mode ``airborne``: the load N_i [N] of a wheel on the road
        (lift-off where it falls to 0), the gap Z_i - U_i [m] of an airborne one
        (touchdown). t [s] and s (the state in the layout ``idx``) are a float and an (n,)
        vector (the list of floats), or arrays (m,) and (n, m) (the array)."""
        v = idx.v
        x = v * t
        arrays = type(s) is np.ndarray and s.ndim == 2
        if not arrays:  # one state: on Python floats
            s = s.tolist() if type(s) is np.ndarray else s
        y, psi, dy, dpsi = s[idx.y], s[idx.psi], s[idx.dy], s[idx.dpsi]
        out = []
        j = idx.first
        for i in (0, 1):
            el = self.suspension[i]
            if not airborne[i]:
                out.append(el.wheel_load(el.vertical_force(t, x, y, psi, v, dy, dpsi)))
                continue
            if el.c > 0.0:
                Z = s[j]
                j += 1
            else:
                Z = self.hanging_height(i, self.axle_heave(i, y, psi, dy, dpsi)[0])
            out.append(Z - el.road_input(x, v)[0])
        return np.array(out) if arrays else out

    def events(self, airborne, idx: VehicleIndex) -> list:
        """[one group: per wheel, lift-off (the load N_i [N]) while on the road, touchdown (the
        gap Z_i - U_i [m]) while airborne] in the mode ``airborne`` (rear, front flags) and the
        state layout ``idx`` (:meth:`event_values`)."""
        kinds = tuple(Event("touchdown" if airborne[i] else "lift-off", i) for i in (0, 1))

        def g(t, s):
            return self.event_values(airborne, t, s, idx)
        floors = tuple(GAP_FLOOR if airborne[i] else LOAD_FLOOR * self.preloads[i]
                       for i in (0, 1))
        return [EventFunction(kinds, g, g, floors)]

    def switch(self, airborne, wheel: int, kind: str, t: float, s, idx: VehicleIndex):
        """(new airborne flags, new state) after ``kind`` ("lift-off" | "touchdown") of
        ``wheel`` (0 rear, 1 front) at time t [s] in state s: a lifting wheel with damping
        starts at the road height, a landing one leaves the state. airborne: the flags before;
        idx: the state layout."""
        after = list(airborne)
        after[wheel] = kind == "lift-off"
        after = tuple(after)
        n = idx.first
        Z = dict(zip(self.state_wheels(airborne), s[n:]))
        if kind == "lift-off":
            Z[wheel] = self.suspension[wheel].road_input(idx.v * t, idx.v)[0]
        return after, np.concatenate([s[:n], [Z[i] for i in self.state_wheels(after)]])


def _general_sum(summed, pf, counts, airborne, t, s, first, x, y, psi, v, dy, dpsi, cp):
    """``summed(airborne, pf, counts, ...)``: :meth:`BilateralContact.sum_point_forces` with
    the elements bound (:meth:`BilateralContact.point_force_sum`)."""
    return summed(airborne, pf, counts, t, s, first, x, y, psi, v, dy, dpsi, cp)


def _own_sum_name(harmonic, small_angle, weight: bool) -> str:
    """The name of the fused sum of pinmm's own set: per spring-damper (rear, front) a
    harmonic road (H) or another (R), the small-angle (S) or exact (E) deflection; with the
    weight compensation (W) or without (N)."""
    return ("_own_sum_" + "".join("H" if h else "R" for h in harmonic)
            + "".join("S" if a else "E" for a in small_angle) + ("W" if weight else "N"))


def _own_sum_source(name: str) -> str:
    """The source of the fused sum ``name`` (:func:`_own_sum_name`): the suspension law's
    bodies (:mod:`pinmm.system.forces`) for both springs, in one scope, then the sums of
    :meth:`BilateralContact.sum_point_forces` (the same operations in the same order)."""
    code = name[len("_own_sum_"):]
    harmonic, small_angle, weight = (code[0] == "H", code[1] == "H"), (
        code[2] == "S", code[3] == "S"), code[4] == "W"
    unpack, body = [], []
    for i, h, a in zip("12", harmonic, small_angle):
        unpack += [f"k{i}", f"c{i}", f"xb{i}"] + ([f"kw{i}", f"U0{i}", f"ph{i}"] if h
                                                   else [f"road{i}"])
        road = (body_road_point(i) + body_harmonic_road(i, dx="v") if h
                else [f"U{i}, dU{i} = road{i}(x, v)"])
        body += (road + body_deflection(a, i) + body_spring_force(i) + body_point_velocity(i))
    if weight:
        unpack.append("W")
    F = "F1 + F2 + W" if weight else "F1 + F2"
    Fp = "[F1, F2, W]" if weight else "[F1, F2]"
    lines = [f"def {name}(summed, pf, counts, consts, airborne, t, s, first, x, y, psi, v, dy,"
             " dpsi, cp):",
             "    if airborne[0] or airborne[1]:",
             "        return summed(airborne, pf, counts, t, s, first, x, y, psi, v, dy, dpsi,"
             " cp)",
             f"    {', '.join(unpack)}, = consts"]
    lines += [f"    {line}" for line in body]
    lines.append(f"    return {F}, xb1 * F1 + xb2 * F2, F1 * w1 + F2 * w2, {Fp}, ()")
    return "\n".join(lines) + "\n"


def __getattr__(name: str):
    """The fused sums of pinmm's own set (``_own_sum_<code>``, :func:`_own_sum_name`),
    compiled on first use (also when a problem is unpickled in another process)."""
    if not name.startswith("_own_sum_") or len(name) != len("_own_sum_") + 5:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    fn = compile_functions({name: _own_sum_source(name)}, {name: (
        "BilateralContact.sum_point_forces of pinmm's own set (the suspension pair with "
        "their constants in ``consts`` (k, c, x_body and the harmonic road's wavenumber, "
        "amplitude, phase or its road_input, per spring), the weight compensation's m_B g) "
        "without the generic loop while both wheels are on the road (the same sums, to the "
        "bit; BilateralContact.point_force_sum).")}, __name__)[name]
    globals()[name] = fn
    return fn


def make_contact(suspension, model: str = "unilateral") -> BilateralContact:
    """The contact object of ``model`` ("unilateral" or "bilateral") for the (rear, front)
    ``suspension`` spring-dampers."""
    cls = UnilateralContact if check_contact(model) == "unilateral" else BilateralContact
    return cls(suspension)
