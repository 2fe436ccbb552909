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

:class:`WheelContact` holds the mode (which wheels are airborne), the law above, and the event
functions (load N_i for a wheel in contact, gap Z_i - U_i for an airborne one) that
:mod:`pinmm.integrate` locates by root-finding.
"""

from __future__ import annotations

import math

from ..errors import InputError
from .forces import SpringDamper

__all__ = ["WheelContact", "CONTACT_MODELS", "check_contact"]

#: The contact models: "unilateral" (default) and "bilateral" (the paper's assumption).
CONTACT_MODELS = ("unilateral", "bilateral")


def check_contact(contact) -> str:
    """``contact`` if it is one of ``CONTACT_MODELS``, else InputError."""
    if not isinstance(contact, str) or contact not in CONTACT_MODELS:
        raise InputError(f"contact = {contact!r} is invalid: must be one of "
                         f"{list(CONTACT_MODELS)} ('unilateral': a wheel leaves the road when "
                         "its load falls to 0; 'bilateral': the paper's wheels glued to the road)")
    return contact


class WheelContact:
    """The contact state and law of the two wheels.

    Args:
        suspension: the (rear, front) :class:`SpringDamper` elements (k_i, c_i, preload N_s,i).
        model: "unilateral" or "bilateral".

    Attributes:
        airborne: [rear, front] flags of the current mode (always False when bilateral).
    """

    def __init__(self, suspension: tuple[SpringDamper, SpringDamper], model: str = "unilateral"):
        self.suspension = tuple(suspension)
        self.model = check_contact(model)
        self.airborne = [False, False]

    @property
    def unilateral(self) -> bool:
        return self.model == "unilateral"

    @property
    def any_airborne(self) -> bool:
        return self.airborne[0] or self.airborne[1]

    def state_wheels(self) -> list[int]:
        """The airborne wheels whose height is a state (c_i > 0), in state order."""
        return [i for i in (0, 1) if self.airborne[i] and self.suspension[i].c > 0.0]

    def axle_heave(self, i: int, y: float, psi: float, dy: float, dpsi: float):
        """(Ya_i [m], dYa_i [m/s]): heave of axle point i in the spring's deflection geometry.

        i: the wheel (0 rear, 1 front); y [m], psi [rad], dy [m/s], dpsi [rad/s]: the vehicle's
        heave, pitch and their rates.
        """
        e = self.suspension[i]
        if e.deflection == "small_angle":
            return y + e.x_body * psi, dy + e.x_body * dpsi
        return y + e.x_body * math.sin(psi), dy + e.x_body * math.cos(psi) * dpsi

    def hanging_height(self, i: int, Ya: float) -> float:
        """Z_i [m] of an airborne wheel without damping: the unloaded spring length.

        i: the wheel (0 rear, 1 front); Ya [m]: the axle point's heave.
        """
        e = self.suspension[i]
        return Ya - e.preload / e.k

    def airborne_rate(self, i: int, Z: float, Ya: float, dYa: float) -> float:
        """dZ_i/dt [m/s] of the airborne wheel i at height Z [m] (c_i > 0).

        i: the wheel (0 rear, 1 front); Z [m]: its height in {S}; Ya [m], dYa [m/s]: the axle
        point's heave and its rate.
        """
        e = self.suspension[i]
        return dYa - (e.preload + e.k * (Z - Ya)) / e.c

    def airborne_force(self, i: int) -> float:
        """The force [N] on the body of airborne wheel i's spring-damper: -N_s,i."""
        return -self.suspension[i].preload

    def wheels(self, t: float, s, first: int, x: float, y: float, psi: float, v: float,
               dy: float, dpsi: float, min_gap=None):
        """(forces on the body (2,) [N], wheel heights Z (2,) [m], dZ/dt of the state wheels
        [m/s]) in the current mode: a wheel in contact feels its spring-damper with the wheel
        on the road (Z = U), an airborne one -N_s,i with its height from the state (damped)
        or the unloaded spring length (undamped).

        Args:
            t: time [s]; s: the state, whose entries from index ``first`` on are the heights
                [m] of the airborne wheels with damping (in ``state_wheels`` order).
            x, y [m], psi [rad]: the vehicle pose in {S}; v, dy [m/s], dpsi [rad/s]: rates.
            min_gap: a list [rear, front] updated with the smallest gap Z - U [m] seen (the
                touchdown monitor of :mod:`pinmm.integrate`), or None.
        """
        F, Z, dZ = [0.0, 0.0], [0.0, 0.0], []
        j = first
        for i in (0, 1):
            el = self.suspension[i]
            if not self.airborne[i]:
                F[i] = el.vertical_force(t, x, y, psi, v, dy, dpsi)
                Z[i] = el.road_input(x, v)[0]
                continue
            F[i] = self.airborne_force(i)
            Ya, dYa = self.axle_heave(i, y, psi, dy, dpsi)
            if el.c > 0.0:
                Z[i] = float(s[j])
                j += 1
                dZ.append(self.airborne_rate(i, Z[i], Ya, dYa))
            else:
                Z[i] = self.hanging_height(i, Ya)
            if min_gap is not None:
                gap = Z[i] - el.road_input(x, v)[0]
                if gap < min_gap[i]:
                    min_gap[i] = gap
        return F, Z, dZ

    def state(self, t: float, s, first: int, x: float, y: float, psi: float, v: float,
              dy: float, dpsi: float):
        """(loads N (2,) [N] (0 for an airborne wheel), gaps Z - U (2,) [m] (0 in contact)):
        the values of the lift-off and touchdown event functions. Args (as for
        :meth:`wheels`): t [s], s (the state), first (index of the first wheel height in s),
        x, y [m], psi [rad], v, dy [m/s], dpsi [rad/s]."""
        F, Z, _ = self.wheels(t, s, first, x, y, psi, v, dy, dpsi)
        loads = [0.0 if self.airborne[i] else self.suspension[i].preload + F[i] for i in (0, 1)]
        gaps = [Z[i] - self.suspension[i].road_input(x, v)[0] if self.airborne[i] else 0.0
                for i in (0, 1)]
        return loads, gaps

    def sum_point_forces(self, point_forces, counts, t: float, s, first: int, x: float,
                         y: float, psi: float, v: float, dy: float, dpsi: float, cp: float,
                         min_load=None, min_gap=None):
        """The vertical point forces on the vehicle summed as scalars, with the wheels' contact
        (the right-hand sides' fast path, :mod:`pinmm.formulations`).

        Args:
            point_forces: the VehiclePointForce elements, the (rear, front) suspension first.
            counts: per element, whether its power is counted in the external work.
            t, s, first, x, y, psi, v, dy, dpsi: as for :meth:`wheels`; cp: cos(psi).
            min_load, min_gap: lists [rear, front] updated with the smallest load [N] of a
                wheel in contact and gap [m] of an airborne one (the event monitors), or None.

        Returns:
            (Fv [N], Mv [N m], P_ext [W], forces [N] per element, dZ [m/s] of the state
            wheels): the sum of the forces, their moment about the CoM before the cos(psi)
            factor, the power of the counted ones.
        """
        Fv = Mv = P_ext = 0.0
        Fp = []
        dZ = ()
        airborne = self.airborne
        wheel_forces = None
        if airborne[0] or airborne[1]:  # both wheels' forces, in the current mode
            wheel_forces, _, dZ = self.wheels(t, s, first, x, y, psi, v, dy, dpsi, min_gap)
        monitor = self.unilateral and min_load is not None
        for k, (el, count) in enumerate(zip(point_forces, counts)):
            if k < 2 and wheel_forces is not None:
                F = wheel_forces[k]
            else:
                F = el.vertical_force(t, x, y, psi, v, dy, dpsi)
            if k < 2 and monitor and not airborne[k]:  # the lift-off monitor
                load = el.preload + F
                if load < min_load[k]:
                    min_load[k] = load
            Fp.append(F)
            Fv += F
            Mv += el.x_body * F
            if count:
                P_ext += F * (dy + el.x_body * cp * dpsi)
        return Fv, Mv, P_ext, Fp, dZ

    def heights(self, t: float, s, first: int, x: float, y: float, psi: float, v: float,
                dy: float, dpsi: float):
        """(Z1, Z2) [m]: the wheels' heights in {S} (the road's in contact). Args (as for
        :meth:`wheels`): t [s], s (the state), first (index of the first wheel height in s),
        x, y [m], psi [rad], v, dy [m/s], dpsi [rad/s]."""
        if self.airborne[0] or self.airborne[1]:
            return tuple(self.wheels(t, s, first, x, y, psi, v, dy, dpsi)[1])
        return tuple(e.road_input(x, v)[0] for e in self.suspension)

    def __repr__(self) -> str:
        return f"WheelContact({self.model!r}, airborne={self.airborne})"
