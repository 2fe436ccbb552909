"""The driver's batched event checks (pinmm.integrate.driver) give what a check after every
accepted step gives, to the last bit.

The driver takes accepted steps in batches, evaluates the event functions of a batch at once on
arrays, skips the scalar check on the steps where no crossing can lie and discards the steps
past an event. The reference here is the same driver with batches of one step and every step
through the scalar check (``_first_event``: the check of every step before batching), on runs
with lift-offs and touchdowns (servo and PD control), flights of a few milliseconds and the
impasse: the samples, events and stop times must be equal, not close. The stacked products
that read the interpolants of many steps at once are compared with each step's own call, and
the batch size's zero of a parabola with numpy's polynomial roots.
"""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.integrate import driver
from pinmm.integrate.steppers import Nordsieck

ROUGH = dict(v=0.7, v_f=0.7, U0=0.07)
FLIGHTS = dict(v=1.0, v_f=1.0, U0=0.042213)
CASES = {
    "rough road, servo": (1, ROUGH, 2.0, None),
    "rough road, PD": (1, ROUGH, 2.0, lambda: pinmm.control.PDGravity(400.0, 40.0)),
    "flights of milliseconds": (1, FLIGHTS, 2.0, None),
    "impasse": (2, {}, 14.0, None),
}


def _run(ex, kw, t_end, ctrl, integrator="LSODA"):
    return pinmm.simulate(pinmm.example_task(ex), pinmm.Params(**kw), t_end=t_end,
                          integrator=integrator, progress=False,
                          controller=None if ctrl is None else ctrl())


def _step_by_step(monkeypatch):
    """The driver with batches of one step, each through the scalar check."""
    monkeypatch.setattr(driver, "BATCH", 1)

    def never_quiet(g0, d0, armed, t0, T1, G1, D1, floors):
        return 0, [np.zeros((len(f), T1.size), dtype=bool) for f in floors]
    monkeypatch.setattr(driver, "_quiet_steps", never_quiet)


def _assert_same(a, b):
    assert a.status == b.status and a.stop_time == b.stop_time
    assert a.contact.events == b.contact.events
    for name in ("t", "y", "psi", "theta1", "theta2", "wheel_loads"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("case", list(CASES))
def test_batched_checks_equal_a_check_after_every_step(case, monkeypatch):
    batched = _run(*CASES[case])
    assert batched.contact.events or batched.status == "impasse"
    _step_by_step(monkeypatch)
    _assert_same(batched, _run(*CASES[case]))


@pytest.mark.parametrize("integrator", ["DOP853", "Adams"])
def test_batched_checks_equal_a_check_after_every_step_with_other_steppers(integrator,
                                                                           monkeypatch):
    """DOP853's interpolants are scipy's (read one by one), Adams's Nordsieck histories."""
    batched = _run(*CASES["rough road, servo"], integrator=integrator)
    _step_by_step(monkeypatch)
    _assert_same(batched, _run(*CASES["rough road, servo"], integrator=integrator))


def _histories(rng, count, n=7):
    """Nordsieck interpolants of random orders (1 .. 12), steps and histories."""
    out = []
    for i in range(count):
        order = int(rng.integers(1, 13))
        h = float(rng.uniform(1e-3, 1e-2))
        yh = rng.standard_normal((n, order + 1)) * 10.0 ** rng.integers(-9, 1, (n, order + 1))
        out.append(Nordsieck(0.01 * (i + 1), h, yh, order))
    return out


def test_stacked_samples_have_the_bits_of_each_steps_call():
    rng = np.random.default_rng(7)
    for _ in range(50):
        order, m = int(rng.integers(1, 13)), int(rng.integers(1, 4))
        dens = [Nordsieck(0.01 * (i + 1), 0.004, rng.standard_normal((7, order + 1)), order)
                for i in range(int(rng.integers(1, 30)))]
        grid = np.sort(rng.uniform(0.0, 1.0, 200))
        entries = []
        for i, dn in enumerate(dens):
            k = int(rng.integers(0, 200 - m))
            entries.append((dn, k, k + m, float(grid[k + m - 1]) - 1e-4 * i, (False, False)))
        rows, X = driver._nordsieck_samples(entries, grid)
        ref = np.vstack([dn(np.minimum(grid[k:j], cut)).T for dn, k, j, cut, _ in entries])
        np.testing.assert_array_equal(rows, np.concatenate([np.arange(k, j)
                                                            for _, k, j, _, _ in entries]))
        np.testing.assert_array_equal(X, ref)


def test_the_batch_states_equal_each_steps_interpolant():
    rng = np.random.default_rng(3)
    dens = _histories(rng, 40)
    ts = np.array([dn.t - rng.uniform(0.0, 1.0) * dn.h for dn in dens])
    ref = np.column_stack([dn(t) for dn, t in zip(dens, ts)])
    np.testing.assert_allclose(driver._states_at(dens, ts), ref, rtol=1e-14,
                               atol=1e-15 * np.max(np.abs(ref)))


@pytest.mark.parametrize("g, d, a", [(1.0, -2.0, 0.0), (1.0, 0.5, -3.0), (2.0, -1.0, 0.2),
                                     (1.0, -1.0, 4.0), (1.0, 1.0, 0.5), (1.0, 0.0, 0.0)])
def test_the_batch_size_finds_the_parabolas_first_zero(g, d, a):
    roots = np.roots([0.5 * a, d, g]) if a else np.roots([d, g]) if d else np.array([])
    real = [r.real for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and r.real > 0.0]
    expected = min(real) if real else np.inf
    assert driver._time_to_zero(g, d, a) == pytest.approx(expected, rel=1e-12)


def test_the_margin_at_a_batchs_ends_has_the_bits_of_each_steps_value():
    """The servo margin evaluated on arrays at the ends of many steps (``ends``) equals its
    scalar ``value`` (one model evaluation per state) at each, to the bit, on states of an
    Example 2 run up to its impasse."""
    p = pinmm.Params()
    model = pinmm.MobileManipulator(p)
    task = pinmm.example_task(2).resolved(p)
    r = pinmm.simulate(task, p, t_end=14.0, progress=False, model=model)
    assert r.status == "impasse"
    prob = pinmm.formulations.servo.ServoProblem(model, task)
    mode, _, _ = prob.start(np.zeros(7))
    impasse = prob.events(mode)[-1]
    assert impasse.values is None and impasse.ends is not None  # checked at the step ends
    S = np.zeros((7, r.t.size))
    S[0], S[1], S[2], S[3] = r.y, r.psi, r.qd[:, 1], r.qd[:, 2]
    ref = np.array([impasse.value(float(t), S[:, i]) for i, t in enumerate(r.t)]).T
    np.testing.assert_array_equal(impasse.ends(r.t, S), ref)
    assert ref[0, -1] < 0.05 * ref[0, 0]  # the run's end: the margin near its threshold
