"""The lift-off map: the smallest road amplitude that lifts a wheel, linear and time domain."""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.studies.liftoff import _min_load, lift_off_map


def test_linear_estimate_is_where_the_time_domain_load_reaches_zero():
    v = 0.6
    lin = lift_off_map([v], interaction=False)
    u = lin.U0[0]
    p = pinmm.Params(v=v, v_f=v, U0=u)
    at, wheel, status = _min_load((pinmm.example_task(1).with_speed(v), p, False, 1, 5.0, 0.01))
    below, _, _ = _min_load((pinmm.example_task(1).with_speed(v), p.replace(U0=0.97 * u), False,
                             1, 5.0, 0.01))
    assert status == "finished" and wheel == lin.wheel[0] == "rear"
    # the static load is 117.72 N: at the linear estimate the minimum is within 0.5 % of it
    assert abs(at) < 0.005 * p.static_preload[0] and below > 0.02 * p.static_preload[0]


def test_linear_map_is_the_static_load_over_the_load_amplitude():
    sp = np.array([0.3, 0.7, 1.2])
    m = lift_off_map(sp)
    fr = pinmm.frequency_response(sp, pinmm.example_task(1), pinmm.Params(U0=1.0),
                                  outputs=("N1", "N2"))
    N0 = pinmm.linearize(pinmm.example_task(1)).operating_point["wheel_loads"]
    expect = np.minimum(N0[0] / fr.amplitudes["N1"], N0[1] / fr.amplitudes["N2"])
    np.testing.assert_allclose(m.U0, expect, rtol=1e-12)
    assert m.status == ["finished"] * 3


@pytest.mark.slow
@pytest.mark.parametrize("interaction", [True, False])
def test_time_domain_bisection_agrees_with_the_linear_estimate(interaction):
    sp = np.array([0.5, 0.9, 1.4])
    lin = lift_off_map(sp, interaction=interaction)
    tm = lift_off_map(sp, interaction=interaction, method="time", rel_tol=2e-3)
    assert tm.status == ["finished"] * 3
    np.testing.assert_allclose(tm.U0, lin.U0, rtol=0.012)
    assert tm.wheel == lin.wheel


def test_no_lift_off_before_the_arm_leaves_its_workspace_is_said():
    tm = lift_off_map([0.05], method="time", max_workers=1)
    assert np.isnan(tm.U0[0]) and "before a wheel left the ground" in tm.status[0]


def test_bad_inputs():
    with pytest.raises(pinmm.InputError, match="speeds"):
        lift_off_map([0.0])
    with pytest.raises(pinmm.InputError, match="method"):
        lift_off_map([0.5], method="exact")
    with pytest.raises(pinmm.InputError, match="rel_tol"):
        lift_off_map([0.5], method="time", rel_tol=2.0)
