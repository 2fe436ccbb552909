"""pinmm._codegen: functions compiled from formula bodies behave as written ones (their
values, their tracebacks' source lines, pickling by qualified name)."""

from __future__ import annotations

import math
import pickle
import traceback

import pytest

from pinmm._codegen import compile_functions, function
from pinmm.system.forces import VehiclePointForce


def test_a_compiled_body_is_its_formula_and_shows_its_lines_in_a_traceback():
    src = {"hyp": function("hyp(a, b)", ["s = a * a + b * b", "r = math.sqrt(s) / (a - b)"],
                           "r")}
    fn = compile_functions(src, {"hyp": "doc"}, "tests.test_codegen")["hyp"]
    assert fn(3.0, 4.0) == math.sqrt(25.0) / (3.0 - 4.0)
    assert fn.__doc__ == "doc" and fn.__module__ == "tests.test_codegen"
    with pytest.raises(ZeroDivisionError) as info:
        fn(1.0, 1.0)
    assert "r = math.sqrt(s) / (a - b)" in "".join(traceback.format_tb(info.tb))


def test_a_compiled_method_pickles_by_its_qualified_name():
    assert pickle.loads(pickle.dumps(VehiclePointForce.point_velocity_cos)) \
        is VehiclePointForce.point_velocity_cos
