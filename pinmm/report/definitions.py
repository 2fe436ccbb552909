"""The report's definitions: run length, analysis windows, start-up samples, quantities and
their display units. Every other module of :mod:`pinmm.report` reads them from here, and the
markdown writer states them in ``report.md``."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["T_END", "EX1_WINDOW", "STEADY_WINDOW", "EX2_EARLY", "EX2_LATE", "START_STEPS",
           "DEFAULT_SPEEDS", "LINEAR_SPEEDS", "NAMES", "DISPLAY", "display"]

#: Duration of each example run [s] (the paper's figures span 10 s).
T_END = 10.0
#: Example 1 steady-state window: the last 4 s of the run [s].
EX1_WINDOW = 4.0
#: The steady-state window (start, end) [s] of every example run: the last ``EX1_WINDOW``.
STEADY_WINDOW = (T_END - EX1_WINDOW, T_END)
#: Example 2 early and late windows [s] (start, end).
EX2_EARLY = (2.0, 5.0)
EX2_LATE = (6.5, 9.5)
#: Start-up samples: the first ``START_STEPS`` samples of a run (t < START_STEPS dt). The
#: paper's Section V scheme starts the arm rates and accelerations at zero, so its first
#: finite-difference step is an artefact; the exact runs start from y = psi = 0, the
#: equilibrium of the vehicle alone, so their first samples are a start-up transient.
START_STEPS = 2
#: Default speeds of the time-domain sweep [m/s].
DEFAULT_SPEEDS = np.linspace(0.05, 1.0, 20)
#: Number of speeds of the linear sweep (same range as the time sweep).
LINEAR_SPEEDS = 400

#: The four generalized coordinates the paper plots and the report compares.
NAMES = ("y", "psi", "theta1", "theta2")
#: Display factor and unit of each: y in mm, angles in deg (numbers.json stays SI).
DISPLAY = {"y": (1e3, "mm"), "psi": (180.0 / math.pi, "deg"),
           "theta1": (180.0 / math.pi, "deg"), "theta2": (180.0 / math.pi, "deg")}


def display(name: str, x: float) -> tuple[float, str]:
    """(value in display units, unit) of the SI value ``x`` [m or rad] of quantity ``name``."""
    f, unit = DISPLAY[name]
    return x * f, unit
