"""Unilateral wheel contact (MODEL.md, "Wheel contact", "Stability measures")."""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
import pinmm.control
from pinmm.signals import load_margin

LIFT = pinmm.Params(v=0.7, v_f=0.7, U0=0.07)   # the rear wheel airborne ~30 % of the time


@pytest.fixture(scope="module")
def lifting():
    return pinmm.simulate(pinmm.example_task(1), LIFT, t_end=8.0)


def test_table_one_never_lifts_off_so_unilateral_equals_bilateral():
    for example in (1, 2):
        u = pinmm.simulate(pinmm.example_task(example), t_end=10.0)
        b = pinmm.simulate(pinmm.example_task(example), t_end=10.0, contact="bilateral")
        assert u.contact_model == "unilateral" and b.contact_model == "bilateral"
        assert u.contact.events == () and np.all(u.contact.in_contact)
        for name in ("q", "qd", "qdd", "tau1", "tau2", "traction", "wheel_loads", "work"):
            np.testing.assert_allclose(getattr(u, name), getattr(b, name), rtol=0, atol=1e-12)


def test_loads_never_negative_and_lift_offs_located(lifting):
    r = lifting
    assert r.finished and np.min(r.wheel_loads) >= 0.0
    kinds = [e[2] for e in r.contact.events]
    assert kinds.count("lift-off") >= 5 and kinds.count("touchdown") >= 5
    # the rear wheel is the one that flies; ~30 % of the time
    air_time = r.contact.airborne_time
    assert 0.2 < air_time[0] / r.t[-1] < 0.4 and air_time[1] == 0.0
    # the flags follow the events, and an airborne wheel is above the road and carries nothing
    road = r.road.height(np.column_stack([r.x - r.params.b, r.x + r.params.a - r.params.b]))
    air = ~r.contact.in_contact
    assert air[:, 0].any()
    assert np.all(r.wheel_loads[air] == 0.0)
    assert np.all(r.contact.wheel_heights[air] >= road[air] - 1e-12)
    np.testing.assert_allclose(r.contact.wheel_heights[~air], road[~air], rtol=0, atol=1e-14)
    # the airborne time equals the time between the located events (sampled estimate)
    assert abs(air[:, 0].mean() * r.t[-1] - r.contact.airborne_time[0]) < \
        2 * r.dt * len(r.contact.events)
    assert r.lift_off == pytest.approx(0.0) and r.signal("contact1").min() == 0.0


def test_bilateral_negative_loads_are_a_contact_violation():
    r = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=8.0, contact="bilateral")
    assert r.status == "contact_violated" and np.min(r.wheel_loads) < -30.0
    assert "wheel loads went negative" in r.message and "contact = 'unilateral'" in r.message
    big = pinmm.simulate(pinmm.example_task(1), pinmm.Params(U0=0.3), t_end=3.0,
                         contact="bilateral")
    assert big.status == "contact_violated"


def test_work_energy_balance_through_lift_offs_and_touchdowns(lifting):
    r = lifting
    gap = r.energy - r.energy[0] - r.work
    assert np.max(np.abs(gap)) < 1e-6 * np.max(np.abs(r.work))


@pytest.mark.slow
def test_event_times_do_not_depend_on_the_tolerance(lifting):
    loose = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=4.0, rtol=1e-6, atol=1e-9)
    tight = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=4.0, rtol=1e-10, atol=1e-13)
    assert [e[1:] for e in loose.contact.events] == [e[1:] for e in tight.contact.events]
    dt = [abs(a[0] - b[0]) for a, b in zip(loose.contact.events, tight.contact.events)]
    assert max(dt) < 1e-6


def test_event_times_do_not_depend_on_the_integrator(lifting):
    other = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=8.0, integrator="DOP853")
    assert [e[1:] for e in other.contact.events] == [e[1:] for e in lifting.contact.events]
    assert max(abs(a[0] - b[0]) for a, b in zip(other.contact.events,
                                                 lifting.contact.events)) < 1e-6


def test_without_interaction_the_vehicle_alone_lifts_off_too():
    r = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=4.0, interaction=False)
    assert r.finished and r.contact.events and np.min(r.wheel_loads) >= 0.0


def test_undamped_wheel_hangs_at_the_unloaded_spring_length():
    p = LIFT.replace(c1=0.0)
    r = pinmm.simulate(pinmm.example_task(1), p, t_end=4.0)
    assert r.finished and any(e[2] == "lift-off" for e in r.contact.events)
    air = ~r.contact.in_contact[:, 0]
    Ya = r.y - p.b * r.psi
    np.testing.assert_allclose(r.contact.wheel_heights[air, 0],
                               Ya[air] - p.static_preload[0] / p.k1, rtol=0, atol=1e-12)
    gap = r.energy - r.energy[0] - r.work
    assert np.max(np.abs(gap)) < 1e-6 * np.max(np.abs(r.work))


def test_load_margin_and_centre_of_pressure(lifting):
    r = lifting
    m = r.signal("load_margin")
    np.testing.assert_allclose(m, load_margin(r.wheel_loads), rtol=0, atol=0)
    N1, N2 = r.wheel_loads.T
    both = (N1 + N2) > 0
    np.testing.assert_allclose(m[both], 2 * np.minimum(N1, N2)[both] / (N1 + N2)[both],
                               rtol=1e-15)
    assert np.all(m[~r.contact.in_contact[:, 0]] == 0.0)
    value, when = r.min_load_margin()
    assert value == 0.0 and r.t[0] <= when <= r.t[-1]
    cop = r.signal("cop")
    assert np.all((cop >= 0.0) & (cop <= r.params.a))
    ok = pinmm.simulate(pinmm.example_task(1), t_end=2.0)
    assert 0.0 < ok.min_load_margin()[0] < 1.0


def test_contact_results_survive_json(lifting, tmp_path):
    back = pinmm.SimulationResult.from_json(lifting.to_json(tmp_path / "r.json"))
    assert back.contact_model == "unilateral"
    assert back.contact.events == lifting.contact.events
    np.testing.assert_array_equal(back.contact.in_contact, lifting.contact.in_contact)
    np.testing.assert_array_equal(back.contact.wheel_heights, lifting.contact.wheel_heights)
    np.testing.assert_array_equal(back.contact.airborne_time, lifting.contact.airborne_time)


def test_bad_contact_options():
    with pytest.raises(pinmm.InputError, match="contact = 'sticky' is invalid"):
        pinmm.simulate(pinmm.example_task(1), t_end=1.0, contact="sticky")
    with pytest.raises(pinmm.InputError, match="not available with method = 'paper'"):
        pinmm.simulate(pinmm.example_task(1), t_end=1.0, method="paper", contact="unilateral")
    r = pinmm.simulate(pinmm.example_task(1), t_end=0.5, method="paper")
    assert r.contact_model == "bilateral"


@pytest.mark.slow
def test_coupled_computed_torque_equals_the_servo_run_through_lift_offs(lifting):
    """The forward formulation under unilateral contact: coupled computed torque keeps the
    arm on the line, so it is the servo run, flights included."""
    ct = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=8.0,
                        controller=pinmm.control.ComputedTorque(400.0, 40.0))
    assert ct.finished and ct.contact_model == "unilateral" and np.min(ct.wheel_loads) >= 0.0
    assert [e[1:] for e in ct.contact.events] == [e[1:] for e in lifting.contact.events]
    assert max(abs(a[0] - b[0]) for a, b in zip(ct.contact.events, lifting.contact.events)) \
        < 1e-8
    np.testing.assert_allclose(ct.q, lifting.q, rtol=0, atol=1e-7)
    np.testing.assert_allclose(ct.contact.airborne_time, lifting.contact.airborne_time, rtol=0,
                               atol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("controller", [pinmm.control.PDGravity(500.0, 50.0),
                                        pinmm.control.ComputedTorque(400.0, 40.0,
                                                                     base="kinematic")])
def test_controllers_with_lift_offs_keep_the_energy_balance(controller):
    r = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=6.0, controller=controller,
                       torque_limits=(20.0, 15.0))
    assert r.finished and r.contact.events and np.min(r.wheel_loads) >= 0.0
    gap = r.energy - r.energy[0] - r.work
    assert np.max(np.abs(gap)) < 1e-6 * np.max(np.abs(r.work))
    b = pinmm.simulate(pinmm.example_task(1), LIFT, t_end=6.0, controller=controller,
                       torque_limits=(20.0, 15.0), contact="bilateral")
    assert b.status == "contact_violated"
