"""Studies: amplitudes and speed sweeps (and, on top of them, parameter studies)."""

from .amplitude import amplitude
from .study import Study
from .sweep import SWEEP_OUTPUTS, steady_window, sweep

__all__ = ["amplitude", "steady_window", "sweep", "SWEEP_OUTPUTS", "Study"]
