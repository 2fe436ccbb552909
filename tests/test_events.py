"""The integration driver's events (pinmm.integrate): found on the integrator's own steps, so
that neither the output interval dt nor the integrator changes what happens.

* The driver on a problem with an analytic answer: an event function that dips below zero for
  2 ms inside one LSODA step of about 1 s is found, at its analytic time.
* The edges of the model at two values of dt and with two integrators (the cases of the
  integration-core issue): lift-offs and touchdowns of Example 1 on a rough road (v = 0.7 m/s,
  U0 = 0.07 m), the same under a controller, flights of a few milliseconds (v = 1 m/s,
  U0 = 0.042213 m), a wheel airborne at t = 0, the impasse of Example 2, torque-limit switches
  with lift-offs. The event lists agree to 1e-6 s between dt = 0.01 and 0.002 s and between
  LSODA and DOP853. The independent reference (tests/reference_contact.py, max step 2e-4 s) is
  compared in the slow tests of tests/test_reference_contact.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.integrate import integrate
from pinmm.studies import batch
from pinmm.system.events import Event, EventFunction, Mode

ROUGH = dict(v=0.7, v_f=0.7, U0=0.07)
FLIGHTS = dict(v=1.0, v_f=1.0, U0=0.042213)
SETTINGS = [(0.01, "LSODA"), (0.002, "DOP853")]
P_B = pinmm.Params().b  # the rear axle behind the CoM [m]


class _Dip:
    """s' = 1 from s = 0 (so s = t) with the event g = (s - 0.5)^2 - (1e-3)^2: below zero
    exactly on (0.499, 0.501) s, inside one step of the integrator."""

    n_base = 1
    faults = ()
    contact = pinmm.system.contact.BilateralContact(pinmm.MobileManipulator().forces.suspension)

    def __init__(self):
        self.calls = []

    def rhs(self, t, s, mode):
        self.calls.append(t)
        return np.ones(1)

    def start(self, s0):
        return Mode(), s0, []

    def events(self, mode):
        def g(t, s):
            value = (np.asarray(s)[0] - 0.5) ** 2 - 1e-6  # a float, or (m,) on arrays
            return np.reshape(value, (1, -1)) if np.ndim(value) else np.array([value])
        return [EventFunction((Event("touchdown", 0, "stop"),), g, g)]

    def stop_event(self, mode, event, t, s):
        return "dip", "", t, None


@pytest.mark.parametrize("integrator", ["LSODA", "DOP853", "Adams"])
def test_a_dip_inside_one_step_is_found_at_its_analytic_time(integrator):
    prob = _Dip()
    traj = integrate(prob, np.zeros(1), np.array([0.0, 1.0]), integrator, 1e-9, 1e-12)
    calls = np.array(prob.calls)
    # the right-hand-side evaluations nearest to the dip are more than 20 dip widths apart:
    # it lies inside one step, unseen by the integrator (LSODA and Adams evaluate at the step
    # ends; DOP853's stages fall inside its steps)
    below, above = np.max(calls[calls < 0.499]), np.min(calls[calls > 0.501])
    assert above - below > (0.02 if integrator == "DOP853" else 0.04)
    assert traj.status == "dip"
    assert abs(traj.stop_time - 0.499) < 1e-9


class _Chatter(_Dip):
    """s = (t, t_last): an event 1e-13 s after each switch, for ever (the mode never settles)."""

    n_base = 2

    def rhs(self, t, s, mode):
        return np.array([1.0, 0.0])

    def events(self, mode):
        def g(t, s):
            s = np.asarray(s)
            value = s[1] + 1e-13 - s[0]
            return np.reshape(value, (1, -1)) if np.ndim(value) else np.array([value])
        return [EventFunction((Event("lift-off", 0),), g, g)]

    def switch(self, mode, event, t, s):
        return mode, np.array([s[0], t])


def test_chattering_switches_stop_the_run_with_a_message():
    traj = integrate(_Chatter(), np.array([0.0, 0.3]), np.linspace(0.0, 1.0, 11), "DOP853")
    assert traj.status == "integrator failed" and "chatter" in traj.message
    # the first switch and 19 more within 1e-12 s are kept; the 20th in a row stops the run
    assert traj.stop_time is None and len(traj.events) == 20
    assert 0.3 <= traj.events[0][0] and traj.events[-1][0] < 0.3 + 1e-10
    assert traj.t.size == 4 and traj.t[-1] == pytest.approx(0.3)  # the samples before it


def _events(**kw):
    r = pinmm.simulate(pinmm.example_task(1), progress=False, **kw)
    events = () if r.contact is None else r.contact.events  # bilateral: no contact record
    return r, np.array([e[0] for e in events]), [e[1:] for e in events]


def _agree(runs):
    """Every run finished with the same events (wheel, kind) at times within 1e-6 s."""
    (r0, t0, k0), rest = runs[0], runs[1:]
    for r, t, k in rest:
        assert r.status == r0.status
        assert k == k0
        assert t.size == 0 or np.max(np.abs(t - t0)) < 1e-6
        assert (r.contact is None) == (r0.contact is None)
        if r.contact is not None:
            np.testing.assert_allclose(r.contact.airborne_time, r0.contact.airborne_time,
                                       atol=1e-6)


@pytest.mark.slow
def test_rough_road_events_do_not_depend_on_dt_or_the_integrator():
    runs = [_events(params=pinmm.Params(**ROUGH), t_end=8.0, dt=dt, integrator=name)
            for dt, name in SETTINGS]
    _agree(runs)
    r, t, kinds = runs[0]
    assert r.status == "finished"
    # the rear wheel starts airborne (an initial event), then 19 flights of the rear wheel
    assert kinds[0] == ("rear", "lift-off") and t[0] == 0.0 and r.lift_off == 0.0
    assert len(kinds) == 39 and sum(k[1] == "lift-off" for k in kinds) == 20
    assert all(a[1] != b[1] for a, b in zip(kinds, kinds[1:]))  # lift-off, touchdown, ...
    # the loads are never negative, airborne exactly 0, and a wheel on the road carries > 0
    assert np.all(r.wheel_loads >= 0.0)
    assert np.all(r.wheel_loads[~r.contact.in_contact] == 0.0)


def test_the_same_dt_gives_the_same_events_to_the_last_bit():
    """The output grid never stops the integrator: dt changes what is written only."""
    a = _events(params=pinmm.Params(**ROUGH), t_end=3.0, dt=0.01)[1]
    b = _events(params=pinmm.Params(**ROUGH), t_end=3.0, dt=0.0005)[1]
    np.testing.assert_array_equal(a, b)


@pytest.mark.slow
def test_flights_of_a_few_milliseconds_are_all_found():
    runs = [_events(params=pinmm.Params(**FLIGHTS), t_end=13.0, dt=dt, integrator=name)
            for dt, name in SETTINGS]
    _agree(runs)
    r, t, kinds = runs[0]
    assert r.status == "finished" and len(kinds) == 80
    lifts = t[[k[1] == "lift-off" for k in kinds]]
    lands = t[[k[1] == "touchdown" for k in kinds]]
    flights = lands - lifts
    assert flights.size == 40 and np.all(flights > 0.0)
    assert np.min(flights) < 0.008  # shorter than the integrator's steps (about 9 ms here)
    assert abs(r.contact.airborne_time[0] - np.sum(flights)) < 1e-12


def test_a_wheel_airborne_at_the_start_is_the_first_event():
    for dt, name in SETTINGS:
        r, t, kinds = _events(params=pinmm.Params(v=0.5, v_f=0.5, U0=0.12), t_end=1.0, dt=dt,
                              integrator=name)
        assert r.status == "finished"
        assert (t[0], kinds[0]) == (0.0, ("rear", "lift-off")) and r.lift_off == 0.0
        assert not r.contact.in_contact[0, 0] and r.wheel_loads[0, 0] == 0.0
        assert len(kinds) == 5 and sum(k[1] == "lift-off" for k in kinds) == 3


@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_events_under_a_controller(contact):
    runs = [_events(params=pinmm.Params(**ROUGH), t_end=3.0, dt=dt, integrator=name,
                    contact=contact, controller=pinmm.control.PDGravity(400.0, 40.0))
            for dt, name in SETTINGS]
    _agree(runs)
    r, t, kinds = runs[0]
    if contact == "unilateral":
        assert r.status == "finished" and kinds[0] == ("rear", "lift-off") and len(kinds) > 5
    else:
        assert r.status == "contact_violated" and not kinds and r.contact is None


@pytest.mark.slow
def test_torque_limit_switches_with_lift_offs_at_two_dt_and_two_integrators():
    out = []
    for dt, name in SETTINGS:
        r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(**ROUGH), t_end=2.0, dt=dt,
                           integrator=name, progress=False, torque_limits=(9.0, 8.0),
                           locate_switches=True,
                           controller=pinmm.control.PDGravity(400.0, 40.0))
        assert r.status == "finished" and r.contact.events and r.controller.switches
        out.append(r)
    a, b = out
    assert [s[1:] for s in a.controller.switches] == [s[1:] for s in b.controller.switches]
    assert max(abs(x[0] - y[0])
               for x, y in zip(a.controller.switches, b.controller.switches)) < 1e-6
    assert [e[1:] for e in a.contact.events] == [e[1:] for e in b.contact.events]
    # every flip of the sampled saturation flags lies in a sample interval with a located
    # switch of that joint
    for j in (0, 1):
        times = [sw[0] for sw in a.controller.switches if sw[1] == j + 1]
        for i in np.nonzero(np.diff(a.controller.saturated[:, j]))[0]:
            assert any(a.t[i] <= ts <= a.t[i + 1] for ts in times)


@pytest.mark.slow
def test_the_impasse_at_two_dt_and_two_integrators():
    stops = []
    for dt, name in SETTINGS:
        r = pinmm.simulate(pinmm.example_task(2), t_end=14.0, dt=dt, integrator=name,
                           progress=False)
        assert r.status == "impasse"
        assert abs(r.servo.margin[-1] - r.impasse_tol) < 0.05 and r.t[-1] <= r.stop_time
        stops.append(r.stop_time)
    assert abs(stops[0] - stops[1]) < 1e-6 and abs(stops[0] - 10.9085) < 1e-4


@pytest.mark.slow
def test_the_batch_keeps_brief_flights():
    """From a state of the steady response on the flights' road, 6 s: the batch hands the run
    to the single path (every flight kept), which finds one flight per road period."""
    p = pinmm.Params(**FLIGHTS)
    lead = pinmm.simulate(pinmm.example_task(1), p, t_end=6.9, progress=False)
    y0 = np.array([lead.y[-1], lead.psi[-1], lead.qd[-1, 1], lead.qd[-1, 2]])
    job = dict(task=pinmm.example_task(1), params=p, t_end=6.0, y0=y0)
    single = pinmm.simulate(progress=False, **job)
    res = batch.run_batch([job])[0]
    lifts = [e for e in single.contact.events if e[2] == "lift-off"]
    assert len(lifts) == 20  # 6 s / (wavelength 0.3 m / 1 m/s)
    assert res.contact.events == single.contact.events


def test_the_summary_agrees_with_the_event_list(capsys):
    """A run that starts airborne: the command line's summary says the wheel lifts off at
    t = 0 s and counts the initial event with the others, as contact_events lists them."""
    from pinmm.cli import main
    args = ["simulate", "--set", "v=0.5", "--set", "v_f=0.5", "--set", "U0=0.12",
            "--t-end", "1"]
    assert main(args) == 0
    out = capsys.readouterr().out
    r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(v=0.5, v_f=0.5, U0=0.12),
                       t_end=1.0, progress=False)
    assert r.contact.events[0][0] == 0.0 and r.contact.events[0][2] == "lift-off"
    assert "a wheel lifts off at t = 0 s" in out
    assert f"{len(r.contact.events)} contact events" in out


@pytest.mark.parametrize("integrator", ["LSODA", "BDF"])
def test_no_false_touchdown_on_the_rounding_noise_of_a_new_flight(integrator):
    """Both wheels in flight in turn under PD control (v = 1.3 m/s, U0 = 0.09 m): a wheel that
    has just lifted off starts at gap 0, and the interpolant's rounding noise about 0 must not
    land it again (it did, 1e-9 s later, and the wheel then pulled the vehicle with -30 N).
    Every wheel on the road carries > 0, every airborne one is above the road, and the front
    wheel's flight is the one the independent reference gives (0.99519 to 1.07777 s)."""
    r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(v=1.3, v_f=1.3, U0=0.09),
                       t_end=1.2, integrator=integrator, progress=False,
                       controller=pinmm.control.PDGravity(400.0, 40.0))
    assert r.status == "finished"
    assert np.min(r.wheel_loads[r.contact.in_contact]) > 0.0
    road = pinmm.HarmonicRoad(0.09, 0.3)
    X = r.q[:, 0][:, None] + np.array([-P_B, 1.0 - P_B])
    gaps = r.contact.wheel_heights - road.height(X.ravel()).reshape(X.shape)
    assert np.min(gaps[~r.contact.in_contact]) >= -1e-9
    front = [e[0] for e in r.contact.events if e[1] == "front"]
    i = int(np.argmin(np.abs(np.array(front) - 0.995)))
    assert front[i:i + 2] == pytest.approx([0.9951895735, 1.0777683230], abs=1e-6)


def test_the_steppers_interpolants_are_scipys_and_join_the_steps():
    """pinmm's LSODA gives scipy's steps, status and interpolant bit for bit (one call of
    the ODEPACK wrapper a step, without scipy's Python layers); Adams's interpolant (VODE's Nordsieck history) passes through the step's start
    and end states, and both solve y'' = -y to their tolerance."""
    from scipy.integrate import LSODA as ScipyLSODA

    from pinmm.integrate.steppers import INTEGRATORS

    def f(t, y):
        return np.array([y[1], -y[0]])
    ours = INTEGRATORS["LSODA"](f, 0.0, np.array([1.0, 0.0]), 20.0, rtol=1e-9, atol=1e-12)
    theirs = ScipyLSODA(f, 0.0, np.array([1.0, 0.0]), 20.0, rtol=1e-9, atol=1e-12)
    while theirs.status == "running":
        ours.step()
        theirs.step()
        assert ours.t == theirs.t and np.array_equal(ours.y, theirs.y)
        assert ours.status == theirs.status and ours.t_old == theirs.t_old
        ts = np.linspace(theirs.t_old, theirs.t, 7)
        assert np.array_equal(ours.dense_output()(ts), theirs.dense_output()(ts))
    _check_steps(INTEGRATORS["Adams"](f, 0.0, np.array([1.0, 0.0]), 20.0, rtol=1e-9,
                                      atol=1e-12),
                 lambda t: np.array([np.cos(t), -np.sin(t)]), 20.0, 1e-7)



def test_lsoda_interpolants_kept_past_later_steps_stay_scipys():
    """Each step's interpolant of pinmm's LSODA, kept while the stepper goes on (the driver
    reads a batch's interpolants after its last step), equals scipy's interpolant of that
    step bit for bit: it owns its Nordsieck history (ODEPACK rewrites its work array at every
    step), over orders that rise and fall (a state of 3 components with a fast mode)."""
    from scipy.integrate import LSODA as ScipyLSODA

    from pinmm.integrate.steppers import LSODA

    def f(t, y):
        return np.array([y[1], -y[0] + 0.3 * np.sin(3.0 * t), -40.0 * (y[2] - np.cos(t))])
    y0 = np.array([1.0, 0.0, 0.5])
    ours = LSODA(f, 0.0, y0, 15.0, rtol=1e-9, atol=1e-12)
    theirs = ScipyLSODA(f, 0.0, y0, 15.0, rtol=1e-9, atol=1e-12)
    kept = []
    while theirs.status == "running":
        ours.step()
        theirs.step()
        kept.append((theirs.t_old, theirs.t, ours.dense_output(), theirs.dense_output()))
    orders = {dense.p.size for _, _, dense, _ in kept}
    assert len(kept) > 50 and len(orders) > 3
    for t0, t1, mine, scipys in kept:
        ts = np.linspace(t0, t1, 5)
        assert np.array_equal(mine(ts), scipys(ts))


def _check_steps(stepper, exact, t_end: float, tol: float) -> None:
    """Step ``stepper`` to t_end [s]: each step's interpolant passes through its start and end
    states and is within tol of ``exact(t)`` at the step's midpoint; the end state too."""
    while stepper.status == "running":
        t0, y0 = stepper.t, stepper.y.copy()
        stepper.step()
        dense = stepper.dense_output()
        assert np.max(np.abs(dense(t0) - y0)) < 1e-13
        assert np.array_equal(dense(stepper.t), stepper.y)
        tm = 0.5 * (t0 + stepper.t)
        assert np.max(np.abs(dense(tm) - exact(tm))) < tol
    assert stepper.t == t_end and np.max(np.abs(stepper.y - exact(t_end))) < tol


def test_adams_with_newton_iteration_solves_a_linear_system_with_a_fast_mode():
    """AdamsNewton (VODE's Adams with Newton's iteration) against the closed form expm(A t) y0
    of a linear system with a fast damped mode (-150 1/s) beside a slow oscillation (-1 +- 10j
    1/s), the shape of the PD + gravity closed loop: the end state and each step's interpolant
    at its midpoint to the tolerance's level, the interpolant through the step's ends.
    expm(A t) y0 is written V exp(lambda t) V^-1 y0 from A's eigenvectors (checked against
    scipy's expm at a few times): scipy's Pade expm at each of the ~2000 steps took 90% of the
    test's time."""
    from scipy.linalg import expm

    from pinmm.integrate.steppers import INTEGRATORS

    A = np.array([[-150.0, 0.0, 0.0], [0.0, -1.0, 10.0], [0.0, -10.0, -1.0]])
    B = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 0.3], [0.2, 0.0, 1.0]])  # couples the modes
    A = B @ A @ np.linalg.inv(B)
    y0 = np.array([1.0, -0.5, 0.25])
    lam, V = np.linalg.eig(A)
    coef = np.linalg.solve(V, y0)

    def exact(t):
        return (V @ (np.exp(lam * t) * coef)).real

    for t in (0.0, 0.01, 0.37, 1.5, 3.0):
        assert np.max(np.abs(exact(t) - expm(A * t) @ y0)) < 1e-14
    _check_steps(INTEGRATORS["AdamsNewton"](lambda t, y: A @ y, 0.0, y0, 3.0, rtol=1e-9,
                                            atol=1e-12),
                 exact, 3.0, 1e-8)


@pytest.mark.parametrize("name", ["Adams", "AdamsNewton"])
def test_vode_adams_stops_where_the_right_hand_side_turns_nan(name):
    """VODE reports success on a right-hand side that turns nan (t stays where it did); the
    stepper fails there with a message naming the time instead of stepping in place forever
    (LSODA's way: the step fails)."""
    from pinmm.integrate.steppers import INTEGRATORS

    s = INTEGRATORS[name](lambda t, y: np.array([np.nan if t > 1.0 else -y[0]]), 0.0,
                          np.array([1.0]), 5.0, rtol=1e-9, atol=1e-12)
    for _ in range(10_000):
        message = s.step()
        if s.status != "running":
            break
    assert s.status == "failed" and s.t <= 1.0 + 1e-12
    assert "no progress at t = " in message and "not finite" in message
