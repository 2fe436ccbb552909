"""Studies: amplitudes and speed sweeps (and, on top of them, parameter studies), the lift-off
map and the batched runs."""

from .amplitude import amplitude
from .batch import run_batch
from .liftoff import lift_off_map
from .study import Study
from .sweep import SWEEP_OUTPUTS, speed_runs, steady_window, sweep

__all__ = ["amplitude", "steady_window", "sweep", "speed_runs", "SWEEP_OUTPUTS", "Study",
           "lift_off_map", "run_batch"]
