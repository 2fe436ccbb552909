"""Road profiles: the ground height under each wheel.

A road is any object with ``height(X)`` and ``slope(X)`` (vectorised over X [m] in {S},
returning [m] and [m/m]).
"""

from .harmonic import FlatRoad, HarmonicRoad, HarmonicSumRoad, check_road

__all__ = ["HarmonicRoad", "HarmonicSumRoad", "FlatRoad", "check_road"]
