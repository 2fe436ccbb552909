"""The unit tables that lived outside pinmm.signals now come from its registry: the study's
run-level outputs, the design page's curves and the report's extremes (each unit written
out here by hand, from MODEL.md's quantities)."""

from __future__ import annotations

from pinmm.signals import QUANTITIES, quantity
from pinmm.studies.outputs import RUN_OUTPUTS


def test_the_studys_run_level_outputs_are_registered_quantities():
    assert RUN_OUTPUTS == {"airborne_time": "s", "airborne_time_rear": "s",
                           "airborne_time_front": "s", "lift_offs": "-", "nfev": "-",
                           "wall_time": "s", "status": ""}
    for name, unit in RUN_OUTPUTS.items():
        assert name in QUANTITIES and quantity(name).unit == unit


def test_the_design_curves_and_the_report_extremes_take_the_registrys_units():
    from pinmm.apps.design.panels import CURVE_UNITS
    from pinmm.apps.report.markdown import extreme_header
    from pinmm.apps.report.numbers import EXTREMES
    assert CURVE_UNITS == {"y": "m", "psi": "rad", "theta1": "rad", "theta2": "rad",
                           "tau1": "N m", "tau2": "N m", "N1": "N", "N2": "N",
                           "theta3": "rad", "tau3": "N m"}  # a URDF arm of 3 joints
    # the numbers.json keys stay as they were (tools/compare_numbers.py reads them)
    assert EXTREMES["max_abs_traction"] == ("max_abs", "traction")
    assert extreme_header("max_abs_traction") == "max abs traction [N]"
    assert list(EXTREMES) == ["max_abs_tau1", "max_abs_tau2", "max_abs_traction", "min_N1",
                              "max_N1", "min_N2", "max_N2"]
