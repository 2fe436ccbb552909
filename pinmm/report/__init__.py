"""Reproduce the paper's Section VI (Figs. 3-16 and every numerical claim) into a folder.

:func:`reproduce` runs Examples 1 and 2 with and without dynamic interaction, the speed sweep of
Figs. 13-16 in the time domain and as a linear frequency response (:mod:`pinmm.linear`),
writes every figure as PNG, the runs as CSV, the sweeps as JSON and a ``report.md`` that sets
each claim of the paper beside the number this model gives. Nothing is tuned to the paper: the
model's numbers are reported as they come out.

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
  lie there are named as start-up values.

Modules (one concept each; data flows down the list):

* :mod:`.definitions` run length, windows, start-up samples, quantities and display units;
* :mod:`.measures` amplitudes, oscillatory part, crossovers, peaks, extremes;
* :mod:`.runs` the simulations, sweeps and linear analyses the report needs, on one executor;
* :mod:`.numbers` the numbers computed from them (``numbers.json``);
* :mod:`.claims` the paper's claims and how each is judged;
* :mod:`.text` number formatting and markdown tables;
* :mod:`.markdown` the ``report.md`` writer;
* :mod:`.files` figures, HTML animations, CSV and JSON files;
* :mod:`.pipeline` :func:`reproduce` and :class:`ReproduceResult`.

The command ``pinmm reproduce`` is :mod:`pinmm.cli.reproduce`.
"""

from .claims import CLAIM_IDS, PAPER, TOLERANCES, Claim, build_claims
from .definitions import (DEFAULT_SPEEDS, EX1_WINDOW, EX2_EARLY, EX2_LATE, LINEAR_SPEEDS,
                          START_STEPS, STEADY_WINDOW, T_END)
from .files import FIGURE_FILES, HTML_FILES
from .markdown import write_report
from .measures import (crossovers, extreme, largest_sample, local_peaks, oscillation,
                       vehicle_natural_frequencies, window_amplitude)
from .numbers import compute_numbers
from .pipeline import ReproduceResult, reproduce
from .text import NUMBER_RE, markdown_table

__all__ = ["reproduce", "ReproduceResult", "Claim", "build_claims", "compute_numbers",
           "write_report", "markdown_table", "crossovers", "local_peaks", "largest_sample",
           "extreme", "oscillation", "window_amplitude", "vehicle_natural_frequencies", "PAPER",
           "TOLERANCES", "CLAIM_IDS", "FIGURE_FILES", "HTML_FILES", "NUMBER_RE", "EX1_WINDOW",
           "STEADY_WINDOW", "EX2_EARLY", "EX2_LATE", "START_STEPS", "T_END", "DEFAULT_SPEEDS",
           "LINEAR_SPEEDS"]
