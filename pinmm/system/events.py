"""Event functions: what :mod:`pinmm.integrate` watches on every accepted integrator step.

An event function g(t, s) fires where it falls from > 0 to <= 0 (a function that starts a
segment at 0 fires only once it has been > 0: the gap of a wheel that has just lifted off,
the load of an undamped wheel that has just landed). Functions come in groups evaluated
together (the two wheels); each component names its :class:`Event`: the kind, the wheel or
joint it concerns and what the driver does when it fires:

* ``"switch"``: the mode changes there (a lift-off, a touchdown, a torque limit saturating or
  releasing) and the integrator restarts from the located state in the new mode;
* ``"stop"``: the run ends there (the impasse).

``values(t, S)`` evaluates the group on arrays (t (m,) [s], S (n, m) states, as a step's dense output
gives them): the driver scans a step's interpolant with it, so that a function that dips below
zero and comes back inside one step is found. An event without ``values`` (``scan=False``:
one that costs a model evaluation, such as the servo margin) is checked at the step ends.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["Event", "EventFunction", "Mode"]


@dataclass(frozen=True)
class Mode:
    """The discrete state of a run, handed to the right-hand side (never kept on a problem).

    Attributes:
        airborne: per wheel (rear, front), True while it is off the road.
        saturated: per arm joint, True while its torque limit clips the controller's torque
            (tracked only when the switches are located).
    """

    airborne: tuple = (False, False)
    saturated: tuple = ()

    def with_saturated(self, joint: int, value: bool) -> "Mode":
        """This mode with joint index ``joint`` (0-based) saturated (``value`` True) or not."""
        s = list(self.saturated)
        s[joint] = bool(value)
        return Mode(self.airborne, tuple(s))


@dataclass(frozen=True)
class Event:
    """One event that fired: its ``kind`` ("lift-off", "touchdown", "saturated", "released",
    "impasse"), the wheel (0 rear, 1 front) or joint (1-based) ``index`` it concerns (None for
    the impasse), and its ``action`` ("switch" or "stop")."""

    kind: str
    index: int | None
    action: str = "switch"


@dataclass(frozen=True)
class EventFunction:
    """A group of k watched functions g_j(t, s), each firing from > 0 to <= 0.

    Attributes:
        events: the k :class:`Event` s the components stand for.
        value: ``(t [s], s) -> (k,)`` array.
        values: ``(t (m,) [s], S (n, m)) -> (k, m)`` on arrays, or None (checked at step ends
            only, e.g. the servo margin, which costs a model evaluation).
        floors: (k,) noise floors in the components' units at rtol 1e-9, atol 1e-12 (None: 0;
            the driver scales them with looser tolerances), see :meth:`floor_values`.
        ends: for a group without ``values``: ``(t (K,) [s], S (n, K)) -> (k, K)``, the values
            at the ends of K accepted steps at once, each the bits of ``value`` there (the
            group is still checked at the step ends only, not scanned), or None (``value``
            step by step).
    """

    events: tuple
    value: Callable = field(repr=False)
    values: Callable | None = field(default=None, repr=False)
    floors: tuple | None = None
    ends: Callable | None = field(default=None, repr=False)

    def floor_values(self) -> np.ndarray:
        """(k,) the components' noise floors (0 where none is given): a component that starts
        a segment within its floor of 0 is armed only once it has been above it."""
        if self.floors is None:
            return np.zeros(len(self.events))
        return np.asarray(self.floors, dtype=float)
