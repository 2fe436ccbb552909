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

    def __repr__(self) -> str:
        return f"WheelContact({self.model!r}, airborne={self.airborne})"
