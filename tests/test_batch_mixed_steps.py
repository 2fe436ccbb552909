"""The batched ABM with a step count per run: runs of different steps dt / m integrated in one
lockstep (what lets the report's design study take each half of its grid as one batch).

Checked against the exact solution of an oscillator (each run to its own order-10 accuracy),
against the same runs each batched alone with its own m, and, through
:func:`pinmm.studies.run_batch`, a batch of jobs of several speeds (so several m) against
each job batched alone."""

from __future__ import annotations

import numpy as np

from pinmm import Params
from pinmm.road import ISO8608Road
from pinmm.studies import run_batch
from pinmm.studies._batch_abm import integrate_abm
from pinmm.tasks import example_task


def _oscillators(w):
    """y'' = -w^2 y per run (w (R,) [rad/s]): the right-hand side and its sample output
    (the energy, so that the outputs too are stored per sample)."""
    def fun(t, y, ids):
        return np.column_stack([y[:, 1], -w[ids] ** 2 * y[:, 0]]), np.zeros(ids.size, bool)

    def full(t, y, ids):
        d, b = fun(t, y, ids)
        return d, b, {"energy": 0.5 * (y[:, 1] ** 2 + (w[ids] * y[:, 0]) ** 2),
                      "t": t.copy()}
    return fun, full


def test_mixed_steps_follow_the_exact_solution():
    """Runs with m = 1, 3, 2, 1 in one call: each run's samples are cos(w t) to the accuracy
    of order 10 at its own step (w h = 0.1 or less), its stored times are the grid, and its
    right-hand-side count is that of its own step count (2 per step after the start-up)."""
    grid = np.arange(1001) * 0.01
    w = np.array([10.0, 30.0, 20.0, 5.0])
    m = np.array([1, 3, 2, 1])
    fun, full = _oscillators(w)
    y0 = np.column_stack([np.ones(4), np.zeros(4)])
    Y, extras, left, nfev, est = integrate_abm(fun, full, y0, grid, m)
    assert not left.any() and np.all(est < 1.0)
    for r in range(4):
        assert np.max(np.abs(Y[r, :, 0] - np.cos(w[r] * grid))) < 1e-8
        assert np.max(np.abs(extras["t"][r] - grid)) < 1e-12
        assert np.max(np.abs(extras["energy"][r] - 0.5 * w[r] ** 2)) < 1e-8 * w[r] ** 2
    # two evaluations per step of its own (the DOP853 start-up's few hundred aside)
    steps = (grid.size - 1) * m
    assert np.all(nfev >= 2 * steps - 20) and np.all(nfev <= 2 * steps + 400)


def test_mixed_steps_equal_each_step_count_alone():
    """The same runs integrated once with their m per run and once per m alone agree to
    1e-13 of each run's amplitude (the arithmetic of each run is its own; only a BLAS
    product's order of summation may differ with the runs' positions in the arrays)."""
    grid = np.arange(601) * 0.01
    w = np.array([10.0, 30.0, 20.0, 12.0, 25.0])
    m = np.array([1, 3, 2, 1, 3])
    fun, full = _oscillators(w)
    y0 = np.column_stack([np.linspace(0.5, 1.5, 5), np.linspace(-1.0, 1.0, 5)])
    Y, extras, _, nfev, _ = integrate_abm(fun, full, y0, grid, m)
    for mv in (1, 2, 3):
        sel = np.flatnonzero(m == mv)
        fun1, full1 = _oscillators(w[sel])
        Y1, ex1, _, nfev1, _ = integrate_abm(fun1, full1, y0[sel], grid, int(mv))
        assert np.array_equal(nfev[sel], nfev1)
        scale = np.max(np.abs(Y1), axis=(1, 2))[:, None, None]
        assert np.max(np.abs(Y[sel] - Y1) / scale) < 1e-13
        assert np.max(np.abs(extras["energy"][sel] - ex1["energy"])
                      / np.max(ex1["energy"])) < 1e-13


def test_run_batch_of_several_speeds_equals_each_speed_alone():
    """Design-study jobs at three speeds (three step counts m) in one run_batch call give the
    runs of each job batched alone, to 1e-12 of each signal's range, with the same
    integrator name (its m) and evaluation count."""
    road = ISO8608Road("C", seed=0)
    task = example_task(1)
    p = Params()
    jobs = [{"task": task, "params": p.replace(v=v, v_f=v, k1=s * p.k1, k2=s * p.k2),
             "t_end": 1.0, "dt": 0.01, "interaction": inter, "road": road}
            for v in (0.3, 1.0, 0.65) for s in (0.5,) for inter in (True, False)]
    together = run_batch(jobs)
    assert len({r.integrator for r in together}) >= 2  # several step counts in one batch
    for job, r in zip(jobs, together):
        alone = run_batch([job])[0]
        assert r.integrator == alone.integrator and r.nfev == alone.nfev
        assert r.status == alone.status == "finished"
        for name in ("q", "qd", "qdd", "tau1", "tau2", "wheel_loads", "energy", "work"):
            a, b = np.asarray(getattr(alone, name)), np.asarray(getattr(r, name))
            span = np.ptp(a, axis=0) if a.ndim > 1 else np.ptp(a)
            assert np.all(np.abs(a - b) <= 1e-12 * np.maximum(span, 1e-300)), name
