"""The tracking simulation: exact servo-constraint method, the paper's method, no interaction."""

import math

import numpy as np
import pytest

import pinmm
from pinmm import InputError, Params, PinmmError, StraightLine, example_task, simulate
from pinmm.studies import amplitude
from pinmm.formulations.servo import ServoProblem


@pytest.fixture(scope="module")
def ex1():
    return simulate(example_task(1))


@pytest.fixture(scope="module")
def ex1_without():
    return simulate(example_task(1), interaction=False)


def test_result_shapes_and_views(ex1):
    r = ex1
    N = 1001
    assert r.finished and r.status == "finished"
    assert r.t.shape == (N,) and np.allclose(np.diff(r.t), 0.01, rtol=0, atol=1e-12)
    for name in ("q", "qd", "qdd"):
        assert getattr(r, name).shape == (N, 5)
    for name in ("tau1", "tau2", "traction", "fx", "fy", "ee_error", "work", "energy"):
        assert getattr(r, name).shape == (N,)
    assert r.wheel_loads.shape == (N, 2) and r.ee.shape == (N, 2)
    assert np.array_equal(r.y, r.q[:, 1]) and np.array_equal(r.theta2, r.q[:, 4])
    assert np.allclose(r.x, 0.3 * r.t, rtol=0, atol=1e-14)
    assert np.all(r.qdd[:, 0] == 0.0)
    assert r.params == Params() and r.task.v_f == 0.3 and r.interaction and r.elbow == 1
    assert np.all(r.theta2 > 0)  # elbow +1


@pytest.mark.parametrize("number", [1, 2])
@pytest.mark.parametrize("interaction", [True, False])
def test_tracking_error(number, interaction):
    r = simulate(example_task(number), interaction=interaction, t_end=6.0)
    assert r.finished
    assert np.max(r.ee_error) < 1e-8
    # and the end effector really moves along the line at v_f
    assert np.allclose(r.ee[:, 0], 0.3 * r.t * math.cos(math.atan(r.task.alpha)), atol=1e-8)


def test_t_end_off_the_sampling_grid_ends_on_t_end():
    """dt does not divide t_end: the exact method adds a last sample at t_end itself (it used
    to stop at 1.23 s and say "reached t_end = 1.2345 s")."""
    r = simulate(example_task(1), t_end=1.2345, dt=0.01)
    assert r.finished and r.t[-1] == 1.2345 and r.t[-2] == pytest.approx(1.23, abs=1e-12)
    assert r.message == "reached t_end = 1.2345 s"
    ref = simulate(example_task(1), t_end=1.2345, dt=0.0005)  # 1.2345 is on this grid
    assert abs(r.y[-1] - ref.y[-1]) < 1e-9 and abs(r.tau1[-1] - ref.tau1[-1]) < 1e-7


def test_paper_method_says_where_it_ended_off_the_grid():
    r = simulate(example_task(1), t_end=1.0, dt=0.03, method="paper", interaction=False)
    assert r.finished and r.t[-1] == pytest.approx(0.99, abs=1e-12)
    assert "ended at t = 0.99 s" in r.message and "t_end = 1 s" in r.message


@pytest.mark.parametrize("interaction", [True, False])
def test_paper_method_step_too_large_says_so(interaction):
    """dt = 0.3 s blows the Section V scheme up in one step; it used to be reported as 'left
    workspace, 3.94 m from the arm base'."""
    r = simulate(example_task(1), t_end=1.0, dt=0.3, method="paper", interaction=interaction)
    assert r.status == "step too large"
    assert "dt = 0.3 s is too large for the method" in r.message and "use dt <=" in r.message
    ok = simulate(example_task(1), t_end=1.0, dt=0.05, method="paper", interaction=interaction)
    assert ok.finished


def test_elbow_down_branch():
    r = simulate(example_task(1), elbow=-1, t_end=2.0)
    assert r.finished and np.all(r.theta2 < 0) and np.max(r.ee_error) < 1e-8


def test_rhs_solves_the_7x7_system(rng):
    """The Schur-complement solve equals the full 7x7 servo-constraint system."""
    mm = pinmm.MobileManipulator()
    prob = ServoProblem(mm, example_task(1).resolved(mm.params))
    for _ in range(20):
        t = rng.uniform(0, 10)
        s = np.concatenate([rng.normal(0, 0.02, 2), rng.normal(0, 0.2, 2), np.zeros(3)])
        A, rvec = prob.servo_system(t, s)
        z = np.linalg.solve(A, rvec)
        ds, st = prob.evaluate(t, s, full=True)
        got = np.array([*st.qdd[1:], st.tau[0], st.tau[1], st.f])
        assert np.max(np.abs(got - z)) / max(1.0, np.max(np.abs(z))) < 1e-11
        # the accelerations satisfy the equations of motion with these forces
        Q = mm.suspension_generalized_forces(st.q, st.qd) + mm.traction_generalized_force(st.q, st.f) \
            + np.array([0, 0, 0, *st.tau])
        assert np.max(np.abs(mm.inverse_dynamics(st.q, st.qd, st.qdd) - Q)) < 1e-10
        # and keep the end-effector acceleration at the desired one (zero)
        assert np.max(np.abs(mm.end_effector_acceleration(st.q, st.qd, st.qdd))) < 1e-11


def test_work_energy_balance(ex1):
    """Work of suspension, traction and actuators equals the change of kinetic + link gravity
    energy (the vehicle's weight and preload cancel) to 1e-6 relative."""
    r = ex1
    dE = r.energy - r.energy[0]
    scale = max(np.max(np.abs(r.work)), np.max(np.abs(dE)))
    assert scale > 0.1
    assert np.max(np.abs(dE - r.work)) / scale < 1e-6


def test_massless_arm_equals_no_interaction():
    p = Params(m1=1e-9, m2=1e-9)
    a = simulate(example_task(1), p, t_end=5.0)
    b = simulate(example_task(1), p, t_end=5.0, interaction=False)
    for name in ("y", "psi", "theta1", "theta2"):
        x, y = getattr(a, name), getattr(b, name)
        assert np.max(np.abs(x - y)) / np.max(np.abs(y)) < 1e-8, name  # O(1e-9) masses


def test_interaction_shifts_y_and_psi_down_to_the_static_equilibrium(ex1, ex1_without):
    """The links' weight moves the vehicle below its vehicle-alone equilibrium. Over the
    steady window (4 whole road periods) the mean heave equals the static equilibrium y* with
    the arm on the line (linearize's operating point, = -(m1 + m2) g / (k1 + k2) here since
    Table I decouples heave and pitch); the mean pitch differs from psi* by the small
    second-order (rectification) effect of the cos(psi) moment arms (5e-5 rad measured)."""
    p = ex1.params
    qstar = pinmm.linearize(example_task(1)).operating_point["q"]
    assert qstar[1] == pytest.approx(-(p.m1 + p.m2) * p.g / (p.k1 + p.k2), rel=1e-12)
    tail = ex1.t >= 6.0
    mean = lambda a: np.trapezoid(a[tail], ex1.t[tail]) / 4.0  # noqa: E731
    assert abs(mean(ex1.y) - qstar[1]) < 1e-9
    assert abs(mean(ex1.psi) - qstar[2]) < 1e-4
    assert abs(mean(ex1_without.y)) < 1e-9 and abs(mean(ex1_without.psi)) < 1e-9


@pytest.mark.slow
def test_paper_method_converges_towards_exact():
    """Section V's scheme is first order in its step (backward-difference arm accelerations):
    halving the step halves the error against the exact solution."""
    task = example_task(1)
    exact = simulate(task, t_end=3.0, dt=0.0025)
    errors = []
    for dt in (0.01, 0.005, 0.0025):
        r = simulate(task, t_end=3.0, dt=dt, method="paper", epsilon=1e-9)
        assert r.finished and r.paper.nonconverged_steps == 0
        k = int(round(dt / 0.0025))
        errors.append(np.max(np.abs(r.y - exact.y[::k][: r.y.size])))
    assert 1.7 < errors[0] / errors[1] < 2.3
    assert 1.7 < errors[1] / errors[2] < 2.3


@pytest.mark.slow
def test_paper_method_iterates_to_epsilon(ex1):
    """Step 7's iteration really runs: a tighter epsilon changes the result and brings it
    closer to the exact solution; what is left is the scheme's first-order step error."""
    loose = simulate(example_task(1), method="paper")
    tight = simulate(example_task(1), method="paper", epsilon=1e-9)
    assert loose.finished and tight.finished
    e_loose = np.max(np.abs(loose.y - ex1.y))
    e_tight = np.max(np.abs(tight.y - ex1.y))
    assert np.max(np.abs(loose.y - tight.y)) > 1e-7
    assert e_tight < e_loose
    half = simulate(example_task(1), method="paper", epsilon=1e-9, dt=0.005)
    e_half = np.max(np.abs(half.y[::2] - ex1.y))
    assert 1.7 < e_tight / e_half < 2.3


def test_paper_method_reports_non_convergence():
    r = simulate(example_task(1), t_end=0.5, method="paper", epsilon=1e-300, max_iterations=1)
    assert r.paper.nonconverged_steps > 0 and "did not reach epsilon" in r.message


def _vehicle_frf(p: Params, omega: float):
    """Analytic steady-state amplitudes (y, psi) of the linear vehicle alone."""
    l1, l2 = p.b, p.a - p.b
    M = np.diag([p.m_B, p.I_G])
    K = np.array([[p.k1 + p.k2, -p.k1 * l1 + p.k2 * l2],
                  [-p.k1 * l1 + p.k2 * l2, p.k1 * l1 ** 2 + p.k2 * l2 ** 2]])
    C = np.array([[p.c1 + p.c2, -p.c1 * l1 + p.c2 * l2],
                  [-p.c1 * l1 + p.c2 * l2, p.c1 * l1 ** 2 + p.c2 * l2 ** 2]])
    k = 2 * math.pi / p.wavelength
    U = p.U0 * np.exp(1j * k * np.array([-p.b, p.a - p.b]))  # phases of the two wheels
    B = np.array([[p.k1, p.k2], [-p.k1 * l1, p.k2 * l2]]) + 1j * omega * \
        np.array([[p.c1, p.c2], [-p.c1 * l1, p.c2 * l2]])
    Z = np.linalg.solve(-omega ** 2 * M + 1j * omega * C + K, B @ U)
    return np.abs(Z)


@pytest.mark.parametrize("v", [0.2, 0.45, 0.6])
def test_no_interaction_matches_vehicle_frequency_response(v):
    p = Params(U0=1e-4, v=v, v_f=v, k1=1500.0)  # k1 changed: heave and pitch coupled
    r = simulate(example_task(1), p, t_end=14.0, interaction=False)
    window = max(4.0, 2 * p.wavelength / v)
    expect = _vehicle_frf(p, 2 * math.pi * v / p.wavelength)
    got = np.array([amplitude(r.y, r.t, window), amplitude(r.psi, r.t, window)])
    assert np.max(np.abs(got - expect) / expect) < 1e-4


def test_lift_off_detected():
    # near the pitch resonance; the road phase puts both wheels at rest on a crest/trough at t = 0
    p = Params(U0=0.08, wavelength=0.4, v=1.0, v_f=1.0)
    road = pinmm.HarmonicRoad(p.U0, p.wavelength, math.pi / 2)
    r = simulate(example_task(1), p, t_end=3.0, interaction=False, road=road)
    assert np.min(r.wheel_loads[0]) > 0
    assert r.lift_off is not None
    i = int(np.argmax(np.min(r.wheel_loads, axis=1) <= 0))
    assert r.t[i - 1] <= r.lift_off <= r.t[i]
    assert simulate(example_task(1), t_end=2.0).lift_off is None


def test_leaving_the_workspace_stops_cleanly():
    task = StraightLine(0.0, 1.2, v_f=0.6)  # the end effector outruns the vehicle (v = 0.3)
    r = simulate(task, t_end=10.0)
    assert not r.finished
    # the arm nears full stretch (1.4 m): the servo margin falls to impasse_tol 3 mm before it
    # (located on the integrator's steps), or the target leaves the workspace
    assert r.status in ("impasse", "left workspace", "arm singular", "singular")
    if r.status == "impasse":
        assert r.servo.margin[-1] > r.impasse_tol and r.stop_time >= r.t[-1]
    assert "t =" in r.message and "reach" in r.message
    assert 3.0 < r.t[-1] < 4.5 and r.t.size == r.q.shape[0]
    assert np.all(np.isfinite(r.q)) and np.max(r.ee_error) < 1e-6


def test_singular_system_stops_cleanly(monkeypatch):
    """Raise the rank threshold so that it trips mid-run: the run stops with status
    'singular', keeps its samples and returns no exploding values."""
    import importlib
    sim = importlib.import_module("pinmm.formulations.servo")
    ok = simulate(example_task(1), t_end=3.0)
    prob = ServoProblem(pinmm.MobileManipulator(), example_task(1).resolved(Params()))
    rc = np.array([prob.evaluate(t, np.concatenate([ok.q[i, 1:3], ok.qd[i, 1:3], np.zeros(3)]),
                                 full=True)[1].rcond for i, t in enumerate(ok.t)])
    assert np.all(rc > 1e-3)  # the real Example 1 is far from singular
    A, _ = prob.servo_system(0.0, np.zeros(7))
    assert 1.0 / np.linalg.cond(A) > 1e-4
    assert rc.min() < rc[0]
    monkeypatch.setattr(sim, "SINGULAR_RCOND", 0.5 * (rc[0] + rc.min()))
    r = simulate(example_task(1), t_end=3.0)
    assert r.status == "singular" and "became singular at t =" in r.message
    assert 0 < r.t[-1] < 3.0 and r.t.size == r.q.shape[0]
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.tau1))
    monkeypatch.setattr(sim, "SINGULAR_RCOND", 10.0)  # singular from the start: an error
    with pytest.raises(pinmm.SimulationError, match="singular at the initial state"):
        simulate(example_task(1), t_end=1.0)


def test_unreachable_start():
    with pytest.raises(pinmm.ReachError, match="unreachable at the start.*distance"):
        simulate(StraightLine(0.0, 3.0))


@pytest.mark.parametrize("kw, match", [
    ({"t_end": 0.0}, "t_end"), ({"t_end": -1.0}, "t_end"), ({"elbow": 0}, "elbow"),
    ({"elbow": 2}, "elbow"), ({"method": "rk4"}, "method"), ({"dt": 0.0}, "dt"),
    ({"dt": -0.01}, "dt"), ({"t_end": float("nan")}, "t_end"), ({"rtol": 0.0}, "rtol"),
    ({"interaction": "yes"}, "interaction"), ({"y0": [0, 0, 0]}, "y0"),
    ({"y0": [0, np.nan, 0, 0]}, "y0"), ({"epsilon": 0.0}, "epsilon"),
    ({"epsilon": float("nan")}, "epsilon"), ({"max_iterations": 0}, "max_iterations"),
    ({"integrator": "euler"}, "integrator"), ({"integrator": ["LSODA"]}, "integrator"),
    ({"model": "x"}, "model must be a pinmm.MobileManipulator"),
])
def test_argument_errors(kw, match):
    with pytest.raises(InputError, match=match) as exc:
        simulate(example_task(1), **kw)
    assert isinstance(exc.value, ValueError) and isinstance(exc.value, PinmmError)


@pytest.mark.parametrize("alpha, beta", [(float("nan"), 1.0), (0.0, float("inf"))])
def test_task_errors(alpha, beta):
    with pytest.raises(InputError, match="alpha|beta"):
        StraightLine(alpha, beta)


def test_csv_and_dict(ex1, tmp_path):
    path = ex1.to_csv(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    assert lines[0].startswith("t [s],x [m],y [m],psi [rad]")
    assert len(lines) == 1 + ex1.t.size
    row = [float(v) for v in lines[500].split(",")]
    assert row[0] == ex1.t[499] and row[2] == ex1.y[499]
    d = ex1.to_dict()
    assert d["inputs"]["interaction"] is True and d["status"] == "finished"
    assert d["arrays"]["tau1"][10] == ex1.tau1[10]
    import json
    json.dumps(d)


def test_plot(ex1, ex1_without):
    import matplotlib
    matplotlib.use("Agg")
    axes = ex1.plot()
    ex1_without.plot(axes=axes, linestyle="--")
    assert len(axes) == 4 and len(axes[0].lines) == 2
    assert "[m]" in axes[0].get_ylabel()


@pytest.mark.parametrize("interaction", [True, False])
def test_sampled_outputs_equal_the_model_methods(interaction):
    """The fast sampling path (shared Pinocchio passes) equals the public model methods."""
    r = simulate(example_task(2), t_end=2.0, interaction=interaction)
    mm = pinmm.MobileManipulator()
    for i in (0, 57, 123, r.t.size - 1):
        q, qd, qdd = r.q[i], r.qd[i], r.qdd[i]
        w = mm.interaction_wrench(q, qd, qdd)
        assert np.max(np.abs([r.fx[i] - w[0], r.fy[i] - w[1], r.tau1[i] - w[2]])) < 1e-10
        assert np.max(np.abs(r.ee[i] - mm.end_effector(q))) < 1e-15
        E = mm.kinetic_energy(q, qd) + mm.gravity_potential_energy(q)
        assert abs(r.energy[i] - E) < 1e-12 * max(1.0, abs(E))
        tau1, tau2, f = mm.actuation(q, qd, qdd)
        assert abs(r.tau2[i] - tau2) < 1e-10 and abs(r.traction[i] - f) < 1e-10
        assert np.allclose(r.wheel_loads[i], mm.wheel_loads(q, qd), rtol=0, atol=1e-10)


def test_result_files_that_cannot_be_written(ex1, tmp_path):
    with pytest.raises(pinmm.OutputError, match="cannot write the CSV file") as exc:
        ex1.to_csv(tmp_path)  # a directory
    assert isinstance(exc.value, OSError) and isinstance(exc.value, PinmmError)
    with pytest.raises(pinmm.OutputError, match="cannot write the JSON file"):
        ex1.to_json(tmp_path)
    with pytest.raises(pinmm.OutputError, match="cannot write the URDF file"):
        pinmm.write_urdf(tmp_path)
    with pytest.raises(InputError, match="params must be a pinmm.Params"):
        pinmm.generate_urdf("x")


def test_result_records_its_options(ex1):
    r = simulate(example_task(1), t_end=0.5, method="paper", epsilon=1e-3,
                 deflection="exact")
    assert (r.integrator, r.paper.epsilon, r.deflection) == ("", 1e-3, "exact")
    assert ex1.integrator == "LSODA" and ex1.paper is None and ex1.inputs["epsilon"] is None
    assert isinstance(ex1.road, pinmm.HarmonicRoad)
    d = r.to_dict()
    assert d["inputs"]["deflection"] == "exact" and d["inputs"]["road"]["type"] == "harmonic"
    assert d["paper"]["epsilon"] == 1e-3 and r.inputs["epsilon"] == 1e-3


@pytest.mark.slow
def test_every_integrator_gives_the_same_run():
    """LSODA (through scipy.integrate.ode, the default) and the solve_ivp steppers agree to
    their tolerances."""
    base = simulate(example_task(1), t_end=2.0, rtol=1e-11, atol=1e-13)
    for integ in ("DOP853", "RK45", "Radau", "Adams"):
        r = simulate(example_task(1), t_end=2.0, rtol=1e-10, atol=1e-12, integrator=integ)
        assert r.integrator == integ and r.finished
        assert np.max(np.abs(r.y - base.y)) < 1e-8 and np.max(np.abs(r.theta2 - base.theta2)) < 1e-8


def test_work_atol():
    r = simulate(example_task(1), t_end=2.0, work_atol=1e-8)
    assert r.work_atol == 1e-8
    with pytest.raises(InputError, match=r"work_atol = -1.0 \[J\]"):
        simulate(example_task(1), work_atol=-1.0)


def test_runs_of_unbounded_size_are_refused_with_the_estimate():
    with pytest.raises(pinmm.InputError, match=r"1e\+07 samples .*about 14 GB.*max_samples = "
                                               r"1000000"):
        simulate(example_task(1), t_end=1.0, dt=1e-7)
    with pytest.raises(pinmm.InputError, match="overflows"):
        simulate(example_task(1), t_end=1e308)
    r = simulate(example_task(1), t_end=0.5, dt=0.01, max_samples=51)  # exactly at the limit
    assert r.t.size == 51
    with pytest.raises(pinmm.InputError, match="max_samples = 50"):
        simulate(example_task(1), t_end=0.5, dt=0.01, max_samples=50)


def test_a_road_faster_than_the_sampling_is_refused():
    """--set wavelength=1e-9 used to run 30 s, leak scipy's 'Excess work done' and exit 3."""
    with pytest.raises(pinmm.InputError, match=r"f = v / wavelength = 0.3 / 1e-09 = 3e\+08 Hz, "
                                               r"above the sampling's Nyquist frequency"):
        simulate(example_task(1), Params(wavelength=1e-9))


def test_no_third_party_warning_leaks(recwarn):
    r = simulate(example_task(1), t_end=2.0, rtol=1e-4, atol=1e-6)
    assert r.finished
    assert not [w for w in recwarn if "scipy" in str(w.filename) or "lsoda" in str(w.message)]


@pytest.mark.parametrize("interaction", [True, False])
def test_the_samples_at_once_equal_the_evaluation_sample_by_sample(interaction, rng):
    """ServoProblem.sample (the outputs of all samples on arrays) gives the rows of
    evaluate(full=True) sample by sample, in every contact mode, and stops at the first sample
    out of reach with the scalar path's error."""
    from pinmm.system.events import Mode
    mm = pinmm.MobileManipulator(Params(U0=0.05))
    prob = ServoProblem(mm, example_task(1).resolved(mm.params), interaction)
    prob.set_reference(0.0, np.zeros(7))
    N = 40
    t = np.sort(rng.uniform(0.0, 8.0, N))
    S = np.full((N, 9), np.nan)
    S[:, :2] = rng.normal(0.0, 0.02, (N, 2))
    S[:, 2:4] = rng.normal(0.0, 0.2, (N, 2))
    S[:, 4:7] = rng.normal(0.0, 5.0, (N, 3))
    airborne = np.array([(False, False), (True, False), (False, True), (True, True)])[
        rng.integers(0, 4, N)]
    S[:, 7:9] = np.where(airborne, rng.normal(0.0, 0.05, (N, 2)), np.nan)
    rows, fault = prob.sample(t, S, airborne)
    assert fault is None and rows.shape == (N, 35)
    for i in range(N):
        air = tuple(airborne[i].tolist())
        si = np.concatenate([S[i, :7], S[i, [7 + w for w in prob.contact.state_wheels(air)]]])
        ref = np.array(prob.evaluate(t[i], si, True, True, Mode(air))[1])
        err = np.abs(rows[i] - ref) / np.maximum(1.0, np.abs(ref))
        assert np.array_equal(np.isnan(rows[i]), np.isnan(ref)) and np.nanmax(err) < 1e-12, i
    # a sample out of reach: the rows before it, and the error of the scalar path
    S[25, 0] = 5.0  # the vehicle 5 m up: the line target out of the arm's reach
    rows, fault = prob.sample(t, S, airborne)
    assert rows.shape == (25, 35) and isinstance(fault, pinmm.ReachError)
    with pytest.raises(pinmm.ReachError, match=str(fault).split(" is ")[0].split("(")[0]):
        prob.evaluate(t[25], S[25, :7], True, True, Mode())
