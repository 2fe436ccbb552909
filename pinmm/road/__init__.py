"""Road profiles: the ground height under each wheel.

A road is any object with ``height(X)`` and ``slope(X)`` (vectorised over X [m] in {S},
returning [m] and [m/m]). pinmm's own profiles derive from :class:`Road` (curvature, sums with
``+``, ``describe()``, ``to_dict()``/:func:`road_from_dict`, ``extent``/``require``):

- :class:`HarmonicRoad` (the paper's sine road), :class:`HarmonicSumRoad`, :class:`FlatRoad`;
- :class:`ISO8608Road`: seeded ISO 8608 random roads (classes A-H or a G_d(n0) value);
- :class:`MeasuredRoad`: samples interpolated by a C2 cubic spline (also from a CSV file);
- :class:`Bump` (half cosine) and :class:`Ramp` (smooth step);
- :class:`RoadSum`: ``road1 + road2``;
- :func:`road_from_spec`: roads from the CLI's text form (e.g. ``"iso8608:C:seed=3"``).
"""

from .base import Road, RoadSum, check_road, check_run
from .harmonic import FlatRoad, HarmonicRoad, HarmonicSumRoad
from .iso8608 import ISO8608_CLASSES, ISO8608_N0, ISO8608Road
from .measured import MeasuredRoad
from .shapes import Bump, Ramp
from .spec import ROAD_SPEC_HELP, ROAD_TYPES, road_from_dict, road_from_spec

__all__ = ["Road", "RoadSum", "HarmonicRoad", "HarmonicSumRoad", "FlatRoad", "ISO8608Road",
           "ISO8608_CLASSES", "ISO8608_N0", "MeasuredRoad", "Bump", "Ramp", "road_from_spec",
           "road_from_dict", "ROAD_SPEC_HELP", "ROAD_TYPES", "check_road", "check_run"]
