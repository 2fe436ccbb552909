"""The report's definitions: run length, analysis windows, start-up samples, quantities and
their display units. Every other module of :mod:`pinmm.apps.report` reads them from here, and the
markdown writer states them in ``report.md``.

Units and labels are not kept here: each quantity's SI unit, display factor and display unit
come from the signal registry (:data:`pinmm.signals.SIGNALS`). The report only chooses a
decimal prefix where it shows a quantity in other units than the registry's display
(:data:`PREFIXES`: y in mm)."""

from __future__ import annotations

import numpy as np

from ...errors import ReachError, SimulationError
from ...signals import SIGNALS

__all__ = ["T_END", "EX1_WINDOW", "STEADY_WINDOW", "EX2_EARLY", "EX2_LATE", "START_STEPS",
           "DEFAULT_SPEEDS", "LINEAR_SPEEDS", "EX2_END_T", "NAMES", "PREFIXES", "DISPLAY",
           "display", "unit", "ROAD_SPEED_RANGE", "ROAD_TABLE_SPEEDS", "LIFT_OFF_SPEEDS",
           "LIFT_OFF_LINEAR_SPEEDS", "LIFT_OFF_REL_TOL", "LIFT_OFF_T_SETTLE", "LIFT_OFF_DT",
           "ISO_SPEEDS", "ISO_CLASSES", "ISO_EXTRA_CLASSES", "ISO_BAND", "LIKELY_P",
           "P_PRINT_FLOOR", "speed_grid", "CONTROL_BANDWIDTH_HZ", "CONTROL_DAMPING",
           "DEMAND_WINDOW", "LIMIT_FRACTION", "LIMIT_SWEEP", "CONTROL_WINDOW",
           "CONTROL_EXAMPLES", "CONTROLLER_NAMES", "LOST_ERROR", "DESIGN_SCALES", "DESIGN_ZETAS",
           "DESIGN_SPEEDS", "DESIGN_FIGURE_SPEED", "DESIGN_ROAD_CLASS", "DESIGN_SEED",
           "DESIGN_DT"]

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
#: Horizon [s] of the Example 2 runs "to their end" (past the paper's 10 s): every run of
#: Example 2 stops before it (impasse, arm singular or target out of reach).
EX2_END_T = 14.0

#: Speed range [m/s] of the real-road sections (lift-off map and ISO 8608 classes).
ROAD_SPEED_RANGE = (0.05, 1.5)
#: Speeds [m/s] of the real-road tables; every grid of that section contains them exactly.
ROAD_TABLE_SPEEDS = (0.3, 0.7, 1.0, 1.5)
#: Speeds [m/s] of the time-domain lift-off map (root-finding on U0 of bilateral runs, about
#: four runs per speed where a wheel lifts): 12 speeds from 0.05 to 1.5 m/s, the table speeds
#: among them, denser at low speeds where U0 changes fastest and the arm's workspace ends.
LIFT_OFF_SPEEDS = np.array([0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.85, 1.0, 1.25, 1.5])
#: Number of speeds of the linear lift-off map (cheap: one frequency response).
LIFT_OFF_LINEAR_SPEEDS = 300
#: Relative width of the time-domain lift-off bracket on U0.
LIFT_OFF_REL_TOL = 5e-3
#: Settling time [s] and sampling interval [s] of the time-domain lift-off runs (then the
#: smallest wheel load is taken over the sweep's steady window, two road periods, >= 3 s).
LIFT_OFF_T_SETTLE, LIFT_OFF_DT = 5.0, 0.01
#: Number of speeds of the ISO 8608 random response.
ISO_SPEEDS = 200
#: The ISO 8608 classes of the figure and the table.
ISO_CLASSES = ("A", "B", "C", "D", "E")
#: Rougher classes, computed only to say from which class on lift-off becomes likely.
ISO_EXTRA_CLASSES = ("F", "G", "H")
#: Band (n_min, n_max) [cycles/m] of the ISO 8608 roads (the ISO8608Road default).
ISO_BAND = (0.05, 10.0)
#: A lift-off probability P(N1 < 0 or N2 < 0) [-] at or above which lift-off is "likely".
LIKELY_P = 0.01
#: Lift-off probabilities [-] below this are printed as "< 1e-09": a Gaussian tail that far
#: out only says that lift-off is negligible (its digits mean nothing; numbers.json keeps
#: the value as computed).
P_PRINT_FLOOR = 1e-9

#: The controller comparison (MODEL.md "The arm under a controller"): the closed-loop natural
#: frequency [Hz] of every joint loop (above the vehicle's 1.6 and 2.5 Hz modes) ...
CONTROL_BANDWIDTH_HZ = 3.0
#: ... and its damping ratio [-] (critical).
CONTROL_DAMPING = 1.0
#: The torque demand of a servo run: its peak |tau_i| per joint over this window [s], after
#: the start-up transient (the whole-run peak of Example 1 is the t = 0 start-up sample; the
#: slowest coupled mode's envelope has fallen to a few per cent by t = 1 s). Example 2's
#: demand is not stationary (the arm climbs its line), so no later window would do.
DEMAND_WINDOW = (1.0, T_END)
#: Torque limits of the limited runs: this fraction [-] of the demand (per joint, of the
#: servo run of the same example and interaction): 10 % of headroom over the demand.
LIMIT_FRACTION = 1.1
#: The limit sweep: the limited runs (Examples 1 and 2 with interaction, every controller)
#: again at these fractions [-] of the demand, to show where tracking is lost as the limit
#: falls (LIMIT_FRACTION among them: those runs are the table's).
LIMIT_SWEEP = (0.8, 0.9, 1.0, 1.05, 1.1, 1.2)
#: The comparison's error window: the last 4 s of each run [s] (the whole run if shorter).
CONTROL_WINDOW = 4.0
#: The examples of the controller comparison.
CONTROL_EXAMPLES = (1, 2)
#: The compared controllers: key -> name in the report.
CONTROLLER_NAMES = {"ct_coupled": "computed torque, coupled base",
                    "ct_kinematic": "computed torque, kinematic base",
                    "pd_gravity": "PD + gravity"}
#: An end-effector error [m] above which a run has lost the line (its first time is reported).
LOST_ERROR = 0.01


#: The suspension design study (:mod:`pinmm.apps.report.design`): stiffness scales s [-] (k1, k2
#: = s times the parameters' k1, k2).
DESIGN_SCALES = (0.5, 0.75, 1.0, 1.5, 2.0)
#: Damping ratios zeta [-] of the vehicle-alone heave mode.
DESIGN_ZETAS = (0.1, 0.25, 0.5, 0.75, 1.0)
#: Speeds v = v_f [m/s].
DESIGN_SPEEDS = (0.3, 0.65, 1.0)
#: The speed [m/s] of the figure's heat maps (the nearest grid speed is drawn).
DESIGN_FIGURE_SPEED = 0.65
#: The road: ISO 8608 class and phase seed (default band 0.05-10 cycles/m).
DESIGN_ROAD_CLASS, DESIGN_SEED = "C", 0
#: Sampling interval [s] of the runs (T_END = 10 s each; window the last EX1_WINDOW = 4 s).
DESIGN_DT = 0.01


def speed_grid(n: int, marks=ROAD_TABLE_SPEEDS, lo: float = ROAD_SPEED_RANGE[0],
               hi: float = ROAD_SPEED_RANGE[1]) -> np.ndarray:
    """``n`` equally spaced speeds [m/s] from ``lo`` to ``hi`` with each of ``marks`` in it
    exactly: a grid point within 1e-9 m/s of a mark becomes the mark, any other mark is
    added (sorted, without duplicates)."""
    g = np.linspace(lo, hi, int(n))
    extra = []
    for m in marks:
        i = int(np.argmin(np.abs(g - m)))
        if abs(g[i] - m) <= 1e-9:
            g[i] = m
        else:
            extra.append(float(m))
    return np.unique(np.concatenate([g, extra]))


#: The four generalized coordinates the paper plots and the report compares.
NAMES = ("y", "psi", "theta1", "theta2")
#: Decimal prefixes the report puts on a registry display unit: name -> (prefix, factor).
PREFIXES = {"y": ("m", 1e3)}


def _display(name: str) -> tuple[float, str]:
    sig = SIGNALS[name]
    prefix, factor = PREFIXES.get(name, ("", 1.0))
    return sig.display_scale * factor, prefix + sig.display_unit


#: Display factor and unit of each of :data:`NAMES` in the report's tables and text, from the
#: registry (:data:`pinmm.signals.SIGNALS`) and :data:`PREFIXES`: y in mm, angles in deg
#: (numbers.json stays SI).
DISPLAY = {name: _display(name) for name in NAMES}


def display(name: str, x: float) -> tuple[float, str]:
    """(value in display units, unit) of the SI value ``x`` (in the registry unit of signal
    ``name``, e.g. [m] or [rad]): the registry's display factor and unit, with the report's
    prefix of :data:`PREFIXES` (y in mm)."""
    f, u = DISPLAY[name] if name in DISPLAY else _display(name)
    return x * f, u


def unit(name: str) -> str:
    """The SI unit of signal ``name`` (registry), e.g. "N m" for "tau1"."""
    return SIGNALS[name].unit


#: The errors the report turns into a note ("... unavailable") instead of stopping: at the
#: parameters given, a target out of the arm's reach at the operating point (ReachError, a
#: SingularityError included) or a run or linearisation that cannot be carried out
#: (SimulationError). Any other error, an InputError from the report's own call included, is
#: a bug and propagates.
UNAVAILABLE = (ReachError, SimulationError)
