"""Physical parameters of the mobile manipulator (the paper's Table I).

All values are SI. Symbols follow the paper (Naderi, Meghdari, Durali, Robotica 2001) so that
users can compare term by term; ``wavelength`` is the paper's lambda.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field, fields

from .errors import ParameterError

__all__ = ["Params"]


def _p(default: float, unit: str, doc: str, rule: str, bound: float):
    return field(default=default, metadata={"unit": unit, "doc": doc, "rule": rule,
                                            "bound": bound})


@dataclass(frozen=True)
class Params:
    """Parameters of the vehicle, suspension, arm, road and task (Table I defaults, SI units).

    Every field is validated on construction; an invalid value raises
    :class:`pinmm.ParameterError` naming the field, the value and the rule; an unknown field
    name (``Params(zz=1)``) is a ParameterError naming it and listing the valid names. Each
    field has a physical bound on its magnitude (:meth:`bounds`: e.g. k1 <= 1e9 N/m, a <= 1e3
    m), far beyond any vehicle pinmm models but small enough that no derived quantity
    overflows.

    Attributes:
        m_B: vehicle (sprung) mass [kg].
        I_G: vehicle central moment of inertia about Z [kg m^2].
        a: wheelbase, distance between the rear and front axles [m].
        b: distance from the rear axle to the vehicle CoM along the body x-axis [m], 0 <= b <= a.
        c: x-coordinate of the arm base {0} in the vehicle frame {B} [m].
        e: y-coordinate of the arm base {0} in {B} [m].
        k1: rear spring stiffness [N/m].
        k2: front spring stiffness [N/m].
        c1: rear damper coefficient [N s/m].
        c2: front damper coefficient [N s/m].
        l1: length of link 1 [m].
        l2: length of link 2 [m].
        m1: mass of link 1, a point mass at its midpoint [kg].
        m2: mass of link 2, a point mass at its midpoint [kg].
        U0: road amplitude [m].
        wavelength: road wavelength (the paper's lambda) [m].
        v: forward speed of the vehicle [m/s].
        v_f: tracking speed of the end effector along its line [m/s].
        g: gravitational acceleration, along -Y of {S} [m/s^2].

    Example:
        >>> from pinmm import Params
        >>> p = Params()
        >>> p.m_B + p.m1 + p.m2
        27.0
        >>> Params(k1=-1.0)
        Traceback (most recent call last):
        ...
        pinmm.errors.ParameterError: k1 = -1.0 [N/m] is invalid: must be > 0 (rear spring stiffness)
    """

    m_B: float = _p(20.0, "kg", "vehicle mass", "positive", 1e6)
    I_G: float = _p(2.0, "kg m^2", "vehicle central inertia about Z", "positive", 1e8)
    a: float = _p(1.0, "m", "wheelbase", "positive", 1e3)
    b: float = _p(0.4, "m", "rear axle to CoM distance", "in [0, a]", 1e3)
    c: float = _p(0.2, "m", "arm base x in {B}", "finite", 1e3)
    e: float = _p(0.2, "m", "arm base y in {B}", "finite", 1e3)
    k1: float = _p(1200.0, "N/m", "rear spring stiffness", "positive", 1e9)
    k2: float = _p(800.0, "N/m", "front spring stiffness", "positive", 1e9)
    c1: float = _p(120.0, "N s/m", "rear damper coefficient", "nonnegative", 1e8)
    c2: float = _p(80.0, "N s/m", "front damper coefficient", "nonnegative", 1e8)
    l1: float = _p(0.7, "m", "length of link 1", "positive", 1e3)
    l2: float = _p(0.7, "m", "length of link 2", "positive", 1e3)
    m1: float = _p(4.0, "kg", "mass of link 1", "positive", 1e6)
    m2: float = _p(3.0, "kg", "mass of link 2", "positive", 1e6)
    U0: float = _p(0.03, "m", "road amplitude", "nonnegative", 1e2)
    wavelength: float = _p(0.3, "m", "road wavelength", "positive", 1e6)
    v: float = _p(0.3, "m/s", "vehicle forward speed", "nonnegative", 1e3)
    v_f: float = _p(0.3, "m/s", "end-effector tracking speed", "nonnegative", 1e3)
    g: float = _p(9.81, "m/s^2", "gravitational acceleration", "nonnegative", 1e3)

    def __post_init__(self) -> None:
        for f in fields(self):
            raw = getattr(self, f.name)
            unit, doc, rule = f.metadata["unit"], f.metadata["doc"], f.metadata["rule"]
            if isinstance(raw, bool):
                raise ParameterError(f"{f.name} = {raw!r} is invalid: must be a number [{unit}]")
            try:
                val = float(raw)
            except (TypeError, ValueError):
                raise ParameterError(
                    f"{f.name} = {raw!r} is invalid: must be a number [{unit}] ({doc})"
                ) from None
            object.__setattr__(self, f.name, val)

            def bad(why: str) -> ParameterError:
                return ParameterError(f"{f.name} = {val!r} [{unit}] is invalid: {why} ({doc})")

            if not math.isfinite(val):
                raise bad("must be finite")
            if rule == "positive" and not val > 0.0:
                raise bad("must be > 0")
            if rule == "nonnegative" and not val >= 0.0:
                raise bad("must be >= 0")
            bound = f.metadata["bound"]
            if abs(val) > bound:
                where = f"<= {bound:g}" if rule != "finite" else f"within +-{bound:g}"
                raise bad(f"must be {where} {unit}, the physical bound of pinmm.Params")
        if not 0.0 <= self.b <= self.a:
            raise ParameterError(
                f"b = {self.b!r} [m] is invalid: must lie in [0, a] = [0, {self.a!r}] "
                "(the CoM lies between the axles)"
            )

    # --- derived quantities -------------------------------------------------------------
    @property
    def arm_mass(self) -> float:
        """Mass of the two links, m1 + m2 [kg]."""
        return self.m1 + self.m2

    @property
    def total_mass(self) -> float:
        """Mass of the whole system, m_B + m1 + m2 [kg]."""
        return self.m_B + self.m1 + self.m2

    @property
    def static_preload(self) -> tuple[float, float]:
        """Static wheel loads (N1, N2) that carry the vehicle's weight alone [N] (lever rule:
        m_B g (a - b)/a at the rear, m_B g b/a at the front)."""
        w = self.m_B * self.g
        return (w * (self.a - self.b) / self.a, w * self.b / self.a)

    def replace(self, **changes) -> "Params":
        """A copy with some fields changed (validated), e.g. ``p.replace(k1=1500.0)``."""
        _check_names(changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the fields, in Table I order of this class."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def bounds(cls) -> dict[str, float]:
        """The physical bound on each field's magnitude, in its unit (e.g. ``{'k1': 1e9,
        ...}``): a value beyond it is refused."""
        return {f.name: f.metadata["bound"] for f in fields(cls)}

    @classmethod
    def units(cls) -> dict[str, str]:
        """Unit of each field, e.g. ``{'k1': 'N/m', ...}``."""
        return {f.name: f.metadata["unit"] for f in fields(cls)}

    def to_dict(self) -> dict[str, float]:
        """The fields as a plain dict [SI units]."""
        return {name: getattr(self, name) for name in self.field_names()}

    @classmethod
    def from_assignments(cls, assignments, base: "Params | None" = None) -> "Params":
        """Parse ``["k1=1500", "c1=100"]`` (command-line ``--set``) onto ``base`` (Table I).

        Args:
            assignments: iterable of ``"NAME=VALUE"`` strings, NAME a field of Params and VALUE
                a number in that field's SI unit (e.g. k1 [N/m]).
            base: the parameters the changes are applied to (default None: Table I).

        Raises:
            ParameterError: an item without ``=``, a VALUE that is not a number, or an unknown
                NAME / invalid value (from :meth:`replace`).
        """
        base = base if base is not None else cls()
        changes: dict[str, float] = {}
        for item in assignments:
            name, sep, value = str(item).partition("=")
            name = name.strip()
            if not sep:
                raise ParameterError(f"--set expects NAME=VALUE, got {item!r}")
            try:
                changes[name] = float(value)
            except ValueError:
                raise ParameterError(
                    f"{name} = {value!r} is invalid: must be a number"
                ) from None
        return base.replace(**changes)


def _check_call(args: tuple, kwargs: dict) -> None:
    """ParameterError for a call ``Params(*args, **kwargs)`` that the dataclass __init__ would
    refuse with a raw TypeError: an unknown name, too many values, a value given twice."""
    names = Params.field_names()
    if len(args) > len(names):
        raise ParameterError(f"Params takes at most {len(names)} positional values "
                             f"({', '.join(names)}), got {len(args)}")
    _check_names(kwargs)
    twice = sorted(set(names[:len(args)]) & set(kwargs))
    if twice:
        raise ParameterError(f"parameter(s) {twice} given both by position and by name")


def _checked_init(init):
    @functools.wraps(init)  # keeps the dataclass signature for help() and inspect
    def __init__(self, *args, **kwargs):
        _check_call(args, kwargs)
        init(self, *args, **kwargs)
    return __init__


Params.__init__ = _checked_init(Params.__init__)


def _check_names(values: dict) -> None:
    """ParameterError naming the keys of ``values`` that are not fields of Params."""
    valid = Params.field_names()
    unknown = sorted(set(values) - set(valid), key=str)
    if unknown:
        raise ParameterError(f"unknown parameter(s) {unknown}; valid names are {list(valid)}")
