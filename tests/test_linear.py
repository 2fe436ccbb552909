"""pinmm.linear: linearisation, modes and frequency response.

* A, B, C, D against central finite differences (step 1e-6) of the exact nonlinear model
  (:meth:`pinmm.formulations.servo.ServoProblem.evaluate` with the road inputs imposed by a
  stub road), to 1e-6 normwise relative -- with and without interaction, both elbows.
* The static equilibrium solves the exact equations to ~1e-13 and balances the links' weight.
* The linear model does not depend on the travel speed when v_f = v.
* Vehicle alone: 1.592 Hz / 2.466 Hz and 0.477 / 0.740 m/s (the paper's values, Table I).
* Linear amplitudes equal time-domain amplitudes (pinmm.simulate + pinmm.studies.amplitude)
  to 1e-4 relative on a small road (U0 = 1e-4 m); on the paper's road (U0 = 0.03 m) y, psi and
  theta1 agree to 2e-3 relative and differ by more than 10x the small road's difference (the
  nonlinearity is real); the table is printed (run pytest -s to see it).
* No test asserts a wall-clock time: the 1000-speed target lives in
  benchmarks/bench_sweep.py.
"""

from __future__ import annotations

import argparse
import json
import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm.studies import amplitude
from pinmm.errors import InputError
from pinmm.cli.modes import add_modes_arguments, cli_modes
from pinmm.linear import (FREQUENCY_RESPONSE_OUTPUTS, OUTPUT_NAMES, Modes, frequency_response,
                          linearize, modes, vehicle_alone_matrices)
from pinmm.linear.model import _serial_twin
from pinmm.system.model import MobileManipulator
from pinmm.params import Params
from pinmm.simulate import simulate
from pinmm.tasks import StraightLine, example_task

FD_STEP = 1e-6
FD_RTOL = 1e-6
EX1 = example_task(1)
EE_ROWS = [OUTPUT_NAMES.index("ee_error_X"), OUTPUT_NAMES.index("ee_error_Y")]
OTHER_ROWS = [i for i in range(len(OUTPUT_NAMES)) if i not in EE_ROWS]
TIME_OUTPUTS = {"y": lambda r: r.y, "psi": lambda r: r.psi, "theta1": lambda r: r.theta1,
                "theta2": lambda r: r.theta2, "tau1": lambda r: r.tau1,
                "tau2": lambda r: r.tau2, "N1": lambda r: r.wheel_loads[:, 0],
                "N2": lambda r: r.wheel_loads[:, 1]}


@pytest.fixture(scope="module")
def lin():
    """Example 1, with interaction, elbow +1 (Table I)."""
    return linearize(EX1)


def _fd(lm):
    """Central differences of the nonlinear model (xdot, outputs) in x and u."""
    Afd, Bfd = np.zeros((4, 4)), np.zeros((4, 4))
    Cfd, Dfd = np.zeros((10, 4)), np.zeros((10, 4))
    for i in range(4):
        e = np.zeros(4)
        e[i] = FD_STEP
        (fp, op), (fm, om) = lm.nonlinear(dx=e), lm.nonlinear(dx=-e)
        Afd[:, i], Cfd[:, i] = (fp - fm) / (2 * FD_STEP), (op - om) / (2 * FD_STEP)
        (fp, op), (fm, om) = lm.nonlinear(du=e), lm.nonlinear(du=-e)
        Bfd[:, i], Dfd[:, i] = (fp - fm) / (2 * FD_STEP), (op - om) / (2 * FD_STEP)
    return Afd, Bfd, Cfd, Dfd


def _rel(X, Y):
    """Normwise relative difference max|X - Y| / max|Y|."""
    return float(np.max(np.abs(X - Y)) / np.max(np.abs(Y)))


# ------------------------------------------------------------------------------ Jacobians
@pytest.mark.parametrize("interaction,elbow", [(True, 1), (True, -1), (False, 1), (False, -1)])
def test_matrices_match_finite_differences(interaction, elbow):
    lm = linearize(EX1, interaction=interaction, elbow=elbow)
    Afd, Bfd, Cfd, Dfd = _fd(lm)
    assert _rel(lm.A, Afd) <= FD_RTOL
    assert _rel(lm.B, Bfd) <= FD_RTOL
    # every dynamic row on its own as well (the y and psi rows have different scales)
    for r in (2, 3):
        assert np.max(np.abs(lm.A[r] - Afd[r])) <= FD_RTOL * np.max(np.abs(lm.A[r]))
        assert np.max(np.abs(lm.B[r] - Bfd[r])) <= FD_RTOL * np.max(np.abs(lm.B[r]))
    for r in OTHER_ROWS:
        scale = max(np.max(np.abs(lm.C[r])), np.max(np.abs(lm.D[r])))
        assert np.max(np.abs(lm.C[r] - Cfd[r])) <= FD_RTOL * scale, OUTPUT_NAMES[r]
        assert np.max(np.abs(lm.D[r] - Dfd[r])) <= FD_RTOL * scale, OUTPUT_NAMES[r]


def test_matrices_match_finite_differences_other_parameters():
    """Random (fixed-seed) parameters away from Table I's symmetries, coupled system."""
    rng = np.random.default_rng(20010)
    p = Params(k1=rng.uniform(900, 1500), k2=rng.uniform(600, 1000), c1=rng.uniform(60, 150),
               c2=rng.uniform(40, 100), c=rng.uniform(-0.2, 0.3), e=rng.uniform(0.1, 0.3),
               l1=rng.uniform(0.6, 0.8), l2=rng.uniform(0.5, 0.7), m1=rng.uniform(2, 5),
               m2=rng.uniform(1, 4), b=rng.uniform(0.3, 0.6))
    lm = linearize(StraightLine(0.0, 1.1), p)
    Afd, Bfd, _, _ = _fd(lm)
    assert _rel(lm.A, Afd) <= FD_RTOL
    assert _rel(lm.B, Bfd) <= FD_RTOL
    assert abs(lm.operating_point["traction"]) <= 1e-12


def test_serial_twin_equals_composite_model():
    """The derivative twin has the composite model's RNEA and CRBA, and its analytical RNEA
    derivatives match finite differences of the composite model (those of the composite
    joint itself do not, see linear._serial_twin)."""
    mm = MobileManipulator()
    m, d = mm.model, mm.data
    tw = _serial_twin(m)
    td = tw.createData()
    rng = np.random.default_rng(7)
    q, v, a = rng.normal(size=(3, 5))
    ref = pin.rnea(m, d, q, v, a).copy()
    assert np.max(np.abs(pin.rnea(tw, td, q, v, a) - ref)) <= 1e-12 * np.max(np.abs(ref))
    M1, M2 = np.triu(pin.crba(m, d, q)), np.triu(pin.crba(tw, td, q))
    assert np.max(np.abs(M1 - M2)) <= 1e-12 * np.max(np.abs(M1))
    dq = pin.computeRNEADerivatives(tw, td, q, v, a)[0].copy()
    fd = np.array([(pin.rnea(m, d, q + FD_STEP * e, v, a) - pin.rnea(m, d, q - FD_STEP * e, v, a))
                   / (2 * FD_STEP) for e in np.eye(5)]).T
    assert _rel(dq, fd) <= FD_RTOL


def test_end_effector_error_rows_vanish(lin):
    """ee_error is identically zero in the servo formulation: its C, D rows are zero to
    machine precision (computed as J_b + J_a K, not set)."""
    assert np.max(np.abs(lin.C[EE_ROWS])) <= 1e-14
    assert np.max(np.abs(lin.D[EE_ROWS])) == 0.0
    assert lin.ee_residual <= 1e-14
    assert np.max(np.abs(lin.operating_point["ee"] - np.array([0.0, 1.2]))) <= 1e-14


# ------------------------------------------------------------------------------ equilibrium
def test_equilibrium_solves_the_exact_equations(lin):
    op = lin.operating_point
    p = lin.params
    assert op["residual"] <= 1e-13
    xdot, out = lin.nonlinear()
    assert np.max(np.abs(xdot)) <= 1e-13
    assert np.max(np.abs(out)) <= 1e-14
    # the links' weight sinks the vehicle and pitches it nose-down (arm base ahead of the CoM)
    assert op["q"][1] < 0 and op["q"][2] < 0
    # static balance: the wheels carry the whole weight; suspension forces the links' weight
    assert math.isclose(sum(op["wheel_loads"]), p.total_mass * p.g, rel_tol=1e-13)
    assert math.isclose(sum(op["suspension_forces"]), p.arm_mass * p.g, rel_tol=1e-13)
    assert np.max(np.abs(op["qd"][1:])) <= 1e-13


def test_vehicle_alone_equilibrium_is_the_origin():
    lm = linearize(EX1, interaction=False)
    assert np.all(lm.operating_point["q"][1:3] == 0.0)
    A, B = vehicle_alone_matrices()
    assert np.max(np.abs(lm.A - A)) <= 1e-12 * np.max(np.abs(A))
    assert np.max(np.abs(lm.B - B)) <= 1e-12 * np.max(np.abs(B))


@pytest.mark.parametrize("interaction", [True, False])
def test_linear_model_independent_of_speed(interaction):
    """With v_f = v the linearisation does not depend on v (Galilean invariance)."""
    ref = linearize(EX1.with_speed(0.3), Params(v=0.3, v_f=0.3), interaction=interaction)
    for v in (0.05, 0.71, 1.0):
        lm = linearize(EX1.with_speed(v), Params(v=v, v_f=v), interaction=interaction)
        for name in "ABCD":
            X, Y = getattr(lm, name), getattr(ref, name)
            assert np.max(np.abs(X - Y)) <= 1e-12 * np.max(np.abs(Y)), (v, name)
        assert np.max(np.abs(lm.operating_point["q"][1:] - ref.operating_point["q"][1:])) \
            <= 1e-14
    # and so the frequency response does not depend on the reference speed
    speeds = np.array([0.2, 0.5, 0.9])
    a = frequency_response(speeds, EX1, Params(v=0.3, v_f=0.3), interaction=interaction)
    b = frequency_response(speeds, EX1, Params(v=0.8, v_f=0.1), interaction=interaction)
    for k in ("y", "psi", "theta1", "tau1", "N2"):
        assert np.max(np.abs(a.amplitudes[k] - b.amplitudes[k])) <= 1e-12 * np.max(
            a.amplitudes[k])


# ------------------------------------------------------------------------------ errors
def test_linearize_rejects_non_stationary_tasks():
    with pytest.raises(InputError, match=r"alpha = 0\.35.*alpha = 0"):
        linearize(example_task(2))
    with pytest.raises(InputError, match=r"v_f = 0\.5 m/s.*v = 0\.3 m/s"):
        linearize(EX1.with_speed(0.5))
    with pytest.raises(ValueError, match=r"elbow = 0"):
        linearize(EX1, elbow=0)
    with pytest.raises(InputError, match="interaction"):
        linearize(EX1, interaction="yes")
    with pytest.raises(InputError, match=r"speeds\[1\] = 0\.0 is invalid.*> 0 m/s"):
        frequency_response([0.3, 0.0], EX1)
    with pytest.raises(InputError, match="unknown outputs"):
        frequency_response([0.3], EX1, outputs=["y", "zeta"])
    with pytest.raises(InputError, match="unknown output"):
        linearize(EX1).output_index("N3")


@pytest.mark.parametrize("speeds,match", [
    (["a"], r"speeds = \['a'\] is invalid: must be numbers \[m/s\]"),
    (["0.3"], r"speeds = \['0\.3'\] is invalid: must be numbers"),
    ([0.3, None], r"speeds = \[0\.3, None\] is invalid: must be numbers"),
    ([[0.3], [0.4, 0.5]], r"speeds = .* is invalid: must be an array of numbers"),
    ([0.3, float("nan")], r"speeds\[1\] = nan is invalid: .* finite and > 0 m/s"),
    ([-0.2, 0.3, 0.0], r"speeds\[0\] = -0\.2, speeds\[2\] = 0\.0 is invalid"),
    ([float("inf")], r"speeds\[0\] = inf is invalid"),
    ([], r"speeds is empty"),
    ([True], r"must be numbers"),
])
def test_frequency_response_rejects_bad_speeds(speeds, match):
    with pytest.raises(InputError, match=match):
        frequency_response(speeds, EX1)


def test_frequency_response_rejects_a_mismatched_linear_model(lin):
    """The road (U0, wavelength, a, b) comes from ``params``, the dynamics from the model:
    both must describe the same system (v and v_f excepted)."""
    p = Params()
    # v and v_f may differ: the model does not depend on them
    ok = frequency_response([0.3, 0.6], EX1, p.replace(v=0.9, v_f=0.1), linear_model=lin)
    ref = frequency_response([0.3, 0.6], EX1, p)
    assert np.array_equal(ok.amplitudes["y"], ref.amplitudes["y"])
    for change, field in (({"k1": 1500.0}, "k1"), ({"a": 1.2}, "a"), ({"b": 0.5}, "b"),
                          ({"U0": 0.01}, "U0"), ({"wavelength": 0.5}, "wavelength"),
                          ({"m1": 5.0}, "m1")):
        other = dataclasses.replace(p, **change)
        with pytest.raises(InputError, match=rf"does not match params .*{field}: "
                                             rf"linear_model\.params\.{field} = "):
            frequency_response([0.3], EX1, other, linear_model=lin)
    with pytest.raises(InputError, match=r"interaction = False does not match linear_model"):
        frequency_response([0.3], EX1, p, interaction=False, linear_model=lin)
    with pytest.raises(InputError, match=r"interaction = 'no' is invalid"):
        frequency_response([0.3], EX1, p, interaction="no", linear_model=lin)
    with pytest.raises(InputError, match=r"elbow = -1 does not match linear_model.elbow = \+1"):
        frequency_response([0.3], EX1, p, elbow=-1, linear_model=lin)
    with pytest.raises(InputError, match=r"task Y = 0 X \+ 1\.1 m .* does not match"):
        frequency_response([0.3], StraightLine(0.0, 1.1), p, linear_model=lin)
    with pytest.raises(InputError, match=r"linear_model must be a pinmm.LinearModel"):
        frequency_response([0.3], EX1, p, linear_model=lin.A)
    # a model of the vehicle alone is accepted with interaction=False
    alone = linearize(EX1, interaction=False)
    fr = frequency_response([0.3], EX1, p, interaction=False, linear_model=alone)
    assert not fr.interaction


# ------------------------------------------------------------------------------ modes
def test_vehicle_alone_modes_match_the_paper():
    p = Params()
    for m in (modes(), modes(EX1, interaction=False), modes(None, p, interaction=True)):
        assert [round(float(f), 3) for f in m.natural_frequencies] == [1.592, 2.466]
        assert [round(float(v), 3) for v in m.critical_speeds] == [0.477, 0.740]
        assert m.dominant == ("heave", "pitch")
        # closed forms of the uncoupled modes
        wy = math.sqrt((p.k1 + p.k2) / p.m_B)
        kp = p.k1 * p.b ** 2 + p.k2 * (p.a - p.b) ** 2
        cp = p.c1 * p.b ** 2 + p.c2 * (p.a - p.b) ** 2
        wp = math.sqrt(kp / p.I_G)
        np.testing.assert_allclose(m.natural_frequencies, [wy / (2 * math.pi), wp / (2 * math.pi)],
                                   rtol=1e-13)
        np.testing.assert_allclose(m.damping_ratios, [(p.c1 + p.c2) / (2 * p.m_B * wy),
                                                      cp / (2 * p.I_G * wp)], rtol=1e-13)
        zeta = m.damping_ratios
        np.testing.assert_allclose(m.damped_frequencies,
                                   m.natural_frequencies * np.sqrt(1 - zeta ** 2), rtol=1e-13)
        np.testing.assert_allclose(np.abs(m.shapes), np.eye(2), atol=1e-14)


def test_coupled_modes_differ_from_vehicle_alone(lin):
    alone = modes()
    for elbow in (1, -1):
        m = modes(EX1, elbow=elbow)
        # the arm adds mass: both modes are lower by more than 5 %
        assert np.all(m.natural_frequencies < 0.95 * alone.natural_frequencies)
        assert np.all(m.damping_ratios > 0) and np.all(m.damping_ratios < 1)
        # heave and pitch are coupled (nonzero off-diagonal shape entries)
        assert np.all(np.abs(m.shapes[1, 0]) > 1e-2) and np.all(np.abs(m.shapes[0, 1]) > 1e-2)
        np.testing.assert_allclose(m.critical_speeds, m.natural_frequencies * 0.3, rtol=1e-15)
    # eigenvalues of the modes are those of A
    m = modes(EX1)
    np.testing.assert_allclose(np.sort_complex(m.eigenvalues.ravel()),
                               np.sort_complex(np.linalg.eigvals(lin.A)), rtol=1e-12)
    np.testing.assert_allclose(np.abs(m.eigenvalues[:, 0]) / (2 * math.pi),
                               m.natural_frequencies, rtol=1e-14)


def test_overdamped_modes_report_the_undamped_frequency():
    """Ten times Table I's damping: both modes are overdamped (real eigenvalue pairs); the
    reported natural frequency is sqrt(lambda1 lambda2)/2 pi = the undamped one."""
    p = Params(c1=1200.0, c2=800.0)
    m = modes(None, p)
    assert np.all(m.damped_frequencies == 0.0)
    np.testing.assert_allclose(m.natural_frequencies, modes().natural_frequencies, rtol=1e-12)
    wy = math.sqrt((p.k1 + p.k2) / p.m_B)
    np.testing.assert_allclose(m.damping_ratios[0], (p.c1 + p.c2) / (2 * p.m_B * wy), rtol=1e-12)
    assert np.all(m.damping_ratios > 1)
    assert m.dominant == ("heave", "pitch")
    # pairs of real eigenvalues, grouped by mode shape (not by magnitude)
    assert np.all(np.abs(m.eigenvalues.imag) == 0.0)
    np.testing.assert_allclose(m.eigenvalues[0].real.prod(), wy ** 2, rtol=1e-12)


def test_modes_table_and_dict():
    m = modes(EX1)
    text = m.table()
    assert repr(m) == text
    assert "f_n [Hz]" in text and "v_crit [m/s]" in text
    assert f"{m.natural_frequencies[0]:.4f}" in text
    d = json.loads(json.dumps(m.to_dict()))
    assert d["natural_frequencies_Hz"] == m.natural_frequencies.tolist()
    assert isinstance(Modes.from_matrix(linearize(EX1).A, 0.3), Modes)


# ------------------------------------------------------------------------------ response
def test_frequency_response_is_consistent(lin):
    """1000 speeds in one batched solve (its wall time is benchmarks/bench_sweep.py's
    business, not a test's)."""
    speeds = np.linspace(0.05, 1.0, 1000)
    fr = frequency_response(speeds, EX1)
    assert fr.method == "linear" and fr.window is None and fr.interaction
    assert set(fr.amplitudes) == set(FREQUENCY_RESPONSE_OUTPUTS)
    assert all(a.shape == (1000,) and np.all(np.isfinite(a)) for a in fr.amplitudes.values())
    assert np.max(fr.amplitudes["ee_error"]) <= 1e-14 * lin.params.U0
    # the batched phasors agree with G(j omega) u computed one speed at a time
    p = lin.params
    for k in (0, 517, 999):
        w = 2 * math.pi * speeds[k] / p.wavelength
        ph = np.array([-2 * math.pi * p.b, 2 * math.pi * (p.a - p.b)]) / p.wavelength
        u = p.U0 * np.concatenate([np.exp(1j * ph), 1j * w * np.exp(1j * ph)])
        Y = lin.transfer([w])[0] @ u
        for name in ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2"):
            assert math.isclose(fr.amplitudes[name][k], abs(Y[OUTPUT_NAMES.index(name)]),
                                rel_tol=1e-12)
    sub = frequency_response([0.3], EX1, outputs=["y"], linear_model=lin)
    assert list(sub.amplitudes) == ["y"]


def _time_amplitudes(v, params, interaction=True, t_end=15.0, dt=0.005):
    """Amplitudes (half peak-to-peak, parabola-refined) over the whole road periods in the
    last 5 s of a run from y = psi = 0."""
    r = simulate(EX1.with_speed(v), params.replace(v=v, v_f=v), t_end=t_end, dt=dt,
                 interaction=interaction)
    assert r.finished, r.message
    period = params.wavelength / v
    window = period * math.floor(5.0 / period)
    amps = {k: amplitude(f(r), r.t, window) for k, f in TIME_OUTPUTS.items()}
    amps["ee_error"] = float(np.max(r.ee_error[r.t >= r.t[-1] - window]))
    return amps


@pytest.mark.parametrize("v", [0.2, 0.3, 0.45])
def test_linear_matches_time_domain_on_a_small_road(v):
    p = Params(U0=1e-4)
    fr = frequency_response([v], EX1, p)
    amps = _time_amplitudes(v, p)
    for k in TIME_OUTPUTS:
        lin_a = fr.amplitudes[k][0]
        assert abs(amps[k] - lin_a) <= 1e-4 * lin_a, (k, amps[k], lin_a)
    assert amps["ee_error"] <= 1e-14 and fr.amplitudes["ee_error"][0] <= 1e-18


def test_linear_matches_time_domain_vehicle_alone():
    p = Params(U0=1e-4)
    v = 0.3
    fr = frequency_response([v], EX1, p, interaction=False)
    amps = _time_amplitudes(v, p, interaction=False)
    for k in TIME_OUTPUTS:
        lin_a = fr.amplitudes[k][0]
        assert abs(amps[k] - lin_a) <= 1e-4 * lin_a, (k, amps[k], lin_a)


#: On the paper's road (U0 = 0.03 m) at v = 0.2, 0.3, 0.45, 0.7 m/s the measured
#: |time - linear| / linear of y, psi, theta1 is at most 4.3e-4 (psi at 0.45 m/s; theta2
#: reaches 8.4e-4 at 0.45 and 2.5e-3 at 0.7 m/s, the torques more where their linear amplitude
#: is small), against at most 5e-8 on the small road (U0 = 1e-4 m, the solver's and the
#: amplitude estimate's noise): the paper-road differences are the nonlinearity (they scale
#: with U0). Bound: 2e-3 (4.6x the largest measured value); the nonlinear difference must
#: exceed 10x the small road's (measured: > 1200x, y the closest).
PAPER_ROAD_RTOL = 2e-3
NONLINEARITY_FACTOR = 10.0
PAPER_ROAD_OUTPUTS = ("y", "psi", "theta1")


@pytest.mark.slow
def test_linear_vs_time_domain_on_the_paper_road():
    """The paper's road (U0 = 0.03 m) is mildly nonlinear: the linear amplitudes of y, psi and
    theta1 stay within 2e-3 of the time-domain ones, and the difference is more than 10x the
    small road's (U0 = 1e-4 m) at the same speeds, i.e. it is the nonlinearity, not noise."""
    speeds = [0.2, 0.3, 0.45, 0.7]
    rel = {}
    for U0 in (0.03, 1e-4):
        p = Params(U0=U0)
        fr = frequency_response(speeds, EX1, p)
        rows = []
        for i, v in enumerate(speeds):
            amps = _time_amplitudes(v, p, t_end=12.0)
            rows.append([(amps[k] - fr.amplitudes[k][i]) / fr.amplitudes[k][i]
                         for k in TIME_OUTPUTS])
        rel[U0] = np.array(rows)  # (speeds, outputs)
        print(f"\nlinear vs time domain, U0 = {U0:g} m: (time - linear) / linear")
        print("   v [m/s] " + " ".join(f"{k:>10}" for k in TIME_OUTPUTS))
        for v, row in zip(speeds, rows):
            print(f"{v:10.3f} " + " ".join(f"{r:+10.2e}" for r in row))
        assert np.all(np.isfinite(rel[U0]))
    cols = [list(TIME_OUTPUTS).index(k) for k in PAPER_ROAD_OUTPUTS]
    paper = np.max(np.abs(rel[0.03][:, cols]), axis=0)   # per output, over the speeds
    small = np.max(np.abs(rel[1e-4][:, cols]), axis=0)
    for k, big, tiny in zip(PAPER_ROAD_OUTPUTS, paper, small):
        print(f"{k}: max |rel diff| {big:.3g} (U0 = 0.03 m), {tiny:.3g} (U0 = 1e-4 m)")
        assert big < PAPER_ROAD_RTOL, (k, big)
        assert big > NONLINEARITY_FACTOR * tiny, (k, big, tiny)


# ------------------------------------------------------------------------------ plots
@pytest.fixture
def agg():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    yield plt
    plt.close("all")


def test_modes_plot(agg):
    m = modes(EX1)
    ax = m.plot()
    bars = [r for r in ax.patches]
    assert len(bars) == 2 * m.natural_frequencies.size
    heights = sorted(b.get_height() for b in bars)
    assert heights == pytest.approx(sorted(np.abs(m.shapes).ravel().tolist()), rel=1e-12)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["|y| [m]", "|psi| [rad]"]
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert all("Hz" in t and "zeta" in t for t in ticks)
    assert f"f_n = {m.natural_frequencies[0]:.3f} Hz" in ticks[0]
    assert "[m]" in ax.get_ylabel() and "[rad]" in ax.get_ylabel()
    # onto given axes
    _, mine = agg.subplots()
    assert modes().plot(axes=mine) is mine


def test_linear_model_plot(agg, lin):
    outputs = ("y", "psi", "theta1", "theta2", "tau1", "N2", "ee_error")
    f = np.linspace(0.1, 6.0, 120)
    axes = lin.plot(frequencies=f, outputs=outputs)
    assert len(axes) == len(outputs)
    units = {"y": "[m/m]", "psi": "[deg/m]", "theta1": "[deg/m]", "theta2": "[deg/m]",
             "tau1": "[N m/m]", "N2": "[N/m]", "ee_error": "[m/m]"}
    # the curves are frequency_response per unit road amplitude at v = f lambda
    fr = frequency_response(f * lin.params.wavelength, EX1, Params(U0=1.0), linear_model=None)
    for ax, name in zip(axes, outputs):
        line = ax.get_lines()[0]
        x, y = line.get_data()
        assert np.array_equal(x, f)
        want = fr.amplitudes[name]
        want = np.degrees(want) if units[name] == "[deg/m]" else want
        np.testing.assert_allclose(y, want, rtol=1e-12, atol=1e-30)
        assert ax.get_ylabel() == f"|{name}| / U0 {units[name]}"
    # and, independently of the shared phasor code, the y curve is |C (jw - A)^-1 B u| with the
    # wheel inputs U1 = sin(w t - k b), U2 = sin(w t + k (a - b)) (k = 2 pi / lambda, U0 = 1 m)
    p = lin.params
    k, w = 2 * np.pi / p.wavelength, 2 * np.pi * f
    U = np.exp(1j * k * np.array([-p.b, p.a - p.b]))  # phasors of U1, U2 per unit amplitude
    iy = lin.output_names.index("y")
    for wi, yi in zip(w, axes[0].get_lines()[0].get_ydata()):
        u = np.concatenate([U, 1j * wi * U])  # (U1, U2, dU1, dU2)
        G = lin.C @ np.linalg.solve(1j * wi * np.eye(4) - lin.A, lin.B) + lin.D
        assert abs(abs((G @ u)[iy]) - yi) <= 1e-12 * yi
    assert axes[-1].get_xlabel().endswith("[Hz]")
    # the natural frequencies are marked
    nat = modes(EX1).natural_frequencies
    marks = sorted(ln.get_xdata()[0] for ln in axes[0].get_lines()[1:])
    assert marks == pytest.approx(sorted(nat), rel=1e-12)
    # default frequencies, onto given axes
    _, mine = agg.subplots(2, 1)
    out = lin.plot(outputs=("y", "psi"), axes=mine)
    assert list(out) == list(mine) and len(mine[0].get_lines()[0].get_xdata()) == 500
    with pytest.raises(InputError, match=r"frequencies\[0\] = -1\.0 is invalid.*> 0 Hz"):
        lin.plot(frequencies=[-1.0, 1.0])
    with pytest.raises(InputError, match="unknown outputs"):
        lin.plot(outputs=("y", "zeta"))
    with pytest.raises(InputError, match="axes must be 2 matplotlib Axes"):
        lin.plot(outputs=("y", "psi"), axes=mine[0])


# ------------------------------------------------------------------------------ CLI
def test_cli_modes(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_modes_arguments(parser)
    out = tmp_path / "modes.json"
    args = parser.parse_args(["--elbow", "-1", "--set", "k1=1500", "--json", str(out)])
    assert cli_modes(args) == 0
    text = capsys.readouterr().out
    assert "vehicle alone" in text and "with interaction, elbow -1" in text
    data = json.loads(out.read_text())
    assert data["params"]["k1"] == 1500.0
    p = Params(k1=1500.0)
    assert data["coupled"]["natural_frequencies_Hz"] == pytest.approx(
        modes(EX1.with_speed(p.v), p, elbow=-1).natural_frequencies.tolist(), rel=1e-14)
    with pytest.raises(InputError, match="alpha"):
        cli_modes(parser.parse_args(["--example", "2"]))


def test_pinocchio_composite_root_derivatives_are_wrong_upstream():
    """Canary for the upstream defect that linear.py works around (docs/pinocchio-notes.md):
    Pinocchio's computeRNEADerivatives on the composite PX-PY-RZ root disagrees with finite
    differences of its own RNEA, while the serial twin agrees to ~1e-8. If Pinocchio fixes
    it, this test fails and the serial twin can be retired."""
    import pinocchio as pin

    from pinmm import MobileManipulator
    mm = MobileManipulator()
    rng = np.random.default_rng(4)
    q, v, a = rng.uniform(-1, 1, 5), rng.normal(size=5), rng.normal(size=5)
    h = 1e-6
    for model, expect_ok in ((mm.model, False), (_serial_twin(mm.model), True)):
        data = model.createData()
        pin.computeRNEADerivatives(model, data, q, v, a)
        fd = np.column_stack([(pin.rnea(model, data, q + h * e, v, a)
                               - pin.rnea(model, data, q - h * e, v, a)) / (2 * h)
                              for e in np.eye(5)])
        pin.computeRNEADerivatives(model, data, q, v, a)
        err = np.max(np.abs(data.dtau_dq - fd))
        assert (err < 1e-6) == expect_ok, err


def test_transfer_and_from_matrix_argument_errors(lin):
    with pytest.raises(InputError, match="omega must be angular frequencies"):
        lin.transfer("a")
    with pytest.raises(InputError, match="finite angular frequencies"):
        lin.transfer([np.nan])
    from pinmm.linear import Modes
    with pytest.raises(InputError, match=r"finite \(2m, 2m\) state matrix"):
        Modes.from_matrix(np.eye(3), 0.3)
    with pytest.raises(InputError, match=r"finite \(2m, 2m\) state matrix"):
        Modes.from_matrix(np.full((4, 4), np.nan), 0.3)


def test_frequency_response_rejects_an_exact_deflection_model():
    lm = linearize(EX1, deflection="exact")
    with pytest.raises(InputError, match="deflection = 'exact'"):
        frequency_response([0.3], EX1, linear_model=lm)


def test_linear_sweep_reports_finished_and_never_returns_nan():
    """The linear method used to set status 'linear' (the CLI then reported every speed as
    failed), and sweep([1e308]) returned NaN amplitudes with only numpy warnings."""
    s = pinmm.sweep([0.2, 0.5], example_task(1), method="linear")
    assert s.status == ["finished", "finished"]
    with pytest.raises(InputError, match=r"speeds\[1\] = 1e\+308 m/s: the excitation frequency"):
        pinmm.sweep([0.3, 1e308], example_task(1), method="linear")
