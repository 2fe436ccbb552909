"""The optional parts of a :class:`pinmm.SimulationResult`, one record each.

A run has a part only when it applies, and then every field of the part is filled:

- :class:`ContactRecord` (``result.contact``): unilateral wheel contact (MODEL.md, "Wheel
  contact"): which wheel is on the road, the wheel heights, the located lift-offs and
  touchdowns, the time each wheel spent in the air. None under bilateral contact (the paper's
  wheels glued to the road: always in contact, at the road's height, no events).
- :class:`ControllerRecord` (``result.controller``): the arm driven by a controller's torques
  (``simulate(..., controller=...)``). None under the servo constraint.
- :class:`ServoRecord` (``result.servo``): the servo-constrained system with dynamic
  interaction, whose margin det S / det S(0) stops a run at an impasse. None under a
  controller and without interaction.
- :class:`PaperRecord` (``result.paper``): the paper's Section V scheme (``method="paper"``).
- :class:`ArmRecord` (``result.arm``): a URDF arm of 3 joints holding the tool angle
  (MODEL.md, "Real arms from a URDF"): its joint names, the third torque, the tool angle and
  its error. None for the paper's arm and for a 2-joint arm (whose q, qd, qdd keep 5 columns).

The per-sample arrays of a record are signals of :data:`pinmm.signals.SIGNALS` (their
``part`` names the record, field and column), so ``result.signal("contact1")``, the table,
the CSV and JSON columns and the plots reach them as they reach the result's own arrays; a
record's other fields are its ``to_dict()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import InputError
from ..signals import SIGNALS

__all__ = ["ContactRecord", "ControllerRecord", "ServoRecord", "PaperRecord", "ArmRecord",
           "RECORDS", "WHEELS", "airborne_time"]

#: The wheels, by index (0 rear, 1 front), as contact events name them.
WHEELS = ("rear", "front")
_CONTACT_KINDS = ("lift-off", "touchdown")
_SWITCH_KINDS = ("saturated", "released")


def _same(a, b) -> bool:
    """Equal values: arrays by shape and value, sequences item by item (private)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def _brief(v) -> str:
    if isinstance(v, np.ndarray):
        return f"array{v.shape}" if v.size > 4 else repr(v.tolist())
    if isinstance(v, tuple) and len(v) > 3:
        return f"({len(v)} items)"
    return repr(v)


class _Record:
    """What every record shares: equality by value (arrays by ``np.array_equal``), a short
    repr, the arrays' signals (from the registry) and ``to_dict()`` of the other fields."""

    #: The attribute of SimulationResult that holds the record.
    name = ""

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in fields(self))

    __hash__ = None

    def __repr__(self) -> str:
        inner = ", ".join(f"{f.name}={_brief(getattr(self, f.name))}" for f in fields(self))
        return f"{type(self).__name__}({inner})"

    @classmethod
    def columns(cls) -> dict[str, tuple[str, ...]]:
        """field -> the names of its signals (one per column, in order; one name for a field
        of shape (N,)), from :data:`pinmm.signals.SIGNALS`."""
        out: dict[str, list] = {}
        for s in SIGNALS.values():
            if s.part and s.part[0] == cls.name:
                out.setdefault(s.part[1], []).append((s.part[2] or 0, s.name))
        return {k: tuple(n for _, n in sorted(v)) for k, v in out.items()}

    def to_dict(self) -> dict:  # pragma: no cover - overridden
        """The JSON-safe fields that are not per-sample arrays (those are signals)."""
        return {}


def _check_dict(d, what: str, where: str) -> dict:
    if not isinstance(d, dict):
        raise InputError(f"{where}: {what} = {d!r:.60} is invalid: must be an object (or null "
                         "when the run has no such part)")
    return d


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def airborne_time(events, end: float) -> np.ndarray:
    """Time [s] each wheel (rear, front) spent off the road over [0, end] [s], from the
    located ``events`` (t [s], wheel (0, 1, "rear" or "front"), "lift-off" | "touchdown") in
    time order; a wheel airborne at the start has its lift-off at t = 0, one airborne at the
    end counts up to ``end``.

    events: the contact events; end: the end of the run [s] (its last sample, or its located
    stop past it).
    """
    total = np.zeros(2)
    since = [None, None]
    for te, w, kind in events:
        w = WHEELS.index(w) if isinstance(w, str) else int(w)
        if kind == "lift-off":
            since[w] = te
        elif since[w] is not None:
            total[w] += te - since[w]
            since[w] = None
    for i in (0, 1):
        if since[i] is not None:
            total[i] += max(0.0, end - since[i])
    return total


def _changes(t, flags) -> list[tuple[float, int, bool]]:
    """(t [s], column, new value) at each sample where a column of ``flags`` (N, k) changes,
    and at t[0] for a column that starts True, in time order (private)."""
    flags = np.asarray(flags, dtype=bool)
    out = [(float(t[0]), j, True) for j in range(flags.shape[1]) if flags.size and flags[0, j]]
    for i, j in zip(*np.nonzero(flags[1:] != flags[:-1])):
        out.append((float(t[i + 1]), int(j), bool(flags[i + 1, j])))
    return sorted(out, key=lambda e: (e[0], e[1]))


@dataclass(frozen=True, eq=False, repr=False)
class ContactRecord(_Record):
    """Unilateral wheel contact over a run of N samples (MODEL.md, "Wheel contact").

    Attributes:
        in_contact: (N, 2) bool, rear and front wheel on the road (signals ``contact1``,
            ``contact2``).
        wheel_heights: (N, 2) Z1, Z2 [m] in {S}: the road height while in contact, the free
            wheel's otherwise (signals ``Z1``, ``Z2``).
        events: the located lift-offs and touchdowns in time order, each (t [s], "rear" |
            "front", "lift-off" | "touchdown"); a wheel airborne at t = 0 has its lift-off
            at t = 0.
        airborne_time: (2,) [s] each wheel spent off the road, up to the run's end.
    """

    in_contact: np.ndarray
    wheel_heights: np.ndarray
    events: tuple
    airborne_time: np.ndarray

    name = "contact"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "in_contact", np.asarray(self.in_contact, dtype=bool))
        set_(self, "wheel_heights", np.asarray(self.wheel_heights, dtype=float))
        set_(self, "events", tuple((float(te), WHEELS[w] if not isinstance(w, str) else w,
                                    str(kind)) for te, w, kind in self.events))
        set_(self, "airborne_time", np.asarray(self.airborne_time, dtype=float))

    @classmethod
    def from_events(cls, in_contact, wheel_heights, events, end: float) -> "ContactRecord":
        """The record of the located ``events`` (t [s], wheel 0 | 1 | name, kind), the
        airborne time counted up to ``end`` [s] (:func:`airborne_time`).

        in_contact: (N, 2) bool; wheel_heights: (N, 2) [m]; events: the contact events up to
        the run's end; end: the run's end [s].
        """
        return cls(in_contact, wheel_heights, events, airborne_time(events, end))

    @classmethod
    def from_samples(cls, t, in_contact, wheel_heights) -> "ContactRecord":
        """The record of sampled states only (a CSV file): the events are the samples where
        a wheel's state changes (so located to the sampling interval, not exactly), the
        airborne time counted from them up to the last sample.

        t: (N,) sample times [s]; in_contact: (N, 2) bool; wheel_heights: (N, 2) [m].
        """
        events = [(te, j, "lift-off" if on else "touchdown")
                  for te, j, on in _changes(t, ~np.asarray(in_contact, dtype=bool))]
        return cls.from_events(in_contact, wheel_heights, events, float(t[-1]) if len(t)
                               else 0.0)

    def to_dict(self) -> dict:
        """``events`` (lists) and ``airborne_time`` [s]."""
        return {"events": [list(e) for e in self.events],
                "airborne_time": [float(v) for v in self.airborne_time]}

    @classmethod
    def from_dict(cls, d, arrays: dict, where: str, end: float) -> "ContactRecord":
        """The record of ``to_dict()``'s ``d`` and its arrays (field -> array), validated;
        a missing ``airborne_time`` is counted from the events up to ``end`` [s].

        d: the saved fields; arrays: ``in_contact`` and ``wheel_heights``; where: named in
        errors; end: the run's end [s].
        """
        d = _check_dict(d, "contact", where)
        raw = d.get("events", [])
        if not isinstance(raw, list):
            raise InputError(f"{where}: contact.events = {raw!r:.60} is invalid: must be a list")
        for i, e in enumerate(raw):
            if not (isinstance(e, list) and len(e) == 3 and _finite(e[0]) and e[1] in WHEELS
                    and e[2] in _CONTACT_KINDS):
                raise InputError(f"{where}: contact.events[{i}] = {e!r:.60} is invalid: must "
                                 f"be [t [s], one of {list(WHEELS)}, one of "
                                 f"{list(_CONTACT_KINDS)}]")
        air = d.get("airborne_time")
        if air is None:
            return cls.from_events(arrays["in_contact"], arrays["wheel_heights"],
                                   [tuple(e) for e in raw], end)
        if not (isinstance(air, list) and len(air) == 2 and all(_finite(v) and v >= 0
                                                                 for v in air)):
            raise InputError(f"{where}: contact.airborne_time = {air!r:.60} is invalid: must "
                             "be 2 finite times >= 0 [s] (rear, front)")
        return cls(arrays["in_contact"], arrays["wheel_heights"], [tuple(e) for e in raw], air)


@dataclass(frozen=True, eq=False, repr=False)
class ControllerRecord(_Record):
    """The arm driven by a controller's torques over a run of N samples
    (:mod:`pinmm.control`, :mod:`pinmm.formulations.forward`).

    Attributes:
        description: the controller's one-line description.
        spec: its ``to_dict()`` (:func:`pinmm.control.controller_from_dict` rebuilds a
            built-in one); {} for a controller without one (a plain function: it cannot be
            rebuilt from a file).
        torque_limits: (tau1_max, tau2_max) [N m] clipping the commanded torques (one per arm
            joint: three for an arm of 3 joints); inf for no limit (see :attr:`limited`; None
            given to the constructor means (inf, inf)).
        tau_commanded: (N, n) the controller's torques before the limits [N m] (signals
            ``tau1_cmd``, ``tau2_cmd`` (, ``tau3_cmd``)); n = 2 for the paper's arm.
        saturated: (N, n) bool, a limit clips the torque (``saturated1``, ``saturated2``
            (, ``saturated3``)).
        theta_d: (N, n) the desired joint angles [rad]: the inverse kinematics of the target
            at the measured vehicle pose (``theta1_d``, ``theta2_d`` (, ``theta3_d``)).
        ee_error_line: (N, 2) the end-effector error along and across the line (across =
            +90 deg from the direction of travel) [m] (``ee_error_along``,
            ``ee_error_across``).
        switches: the located torque-limit switches, each (t [s], joint 1 | 2, "saturated" |
            "released") (``simulate(..., locate_switches=True)``; empty otherwise).
    """

    description: str
    spec: dict
    torque_limits: tuple
    tau_commanded: np.ndarray
    saturated: np.ndarray
    theta_d: np.ndarray
    ee_error_line: np.ndarray
    switches: tuple = ()

    name = "controller"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "description", str(self.description))
        set_(self, "spec", dict(self.spec))
        n = np.shape(self.tau_commanded)[1] if np.ndim(self.tau_commanded) == 2 else 2
        limits = (math.inf,) * n if self.torque_limits is None else self.torque_limits
        set_(self, "torque_limits", tuple(float(v) for v in limits))
        for f in ("tau_commanded", "theta_d", "ee_error_line"):
            set_(self, f, np.asarray(getattr(self, f), dtype=float))
        set_(self, "saturated", np.asarray(self.saturated, dtype=bool))
        set_(self, "switches", tuple((float(te), int(j), str(kind))
                                     for te, j, kind in self.switches))

    @property
    def limited(self) -> bool:
        """True when a torque limit is finite (``simulate(..., torque_limits=...)``)."""
        return any(math.isfinite(v) for v in self.torque_limits)

    def to_dict(self) -> dict:
        """``description``, ``spec``, ``torque_limits`` [N m] (null without limits) and
        ``switches`` (lists)."""
        return {"description": self.description, "spec": self.spec,
                "torque_limits": list(self.torque_limits) if self.limited else None,
                "switches": [list(sw) for sw in self.switches]}

    @classmethod
    def from_dict(cls, d, arrays: dict, where: str) -> "ControllerRecord":
        """The record of ``to_dict()``'s ``d`` and its arrays (field -> array), validated.

        d: the saved fields; arrays: ``tau_commanded``, ``saturated``, ``theta_d``,
        ``ee_error_line``; where: named in errors.
        """
        d = _check_dict(d, "controller", where)
        desc, spec = d.get("description", ""), d.get("spec") or {}
        if not isinstance(desc, str):
            raise InputError(f"{where}: controller.description = {desc!r:.60} is invalid: "
                             "must be a string")
        if not isinstance(spec, dict):
            raise InputError(f"{where}: controller.spec = {spec!r:.60} is invalid: must be an "
                             "object (the controller's to_dict())")
        limits = d.get("torque_limits")
        n = np.shape(arrays["tau_commanded"])[1] if np.ndim(arrays["tau_commanded"]) == 2 else 2
        if limits is not None and not (isinstance(limits, list) and len(limits) == n
                  and all(_finite(v) and v > 0 for v in limits)):
            raise InputError(f"{where}: controller.torque_limits = {limits!r:.60} is invalid: "
                             f"must be null or {n} finite torques > 0 [N m] (one per joint)")
        switches = d.get("switches", [])
        if not isinstance(switches, list):
            raise InputError(f"{where}: controller.switches = {switches!r:.60} is invalid: "
                             "must be a list")
        for i, sw in enumerate(switches):
            if not (isinstance(sw, list) and len(sw) == 3 and _finite(sw[0])
                    and sw[1] in range(1, n + 1) and not isinstance(sw[1], bool)
                    and sw[2] in _SWITCH_KINDS):
                raise InputError(f"{where}: controller.switches[{i}] = {sw!r:.60} is invalid: "
                                 f"must be [t [s], joint 1 .. {n}, one of "
                                 f"{list(_SWITCH_KINDS)}]")
        return cls(desc, spec, limits, arrays["tau_commanded"], arrays["saturated"],
                   arrays["theta_d"], arrays["ee_error_line"], [tuple(s) for s in switches])

    @staticmethod
    def switches_from_samples(t, saturated) -> list:
        """The switches of sampled flags only (a CSV file): (t [s], joint, kind) at each
        sample where a limit starts or stops clipping (to the sampling interval), one at
        t[0] for a limit that clips there.

        t: (N,) sample times [s]; saturated: (N, 2) bool.
        """
        return [(te, j + 1, "saturated" if on else "released")
                for te, j, on in _changes(t, saturated)]


@dataclass(frozen=True, eq=False, repr=False)
class ServoRecord(_Record):
    """The servo-constrained system with dynamic interaction over a run of N samples
    (MODEL.md, "Servo constraint"): its margin reaching ``impasse_tol`` stops the run with
    status "impasse".

    Attributes:
        margin: (N,) det S / det S(0) [-] (signal ``servo_margin``): 1 at the start, 0 at an
            impasse.
    """

    margin: np.ndarray

    name = "servo"

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", np.asarray(self.margin, dtype=float))

    def to_dict(self) -> dict:
        """{} (the margin is a signal)."""
        return {}

    @classmethod
    def from_dict(cls, d, arrays: dict, where: str) -> "ServoRecord":
        """The record of ``to_dict()``'s ``d`` and its array ``margin``, validated.

        d: the saved fields ({}); arrays: ``margin``; where: named in errors.
        """
        _check_dict(d, "servo", where)
        return cls(arrays["margin"])


@dataclass(frozen=True, eq=False, repr=False)
class PaperRecord(_Record):
    """The paper's Section V scheme (``simulate(..., method="paper")``,
    :mod:`pinmm.paper_scheme`).

    Attributes:
        epsilon: the convergence threshold of its iteration [-] (the paper's 0.01).
        nonconverged_steps: the steps whose iteration hit the cap ``max_iterations`` before
            reaching ``epsilon``.
    """

    epsilon: float
    nonconverged_steps: int

    name = "paper"

    def __post_init__(self) -> None:
        object.__setattr__(self, "epsilon", float(self.epsilon))
        object.__setattr__(self, "nonconverged_steps", int(self.nonconverged_steps))

    def to_dict(self) -> dict:
        """``epsilon`` and ``nonconverged_steps``."""
        return {"epsilon": self.epsilon, "nonconverged_steps": self.nonconverged_steps}

    @classmethod
    def from_dict(cls, d, arrays: dict, where: str) -> "PaperRecord":
        """The record of ``to_dict()``'s ``d``, validated.

        d: the saved fields; arrays: none ({}); where: named in errors.
        """
        d = _check_dict(d, "paper", where)
        eps, n = d.get("epsilon"), d.get("nonconverged_steps", 0)
        if not (_finite(eps) and eps > 0):
            raise InputError(f"{where}: paper.epsilon = {eps!r:.60} is invalid: must be a "
                             "finite number > 0")
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            raise InputError(f"{where}: paper.nonconverged_steps = {n!r:.60} is invalid: must "
                             "be an integer >= 0")
        return cls(eps, n)


@dataclass(frozen=True, eq=False, repr=False)
class ArmRecord(_Record):
    """A URDF arm of 3 joints holding the tool angle over a run of N samples (MODEL.md, "Real
    arms from a URDF"); its joint angles are q[:, 3:6] (signal ``theta3`` for the third).

    Attributes:
        joints: the URDF's names of the active joints theta1, theta2, theta3, root to tip.
        tool_angle_d: phi_d [rad] in {S}, the tool angle the task holds.
        tau3: (N,) the torque on theta3 [N m] (signal ``tau3``; ``tau1``, ``tau2`` are the
            result's own).
        tool_angle: (N,) the tool angle phi [rad] in {S} (wrapped to (-pi, pi]), the
            end-effector frame's x-axis in the X-Y plane (signal ``tool_angle``).
        tool_angle_error: (N,) phi - phi_d wrapped to (-pi, pi] [rad] (``tool_angle_error``).
    """

    joints: tuple
    tool_angle_d: float
    tau3: np.ndarray
    tool_angle: np.ndarray
    tool_angle_error: np.ndarray

    name = "arm"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "joints", tuple(str(j) for j in self.joints))
        set_(self, "tool_angle_d", float(self.tool_angle_d))
        for f in ("tau3", "tool_angle", "tool_angle_error"):
            set_(self, f, np.asarray(getattr(self, f), dtype=float))

    @staticmethod
    def wrap(angle):
        """angle [rad] wrapped to (-pi, pi] (floats or arrays)."""
        return -np.remainder(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi) + np.pi

    @classmethod
    def from_run(cls, joints, tool_angle_d: float, tau3, tool_angle) -> "ArmRecord":
        """The record of a run: the joint names ``joints``, ``tool_angle_d`` = phi_d [rad],
        ``tau3`` the torques on theta3 (N,) [N m] and ``tool_angle`` (N,) [rad] (its error
        computed here)."""
        return cls(joints, tool_angle_d, tau3, tool_angle,
                   cls.wrap(np.asarray(tool_angle, dtype=float) - tool_angle_d))

    def to_dict(self) -> dict:
        """``joints`` and ``tool_angle_d`` [rad]."""
        return {"joints": list(self.joints), "tool_angle_d": self.tool_angle_d}

    @classmethod
    def from_dict(cls, d, arrays: dict, where: str) -> "ArmRecord":
        """The record of ``to_dict()``'s ``d`` and its arrays (``tau3``, ``tool_angle``,
        ``tool_angle_error``), validated. where: named in errors."""
        d = _check_dict(d, "arm", where)
        joints, phi = d.get("joints"), d.get("tool_angle_d")
        if not (isinstance(joints, list) and len(joints) == 3
                and all(isinstance(j, str) for j in joints)):
            raise InputError(f"{where}: arm.joints = {joints!r:.60} is invalid: must be the "
                             "names of the 3 active joints")
        if not _finite(phi):
            raise InputError(f"{where}: arm.tool_angle_d = {phi!r:.60} is invalid: must be a "
                             "finite angle [rad]")
        return cls(joints, phi, arrays["tau3"], arrays["tool_angle"], arrays["tool_angle_error"])


#: The records, by the attribute of SimulationResult that holds each.
RECORDS = {c.name: c for c in (ContactRecord, ControllerRecord, ServoRecord, PaperRecord,
                               ArmRecord)}
