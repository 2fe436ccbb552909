"""The one registry of output quantities (signals): name, unit, plot label, how computed.

Every per-sample output of a :class:`pinmm.SimulationResult` is listed here once. Results
(CSV/JSON columns and their units), plots (axis labels, display units), sweeps (which
amplitudes exist), the report and the command line read this table; nothing else keeps its own
list of names and units.

A signal's ``get(result)`` reads the samples (N,) from any object with the
:class:`SimulationResult` attributes (``q``, ``qd``, ``tau1``, ...), in SI units; ``display``
gives the factor and unit used on plots (angles in degrees). The signals of a result's optional
parts live in its sub-records (``result.contact``, ``result.controller``, ``result.servo``):
their ``part`` says where (e.g. ``("contact", "in_contact", 0)`` for ``contact1``), and ``get``
gives None when the result has no such record.

>>> SIGNALS["psi"].unit, SIGNALS["psi"].display_unit
('rad', 'deg')
>>> [s.name for s in signals_with_unit("N m")]
['tau1', 'tau2', 'tau3', 'tau1_cmd', 'tau2_cmd', 'tau3_cmd']

A URDF arm of 3 joints (MODEL.md, "Real arms from a URDF") adds the optional signals of its
third joint (``theta3``, ``dtheta3``, ``ddtheta3``: the columns of q, qd, qdd; ``tau3``,
``tool_angle``, ``tool_angle_error`` of ``result.arm``; ``tau3_cmd``, ``saturated3``,
``theta3_d`` of ``result.controller``): :data:`JOINT3_SIGNALS`, absent (None) otherwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import InputError

__all__ = ["Signal", "SIGNALS", "signal", "signals_with_unit", "CSV_SIGNALS", "SWEEP_SIGNALS",
           "COORDINATE_NAMES", "load_margin", "QUANTITIES", "TEXT_QUANTITIES", "quantity",
           "unit", "units", "JOINT3_SIGNALS"]

#: The generalized coordinates, in order (MODEL.md).
COORDINATE_NAMES = ("x", "y", "psi", "theta1", "theta2")
_COORD_UNITS = ("m", "m", "rad", "rad", "rad")
_COORD_TEX = ("x", "y", r"\psi", r"\theta_1", r"\theta_2")
_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Signal:
    """One output quantity.

    Attributes:
        name: its key (CSV column, ``amplitudes`` key, ``quantity`` name).
        unit: SI unit of the stored samples, e.g. "m", "rad", "N m".
        description: what it is, with its frame (e.g. "heave of the vehicle CoM in {S}").
        get: ``get(result) -> (N,)`` samples in ``unit``.
        symbol: plot symbol (matplotlib mathtext allowed).
        display_scale, display_unit: plots show ``display_scale * samples`` in
            ``display_unit`` (angles in degrees).
        sweep: True if a time-domain sweep can give its steady-state amplitude.
        optional: True if a result may lack it (``get`` returns None then).
        part: where a signal of a sub-record lives: (record, field, column), e.g.
            ``("contact", "in_contact", 0)`` for ``result.contact.in_contact[:, 0]`` (column
            None for a field of shape (N,)); () for the result's own arrays.
    """

    name: str
    unit: str
    description: str
    get: Callable
    symbol: str = ""
    display_scale: float = 1.0
    display_unit: str = ""
    sweep: bool = False
    optional: bool = False
    part: tuple = ()

    def __post_init__(self) -> None:
        if not self.display_unit:
            object.__setattr__(self, "display_unit", self.unit)
        if not self.symbol:
            object.__setattr__(self, "symbol", self.name)

    @property
    def label(self) -> str:
        """Axis label with the display unit, e.g. "$\\psi$ [deg]"."""
        return f"{self.symbol} [{self.display_unit}]"

    @property
    def amplitude_label(self) -> str:
        """Axis label of the signal's amplitude, e.g. "amplitude of $\\psi$ [deg]"."""
        return f"amplitude of {self.symbol} [{self.display_unit}]"

    @property
    def header(self) -> str:
        """CSV header cell, e.g. "psi [rad]"."""
        return f"{self.name} [{self.unit}]"

    def values(self, result) -> np.ndarray | None:
        """The samples (N,) in ``unit`` as a float array (None for a missing optional one).

        Args:
            result: the :class:`pinmm.SimulationResult` the samples are read from.
        """
        v = self.get(result)
        return None if v is None else np.asarray(v, dtype=float)

    def display(self, result) -> np.ndarray:
        """The samples (N,) in the display unit ``display_unit`` (a new float array).

        Args:
            result: the :class:`pinmm.SimulationResult` the samples are read from.

        Raises:
            InputError: the result lacks this (optional) signal.
        """
        v = self.values(result)
        if v is None:
            raise self.absent(result)
        return self.display_scale * v

    def absent(self, result=None) -> InputError:
        """The error for a result that lacks this (optional) signal: it names the signal,
        what it is and, for a signal of a sub-record, the record that is None (or, for a
        third joint's signal, that the run's arm has 2 joints).

        result: the result asked (None: not named)."""
        if self.part and result is not None and getattr(result, self.part[0], None) is not None:
            why = ": the run's arm has 2 joints"
        elif self.part:
            why = f": result.{self.part[0]} is None"
        else:
            why = ": the run's arm has 2 joints" if self.name in JOINT3_SIGNALS else ""
        return InputError(f"this result has no {self.name!r} ({self.description}){why}")


def _col(attr: str, j: int):
    return lambda r: getattr(r, attr)[:, j]


def _col_if(attr: str, j: int):
    """Column j of ``result.<attr>``, None when it has fewer columns (the third arm joint)."""
    def get(r):
        a = getattr(r, attr)
        return a[:, j] if np.ndim(a) == 2 and np.shape(a)[1] > j else None
    return get


def _in_record(name: str, unit: str, description: str, record: str, attr: str,
               j: int | None = None, **kw) -> Signal:
    """The signal ``name`` held by ``result.<record>.<attr>`` (its column j, or the whole
    (N,) field for j None); None for a result without that record."""
    def get(r):
        rec = getattr(r, record, None)
        if rec is None:
            return None
        a = np.asarray(getattr(rec, attr), dtype=float)
        if j is None:
            return a
        return a[:, j] if a.ndim == 2 and a.shape[1] > j else None  # (the third joint's)
    return Signal(name, unit, description, get, optional=True, part=(record, attr, j), **kw)


def load_margin(loads) -> np.ndarray:
    """2 min(N1, N2) / (N1 + N2) [-] of wheel loads (N, 2) [N] (MODEL.md, "Stability
    measures"); 0 where the loads sum to <= 0 (nothing carries the vehicle)."""
    loads = np.asarray(loads, dtype=float)
    total = loads.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        m = 2.0 * loads.min(axis=1) / total
    return np.where(total > 0.0, np.maximum(m, 0.0), 0.0)


def _load_margin(r):
    return load_margin(r.wheel_loads)


def _cop(r):
    loads = np.asarray(r.wheel_loads, dtype=float)
    total = loads.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(total > 0.0, r.params.a * loads[:, 1] / total, np.nan)


#: The coordinates' signals: (name prefix, unit suffix, description prefix, the result's
#: field, the TeX accent) of the coordinate, its rate and its acceleration.
_ORDERS = (("", "", "", "q", ""), ("d", "/s", "rate of ", "qd", r"\dot "),
           ("dd", "/s^2", "acceleration of ", "qdd", r"\ddot "))


def _coordinate(order: tuple, name: str, unit: str, tex: str, get, description: str,
                **kw) -> Signal:
    """The signal of a coordinate ``name`` [``unit``] (its TeX ``tex``), or of its rate or
    acceleration (``order``, one of :data:`_ORDERS`), read by ``get``; an angle is shown in
    degrees."""
    prefix, suffix, what, _, dots = order
    angle = unit == "rad"
    return Signal(prefix + name, unit + suffix, what + description, get,
                  symbol=f"${dots}{{{tex}}}$" if prefix or tex.startswith("\\") else name,
                  display_scale=_DEG if angle else 1.0,
                  display_unit=("deg" + suffix) if angle else unit + suffix, **kw)


def _build() -> dict[str, Signal]:
    s: list[Signal] = [Signal("t", "s", "time", lambda r: r.t)]
    for order in _ORDERS:
        attr = order[3]
        for j, (name, unit, tex) in enumerate(zip(COORDINATE_NAMES, _COORD_UNITS, _COORD_TEX)):
            s.append(_coordinate(order, name, unit, tex, _col(attr, j),
                                 f"the coordinate {name} (MODEL.md)",
                                 sweep=(order[0] == "" and name != "x")))
    s += [_coordinate(order, "theta3", "rad", r"\theta_3", _col_if(order[3], 5),
                      "the third arm joint's angle theta3 (a URDF arm of 3 joints)",
                      optional=True) for order in _ORDERS]
    s += [
        Signal("tau1", "N m", "actuator torque on theta1 (reacts on the vehicle)",
               lambda r: r.tau1, symbol=r"$\tau_1$", sweep=True),
        Signal("tau2", "N m", "actuator torque on theta2", lambda r: r.tau2,
               symbol=r"$\tau_2$", sweep=True),
        _in_record("tau3", "N m", "actuator torque on theta3 (a URDF arm of 3 joints)", "arm",
                   "tau3", symbol=r"$\tau_3$"),
        _in_record("tool_angle", "rad", "tool angle phi: the end-effector frame's x-axis in the "
                   "X-Y plane of {S} (a URDF arm of 3 joints)", "arm", "tool_angle",
                   symbol=r"$\phi$", display_scale=_DEG, display_unit="deg"),
        _in_record("tool_angle_error", "rad", "tool angle minus the task's phi_d, wrapped to "
                   "(-pi, pi] (a URDF arm of 3 joints)", "arm", "tool_angle_error",
                   symbol=r"$\phi - \phi_d$", display_scale=_DEG, display_unit="deg"),
        Signal("traction", "N", "horizontal traction f in {S} at the rear axle",
               lambda r: r.traction, symbol="traction f"),
        Signal("fx", "N", "force of the base on link 1 at {0}, x in {0}", lambda r: r.fx,
               symbol=r"$f_x$"),
        Signal("fy", "N", "force of the base on link 1 at {0}, y in {0}", lambda r: r.fy,
               symbol=r"$f_y$"),
        Signal("F1", "N", "rear suspension force, vertical in {S}, preload excluded",
               _col("suspension_forces", 0), symbol="rear suspension force F1"),
        Signal("F2", "N", "front suspension force, vertical in {S}, preload excluded",
               _col("suspension_forces", 1), symbol="front suspension force F2"),
        Signal("N1", "N", "rear wheel load (preload + F1)", _col("wheel_loads", 0),
               symbol="rear wheel load N1", sweep=True),
        Signal("N2", "N", "front wheel load (preload + F2)", _col("wheel_loads", 1),
               symbol="front wheel load N2", sweep=True),
        Signal("ee_X", "m", "end effector X in {S}", _col("ee", 0), symbol="end effector X"),
        Signal("ee_Y", "m", "end effector Y in {S}", _col("ee", 1), symbol="end effector Y"),
        Signal("ee_error", "m", "distance of the end effector from its target",
               lambda r: r.ee_error, symbol="end-effector error", sweep=True),
        Signal("desired_X", "m", "end-effector target X in {S}", _col("desired", 0),
               symbol="target X"),
        Signal("desired_Y", "m", "end-effector target Y in {S}", _col("desired", 1),
               symbol="target Y"),
        Signal("work", "J", "work of the external forces, traction and actuators since t = 0 "
               "(equals energy - energy[0] only with interaction: without it the arm's "
               "reaction on the vehicle is not applied)", lambda r: r.work, symbol="work"),
        Signal("energy", "J", "kinetic + link gravity energy (vehicle weight excluded; its "
               "change equals the work only with interaction)", lambda r: r.energy,
               symbol="energy"),
        _in_record("servo_margin", "-", "det S / det S(0) of the servo-constrained system "
                   "(0 at an impasse; with interaction only)", "servo", "margin",
                   symbol="servo margin"),
        Signal("load_margin", "-", "wheel-load margin 2 min(N1, N2) / (N1 + N2): 1 for equal "
               "loads, 0 when a wheel carries nothing", _load_margin, symbol="load margin",
               sweep=True),
        Signal("cop", "m", "centre of pressure from the rear axle along the wheelbase, "
               "a N2 / (N1 + N2) (NaN while both wheels are off the road)", _cop,
               symbol="centre of pressure", optional=True),
        _in_record("Z1", "m", "rear wheel height in {S} (the road height while in contact)",
                   "contact", "wheel_heights", 0, symbol="rear wheel height Z1"),
        _in_record("Z2", "m", "front wheel height in {S} (the road height while in contact)",
                   "contact", "wheel_heights", 1, symbol="front wheel height Z2"),
        _in_record("contact1", "-", "rear wheel on the road (1) or airborne (0)",
                   "contact", "in_contact", 0, symbol="rear wheel in contact"),
        _in_record("contact2", "-", "front wheel on the road (1) or airborne (0)",
                   "contact", "in_contact", 1, symbol="front wheel in contact"),
        _in_record("tau1_cmd", "N m", "torque on theta1 commanded by the controller (before "
                   "the limits)", "controller", "tau_commanded", 0,
                   symbol=r"commanded $\tau_1$"),
        _in_record("tau2_cmd", "N m", "torque on theta2 commanded by the controller (before "
                   "the limits)", "controller", "tau_commanded", 1,
                   symbol=r"commanded $\tau_2$"),
        _in_record("tau3_cmd", "N m", "torque on theta3 commanded by the controller (before "
                   "the limits; an arm of 3 joints)", "controller", "tau_commanded", 2,
                   symbol=r"commanded $\tau_3$"),
        _in_record("saturated1", "-", "the theta1 torque limit clips (1) or not (0)",
                   "controller", "saturated", 0, symbol=r"$\tau_1$ saturated"),
        _in_record("saturated2", "-", "the theta2 torque limit clips (1) or not (0)",
                   "controller", "saturated", 1, symbol=r"$\tau_2$ saturated"),
        _in_record("saturated3", "-", "the theta3 torque limit clips (1) or not (0) (an arm "
                   "of 3 joints)", "controller", "saturated", 2, symbol=r"$\tau_3$ saturated"),
        _in_record("ee_error_along", "m", "end-effector error along the line (direction of "
                   "travel)", "controller", "ee_error_line", 0, symbol="error along the line"),
        _in_record("ee_error_across", "m", "end-effector error across the line (+90 deg from "
                   "the direction of travel)", "controller", "ee_error_line", 1,
                   symbol="error across the line"),
        _in_record("theta1_d", "rad", "desired theta1 (inverse kinematics at the measured "
                   "vehicle pose)", "controller", "theta_d", 0, symbol=r"$\theta_{1,d}$",
                   display_scale=_DEG, display_unit="deg"),
        _in_record("theta2_d", "rad", "desired theta2 (inverse kinematics at the measured "
                   "vehicle pose)", "controller", "theta_d", 1, symbol=r"$\theta_{2,d}$",
                   display_scale=_DEG, display_unit="deg"),
        _in_record("theta3_d", "rad", "desired theta3 (inverse kinematics at the measured "
                   "vehicle pose; an arm of 3 joints)", "controller", "theta_d", 2,
                   symbol=r"$\theta_{3,d}$", display_scale=_DEG, display_unit="deg"),
    ]
    return {x.name: x for x in s}


#: The signals of a third arm joint (a URDF arm of 3 joints), absent from other runs.
JOINT3_SIGNALS = ("theta3", "dtheta3", "ddtheta3", "tau3", "tool_angle", "tool_angle_error",
                  "tau3_cmd", "saturated3", "theta3_d")

#: Every signal, by name.
SIGNALS: dict[str, Signal] = _build()
#: The columns of :meth:`SimulationResult.to_csv`, in order.
CSV_SIGNALS: tuple[str, ...] = tuple(SIGNALS)
#: The signals whose steady-state amplitude a time-domain sweep can compute.
SWEEP_SIGNALS: tuple[str, ...] = tuple(n for n, s in SIGNALS.items() if s.sweep)


def _absent(r):
    return None


def _quantity(name, unit, description, symbol=""):
    return Signal(name, unit, description, _absent, symbol=symbol, optional=True)


def _build_quantities() -> dict[str, Signal]:
    q = [
        _quantity("v", "m/s", "travel speed of the vehicle (v_f = v in sweeps)", "v"),
        _quantity("frequency", "Hz", "road excitation frequency f = v / wavelength",
                  "f"),
        _quantity("U0", "m", "road amplitude at which a wheel first leaves the ground",
                  "lift-off road amplitude U0"),
        _quantity("window", "s", "steady-state window of a time-domain sweep speed",
                  "window"),
        _quantity("ee_error_X", "m", "end-effector error X in {S} (ee - desired)",
                  "end-effector error X"),
        _quantity("ee_error_Y", "m", "end-effector error Y in {S} (ee - desired)",
                  "end-effector error Y"),
        _quantity("U1", "m", "road height under the rear wheel", "U1"),
        _quantity("U2", "m", "road height under the front wheel", "U2"),
        _quantity("dU1", "m/s", "time rate of the road height under the rear wheel", "dU1"),
        _quantity("dU2", "m/s", "time rate of the road height under the front wheel", "dU2"),
        _quantity("lift_off_probability", "-", "probability that a wheel is unloaded "
                  "(N1 < 0 or N2 < 0) at a random instant", "P(N1 < 0 or N2 < 0)"),
        _quantity("lift_off_probability_rear", "-", "probability that N1 < 0", "P(N1 < 0)"),
        _quantity("lift_off_probability_front", "-", "probability that N2 < 0",
                  "P(N2 < 0)"),
        _quantity("lift_off_rate_rear", "1/s", "mean rate of rear-wheel lift-offs (Rice)",
                  "rear lift-off rate"),
        _quantity("lift_off_rate_front", "1/s", "mean rate of front-wheel lift-offs (Rice)",
                  "front lift-off rate"),
        _quantity("wheel_load_correlation", "-", "correlation coefficient of N1 and N2",
                  "N1-N2 correlation"),
        _quantity("status", "", "why a run or speed stopped ('finished' when it did not)",
                  "status"),
        _quantity("airborne_time", "s", "time off the road over a run, both wheels summed",
                  "airborne time"),
        _quantity("airborne_time_rear", "s", "time the rear wheel is off the road over a run",
                  "rear airborne time"),
        _quantity("airborne_time_front", "s", "time the front wheel is off the road over a "
                  "run", "front airborne time"),
        _quantity("lift_offs", "-", "number of lift-off events of a run (both wheels)",
                  "lift-offs"),
        _quantity("nfev", "-", "right-hand-side evaluations of a run", "nfev"),
        _quantity("wall_time", "s", "wall-clock time of a run (differs from one machine, or "
                  "one repetition, to the next)", "wall time"),
        _quantity("wheel", "", "which wheel leaves the ground first ('rear' or 'front')",
                  "wheel"),
        _quantity("row", "", "row of a linear model's system matrix [A B; C D]: a state's "
                  "rate d(name)/dt or an output", "row"),
    ]
    return {x.name: x for x in q}


#: Quantities of the other result objects (sweeps, linear models, random responses, the
#: lift-off map) that are not per-sample signals of a simulation: index axes (``v``),
#: the linear model's inputs and end-effector error components, probabilities and rates.
#: Their ``get`` reads nothing (``values`` gives None).
QUANTITIES: dict[str, Signal] = _build_quantities()
#: Text quantities (a CSV writes them as they are, not as numbers).
TEXT_QUANTITIES = ("status", "wheel", "row")


def quantity(name: str) -> Signal:
    """The :class:`Signal` or quantity called ``name`` (:data:`SIGNALS`, then
    :data:`QUANTITIES`); a ``"statistic:signal"`` name (e.g. ``"rms:y"``) is its signal's
    quantity (same unit and display unit). An unknown name raises InputError listing the
    valid ones.

    name: the quantity's name, e.g. "traction", "v", "ee_error_X" or "amplitude:psi".
    """
    if isinstance(name, str) and ":" in name:
        name = name.partition(":")[2]
    if isinstance(name, str) and name in SIGNALS:
        return SIGNALS[name]
    if isinstance(name, str) and name in QUANTITIES:
        return QUANTITIES[name]
    raise InputError(f"unknown quantity {name!r}; valid names: {list(SIGNALS)} and "
                     f"{list(QUANTITIES)}")


def unit(name: str) -> str:
    """The SI unit of the signal or quantity ``name`` (see :func:`quantity`), e.g. "N m" for
    "tau1", "m/s" for "v", "rad" for "rms:psi".

    name: the quantity's name.
    """
    return quantity(name).unit


def units(names) -> tuple[str, ...]:
    """The SI units of ``names`` (an iterable of names, see :func:`unit`), in order."""
    return tuple(unit(n) for n in names)


def signal(name: str) -> Signal:
    """The :class:`Signal` called ``name``; an unknown name raises InputError listing the
    valid ones."""
    try:
        return SIGNALS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown signal {name!r}; valid names: {list(SIGNALS)}") from None


def signals_with_unit(unit: str) -> list[Signal]:
    """The signals stored in ``unit`` (e.g. "N m")."""
    return [s for s in SIGNALS.values() if s.unit == unit]
