"""Integration: the one event-driven driver of every formulation (:mod:`.driver`).

Stop reasons (``status``): "finished", "impasse", "left workspace", "arm singular",
"singular" (the Schur complement numerically singular without an impasse crossing),
"controller_error", "integrator failed".
"""

from ..formulations.servo import IMPASSE_TOL
from .driver import INTEGRATORS, SCAN_POINTS, Trajectory, hermite_min, integrate

__all__ = ["INTEGRATORS", "IMPASSE_TOL", "SCAN_POINTS", "Trajectory", "integrate", "hermite_min"]
