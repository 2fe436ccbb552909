"""Reproduce the paper's Section VI (Figs. 3-16 and every numerical claim) into a folder.

:func:`reproduce` runs Examples 1 and 2 with and without dynamic interaction, Example 2 past
the paper's 10 s to where each run stops (``EX2_END_T`` = 14 s at most; both elbow branches,
with and without interaction: impasse, arm singular or target out of reach), the speed sweep of
Figs. 13-16 in the time domain and as a linear frequency response (:mod:`pinmm.linear`),
compares the built-in controllers of :mod:`pinmm.control` on Examples 1 and 2 at gains of the
same closed-loop bandwidth (3 Hz, critically damped; with and without interaction, without
torque limits and with 110 % of the servo run's torque demand after its start-up transient,
t = 1-10 s, and a sweep of that limit from 80 to 120 %), runs the suspension design study
(stiffness scale x heave damping ratio x speed on ISO 8608 class C, with and without
interaction, in two batched calls: :mod:`.design`), writes every figure as PNG,
the runs as CSV, the sweeps as JSON and a ``report.md`` that sets each claim of the paper
beside the number this model gives. Nothing is tuned to the paper: the model's numbers are
reported as they come out.

Definitions used throughout (also written into the report):

* amplitude: half the peak-to-peak value (:func:`pinmm.studies.amplitude`, extremes refined
  by a parabola through the neighbouring samples);
* Example 1 steady state: the last ``EX1_WINDOW`` = 4 s of the 10 s run (6-10 s), also the
  steady-state window of every run's extremes;
* Example 2 early / late windows: ``EX2_EARLY`` = 2-5 s and ``EX2_LATE`` = 6.5-9.5 s, on the
  raw signal and on its oscillatory part (signal minus its centred moving mean over one road
  period lambda / v; the late window ends half a period before 10 s so that mean is defined);
* crossover speed: where (amplitude with) - (amplitude without) changes sign, by linear
  interpolation between the two neighbouring sweep speeds;
* peak: an interior local maximum of an amplitude curve (never an end of the speed range);
* start-up samples: the first ``START_STEPS`` = 2 samples of a run; whole-run extremes that
  lie there are named as start-up values;
* reach margin: the distance of the end-effector target from the arm base to the nearest
  limit of the reach [|l1 - l2|, l1 + l2] (:func:`reach_margin`; negative outside).

Units and labels of quantities come from the signal registry (:data:`pinmm.signals.SIGNALS`).

Modules (one concept each; data flows down the list):

* :mod:`.definitions` run length, windows, start-up samples, quantities and their display
  (from the signal registry);
* :mod:`.measures` amplitudes, oscillatory part, crossovers, peaks, extremes, reach margin;
* :mod:`.controllers` the compared controllers, their gains of one bandwidth and the
  end-effector error of a run under one;
* :mod:`.runs` the simulations, sweeps and linear analyses the report needs, on one executor;
* :mod:`.design` the suspension design study's grid, its batched runs and their outputs;
* :mod:`.numbers` the numbers computed from them (``numbers.json``);
* :mod:`.claims` the paper's claims and how each is judged;
* :mod:`.text` number formatting, markdown tables and short stop reasons;
* :mod:`.markdown` the ``report.md`` writer;
* :mod:`.figures` the report's own figures (the servo margin of Example 2 to its end);
* :mod:`.files` figures, HTML animations, CSV and JSON files;
* :mod:`.pipeline` :func:`reproduce` and :class:`ReproduceResult`.

The command ``pinmm reproduce`` is :mod:`pinmm.cli.reproduce`.
"""

from .claims import CLAIM_IDS, PAPER, TOLERANCES, Claim, build_claims
from .definitions import (DEFAULT_SPEEDS, EX1_WINDOW, EX2_EARLY, EX2_END_T, EX2_LATE,
                          LINEAR_SPEEDS, START_STEPS, STEADY_WINDOW, T_END)
from .files import FIGURE_FILES, HTML_FILES
from .markdown import write_report
from .measures import (crossovers, extreme, largest_sample, local_peaks, oscillation,
                       reach_margin, vehicle_natural_frequencies, window_amplitude)
from .numbers import compute_numbers
from .pipeline import ReproduceResult, reproduce
from .text import NUMBER_RE, markdown_table

__all__ = ["reproduce", "ReproduceResult", "Claim", "build_claims", "compute_numbers",
           "write_report", "markdown_table", "crossovers", "local_peaks", "largest_sample",
           "extreme", "oscillation", "window_amplitude", "reach_margin",
           "vehicle_natural_frequencies", "PAPER", "TOLERANCES", "CLAIM_IDS", "FIGURE_FILES",
           "HTML_FILES", "NUMBER_RE", "EX1_WINDOW", "STEADY_WINDOW", "EX2_EARLY", "EX2_LATE",
           "EX2_END_T", "START_STEPS", "T_END", "DEFAULT_SPEEDS", "LINEAR_SPEEDS"]
