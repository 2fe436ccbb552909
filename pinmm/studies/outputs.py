"""The outputs of a parameter study: what one run contributes to a row of the table.

An output is either ``"statistic:signal"`` (a statistic of any signal of the registry
:data:`pinmm.signals.SIGNALS` over the run's steady-state window) or a run-level quantity.

Statistics over the window (the last ``window`` seconds of the record, in the signal's SI unit):

- ``amplitude``: half the peak-to-peak value, extremes refined by a parabola
  (:func:`pinmm.studies.amplitude`);
- ``rms``: root mean square about the mean, sqrt(1/T int (s - mean)^2 dt) (trapezoidal rule);
- ``mean``: the time average 1/T int s dt (trapezoidal rule);
- ``max``, ``min``, ``max_abs``: the extreme samples (not refined).

Run-level outputs (over the whole run, [0, t_end]):

- ``airborne_time`` [s]: time off the road summed over both wheels (the rear and the front
  wheel separately: ``airborne_time_rear``, ``airborne_time_front``);
- ``lift_offs`` [-]: number of lift-off events (both wheels);
- ``nfev`` [-]: right-hand-side evaluations; ``wall_time`` [s]: the run's wall time (these two
  differ from one machine, or one repetition, to the next);
- ``status``: always a column of the table (so is ``message``); listing it is allowed.

A value that cannot be computed is None (an empty cell, pandas NA), never NaN, and the row's
message says why: the run stopped before t_end (the window, or the run, is not covered), the
signal is missing (``servo_margin`` without interaction) or not finite in the window (``cop``
while both wheels are off the road).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..signals import SIGNALS, unit
from .amplitude import amplitude

__all__ = ["Output", "STATISTICS", "RUN_OUTPUTS", "ALWAYS", "parse_output", "parse_outputs",
           "evaluate", "covers"]

#: Statistics of a signal over the window.
STATISTICS = ("amplitude", "rms", "max", "min", "max_abs", "mean")
#: Run-level outputs and their units, from the registry's quantities ("status" is text).
RUN_OUTPUTS = {n: unit(n) for n in ("airborne_time", "airborne_time_rear",
                                    "airborne_time_front", "lift_offs", "nfev", "wall_time",
                                    "status")}
#: Columns every table has, whether listed or not.
ALWAYS = ("status", "message")
_INTEGER = ("lift_offs", "nfev")
_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy < 2 has only trapz


@dataclass(frozen=True)
class Output:
    """One output column: ``name`` (the column), ``statistic`` and ``signal`` (None for a
    run-level output), ``unit`` (SI, the signal's for a statistic) and ``integer``."""

    name: str
    statistic: str | None
    signal: str | None
    unit: str
    integer: bool = False


def parse_output(text, where: str = "outputs") -> Output:
    """The :class:`Output` named by ``text``; InputError naming ``where`` for an unknown one."""
    if not isinstance(text, str):
        raise InputError(f"{where}: {text!r} is not an output name (a string such as "
                         "'amplitude:y' or 'airborne_time')")
    if text in RUN_OUTPUTS:
        return Output(text, None, None, RUN_OUTPUTS[text], text in _INTEGER)
    stat, sep, name = text.partition(":")
    if not sep:
        raise InputError(f"{where}: unknown output {text!r}; an output is 'statistic:signal' "
                         f"(statistics {', '.join(STATISTICS)}) or one of "
                         f"{', '.join(RUN_OUTPUTS)}")
    if stat not in STATISTICS:
        raise InputError(f"{where}: unknown statistic {stat!r} in {text!r}; valid: "
                         f"{', '.join(STATISTICS)}")
    if name not in SIGNALS or name == "t":
        raise InputError(f"{where}: unknown signal {name!r} in {text!r}; valid: "
                         f"{', '.join(n for n in SIGNALS if n != 't')}")
    return Output(text, stat, name, SIGNALS[name].unit)


def parse_outputs(outputs, where: str = "outputs") -> tuple[Output, ...]:
    """The outputs of a list of names ``outputs`` (at least one, no repeats; "status" is
    dropped: it is always a column); errors name ``where`` (e.g. "outputs")."""
    if isinstance(outputs, str) or not hasattr(outputs, "__iter__"):
        raise InputError(f"{where} must be a list of output names, got {outputs!r}")
    names = list(outputs)
    parsed = [parse_output(n, f"{where}[{i}]") for i, n in enumerate(names)]
    seen = set()
    for p in parsed:
        if p.name in seen:
            raise InputError(f"{where}: {p.name!r} is listed twice")
        seen.add(p.name)
    parsed = [p for p in parsed if p.name not in ALWAYS]
    if not parsed:
        raise InputError(f"{where} is empty: list at least one output, e.g. 'amplitude:y'")
    return tuple(parsed)


def covers(result, t_end: float) -> bool:
    """True when the record of ``result`` reaches ``t_end`` [s] (within one sample interval:
    the paper's fixed-step method ends on its last whole step)."""
    t = result.t
    return t.size >= 1 and float(t[-1]) >= t_end - result.dt * (1.0 + 1e-9)


def _statistic(stat: str, s: np.ndarray, t: np.ndarray, window: float) -> float:
    if stat == "amplitude":
        return amplitude(s, t, window)
    start = int(np.searchsorted(t, t[-1] - window - 1e-12))
    w, tw = s[start:], t[start:]
    if stat == "max":
        return float(np.max(w))
    if stat == "min":
        return float(np.min(w))
    if stat == "max_abs":
        return float(np.max(np.abs(w)))
    span = float(tw[-1] - tw[0])
    mean = float(_trapezoid(w, tw) / span)
    if stat == "mean":
        return mean
    return math.sqrt(max(0.0, float(_trapezoid((w - mean) ** 2, tw) / span)))


def _run_level(name: str, result):
    contact = result.contact  # None under bilateral contact: the wheels never leave the road
    air = np.zeros(2) if contact is None else contact.airborne_time
    if name == "airborne_time":
        return float(np.sum(air))
    if name == "airborne_time_rear":
        return float(air[0])
    if name == "airborne_time_front":
        return float(air[1])
    if name == "lift_offs":
        return 0 if contact is None else int(sum(1 for e in contact.events
                                                 if e[2] == "lift-off"))
    if name == "nfev":
        return int(result.nfev)
    return float(result.wall_time)  # wall_time


def evaluate(result, outputs: tuple[Output, ...], window: float, t_end: float):
    """The ``outputs`` of one :class:`pinmm.SimulationResult` ``result`` over the last
    ``window`` [s] of a run of ``t_end`` [s].

    Returns:
        (values, notes): ``values`` maps each output name to a float (int for counts) or None;
        ``notes`` lists, for the None values, why (one short phrase each).
    """
    values: dict[str, float | int | None] = {o.name: None for o in outputs}
    if not covers(result, t_end):
        last = float(result.t[-1]) if result.t.size else 0.0
        return values, [f"outputs empty: the run stopped at t = {last:.6g} s, before t_end = "
                        f"{t_end:g} s (the window is the last {window:g} s)"]
    notes = []
    t = result.t
    cache: dict[str, np.ndarray | None] = {}
    for o in outputs:
        if o.statistic is None:
            values[o.name] = _run_level(o.name, result)
            continue
        if o.signal not in cache:
            cache[o.signal] = SIGNALS[o.signal].values(result)
        s = cache[o.signal]
        if s is None:
            notes.append(f"{o.name} empty: this run has no {o.signal} "
                         f"({SIGNALS[o.signal].description})")
            continue
        start = int(np.searchsorted(t, t[-1] - window - 1e-12))
        if not np.all(np.isfinite(s[start:])):
            notes.append(f"{o.name} empty: {o.signal} is not finite in the window "
                         f"({SIGNALS[o.signal].description})")
            continue
        values[o.name] = _statistic(o.statistic, s, t, window)
    return values, notes
