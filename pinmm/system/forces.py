"""Force elements: everything that pushes on the system besides the actuators.

A force element maps the state to a generalized force conjugate to the minimal coordinates
q = [x, y, psi, theta1, theta2]::

    generalized_force(t, q, qd) -> (5,)   [N, N, N m, N m, N m]

and may give its derivatives for the linearisation::

    jacobians(t, q, qd) -> (dQ/dq, dQ/dqd)   (5x5 each) [N/m, N/rad, ... ; N s/m, ...]

On a vehicle carrying a URDF arm with n joints (:class:`pinmm.Arm`) the coordinates are
q = [x, y, psi, theta1 .. theta_n] and every 5 above is 3 + n (``ForceSet(..., nv=3 + n)``);
the built-in elements take their size from q.

An element that gives none (``jacobians`` returns None) is differentiated numerically by
:func:`numerical_jacobians` (central differences). Any object with a ``generalized_force``
method is a force element; subclass :class:`ForceElement` to inherit the defaults.

Built-ins (MODEL.md, "Forces"):

* :class:`SpringDamper`: a vertical spring-damper between the road and the vehicle at a body
  point (x_body, 0) of {B}; the suspension is two of them (rear k1, c1 at x_body = -b, front
  k2, c2 at x_body = a - b), with the small-angle or exact deflection.
* :class:`WeightCompensation`: the upward force m_B g at the vehicle CoM that cancels the
  vehicle's own weight (y is measured from the vehicle's static equilibrium).
* :class:`Traction`: the horizontal force f in {S} at the rear axle point, the unknown of the
  x row (it keeps xdd = 0); its generalized force is f [1, 0, b sin psi, 0, 0].

:class:`VehiclePointForce` is the family of world-vertical forces F on the vehicle at a body
point (x_body, 0): their generalized force is [0, F, x_body cos(psi) F, 0, 0] and the
formulations sum them as scalars (the fast path of the right-hand side).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .._checks import as_scalar, as_vector
from .._codegen import compile_functions, function
from ..errors import InputError, NotSupportedError, ParameterError
from ..params import Params
from ..road import HarmonicRoad, check_road, road_from_dict

__all__ = ["ForceElement", "VehiclePointForce", "SpringDamper", "WeightCompensation",
           "Traction", "ForceSet", "numerical_jacobians", "check_force_element",
           "force_from_dict", "call_force", "spring_force", "DEFLECTIONS"]

#: The spring deflection options: "small_angle" (y + x_body psi, the paper's) or "exact"
#: (y + x_body sin psi, a potential force).
DEFLECTIONS = ("small_angle", "exact")


# ----------------------------------------------------------------- the suspension law, once
# Each formula is a body of straight-line source in the names of the class docstring (the
# point X = x + x_body under which the road is U, dU; the deflection s, ds; the force F; the
# point's vertical velocity w); ``i`` suffixes every name of one spring-damper (so that the
# contact's fused sum of the suspension pair, :mod:`pinmm.system.contact`, holds both), ``f``
# prefixes the math functions ("" for math's on floats, "np." for numpy's on arrays), ``dx``
# names the forward speed. The functions below and the fused sum are compiled from the same
# bodies: the same floating-point operations in the same order.
def body_road_point(i: str = "") -> list:
    """X<i> = x + xb<i>: the road position under the point."""
    return [f"X{i} = x + xb{i}"]


def body_harmonic_road(i: str = "", f: str = "", dx: str = "dx") -> list:
    """U<i>, dU<i> of the harmonic road U0 sin(kw X + ph) at X<i> (speed ``dx``)."""
    return [f"a{i} = kw{i} * X{i} + ph{i}",
            f"U{i}, dU{i} = U0{i} * {f}sin(a{i}), U0{i} * kw{i} * {f}cos(a{i}) * {dx}"]


def body_deflection(small_angle: bool, i: str = "", f: str = "") -> list:
    """s<i>, ds<i>: xb psi, xb dpsi (small angle) or xb sin psi, xb cos(psi) dpsi (exact)."""
    if small_angle:
        return [f"s{i}, ds{i} = xb{i} * psi, xb{i} * dpsi"]
    return [f"s{i}, ds{i} = xb{i} * {f}sin(psi), xb{i} * {f}cos(psi) * dpsi"]


def body_spring_force(i: str = "") -> list:
    """F<i> = k (U - y - s) + c (dU - dy - ds)."""
    return [f"F{i} = k{i} * (U{i} - y - s{i}) + c{i} * (dU{i} - dy - ds{i})"]


def body_point_velocity(i: str = "") -> list:
    """w<i> = dy + xb cp dpsi (cp = cos psi)."""
    return [f"w{i} = dy + xb{i} * cp * dpsi"]


_FORCE_ARGS = "k, c, xb, U, dU, y, psi, dy, dpsi"
_VERTICAL_ARGS = "k, c, xb, kw, U0, ph, x, dx, y, psi, dy, dpsi"
_LAW = compile_functions({name: function(f"{name}({args})", body, result) for name, args, body,
                          result in (
    ("spring_force", "k, c, U, dU, y, s, dy, ds", body_spring_force(), "F"),
    ("_harmonic_input", "X, dx, kw, U0, ph", body_harmonic_road(), "U, dU"),
    ("_harmonic_input_arrays", "X, dx, kw, U0, ph", body_harmonic_road(f="np."), "U, dU"),
    ("_small_angle", "xb, psi, dpsi", body_deflection(True), "s, ds"),
    ("_exact", "xb, psi, dpsi", body_deflection(False), "s, ds"),
    ("_exact_arrays", "xb, psi, dpsi", body_deflection(False, f="np."), "s, ds"),
    ("_force_small_angle", _FORCE_ARGS, body_deflection(True) + body_spring_force(), "F"),
    ("_force_exact", _FORCE_ARGS, body_deflection(False) + body_spring_force(), "F"),
    ("_force_exact_arrays", _FORCE_ARGS, body_deflection(False, f="np.") + body_spring_force(),
     "F"),
    ("_vertical_small_angle", _VERTICAL_ARGS, body_road_point() + body_harmonic_road()
     + body_deflection(True) + body_spring_force(), "F"),
    ("_vertical_exact", _VERTICAL_ARGS, body_road_point() + body_harmonic_road()
     + body_deflection(False) + body_spring_force(), "F"),
    ("point_velocity_cos", "self, cp, dy, dpsi", ["xb = self.x_body"] + body_point_velocity(),
     "w"))}, {
    "spring_force": """The suspension law F = k (U - y - s) + c (dU - dy - ds) [N]: stiffness
    k [N/m] and damping c [N s/m] between the road height U [m] (rate dU [m/s]) and the body
    point at heave y + s [m] (rate dy + ds [m/s]), floats or numpy arrays. With every argument
    replaced by its time derivative it gives dF/dt [N/s] (the batch's lift-off watch).""",
    "_harmonic_input": "(U [m], dU/dt [m/s]) of the harmonic road (wavenumber kw [rad/m], "
                       "amplitude U0 [m], phase ph [rad]) at X [m] for the speed dx [m/s].",
    "_harmonic_input_arrays": "_harmonic_input on numpy arrays.",
    "_small_angle": "(s [m], ds [m/s]) = (xb psi, xb dpsi).",
    "_exact": "(s [m], ds [m/s]) = (xb sin psi, xb cos(psi) dpsi) (floats).",
    "_exact_arrays": "_exact on numpy arrays.",
    "_force_small_angle": "F [N] of the suspension law with the small-angle deflection.",
    "_force_exact": "F [N] of the suspension law with the exact deflection (floats).",
    "_force_exact_arrays": "_force_exact on numpy arrays.",
    "_vertical_small_angle": "F [N] on the harmonic road (floats): road input, small-angle "
                             "deflection and the law in one call (SpringDamper.vertical_force).",
    "_vertical_exact": "F [N] on the harmonic road with the exact deflection (floats), in one "
                       "call (SpringDamper.vertical_force).",
    "point_velocity_cos": """:meth:`point_velocity` [m/s], dy + x_body cp dpsi, from
        cp = cos(psi) already at hand (the right-hand sides' fast path computes it once per
        call).

        cp [-]: the cosine of the vehicle's pitch; dy [m/s], dpsi [rad/s]: its heave rate and
        pitch rate (floats, or numpy arrays of one shape: then the velocity is an array).
        """,
}, __name__)
spring_force = _LAW["spring_force"]
_harmonic_input, _harmonic_input_arrays = _LAW["_harmonic_input"], _LAW["_harmonic_input_arrays"]
_small_angle, _exact, _exact_arrays = _LAW["_small_angle"], _LAW["_exact"], _LAW["_exact_arrays"]
_force_small_angle, _force_exact = _LAW["_force_small_angle"], _LAW["_force_exact"]
_force_exact_arrays = _LAW["_force_exact_arrays"]
_vertical_small_angle, _vertical_exact = _LAW["_vertical_small_angle"], _LAW["_vertical_exact"]
_VERTICAL = {True: _vertical_small_angle, False: _vertical_exact}  # module names: picklable


class ForceElement:
    """Base class of the force elements (see the module docstring for the protocol).

    Subclasses implement :meth:`generalized_force`; :meth:`jacobians` defaults to None
    (numerical differentiation by the caller)."""

    #: A short name for messages and results.
    name: str = "force element"

    def generalized_force(self, t: float, q, qd) -> np.ndarray:  # pragma: no cover - abstract
        """Generalized force (5,) [N, N, N m, N m, N m] at time t [s], state q, qd."""
        raise NotImplementedError

    def jacobians(self, t: float, q, qd):
        """(dQ/dq, dQ/dqd), each (5, 5), or None for numerical differentiation.

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s].
        """
        return None

    def power(self, t: float, q, qd) -> float:
        """Power Q . qd [W] that the element delivers to the system.

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s].
        """
        return float(np.dot(self.generalized_force(t, q, qd), qd))


class VehiclePointForce(ForceElement):
    """A force F [N] vertical in {S} (positive up) on the vehicle at the body point
    (x_body, 0) of {B}; its generalized force is [0, F, x_body cos(psi) F, 0, 0].

    Subclasses implement :meth:`vertical_force`."""

    x_body: float = 0.0

    def vertical_force(self, t: float, x: float, y: float, psi: float, dx: float, dy: float,
                       dpsi: float) -> float:  # pragma: no cover - abstract
        """F [N] at time t [s] for the vehicle pose (x [m], y [m], psi [rad]) and its rates.

        t: time [s]; x, y [m], psi [rad]: the vehicle pose in {S}; dx, dy [m/s], dpsi [rad/s]:
        its rates.
        """
        raise NotImplementedError

    def generalized_force(self, t: float, q, qd) -> np.ndarray:
        """[0, F, x_body cos(psi) F, 0 ..] (the size of q) [N, N, N m, N m ..] at time t [s],
        state q, qd."""
        F = self.vertical_force(t, q[0], q[1], q[2], qd[0], qd[1], qd[2])
        Q = np.zeros(len(q))
        Q[1], Q[2] = F, self.x_body * F * math.cos(q[2])
        return Q

    def point_velocity(self, psi, dy, dpsi):
        """Vertical velocity [m/s] of the body point (x_body, 0) in {S}: dy + x_body cos(psi)
        dpsi. Its partial derivatives in (dy, dpsi), (1, x_body cos psi), are the point's rows
        of the generalized force [N per N].

        psi [rad], dy [m/s], dpsi [rad/s]: the vehicle's pitch, heave rate and pitch rate
        (floats, or numpy arrays of one shape: then the velocity is an array).
        """
        c = np.cos(psi) if type(psi) is np.ndarray else math.cos(psi)
        return self.point_velocity_cos(c, dy, dpsi)

    #: :meth:`point_velocity` from cp = cos(psi) at hand (the suspension law's body, compiled
    #: as the method: the generic sum of the right-hand sides calls it per element)
    point_velocity_cos = _LAW["point_velocity_cos"]


# a method of the class (pickle finds it by its qualified name)
VehiclePointForce.point_velocity_cos.__qualname__ = "VehiclePointForce.point_velocity_cos"


def _size(nv) -> int:
    """``nv`` (the number of generalized coordinates, 3 + n for n = 1 .. 3 arm joints) or
    InputError."""
    if isinstance(nv, bool) or not isinstance(nv, (int, np.integer)) or not 4 <= nv <= 6:
        raise InputError(f"nv = {nv!r} is invalid: the number of generalized coordinates must "
                         "be 3 + n, an integer with n = 1 .. 3 arm joints")
    return int(nv)


def _number(value, name: str, unit: str, rule: str = "finite") -> float:
    try:
        v = as_scalar(value, name)
    except InputError:
        raise ParameterError(f"{name} = {value!r} [{unit}] is invalid: must be a finite "
                             "number") from None
    if rule == ">= 0" and v < 0:
        raise ParameterError(f"{name} = {v!r} [{unit}] is invalid: must be >= 0")
    return v


class SpringDamper(VehiclePointForce):
    """A vertical spring-damper between the road and the vehicle at the body point
    (x_body, 0) of {B}, acting vertically in {S} (MODEL.md, "Forces").

    F = k (U - y - s) + c (dU - dy - ds), with the road U = U(x + x_body) under the point
    (its nominal position), dU = U'(x + x_body) dx, and the deflection s = x_body psi,
    ds = x_body dpsi ("small_angle", the paper's) or s = x_body sin psi,
    ds = x_body cos(psi) dpsi ("exact"). F excludes the static preload: the wheel load is
    ``preload + F``.

    Args:
        k: stiffness [N/m] (> 0 for a suspension spring; >= 0 for an added one).
        c: damping [N s/m] (>= 0).
        x_body: body x-coordinate of the point in {B} [m] (-b: rear axle, a - b: front axle).
        road: the road profile (``height(X)`` [m], ``slope(X)`` [m/m]).
        deflection: "small_angle" or "exact".
        preload: static share of the vehicle's weight carried here [N] (0 for an added
            spring): the wheel load is preload + F (:meth:`wheel_load`, read by :meth:`load`
            and by the contact models' loads and lift-off events).
        name: a label.
    """

    #: The ``"type"`` of :meth:`to_dict`.
    kind = "spring_damper"
    #: The fields of the law, fixed at construction (the element is a value: equal elements
    #: hash alike, and the right-hand sides compile its constants in; :meth:`with_road` or a
    #: new SpringDamper for another one).
    FIELDS = ("k", "c", "x_body", "preload", "deflection", "road", "name")

    def __setattr__(self, name, value):
        if name in self.FIELDS and name in self.__dict__:
            raise NotSupportedError(
                f"SpringDamper.{name} = {value!r}: a spring-damper's fields are fixed at "
                f"construction ({name} = {getattr(self, name)!r}); build a new SpringDamper "
                "(or with_road) instead")
        super().__setattr__(name, value)

    def __init__(self, k: float, c: float, x_body: float, road, deflection: str = "small_angle",
                 preload: float = 0.0, name: str = "spring-damper"):
        self.k = _number(k, "k", "N/m", ">= 0")
        self.c = _number(c, "c", "N s/m", ">= 0")
        self.x_body = _number(x_body, "x_body", "m")
        self.preload = _number(preload, "preload", "N")
        if deflection not in DEFLECTIONS:
            raise InputError(f"deflection = {deflection!r} is invalid: must be one of "
                             f"{DEFLECTIONS}")
        self.deflection = deflection
        self.road = check_road(road)
        self.name = str(name)
        # scalar fast path of the paper's road: (wavenumber [rad/m], U0 [m], phase [rad])
        self._harmonic = ((road.wavenumber, road.U0, road.phase) if type(road) is HarmonicRoad
                          else None)
        self._small_angle = deflection == "small_angle"
        hs = getattr(road, "height_slope", None)  # one evaluation for both (pinmm.road.Road)
        self._height_slope = hs if callable(hs) else None
        # vertical_force on floats on the harmonic road: its constants bound, one call
        self._vertical = (None if self._harmonic is None else functools.partial(
            _VERTICAL[self._small_angle], self.k, self.c, self.x_body, *self._harmonic))

    @property
    def harmonic(self):
        """(wavenumber [rad/m], U0 [m], phase [rad]) of the road when it is one
        :class:`pinmm.road.HarmonicRoad` (its closed form is then compiled into the
        right-hand sides' sums), else None."""
        return self._harmonic

    def road_input(self, x, dx) -> tuple:
        """(U [m], dU/dt [m/s]) of the road under the point, at vehicle position x [m] and
        forward speed dx [m/s] (floats, or x a numpy array: the arrays (U, dU))."""
        X = x + self.x_body
        array = type(X) is np.ndarray
        h = self._harmonic
        if h is not None:
            return (_harmonic_input_arrays if array else _harmonic_input)(X, dx, *h)
        Xa = X if array else np.array([X])
        if self._height_slope is not None:
            U, S = self._height_slope(Xa)
        else:
            U, S = self.road.height(Xa), self.road.slope(Xa)
        if array:
            return np.asarray(U, dtype=float), np.asarray(S, dtype=float) * dx
        return float(U[0]), float(S[0]) * dx

    def deflection_of(self, psi, dpsi) -> tuple:
        """(s [m], ds/dt [m/s]): the spring's deflection at the pitch psi [rad] and its rate
        dpsi [rad/s] (floats or numpy arrays), x_body psi ("small_angle") or
        x_body sin psi ("exact")."""
        if self._small_angle:
            return _small_angle(self.x_body, psi, dpsi)
        return (_exact_arrays if type(psi) is np.ndarray else _exact)(self.x_body, psi, dpsi)

    def deflection_acceleration(self, psi, dpsi, ddpsi):
        """d^2 s/dt^2 [m/s^2] of the deflection (:meth:`deflection_of`) at the pitch psi [rad],
        its rate dpsi [rad/s] and acceleration ddpsi [rad/s^2] (floats or numpy arrays of one
        shape): x_body ddpsi ("small_angle") or x_body (cos(psi) ddpsi - sin(psi) dpsi^2)
        ("exact")."""
        xb = self.x_body
        if self._small_angle:
            return xb * ddpsi
        if type(psi) is np.ndarray:
            c, s = np.cos(psi), np.sin(psi)
        else:
            c, s = math.cos(psi), math.sin(psi)
        return xb * (c * ddpsi - s * dpsi * dpsi)

    def vertical_force(self, t, x, y, psi, dx, dy, dpsi):
        """F [N] (see the class docstring). t: time [s]; x, y [m], psi [rad]: the vehicle pose in
        {S}; dx, dy [m/s], dpsi [rad/s]: its rates (floats, or numpy arrays of one shape for
        x, y, psi, dy, dpsi: then F is an array)."""
        if self._vertical is not None and type(x) is float and type(psi) is not np.ndarray:
            return self._vertical(x, dx, y, psi, dy, dpsi)  # road_input + force_on_road
        U, dU = self.road_input(x, dx)
        return self.force_on_road(U, dU, y, psi, dy, dpsi)

    def force_on_road(self, U, dU, y, psi, dy, dpsi):
        """F [N] for the road height U [m] and its rate dU [m/s] under the point (its
        :meth:`road_input`), the vehicle heave y [m], pitch psi [rad] and their rates dy
        [m/s], dpsi [rad/s] (floats, or numpy arrays of one shape)."""
        force = (_force_small_angle if self._small_angle else
                 _force_exact_arrays if type(psi) is np.ndarray else _force_exact)
        return force(self.k, self.c, self.x_body, U, dU, y, psi, dy, dpsi)

    def load(self, t: float, q, qd) -> float:
        """Normal load [N] of the wheel under this spring: preload + F (:meth:`wheel_load`).

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s].
        """
        return self.wheel_load(self.vertical_force(t, q[0], q[1], q[2], qd[0], qd[1], qd[2]))

    def wheel_load(self, F):
        """Normal load N = preload + F [N] of the wheel on the road under this spring, from its
        force F [N] (:meth:`vertical_force`, positive up on the body; a float or a numpy
        array: then N is an array, entry for entry the float's bits)."""
        return self.preload + F

    def deflection_slope(self, psi: float) -> float:
        """d s / d psi [m/rad] of the deflection s(psi) at pitch psi [rad]."""
        return self.x_body if self._small_angle else self.x_body * math.cos(psi)

    def state_jacobian(self, psi: float, dpsi: float = 0.0) -> np.ndarray:
        """dF/d(y, psi, dy, dpsi) (4,) [N/m, N/rad, N s/m, N s/rad]."""
        g = self.deflection_slope(psi)
        dF_dpsi = -self.k * g
        if not self._small_angle:  # d/dpsi of c x_body cos(psi) dpsi
            dF_dpsi += self.c * self.x_body * math.sin(psi) * dpsi
        return np.array([-self.k, dF_dpsi, -self.c, -self.c * g])

    def input_jacobian(self) -> np.ndarray:
        """dF/d(U, dU) (2,) [N/m, N s/m]: the road height and rate under the point."""
        return np.array([self.k, self.c])

    def jacobians(self, t, q, qd):
        """(dQ/dq, dQ/dqd) (5x5 each, or (3 + n) x (3 + n) for the size of q), analytical.
        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s]."""
        psi, dpsi = float(q[2]), float(qd[2])
        F = self.vertical_force(t, q[0], q[1], psi, qd[0], qd[1], dpsi)
        dF = self.state_jacobian(psi, dpsi)
        # d(U, dU)/dx and d(dU)/d(dx): the road moves under the point as x advances
        X = np.array([float(q[0]) + self.x_body])
        slope = float(self.road.slope(X)[0])
        curv = (float(self.road.curvature(X)[0]) if hasattr(self.road, "curvature")
                else _central_slope_derivative(self.road, float(X[0])))
        dF_dx = self.k * slope + self.c * curv * float(qd[0])
        dF_ddx = self.c * slope
        cp, sp = math.cos(psi), math.sin(psi)
        n = len(q)
        dQ_dq = np.zeros((n, n))
        dQ_dqd = np.zeros((n, n))
        row_F_q, row_F_qd = np.zeros(n), np.zeros(n)
        row_F_q[:3] = dF_dx, dF[0], dF[1]
        row_F_qd[:3] = dF_ddx, dF[2], dF[3]
        dQ_dq[1] = row_F_q
        dQ_dq[2] = self.x_body * cp * row_F_q
        dQ_dq[2, 2] -= self.x_body * sp * F
        dQ_dqd[1] = row_F_qd
        dQ_dqd[2] = self.x_body * cp * row_F_qd
        return dQ_dq, dQ_dqd

    def with_road(self, road) -> "SpringDamper":
        """The same spring-damper on another road."""
        return SpringDamper(self.k, self.c, self.x_body, road, self.deflection, self.preload,
                            self.name)

    def _key(self) -> tuple:
        return (self.k, self.c, self.x_body, self.road, self.deflection, self.preload,
                self.name)

    def __eq__(self, other) -> bool:
        return type(other) is type(self) and other._key() == self._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def to_dict(self) -> dict:
        """A JSON-safe dict that :func:`force_from_dict` turns back into an equal element:
        ``{"type": "spring_damper", "k" [N/m], "c" [N s/m], "x_body" [m], "road" (the road's
        ``to_dict()``), "deflection", "preload" [N], "name"}``.

        Raises:
            InputError: the road has no ``to_dict()`` (a user's road object).
        """
        road_d = getattr(self.road, "to_dict", None)
        if not callable(road_d):
            raise InputError(f"{self!r} cannot be described by a dict: its road "
                             f"{self.road!r} has no to_dict() (use a pinmm.road profile)")
        return {"type": self.kind, "k": self.k, "c": self.c, "x_body": self.x_body,
                "road": road_d(), "deflection": self.deflection, "preload": self.preload,
                "name": self.name}

    @classmethod
    def from_dict(cls, d: dict) -> "SpringDamper":
        """The element that :meth:`to_dict` describes (see :func:`force_from_dict`).

        d: the dict of :meth:`to_dict` (SI units).
        """
        return force_from_dict(d)

    def __repr__(self) -> str:
        return (f"SpringDamper(k={self.k:g} N/m, c={self.c:g} N s/m, x_body={self.x_body:g} m, "
                f"deflection={self.deflection!r}, name={self.name!r})")


def _central_slope_derivative(road, X: float, h: float = 1e-5) -> float:
    """d(slope)/dX [1/m] by a central difference (for roads without ``curvature``)."""
    s = road.slope(np.array([X - h, X + h]))
    return float((s[1] - s[0]) / (2 * h))


class WeightCompensation(VehiclePointForce):
    """The upward force m_B g [N] at the vehicle CoM (x_body = 0) that cancels the vehicle's
    weight: y is measured from the static equilibrium of the vehicle alone, so the equations
    of motion never contain m_B g (MODEL.md, "Bodies"). Its work cancels that of the
    vehicle's weight, so it is not counted in the work integrals."""

    name = "weight compensation"
    #: The element cancels the vehicle's weight: energy balances leave both out.
    cancels_vehicle_weight = True

    def __init__(self, weight: float):
        self.weight = _number(weight, "weight", "N", ">= 0")
        self.x_body = 0.0

    def vertical_force(self, t, x, y, psi, dx, dy, dpsi) -> float:
        """m_B g [N], whatever the state. t: time [s]; x, y [m], psi [rad]: the vehicle pose in
        {S}; dx, dy [m/s], dpsi [rad/s]: its rates."""
        return self.weight

    def without_weight(self, energy, y):
        """energy - m_B g y [J]: an energy [J] whose gravity potential counts the vehicle's
        weight m_B g [N] at the heave y [m] (Pinocchio's, gravity -g Y in {S}), with that
        weight taken out, as this element cancels it (floats or numpy arrays of one shape)."""
        return energy - self.weight * y

    def jacobians(self, t, q, qd):
        """Zero (the size of q): the force is constant. t: time [s]; q, qd: the configuration
        (5,) [m, m, rad, rad, rad] and its rates [m/s, rad/s]."""
        n = len(q)
        return np.zeros((n, n)), np.zeros((n, n))

    def __repr__(self) -> str:
        return f"WeightCompensation(weight={self.weight:g} N)"


class Traction:
    """The horizontal traction f [N] in {S} at the rear axle point (world position
    (x - b cos psi, y - b sin psi)): the unknown of the x row that keeps xdd = 0. Its
    generalized force is f [1, 0, b sin psi, 0, 0] (MODEL.md, "Forces"); ``nv`` is the number
    of generalized coordinates (5; 3 + n for an arm with n joints)."""

    name = "traction"

    def __init__(self, b: float, nv: int = 5):
        self.b = _number(b, "b", "m")
        self.nv = _size(nv)
        self._tail = (0.0,) * (self.nv - 3)

    def direction(self, psi: float) -> np.ndarray:
        """d(generalized force)/df (nv,) [1, 0, b sin psi, 0 ..] [-, -, m, - ..] at the pitch
        psi [rad]."""
        return np.array((1.0, 0.0, self.b * math.sin(psi)) + self._tail)

    def generalized_force(self, q, f: float) -> np.ndarray:
        """f [1, 0, b sin psi, 0 ..] (nv,) [N, N, N m, N m ..] for the traction f [N].

        q: the configuration (5,) [m, m, rad, rad, rad] (its pitch q[2] is used); f: the
        traction [N].
        """
        return as_scalar(f, "f") * self.direction(float(q[2]))

    def power(self, psi, dx, dpsi, f):
        """f (dx + b sin(psi) dpsi) [W] at the pitch psi [rad], forward speed dx [m/s], pitch
        rate dpsi [rad/s] and traction f [N] (floats, or numpy arrays of one shape)."""
        sp = np.sin(psi) if type(psi) is np.ndarray else math.sin(psi)
        return f * (dx + self.b * sp * dpsi)

    def __repr__(self) -> str:
        return f"Traction(b={self.b:g} m)"


#: Force elements :func:`force_from_dict` can rebuild, by their ``to_dict()["type"]``.
FORCE_TYPES = {"spring_damper": SpringDamper}


def force_from_dict(d) -> ForceElement:
    """The force element that ``element.to_dict()`` describes
    (``force_from_dict(e.to_dict()) == e`` for the built-ins of :data:`FORCE_TYPES`).

    Args:
        d: the dict, with ``"type"`` (a key of :data:`FORCE_TYPES`) and the element's
            constructor arguments in SI units (a road as its ``to_dict()``).

    Raises:
        InputError: not a dict, an unknown ``"type"`` (the message lists the known ones), or
            arguments the element refuses (ParameterError for an invalid number).
    """
    if not isinstance(d, dict) or d.get("type") not in FORCE_TYPES:
        raise InputError(f"a force element dict needs a 'type' among {list(FORCE_TYPES)}, "
                         f"got {d!r} (a user's element without a to_dict() cannot be rebuilt)")
    args = {k: v for k, v in d.items() if k != "type"}
    if isinstance(args.get("road"), dict):
        args["road"] = road_from_dict(args["road"])
    try:
        return FORCE_TYPES[d["type"]](**args)
    except TypeError as exc:
        raise InputError(f"force element dict {d!r} has the wrong keys for type "
                         f"{d['type']!r}: {exc}") from None


def check_force_element(element, nv: int = 5):
    """Return ``element`` if it has a callable ``generalized_force``; else raise InputError
    (``nv``: the number of generalized forces it must return, for the message)."""
    if not callable(getattr(element, "generalized_force", None)):
        raise InputError(f"a force element needs a generalized_force(t, q, qd) method "
                         f"returning {nv} generalized forces [N, N, N m{', N m' * (nv - 3)}]; "
                         f"got {element!r}")
    return element


def call_force(element, t, q, qd) -> np.ndarray:
    """The generalized force (5,) [N, N, N m, N m, N m] of ``element`` at time t [s] and
    state q (5,), qd (5,), checked: an element that fails or returns other than five numbers
    (len(q) numbers: 3 + n for an arm with n joints) raises an InputError naming it and the
    time."""
    try:
        Q = element.generalized_force(t, q, qd)
    except Exception as exc:  # noqa: BLE001 - a user's element failing is reported with its name
        raise InputError(f"force element {element!r} failed at t = {t:.6g} s: {exc}") from exc
    try:
        return as_vector(Q, f"generalized_force of {element!r}", len(q))
    except InputError as exc:
        raise InputError(f"{exc} (at t = {t:.6g} s)") from None


#: Relative step of the central differences in :func:`numerical_jacobians`: the truncation
#: error is O(h^2) and the rounding error O(eps / h); h = eps^(1/3) balances them, giving about
#: 1e-10 relative accuracy for smooth elements (the tests require 1e-8).
_FD_STEP = float(np.finfo(float).eps ** (1.0 / 3.0))


def numerical_jacobians(element, t: float, q, qd, size: int = 5):
    """(dQ/dq, dQ/dqd) (5x5 each) of ``element`` by central differences, with the step
    h_i = eps^(1/3) max(1, |z_i|) per coordinate (about 1e-10 relative accuracy for smooth
    elements).

    element: the force element; t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad]
    and its rates [m/s, rad/s] (``size`` numbers each: 3 + n for an arm with n joints).
    size: the number of generalized coordinates.
    """
    q = as_vector(q, "q", size)
    qd = as_vector(qd, "qd", size)
    out = []
    for which in (0, 1):
        J = np.zeros((size, size))
        base = (q, qd)[which]
        for i in range(size):
            h = _FD_STEP * max(1.0, abs(base[i]))
            zp, zm = base.copy(), base.copy()
            zp[i] += h
            zm[i] -= h
            if which == 0:
                Qp, Qm = call_force(element, t, zp, qd), call_force(element, t, zm, qd)
            else:
                Qp, Qm = call_force(element, t, q, zp), call_force(element, t, q, zm)
            J[:, i] = (Qp - Qm) / (zp[i] - zm[i])
        out.append(J)
    return out[0], out[1]


class ForceSet:
    """The force elements acting on one system.

    Args:
        params: the parameters (k1, c1, k2, c2 [N/m, N s/m], a, b [m], m_B [kg], g [m/s^2]).
        road: the road under the wheels (``height(X)`` [m], ``slope(X)`` [m/m]).
        deflection: "small_angle" or "exact" spring deflections.
        user: the user's force elements.
        nv: the number of generalized coordinates (5; 3 + n for an arm with n joints): the
            size of every generalized force.

    Attributes:
        suspension: (rear, front) :class:`SpringDamper` (k1, c1 at -b; k2, c2 at a - b).
        weight: the :class:`WeightCompensation`.
        traction: the :class:`Traction` (the unknown of the x row).
        user: the user's elements (any objects with ``generalized_force``).
    """

    def __init__(self, params: Params, road, deflection: str = "small_angle", user=(),
                 nv: int = 5):
        """Args: params: the parameters (k1, c1, k2, c2, a, b, m_B, g); road: the road under the
        wheels; deflection: 'small_angle' or 'exact'; user: the user's force elements; nv: the
        number of generalized coordinates."""
        p = params
        self.params = p
        self.deflection = deflection
        self.nv = _size(nv)
        self.road = check_road(road)
        pre = p.static_preload
        self.suspension = (
            SpringDamper(p.k1, p.c1, -p.b, road, deflection, pre[0], "rear suspension (k1, c1)"),
            SpringDamper(p.k2, p.c2, p.a - p.b, road, deflection, pre[1],
                         "front suspension (k2, c2)"))
        self.weight = WeightCompensation(p.m_B * p.g)
        self.traction = Traction(p.b, self.nv)
        if user is None:
            user = ()
        if not isinstance(user, (list, tuple)):
            raise InputError(f"forces must be a list of force elements, got {user!r}")
        self.user = tuple(check_force_element(e, self.nv) for e in user)

    @property
    def elements(self) -> tuple:
        """Every element except the traction: suspension (rear, front), weight, user's."""
        return (*self.suspension, self.weight, *self.user)

    def vehicle_point_forces(self, include_weight: bool = True) -> tuple:
        """The elements that are vertical point forces on the vehicle (summed as scalars),
        in the order rear, front, weight, user's.

        include_weight: include the weight compensation.
        """
        els = (*self.suspension, self.weight) if include_weight else self.suspension
        return els + tuple(e for e in self.user if isinstance(e, VehiclePointForce))

    def general_forces(self) -> tuple:
        """The user's elements that are not vertical point forces on the vehicle."""
        return tuple(e for e in self.user if not isinstance(e, VehiclePointForce))

    def generalized_force(self, t: float, q, qd, include_weight: bool = True) -> np.ndarray:
        """Sum of the elements' generalized forces (5,) [N, N, N m, N m, N m] (the traction
        excluded: it is an unknown).

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s]. include_weight: add the weight compensation m_B g (the raw Pinocchio equations
        need it; the vehicle-alone ones and MobileManipulator's public dynamics do not).
        """
        q = as_vector(q, "q", self.nv)
        qd = as_vector(qd, "qd", self.nv)
        Q = np.zeros(self.nv)
        for e in self.elements:
            if e is self.weight and not include_weight:
                continue
            Q += call_force(e, t, q, qd)
        return Q

    def jacobians(self, t: float, q, qd, include_weight: bool = True):
        """(dQ/dq, dQ/dqd) (5x5 each) of the sum: analytical where an element gives them,
        else by :func:`numerical_jacobians`.

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s]. include_weight: as for generalized_force (its Jacobian is zero).
        """
        q = as_vector(q, "q", self.nv)
        qd = as_vector(qd, "qd", self.nv)
        Jq, Jv = np.zeros((self.nv, self.nv)), np.zeros((self.nv, self.nv))
        for e in self.elements:
            if e is self.weight and not include_weight:
                continue
            jac = e.jacobians(t, q, qd) if callable(getattr(e, "jacobians", None)) else None
            if jac is None:
                jac = numerical_jacobians(e, t, q, qd, self.nv)
            Jq += np.asarray(jac[0], dtype=float)
            Jv += np.asarray(jac[1], dtype=float)
        return Jq, Jv

    def suspension_forces(self, t: float, q, qd) -> tuple[float, float]:
        """(F1 rear, F2 front) [N], vertical in {S}, excluding the preload.

        t: time [s]; q, qd: the configuration (5,) [m, m, rad, rad, rad] and its rates [m/s,
        rad/s].
        """
        r, f = self.suspension
        args = (t, q[0], q[1], q[2], qd[0], qd[1], qd[2])
        return float(r.vertical_force(*args)), float(f.vertical_force(*args))

    def with_road(self, road) -> "ForceSet":
        """The same forces on another road: the suspension, and every user element that has a
        ``with_road(road)`` method (e.g. a :class:`SpringDamper`); the others are shared."""
        user = [e.with_road(road) if callable(getattr(e, "with_road", None)) else e
                for e in self.user]
        return ForceSet(self.params, road, self.deflection, user, self.nv)

    def __repr__(self) -> str:
        return (f"ForceSet(suspension={list(self.suspension)}, weight={self.weight!r}, "
                f"traction={self.traction!r}, user={list(self.user)})")
