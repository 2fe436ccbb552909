"""Batched simulation (pinmm.studies.batch): vectorised kinematics and right-hand side against
Pinocchio and the single-run formulation, the vectorised integrators against scipy and exact
solutions, every batched run against pinmm.simulate, and the runs that leave the batch."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import pinmm
from pinmm import Params, StraightLine
from pinmm.errors import InputError
from pinmm.formulations.servo import ServoProblem
from pinmm.road import HarmonicRoad, ISO8608Road
from pinmm.studies import batch
from pinmm.studies._batch_abm import adams_coefficients, integrate_abm, stable_step
from pinmm.studies._batch_dop853 import integrate_batch, tableau
from pinmm.studies._batch_servo import BatchServo, ChainGeometry, _IsoRoads
from conftest import random_params

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: The signals compared with the single path (relative to each signal's range): the result's
#: arrays and those of its records ("record.field").
SIGNALS = ("q", "qd", "qdd", "tau1", "tau2", "traction", "fx", "fy", "suspension_forces",
           "wheel_loads", "energy", "work", "servo.margin", "contact.wheel_heights", "ee")


def _get(result, name):
    """The array ``name`` of ``result`` ("record.field": None without the record)."""
    record, _, field = name.rpartition(".")
    owner = getattr(result, record) if record else result
    return None if owner is None else getattr(owner, field)


def _agreement(batched, single) -> dict:
    """Largest |batched - single| / range(single) per signal (the range of a constant
    signal counted as 1 in its unit)."""
    out = {}
    for name in SIGNALS:
        a, b = _get(batched, name), _get(single, name)
        if b is None:
            assert a is None, name
            continue
        assert a.shape == b.shape, name
        rng = np.ptp(b, axis=0)
        rng = np.where(rng > 1e-9, rng, 1.0)
        out[name] = float(np.max(np.max(np.abs(a - b), axis=0) / rng))
    return out


def _spec(**job):
    return batch._spec(job)[1]


# -- geometry -------------------------------------------------------------------------------
def test_chain_geometry_matches_pinocchio(rng):
    for _ in range(5):
        p = random_params(rng)
        mm = pinmm.MobileManipulator(p)
        geo = ChainGeometry(mm)
        m, d = mm.model, mm.model.createData()
        fee = mm.frame_id("end_effector")
        qs = np.column_stack([rng.uniform(-2, 2, 8), rng.uniform(-0.2, 0.2, 8),
                              rng.uniform(-0.5, 0.5, 8), rng.uniform(-np.pi, np.pi, (8, 2))])
        qds = rng.normal(0, 1.5, (8, 5))
        J = geo.jacobian(qs)
        A = geo.bias_acceleration(qs, qds)
        for q, qd, Jb, Ab in zip(qs, qds, J, A):
            Jp = pin.computeFrameJacobian(m, d, q, fee, _LWA)[:2]
            pin.forwardKinematics(m, d, q, qd, np.zeros(5))
            Ap = pin.getFrameClassicalAcceleration(m, d, fee, _LWA).linear[:2]
            Xp = pin.updateFramePlacement(m, d, fee).translation[:2]
            np.testing.assert_allclose(Jb, Jp, rtol=0, atol=1e-12)
            np.testing.assert_allclose(Ab, Ap, rtol=0, atol=1e-12 * max(1.0, np.abs(Ap).max()))
            ee = geo.points(*q)[2]
            np.testing.assert_allclose(ee, Xp, rtol=0, atol=1e-12)
        assert (geo.m_B, geo.m1, geo.m2, geo.l1, geo.l2) == pytest.approx(
            (p.m_B, p.m1, p.m2, p.l1, p.l2), rel=1e-15)


# -- the right-hand side --------------------------------------------------------------------
@pytest.mark.parametrize("interaction", [True, False])
@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
@pytest.mark.parametrize("roadkind", ["harmonic", "iso8608"])
def test_rhs_matches_servo_problem(rng, interaction, deflection, roadkind):
    """The batched right-hand side and its outputs equal ServoProblem.evaluate run by run."""
    base = Params(v=0.4, v_f=0.4)
    runs, problems = [], []
    for k in range(6):
        p = base.replace(v=rng.uniform(0.1, 1.0), k1=rng.uniform(800, 2000),
                         c2=rng.uniform(20, 150), U0=rng.uniform(0.0, 0.04))
        p = p.replace(v_f=p.v * rng.uniform(0.8, 1.2))
        road = (HarmonicRoad(p.U0, p.wavelength, rng.uniform(0, 6)) if roadkind == "harmonic"
                else ISO8608Road("C", seed=k, n_harmonics=400))
        task = StraightLine(0.1 * rng.normal(), 1.1 + 0.1 * rng.normal(), v_f=p.v_f)
        elbow = 1 if k % 2 else -1
        runs.append({"params": p, "task": task, "elbow": elbow, "road": road})
        mm = pinmm.MobileManipulator(p, deflection=deflection, road=road)
        problems.append(ServoProblem(mm, task, interaction, elbow))
    mm0 = pinmm.MobileManipulator(base, deflection=deflection)
    rhs = BatchServo(mm0, runs, interaction, deflection, 1e-2)
    s0 = np.zeros((6, 7))
    rhs.set_reference(s0)
    for prob in problems:
        prob.set_reference(0.0, np.zeros(7))
    t = rng.uniform(0.0, 3.0, 6)
    s = np.column_stack([rng.normal(0, 0.01, 6), rng.normal(0, 0.02, 6), rng.normal(0, 0.1, 6),
                         rng.normal(0, 0.2, 6), rng.normal(0, 1, (6, 3))])
    ds, bad, extra = rhs.evaluate(t, s, np.arange(6), full=True)
    assert not bad.any()
    for r, prob in enumerate(problems):
        ref, state = prob.evaluate(t[r], s[r], full=True)
        scale = np.maximum(np.abs(ref), 1.0)
        np.testing.assert_allclose(ds[r], ref, rtol=0, atol=1e-10 * scale.max())
        for name, value in (("q", state.q), ("qd", state.qd), ("qdd", state.qdd),
                            ("tau", state.tau), ("f", state.f), ("F", state.F),
                            ("ee", state.ee), ("wrench", state.wrench),
                            ("energy", state.energy)):
            value = np.asarray(value, dtype=float)
            tol = 1e-10 * max(1.0, float(np.abs(value).max()))
            np.testing.assert_allclose(extra[name][r], value, rtol=0, atol=tol, err_msg=name)
        if interaction:
            assert extra["det"][r] / rhs.det0[r] == pytest.approx(
                state.det / prob.det0, rel=1e-10)


@pytest.mark.parametrize("interaction", [True, False])
@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_watched_load_rates_are_the_loads_time_derivatives(rng, interaction, deflection):
    """The batch's lift-off watch: its rates dN_i/dt (the suspension law on the time
    derivatives, with SpringDamper.deflection_acceleration) equal central differences (one
    Richardson step) of its loads N_i along the flow's tangent (t +- h, s +- h ds), which has
    the flow's first derivative; harmonic and ISO 8608 roads."""
    base = Params(v=0.4, v_f=0.4)
    runs = []
    for k in range(6):
        p = base.replace(v=rng.uniform(0.1, 1.0), k1=rng.uniform(800, 2000),
                         c2=rng.uniform(20, 150), U0=rng.uniform(0.0, 0.04))
        road = (HarmonicRoad(p.U0, p.wavelength, rng.uniform(0, 6)) if k % 2
                else ISO8608Road("C", seed=k, n_harmonics=400))
        runs.append({"params": p, "task": StraightLine(0.0, 1.1 + 0.02 * k, v_f=p.v), "elbow": 1,
                     "road": road})
    for kind in ("harmonic", "iso8608"):
        group = [r for r in runs if (type(r["road"]) is HarmonicRoad) == (kind == "harmonic")]
        rhs = BatchServo(pinmm.MobileManipulator(base, deflection=deflection), group,
                         interaction, deflection, 1e-2)
        m = len(group)
        ids = np.arange(m)
        rhs.set_reference(np.zeros((m, 7)))
        t = rng.uniform(0.0, 3.0, m)
        s = np.column_stack([rng.normal(0, 0.01, m), rng.normal(0, 0.1, m),
                             rng.normal(0, 0.1, m), rng.normal(0, 0.5, m),
                             rng.normal(0, 1, (m, 3))])
        ds, bad, extra = rhs.evaluate(t, s, ids)
        assert not bad.any()
        loads = lambda h: rhs.evaluate(t + h, s + h * ds, ids)[2]["watched"][:, :2]  # noqa: E731
        d = lambda h: (loads(h) - loads(-h)) / (2 * h)  # noqa: E731
        h = 2e-4
        rate = (4 * d(h / 2) - d(h)) / 3
        scale = np.max(np.abs(extra["watched"][:, 2:]))
        np.testing.assert_allclose(extra["watched"][:, 2:], rate, rtol=0, atol=1e-9 * scale)


def _road_sums(road, X):
    """U, dU/dX, d^2U/dX^2 of an ISO 8608 road at X [m] from its definition, term by term:
    sum_k A_k cos(2 pi n_k X + phi_k) and its derivatives."""
    w = 2.0 * np.pi * np.asarray(road.frequencies)
    A, phi = np.asarray(road.amplitudes), np.asarray(road.phases)
    arg = np.multiply.outer(X, w) + phi
    return ((A * np.cos(arg)).sum(-1), -(A * w * np.sin(arg)).sum(-1),
            -(A * w * w * np.cos(arg)).sum(-1))


def test_mass_rows_are_pinocchios_crba(rng):
    """The mass matrix the batch hands the servo kernels (ChainGeometry.mass_rows: the bodies'
    CoM Jacobians and central inertias) is Pinocchio's CRBA, entry by entry, for random
    parameters and configurations."""
    for _ in range(4):
        p = random_params(rng)
        mm = pinmm.MobileManipulator(p)
        geo = ChainGeometry(mm)
        qs = np.column_stack([rng.uniform(-2, 2, 7), rng.uniform(-0.2, 0.2, 7),
                              rng.uniform(-0.5, 0.5, 7), rng.uniform(-np.pi, np.pi, (7, 2))])
        x, y, psi, th1, th2 = qs.T
        p0, p2, _, angles = geo.points(x, y, psi, th1, th2)
        Mu = geo.mass_rows(geo.link_centres(x, y, p0, p2, angles))
        m, d = mm.model, mm.model.createData()
        for r, q in enumerate(qs):
            M = pin.crba(m, d, q)
            M = np.triu(M) + np.triu(M, 1).T
            got = np.array([[np.broadcast_to(Mu[i][j], (7,))[r] for j in range(5)]
                            for i in range(5)])
            np.testing.assert_allclose(got, M, rtol=0, atol=1e-13 * np.abs(M).max())


def test_iso_roads_evaluate_each_distinct_road_and_position_once(rng):
    """The batch's ISO 8608 roads: runs on one road (the same object, or another with equal
    harmonics) share its matrices, and each (road, position) row of a call is evaluated once;
    every run still gets its own road's values at its own positions (the definition summed
    term by term), a call at the rows of the last one gives the same values, other rows
    new ones."""
    a = ISO8608Road("C", seed=1, n_harmonics=300)
    b = ISO8608Road("E", seed=2, n_harmonics=300)
    roads = [a, b, a, ISO8608Road("C", seed=1, n_harmonics=300), b]
    iso = _IsoRoads(roads)
    assert iso.mats.shape[0] == 2 and iso.road_of.tolist() == [0, 1, 0, 0, 1]
    ids = np.array([0, 1, 2, 3, 4, 0, 3, 4])
    for _ in range(3):
        X = rng.uniform(0.0, 40.0, (ids.size, 2))
        X[2:4] = X[0]      # runs 0, 2, 3: one road, one position
        X[7, 1] = X[4, 1]  # the front axles of two runs of road b
        got = iso.height_slope(ids, X)
        for r, run in enumerate(ids):
            ref = _road_sums(roads[run], X[r])
            for g, e in zip(got, ref):
                scale = np.abs(np.asarray(roads[run].amplitudes)).sum() * (
                    1 + 2 * np.pi * roads[run].n_max) ** 2
                np.testing.assert_allclose(g[r], e, rtol=0, atol=1e-13 * scale)
        again = iso.height_slope(ids, X.copy())
        assert all(np.array_equal(g, h) for g, h in zip(got, again))


# -- the integrators ------------------------------------------------------------------------
def _oscillators(omega, zeta):
    def fun(t, y, ids):
        w, z = omega[ids], zeta[ids]
        return (np.column_stack([y[:, 1], -w * w * y[:, 0] - 2 * z * w * y[:, 1]
                                 + np.cos(1.3 * w * t)]), np.zeros(ids.size, dtype=bool))
    return fun


def test_dop853_is_scipys_per_run():
    """Each batched run takes scipy DOP853's steps: the same samples to rounding."""
    omega = np.array([3.0, 10.0, 21.0, 40.0])
    zeta = np.array([0.05, 0.2, 0.1, 0.02])
    grid = np.arange(201) * 0.01
    y0 = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, -0.5], [0.1, 2.0]])
    out = integrate_batch(_oscillators(omega, zeta), y0, grid, 1e-8, 1e-11)
    assert out.done.all() and not out.left.any()
    for r in range(4):
        def f1(t, y, r=r):
            return _oscillators(omega, zeta)(np.array([t]), y[None], np.array([r]))[0][0]
        sol = solve_ivp(f1, (0, 2.0), y0[r], method="DOP853", rtol=1e-8, atol=1e-11,
                        t_eval=grid)
        for comp in range(2):  # rounding level of each component's scale
            scale = np.abs(sol.y[comp]).max()
            np.testing.assert_allclose(out.Y[r, :, comp], sol.y[comp], rtol=0,
                                       atol=1e-12 * scale)


def test_dop853_tableau_from_the_public_class():
    """The tableau assembled from scipy.integrate.DOP853's attributes is consistent (row sums
    of A are C, the weights B sum to 1, stage 12 is the step's last evaluation) and, where
    scipy still has its private coefficient module, equal to it bit for bit."""
    A, B, C, E3, E5, D = tableau()
    assert A.shape == (16, 16) and C.shape == (16,) and D.shape[1] == 16
    np.testing.assert_allclose(A.sum(axis=1), C, rtol=0, atol=1e-14)
    assert abs(B.sum() - 1.0) < 1e-14
    np.testing.assert_array_equal(A[12, :12], B)
    assert abs(E5.sum()) < 1e-14 and abs(E3.sum()) < 1e-14  # error weights: differences
    try:
        from scipy.integrate._ivp import dop853_coefficients as private
    except ImportError:  # pragma: no cover - a scipy without the module
        return
    for ours, theirs in ((A, private.A), (B, private.B), (C, private.C), (E3, private.E3),
                         (E5, private.E5), (D, private.D)):
        np.testing.assert_array_equal(ours, theirs)


def test_adams_coefficients_are_exact():
    """The classical tables (Hairer-Norsett-Wanner I, III.1) to the last bit."""
    assert adams_coefficients([0, -1]).tolist() == [1.5, -0.5]  # AB2
    assert adams_coefficients([1, 0]).tolist() == [0.5, 0.5]  # trapezoid (AM2)
    ab4 = adams_coefficients([0, -1, -2, -3])
    np.testing.assert_array_equal(ab4, np.array([55, -59, 37, -9]) / 24)
    am4 = adams_coefficients([1, 0, -1, -2])
    np.testing.assert_array_equal(am4, np.array([9, 19, -5, 1]) / 24)
    for k in (6, 10):  # consistency: the weights sum to 1
        assert adams_coefficients([-j for j in range(k)]).sum() == pytest.approx(1, rel=1e-13)


def _undamped(w):
    def fun(t, y, ids):
        return np.column_stack([y[:, 1], -w[ids] ** 2 * y[:, 0]]), np.zeros(ids.size, bool)

    def full(t, y, ids):
        d, b = fun(t, y, ids)
        return d, b, {}
    return fun, full


def test_abm_error_on_an_oscillator():
    """Order 10, omega h = 0.1 (inside the stability region): global error below 1e-8 of the
    amplitude over 15 s (24 periods) against the exact solution, and the
    error falls with the step (h / 2: at least 100 times smaller)."""
    grid = np.arange(1501) * 0.01
    fun, full = _undamped(np.array([10.0]))
    errs = []
    for m in (1, 2):
        Y, _, left, _, est = integrate_abm(fun, full, np.array([[1.0, 0.0]]), grid, m)
        assert not left.any() and est[0] < 1.0
        errs.append(np.max(np.abs(Y[0, :, 0] - np.cos(10.0 * grid))))
    assert errs[0] < 1e-8
    assert errs[1] < errs[0] / 100


def test_stable_step_is_the_stability_boundary():
    """Just inside stable_step the undamped oscillator stays bounded; 10 % beyond it the
    PECE iteration grows and the guard takes the run out of the batch."""
    w = 10.0
    h = stable_step([1j * w, -1j * w], 10)
    for factor, leaves in ((0.97, False), (1.1, True)):
        dt = factor * h
        grid = np.arange(int(60.0 / dt)) * dt
        fun, full = _undamped(np.array([w]))
        Y, _, left, _, _ = integrate_abm(fun, full, np.array([[1.0, 0.0]]), grid, 1,
                                         guard=1e-3)
        assert bool(left[0]) is leaves


# -- batched runs against the single path ---------------------------------------------------
def _check_against_single(jobs, bound=1e-6):
    results = batch.run_batch(jobs)
    for job, res in zip(jobs, results):
        single = pinmm.simulate(progress=False, **job)
        assert res.integrator.startswith("ABM10"), res.integrator
        assert res.status == single.status == "finished"
        assert res.message == single.message
        worst = _agreement(res, single)
        assert max(worst.values()) < bound, worst
        np.testing.assert_array_equal(res.t, single.t)
        np.testing.assert_array_equal(res.desired, single.desired)
        assert (res.contact is None) == (single.contact is None)
        if single.contact is not None:  # unilateral: no event, like the single path
            np.testing.assert_array_equal(res.contact.in_contact, single.contact.in_contact)
            assert res.contact.events == single.contact.events == ()
            np.testing.assert_array_equal(res.contact.airborne_time,
                                          single.contact.airborne_time)
        assert res.lift_off == single.lift_off
        assert res.contact_model == single.contact_model and res.elbow == single.elbow
        assert (res.servo is None) == (single.servo is None) and res.controller is None
        assert res.interaction == single.interaction and res.task == single.task
    return results


@pytest.mark.slow
def test_batch_agrees_with_single_path_sample():
    ex1 = StraightLine(0.0, 1.2)
    jobs = [dict(task=ex1, params=Params(v=v, v_f=v), t_end=3.0) for v in (0.05, 0.48, 1.0)]
    jobs.append(dict(task=ex1, params=Params(v=0.74, v_f=0.74), t_end=3.0, interaction=False))
    jobs.append(dict(task=ex1, params=Params(v=0.3, v_f=0.3), t_end=3.0, contact="bilateral",
                     elbow=-1, deflection="exact"))
    jobs.append(dict(task=ex1, params=Params(v=0.6, v_f=0.6), t_end=3.0,
                     road=ISO8608Road("B", seed=3, n_harmonics=400)))
    jobs.append(dict(task=ex1, params=Params(v=0.4, v_f=0.4, m2=3.5, l2=0.75, k2=900.0),
                     t_end=3.0, y0=[0.002, -0.01, 0.0, 0.05]))  # another model, y0 != 0
    results = _check_against_single(jobs)
    assert results[0].servo.margin[0] == pytest.approx(1.0, rel=1e-14)
    assert results[3].servo is None       # without interaction
    assert results[4].contact is None     # bilateral contact


@pytest.mark.slow
def test_batch_agrees_with_single_path_sweep():
    """Example 1 sweep, 15 s: a sample of speeds, with and without interaction."""
    ex1 = StraightLine(0.0, 1.2)
    speeds = np.linspace(0.05, 1.0, 12)
    jobs = [dict(task=ex1, params=Params(v=v, v_f=v), t_end=15.0, interaction=bool(k % 3))
            for k, v in enumerate(speeds)]
    jobs.append(dict(task=ex1, params=Params(v=0.5, v_f=0.5), t_end=15.0,
                     road=ISO8608Road("C", seed=7)))
    _check_against_single(jobs)


@pytest.mark.slow
def test_events_and_unsupported_jobs_go_through_simulate():
    """Runs with a lift-off, an impasse, a negative bilateral load, a workspace exit and
    jobs with options the batch does not take: exactly the single path's results."""
    ex1, ex2 = StraightLine(0.0, 1.2), StraightLine(0.35, 0.40)
    bumpy = Params(v=0.74, v_f=0.74, U0=0.06)
    jobs = [dict(task=ex1, params=bumpy, t_end=3.0),                          # lift-off
            dict(task=ex1, params=bumpy, t_end=3.0, contact="bilateral"),     # N < 0
            dict(task=ex2, params=Params(), t_end=12.0),                      # impasse
            dict(task=ex1, params=Params(v=0.3, v_f=0.5), t_end=7.0),         # leaves reach
            dict(task=ex1, params=Params(), t_end=1.0, method="paper"),       # unsupported
            dict(task=ex1, params=Params(), t_end=1.0, integrator="DOP853"),  # unsupported
            dict(task=ex1, params=Params(), t_end=1.005),                     # uneven grid
            dict(task=ex1, params=Params(v=0.3, v_f=0.3), t_end=1.0)]         # batched
    results = batch.run_batch(jobs)
    statuses = []
    for job, res in zip(jobs[:-1], results[:-1]):
        single = pinmm.simulate(progress=False, **job)
        assert res.integrator == single.integrator
        assert (res.status, res.message) == (single.status, single.message)
        assert res.contact == single.contact
        for name in SIGNALS:
            a, b = _get(res, name), _get(single, name)
            if b is None:
                assert a is None
            else:
                np.testing.assert_array_equal(a, b, err_msg=name)
        statuses.append(res.status)
    assert results[0].contact.events  # a located lift-off
    assert statuses[1] == "contact_violated"
    assert statuses[2] == "impasse"
    assert statuses[3] in ("impasse", "left workspace", "arm singular", "singular")
    assert results[-1].integrator.startswith("ABM10")


def test_guard_sends_runs_to_the_single_path():
    """A guard no step can meet: every run leaves the batch and is simulated singly."""
    job = dict(task=StraightLine(0.0, 1.2), params=Params(), t_end=1.0)
    res = batch.run_batch([job], guard=1e-15)[0]
    single = pinmm.simulate(progress=False, **job)
    assert res.integrator == single.integrator == "LSODA"
    np.testing.assert_array_equal(res.q, single.q)


def test_result_round_trip(tmp_path):
    job = dict(task=StraightLine(0.0, 1.2), params=Params(v=0.5, v_f=0.5), t_end=1.0)
    res = batch.run_batch([job])[0]
    back = pinmm.SimulationResult.from_json(res.to_json(tmp_path / "r.json"))
    np.testing.assert_allclose(back.q, res.q, rtol=1e-15, atol=0)
    assert back.integrator == res.integrator and back.status == "finished"


def test_bad_arguments():
    with pytest.raises(InputError, match="jobs must be a list"):
        batch.run_batch("not a list")
    with pytest.raises(InputError, match="guard"):
        batch.run_batch([], guard=2.0)
    with pytest.raises(InputError, match="batch_size"):
        batch.run_batch([], batch_size=0)
    assert batch.run_batch([]) == []
    runs = [{"params": Params(), "task": StraightLine(0.0, 1.2, v_f=0.3), "elbow": 1,
             "road": HarmonicRoad(0.02, 1.0)}]
    with pytest.raises(InputError, match="deflection = 'exact' .* uses 'small_angle'"):
        BatchServo(pinmm.MobileManipulator(), runs, True, "exact", 1e-2)


def test_spec_groups_rigid_bodies():
    """Jobs that differ in speed, springs or road share a batch; masses make a new one."""
    ex1 = StraightLine(0.0, 1.2)
    k1 = batch._spec(dict(task=ex1, params=Params(v=0.2, k1=900.0)))[0]
    k2 = batch._spec(dict(task=ex1, params=Params(v=0.9, c2=50.0)))[0]
    k3 = batch._spec(dict(task=ex1, params=Params(m2=3.5)))[0]
    assert k1 == k2 != k3
    assert batch._spec(dict(task=ex1, forces=[object()])) is None
    assert batch._spec(dict(task=ex1, forces=[], max_samples=2000)) is not None
    assert batch._spec(dict(task=ex1, t_end=30.0, max_samples=2000)) is None
    assert batch._spec(dict(task=ex1, epsilon=-1.0)) is None
    assert _spec(task=ex1)["contact"] == "unilateral"
