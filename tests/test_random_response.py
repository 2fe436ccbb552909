"""pinmm.linear.random_response: the stationary random response to ISO 8608 roads.

* Exact check: a road of one harmonic gives rms^2 = frequency_response amplitude^2 / 2 for
  every output, and the N1-N2 covariance Re(Y1 conj Y2) / 2, to 1e-10 relative.
* Time domain: pinmm.simulate on ISO 8608 roads of classes A, B, C (random phases, seeded),
  RMS about the mean after settling, against random_response at the same speed (see
  ``test_time_domain`` for the choice of band and window that removes the statistical error).
* Quadrature converged: doubling the nodes changes every RMS by < 1e-4 relative.
* The modal evaluation equals C (j omega I - A)^-1 B + D (LinearModel.transfer) per node, and
  the per-frequency solve fallback equals the modal one.
* Lift-off probabilities against scipy's normal and bivariate normal CDFs; Rice's rate
  against its definition from the PSD.
* Linearity in the road class (rms ~ sqrt(G_d(n0))), vectorisation over speeds, bad inputs.
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest
from scipy import stats

import pinmm
from pinmm.errors import InputError, PinmmError
from pinmm.linear import RandomResponse, frequency_response, linearize, random_response
from pinmm.linear.random import _bivariate_lower, _Kernel
from pinmm.params import Params
from pinmm.road import HarmonicRoad, ISO8608Road
from pinmm.tasks import StraightLine, example_task

LINEAR_OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2")
SPEEDS = np.array([0.05, 0.2, 0.3, 0.477, 0.74, 1.0])


# ------------------------------------------------------------------------ exact checks
@pytest.mark.parametrize("interaction", [True, False])
def test_single_harmonic_equals_frequency_response(interaction):
    """A one-harmonic ISO road (n = 1/lambda, amplitude A) has variance A^2/2 |H u|^2: the
    same as frequency_response's amplitude^2 / 2 with U0 = A (different code paths: modal
    decomposition against a batched solve)."""
    road = ISO8608Road("C", seed=4, n_min=1.2, n_max=2.2, n_harmonics=1)  # n = 1.7
    n0, A = float(road.frequencies[0]), float(road.amplitudes[0])
    p = Params().replace(U0=A, wavelength=1.0 / n0)
    rr = random_response(SPEEDS, road=road, params=p, interaction=interaction,
                         spectrum="harmonics")
    fr = frequency_response(SPEEDS, params=p, interaction=interaction)
    for name in LINEAR_OUTPUTS:
        np.testing.assert_allclose(rr.rms[name] ** 2, fr.amplitudes[name] ** 2 / 2,
                                   rtol=1e-10, atol=0, err_msg=name)
    Y1, Y2 = fr.phasors["N1"], fr.phasors["N2"]
    i, j = rr.names.index("N1"), rr.names.index("N2")
    np.testing.assert_allclose(rr.covariance[:, i, j], (Y1 * Y2.conj()).real / 2, rtol=1e-10,
                               atol=0)
    assert rr.n_points == 1


def test_modal_evaluation_equals_transfer_and_solve_fallback():
    rr = random_response([0.3, 0.8])
    lm = rr.linear_model
    p = rr.params
    for v in (0.3, 0.8):
        f, S = rr.psd("y", v)
        n = f / v
        omega = 2 * math.pi * f
        H = lm.transfer(omega)                                   # (P, 10, 4)
        e1, e2 = np.exp(-2j * math.pi * n * p.b), np.exp(2j * math.pi * n * (p.a - p.b))
        u = np.stack([e1, e2, 1j * omega * e1, 1j * omega * e2], axis=1)
        Y = np.einsum("pij,pj->pi", H, u)
        ref = np.abs(Y[:, lm.output_index("y")]) ** 2 * rr.road.psd(n) / v
        np.testing.assert_allclose(S, ref, rtol=1e-10, atol=0)
    C = np.vstack([lm.C, np.ones((1, 4))])
    D = np.vstack([lm.D, np.ones((1, 4))])
    n = np.linspace(0.05, 10.0, 37)
    v = np.array([0.1, 0.5, 1.0])
    modal = _Kernel(lm.A, lm.B, C, D, p.a, p.b, modal=True).phasors(n, v)
    solve = _Kernel(lm.A, lm.B, C, D, p.a, p.b, modal=False).phasors(n, v)
    np.testing.assert_allclose(modal, solve, rtol=1e-10, atol=1e-14 * np.abs(solve).max())


# ------------------------------------------------------------------------ time domain
# Why this band and this window. For a Gaussian road, the RMS estimated over a run of T
# seconds has the relative standard error ~ 1 / (2 sqrt(T B_eff)), B_eff = (int S)^2 /
# int S^2 the output's statistical bandwidth (~ 1 / (2 x correlation time)), i.e.
# ~ 1 / sqrt(number of correlation times). With the default band (n_min = 0.05 cycles/m) the
# heave y at 0.5 m/s has B_eff ~ 0.05 Hz: 60 s would give +-28 %, too loose to test
# anything. An ISO 8608 realisation is a sum of N harmonics of FIXED amplitudes
# sqrt(2 G_d(n_k) dn) with random phases on the grid n_k = n_min + (k + 1/2) dn: over exactly
# one repeat length L = 1/dn (a window of L / v seconds), with n_min / dn + 1/2 an integer,
# the harmonics and their products are orthogonal, so the window's mean square is
# sum_k A_k^2 / 2 |Y(n_k)|^2 for EVERY seed: the statistical error vanishes, leaving
# (a) the midpoint rule of the PSD integral (~ dn^2 / (12 n_min^2) ~ 1e-3 relative here),
# (b) the model's nonlinearity (~ road RMS / suspension travel scales, ~1e-3 for class C),
# (c) the transient from y = psi = 0, which decays as exp(-4.1 t): 6 s of settling leave
# ~1e-11. The harmonic lines (spectrum="harmonics") remove (a) too. Tolerances: 10 % for the
# ensemble RMS (the task's bound for classes A-C; measured <= 1e-3) and 1 % for the
# realisation's own lines (measured <= 1.1e-3, the largest for tau1 without interaction: the
# arm's inverse dynamics is quadratic in the rates; the vehicle alone is exactly linear and
# its y agrees to 6e-12). The runs must stay linear: no lift-off (minimum wheel load > 0).
DN = 0.05          # [cycles/m] harmonic spacing: repeat length 20 m
N_MIN = 0.475      # [cycles/m] n_min / dn + 1/2 = 10, an integer
N_HARMONICS = 200  # n_max = 10.475 cycles/m (wavelengths 2.1 m to 0.095 m)
SETTLE = 6.0       # [s]
DT = 0.005         # [s] (8000 or 4000 samples per window; exact for the band-limited sums)
COMPARED = ("y", "psi", "theta1", "tau1", "N1", "traction")


@pytest.mark.slow
@pytest.mark.parametrize("road_class, seed, v, interaction",
                         [("A", 3, 0.5, True), ("B", 1, 1.0, True), ("C", 2, 0.5, True),
                          ("C", 5, 1.0, False)])
def test_time_domain(road_class, seed, v, interaction):
    road = ISO8608Road(road_class, seed=seed, n_min=N_MIN, n_max=N_MIN + N_HARMONICS * DN,
                       n_harmonics=N_HARMONICS)
    assert abs(N_MIN / road.dn + 0.5 - round(N_MIN / road.dn + 0.5)) < 1e-9
    p = Params(v=v, v_f=v)
    window = road.repeat_length / v
    run = pinmm.simulate(example_task(1), params=p, road=road, t_end=SETTLE + window, dt=DT,
                         interaction=interaction, progress=False)
    assert run.status == "finished", run.message
    keep = (run.t >= SETTLE - 1e-9) & (run.t < SETTLE + window - 1e-9)
    assert keep.sum() == round(window / DT)
    assert run.lift_off is None and run.wheel_loads.min() > 0   # linear regime: no lift-off
    signals = {"y": run.q[keep, 1], "psi": run.q[keep, 2], "theta1": run.q[keep, 3],
               "tau1": run.tau1[keep], "N1": run.wheel_loads[keep, 0],
               "traction": run.traction[keep]}
    ensemble = random_response([v], road=road, params=p, interaction=interaction)
    lines = random_response([v], road=road, params=p, interaction=interaction,
                            spectrum="harmonics")
    rows = []
    for name in COMPARED:
        sim = float(np.std(signals[name]))       # about the window's mean
        ens, lin = float(ensemble.rms[name][0]), float(lines.rms[name][0])
        rows.append(f"{name}: sim {sim:.6e}, ensemble {ens:.6e} ({sim / ens - 1:+.1e}), "
                    f"lines {lin:.6e} ({sim / lin - 1:+.1e})")
        assert sim == pytest.approx(ens, rel=0.10), rows[-1]
        assert sim == pytest.approx(lin, rel=0.01), rows[-1]
    print("\n".join(rows))
    # the linear model (bilateral contact) also says lift-off is (practically) impossible
    assert ensemble.lift_off_probability[0] < 1e-12


# ------------------------------------------------------------------------ quadrature
@pytest.mark.parametrize("band", [(0.05, 10.0), (0.011, 2.83), (0.5, 30.0)])
def test_quadrature_converged(band):
    road = ISO8608Road("C", n_min=band[0], n_max=band[1])
    speeds = np.linspace(0.05, 1.0, 40)
    base = random_response(speeds, road=road)
    finer = random_response(speeds, road=road, n_points=2 * base.n_points)
    for name in LINEAR_OUTPUTS + ("traction",):
        rel = np.max(np.abs(finer.rms[name] / base.rms[name] - 1))
        assert rel < 1e-4, (name, rel, base.n_points)


def test_continuous_approaches_the_harmonic_lines():
    """The realisation's lines are the midpoint rule of the PSD integral: with dn small they
    converge to the ensemble RMS (relative difference ~ dn^2 / (12 n_min^2))."""
    coarse = ISO8608Road("B", n_min=0.5, n_max=10.5, n_harmonics=100)
    fine = ISO8608Road("B", n_min=0.5, n_max=10.5, n_harmonics=1600)
    ens = random_response(SPEEDS, road=fine)
    d = {}
    for road in (coarse, fine):
        lines = random_response(SPEEDS, road=road, spectrum="harmonics")
        d[road.n_harmonics] = max(np.max(np.abs(lines.rms[k] / ens.rms[k] - 1))
                                  for k in LINEAR_OUTPUTS)
    assert d[1600] < d[100] / 50                      # second order: 16^2 = 256 in theory
    assert d[1600] < 1e-4


# ------------------------------------------------------------------------ statistics
def test_lift_off_probabilities_against_scipy():
    road = ISO8608Road("H")
    rr = random_response([0.3, 0.6, 1.0], road=road)
    Nbar = rr.mean_wheel_loads
    np.testing.assert_allclose(Nbar, rr.linear_model.operating_point["wheel_loads"])
    i, j = rr.names.index("N1"), rr.names.index("N2")
    for k in range(3):
        cov = rr.covariance[k][np.ix_([i, j], [i, j])]
        sig = np.sqrt(np.diag(cov))
        np.testing.assert_allclose(rr.lift_off_probability_wheel[k],
                                   stats.norm.cdf(-Nbar / sig), rtol=1e-12, atol=1e-300)
        # P(either < 0) = 1 - P(N1 >= 0, N2 >= 0) = 1 - P(-N1 <= 0, -N2 <= 0)
        both_loaded = stats.multivariate_normal.cdf(np.zeros(2), mean=-Nbar, cov=cov,
                                                    abseps=1e-12, releps=1e-12)
        assert rr.lift_off_probability[k] == pytest.approx(1 - both_loaded, rel=1e-6,
                                                           abs=1e-10)
        assert rr.wheel_load_correlation[k] == pytest.approx(cov[0, 1] / sig[0] / sig[1])
        # Rice: nu = sigma_dN / (2 pi sigma_N) exp(-Nbar^2 / (2 sigma^2)), sigma_dN^2 from
        # the PSD of dN/dt, (2 pi f)^2 S(f) (checked here against a finer quadrature)
    fine = random_response([0.3, 0.6, 1.0], road=road, n_points=4 * rr.n_points)
    np.testing.assert_allclose(rr.lift_off_rate, fine.lift_off_rate, rtol=1e-8)
    assert np.all(rr.lift_off_probability[1:] > 1e-3)   # class H at speed: wheels lift
    assert np.all(np.diff(rr.lift_off_probability) > 0)


def test_rice_rate_from_psd():
    rr = random_response([0.7], road=ISO8608Road("G"), n_points=4096)
    f, S = rr.psd("N1", 0.7)
    o = np.argsort(f)
    f, S = f[o], S[o]
    var = np.trapezoid(S, f)
    dvar = np.trapezoid((2 * math.pi * f) ** 2 * S, f)
    assert var == pytest.approx(rr.rms["N1"][0] ** 2, rel=1e-4)
    nu = math.sqrt(dvar / var) / (2 * math.pi) * math.exp(
        -rr.mean_wheel_loads[0] ** 2 / (2 * var))
    assert rr.lift_off_rate[0, 0] == pytest.approx(nu, rel=1e-3)


def test_bivariate_edge_cases_are_bounded():
    h = np.array([-1.0, -2.0, -0.5, -3.0, -1.0])
    k = np.array([-1.5, -2.0, -0.5, -1.0, -1.0])
    rho = np.array([0.3, 1.0, -1.0, -0.999999, 0.999999])
    got = _bivariate_lower(h, k, rho)
    for a, b, r, g in zip(h, k, rho, got):
        if abs(r) == 1.0:
            want = (stats.norm.cdf(min(a, b)) if r > 0
                    else max(0.0, stats.norm.cdf(a) + stats.norm.cdf(b) - 1))
        else:
            want = stats.multivariate_normal.cdf([a, b], cov=[[1, r], [r, 1]],
                                                 abseps=1e-12, releps=1e-12)
        assert g == pytest.approx(want, rel=1e-5, abs=1e-12), (a, b, r)


# ------------------------------------------------------------------------ structure
def test_linear_in_road_roughness_and_vectorised_over_speeds():
    a = random_response(SPEEDS, road=ISO8608Road("A"))
    b = random_response(SPEEDS, road=ISO8608Road("B"))
    for name in LINEAR_OUTPUTS + ("traction",):
        np.testing.assert_allclose(b.rms[name], 2.0 * a.rms[name], rtol=1e-12)  # 64 = 4 x 16
    for k, v in enumerate(SPEEDS):
        one = random_response([v], road=ISO8608Road("A"))
        for name in LINEAR_OUTPUTS:
            assert one.rms[name][0] == pytest.approx(a.rms[name][k], rel=1e-12)


def test_result_fields_and_end_effector_demand():
    road = ISO8608Road("C", seed=7)
    rr = random_response(SPEEDS, road=road)
    assert isinstance(rr, RandomResponse)
    assert rr.road is road and rr.band == road.band
    np.testing.assert_array_equal(rr.speeds, SPEEDS)
    for name in LINEAR_OUTPUTS + ("traction", "ee_error"):
        assert rr.rms[name].shape == SPEEDS.shape and np.all(np.isfinite(rr.rms[name]))
    assert rr.units["traction"] == "N" and rr.units["tau1"] == "N m" and rr.units["y"] == "m"
    # the servo formulation tracks exactly: the end-effector error is rounding only
    assert np.all(rr.rms["ee_error"] < 1e-12 * rr.rms["y"])
    # the covariance is symmetric positive semi-definite and its diagonal is rms^2
    cov = rr.covariance
    np.testing.assert_allclose(cov, np.swapaxes(cov, 1, 2), rtol=0, atol=1e-14 * cov.max())
    assert np.all(np.linalg.eigvalsh(cov) > -1e-12 * cov.max())
    f, S = rr.psd("tau1", 0.477)
    assert f.min() >= 0.477 * road.band[0] * (1 - 1e-12)
    assert f.max() <= 0.477 * road.band[1] * (1 + 1e-12)
    assert np.all(S >= 0)
    fx, Sx = rr.psd("ee_error", 0.477)
    assert np.all(Sx < 1e-20)
    # the road's class only scales; the seed does not enter the ensemble statistics
    other = random_response(SPEEDS, road=ISO8608Road("C", seed=8))
    np.testing.assert_array_equal(other.rms["y"], rr.rms["y"])


def test_plot_has_the_registry_labels_and_display_units():
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pinmm.signals import SIGNALS
    rr = random_response(np.linspace(0.1, 1.0, 12), road=ISO8608Road("D"))
    axes = rr.plot()
    labels = [ax.get_ylabel() for ax in axes]
    sym = {n: SIGNALS[n].symbol for n in ("y", "psi", "theta1", "tau1", "traction")}
    assert labels[:3] == [f"RMS of {sym['y']} [m]", f"RMS of {sym['psi']} [deg]",
                          f"RMS of {sym['theta1']} [deg]"]
    assert f"RMS of {sym['tau1']} [N m]" in labels and "RMS of traction f [N]" in labels
    assert axes[-1].get_xlabel().endswith("[m/s]")
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), rr.rms["y"])
    np.testing.assert_allclose(axes[1].lines[0].get_ydata(),
                               np.degrees(rr.rms["psi"]), rtol=1e-14)
    assert SIGNALS["psi"].display_unit == "deg"
    plt.close("all")


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("road", [HarmonicRoad(0.03, 0.3), "iso8608:C", 3.0])
def test_non_random_road_is_refused(road):
    with pytest.raises(InputError, match=r"\.psd.*\.band|\.psd\(n\)"):
        random_response([0.3], road=road)


def test_bad_road_spectra():
    class NoBand:
        def psd(self, n):
            return np.ones_like(n)

    class BadBand(NoBand):
        band = (2.0, 1.0)

    class NanPsd:
        band = (0.1, 1.0)

        def psd(self, n):
            return np.full_like(n, np.nan)

    with pytest.raises(InputError, match=r"\.band"):
        random_response([0.3], road=NoBand())
    with pytest.raises(InputError, match="n_min < n_max"):
        random_response([0.3], road=BadBand())
    with pytest.raises(InputError, match="finite values >= 0"):
        random_response([0.3], road=NanPsd())
    class PsdOnly(NoBand):
        band = (0.1, 1.0)

    with pytest.raises(InputError, match="frequencies"):
        random_response([0.3], road=PsdOnly(), spectrum="harmonics")


@pytest.mark.parametrize("speeds", [[0.0], [-0.3], [np.nan], [], "fast", [0.3, np.inf]])
def test_bad_speeds(speeds):
    with pytest.raises(InputError, match="speeds"):
        random_response(speeds)


def test_bad_options_and_tasks():
    with pytest.raises(InputError, match="alpha"):
        random_response([0.3], task=example_task(2))
    with pytest.raises(InputError, match="StraightLine"):
        random_response([0.3], task="line")
    with pytest.raises(InputError, match="spectrum"):
        random_response([0.3], spectrum="lines")
    for bad in (True, 10, 100.5, "many"):
        with pytest.raises(InputError, match="n_points"):
            random_response([0.3], n_points=bad)
    with pytest.raises(InputError, match="elbow"):
        random_response([0.3], elbow=2)
    with pytest.raises(InputError, match="too large for floating point"):
        random_response([1e300])
    rr = random_response([0.3])
    with pytest.raises(InputError, match="unknown output"):
        rr.psd("heave", 0.3)
    with pytest.raises(InputError, match="not one of the response's speeds"):
        rr.psd("y", 0.31)
    with pytest.raises(InputError, match="unknown outputs"):
        rr.plot(outputs=("heave",))
    # every error is a PinmmError and a ValueError
    with pytest.raises(PinmmError):
        random_response([0.3], road=HarmonicRoad(0.03, 0.3))
    with pytest.raises(ValueError):
        random_response([0.3], road=HarmonicRoad(0.03, 0.3))


def test_task_speed_is_replaced_and_level_line_any_height():
    # v_f of the task is replaced by each speed (as in frequency_response)
    a = random_response([0.4], task=StraightLine(0.0, 1.2, v_f=0.9))
    b = random_response([0.4], task=example_task(1))
    assert a.rms["y"][0] == b.rms["y"][0]
    lm = linearize(example_task(1).with_speed(0.3), Params())
    np.testing.assert_allclose(b.linear_model.A, lm.A, rtol=1e-12, atol=1e-12)
