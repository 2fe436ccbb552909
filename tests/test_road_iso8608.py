"""ISO 8608 random roads: spectrum, variance, reproducibility and bad input."""

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from pinmm import InputError, ParameterError
from pinmm.road import ISO8608_CLASSES, ISO8608_N0, ISO8608Road, road_from_dict


def _octave_errors(road, U, dx, nperseg):
    """Relative errors of the Welch PSD of samples U (spacing dx [m]) against road.psd in
    octave bands [n_min 2^j, n_min 2^(j+1)) (the last band ends at n_max), comparing the
    band power sum P df with the same sum of G_d over the same bins."""
    f, P = scipy.signal.welch(U, fs=1.0 / dx, nperseg=nperseg)
    edges = [road.n_min]
    while edges[-1] * 2 < road.n_max:
        edges.append(edges[-1] * 2)
    edges.append(road.n_max)
    errs = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (f >= lo) & (f < hi)
        assert sel.sum() >= 8  # each octave is resolved by at least 8 Welch bins
        errs.append(P[sel].sum() / road.psd(f[sel]).sum() - 1.0)
    outside = P[f > road.n_max * 1.1].sum() * (f[1] - f[0])
    return np.array(errs), outside


@pytest.mark.parametrize("road", [
    ISO8608Road("C", seed=0),
    ISO8608Road(None, seed=11, n_min=0.2, n_max=5.0, n_harmonics=1000, Gd0=5e-5),
], ids=["classC-default-band", "Gd0-band0.2-5"])
def test_welch_psd_and_variance(road):
    # The realisation is sampled every dx = 1/(5 n_max) (Nyquist 2.5 n_max: no aliasing,
    # the profile has no content above n_max) over L = 1000 m (5 repeat lengths 1/dn for the
    # class C road, 25 for the other). Welch segments of 2^14 samples (328 m resp. 655 m) give
    # bins df = 1/(nperseg dx) of 0.003 resp. 0.0015 cycles/m, so the lowest octave
    # [n_min, 2 n_min] holds >= 16 bins and Hann leakage at the band edge (~2 bins) costs
    # a few %, while 2-3 overlapping segments average the cross terms of the harmonics.
    # Observed errors are <= 3 % per octave and <= 0.3 % on the variance; the
    # tolerances (15 % per octave, 5 % on the variance) catch any wrong factor in the
    # amplitude sqrt(2 G_d dn) (a factor 2 is 100 %), a wrong exponent (w = 2.5 is 41 % per
    # octave) or a wrong n0 (10 % off is 21 %).
    dx = 1.0 / (5.0 * road.n_max)
    X = np.arange(0.0, 1000.0, dx)
    U = road.height(X)
    errs, outside = _octave_errors(road, U, dx, nperseg=2 ** 14)
    assert np.max(np.abs(errs)) < 0.15, errs
    assert abs(np.var(U) / road.variance - 1.0) < 0.05
    assert abs(np.mean(U)) < 0.05 * road.rms
    assert outside < 1e-3 * road.variance  # no power above the band


def test_spectrum_properties():
    r = ISO8608Road("E", seed=4, n_min=0.05, n_max=10.0, n_harmonics=2000)
    g0 = ISO8608_CLASSES["E"]
    assert g0 == 4096e-6 and r.Gd_n0 == g0 and ISO8608_N0 == 0.1
    assert r.band == (0.05, 10.0)
    # G_d(n) = G_d(n0) (n / n0)^-2 inside the band, 0 outside (vectorised)
    n = np.array([0.01, 0.05, 0.1, 1.0, 10.0, 10.5, -1.0])
    assert np.allclose(r.psd(n), [0, g0 * 4, g0, g0 / 100, g0 / 1e4, 0, 0], rtol=1e-14, atol=0)
    assert float(r.psd(0.2)) == pytest.approx(g0 / 4, rel=1e-14)
    # variance: exact integral of the PSD over the band
    quad = scipy.integrate.quad(lambda x: float(r.psd(x)), 0.05, 10.0, limit=200,
                                epsabs=0, epsrel=1e-12)[0]
    assert r.variance == pytest.approx(quad, rel=1e-10)
    assert r.rms == pytest.approx(math.sqrt(quad), rel=1e-10)
    # the grid: midpoints of n_harmonics equal bins
    dn = 9.95 / 2000
    assert r.dn == pytest.approx(dn, rel=1e-15)
    assert np.allclose(r.frequencies, 0.05 + (np.arange(2000) + 0.5) * dn, rtol=1e-15, atol=0)
    assert np.allclose(r.amplitudes, np.sqrt(2 * r.psd(r.frequencies) * dn), rtol=1e-14)
    assert r.repeat_length == pytest.approx(1 / dn)
    # realised variance: the midpoint rule of the integral, below it (n^-2 is convex) by
    # sum_k [dn / (m_k^2 - dn^2/4) - dn / m_k^2] G_d(n0) n0^2 exactly (per-bin integrals)
    assert r.realised_variance == pytest.approx(np.sum(r.psd(r.frequencies)) * dn, rel=1e-12)
    m = r.frequencies
    gap = g0 * 0.01 * np.sum(dn / (m * m - dn * dn / 4) - dn / (m * m))
    assert r.variance - r.realised_variance == pytest.approx(gap, rel=1e-6)
    # ... which is ~ dn^2 / (12 n_min^2) relative (the leading term, for n_max >> n_min)
    assert 1 - r.realised_variance / r.variance == pytest.approx((dn / 0.05) ** 2 / 12,
                                                                 rel=0.01)
    assert np.all((r.phases >= 0) & (r.phases < 2 * np.pi))
    with pytest.raises(InputError, match="finite spatial frequencies"):
        r.psd([1.0, np.nan])
    with pytest.raises(InputError, match="spatial frequencies"):
        r.psd("x")


def test_height_is_the_documented_sum():
    # U = sum_k A_k cos(2 pi n_k X + phi_k), phases 2 pi default_rng(seed).random(N)
    r = ISO8608Road("B", seed=42, n_min=0.1, n_max=4.0, n_harmonics=137)
    phi = 2 * np.pi * np.random.default_rng(42).random(137)
    assert np.array_equal(r.phases, phi)
    X = np.linspace(-20.0, 50.0, 3001)
    w = 2 * np.pi * r.frequencies
    arg = np.multiply.outer(X, w) + phi
    scale = r.amplitudes.sum()
    assert np.max(np.abs(r.height(X) - np.cos(arg) @ r.amplitudes)) < 1e-12 * scale
    assert np.max(np.abs(r.slope(X) + np.sin(arg) @ (r.amplitudes * w))) < \
        1e-12 * scale * w.max()
    assert np.max(np.abs(r.curvature(X) + np.cos(arg) @ (r.amplitudes * w * w))) < \
        1e-12 * scale * w.max() ** 2


def test_evaluation_does_not_depend_on_the_batch():
    r = ISO8608Road("C", seed=5)
    X = np.random.default_rng(3).uniform(-100, 100, 60000)  # > one evaluation chunk
    U = r.height(X)
    assert np.array_equal(U[:10], [float(r.height(x)) for x in X[:10]])
    assert np.array_equal(U[:10], np.concatenate([r.height(X[i:i + 2]) for i in range(0, 10, 2)]))
    assert np.array_equal(U.reshape(3, -1, 1), r.height(X.reshape(3, -1, 1)))


def test_seeds():
    X = np.linspace(0, 30, 500)
    a, b = ISO8608Road("C", seed=1), ISO8608Road("C", seed=1)
    assert a == b and np.array_equal(a.height(X), b.height(X))
    assert np.array_equal(a.slope(X), b.slope(X))
    assert ISO8608Road("C", seed=np.int64(1)) == a
    c = ISO8608Road("C", seed=2)
    assert c != a and np.max(np.abs(c.height(X) - a.height(X))) > 0.1 * a.rms


def test_same_road_in_a_subprocess():
    X = np.linspace(-3.0, 27.0, 41)
    road = ISO8608Road("D", seed=123, n_max=8.0)
    code = ("import numpy as np; from pinmm.road import ISO8608Road; "
            "r = ISO8608Road('D', seed=123, n_max=8.0); X = np.linspace(-3.0, 27.0, 41); "
            "print(r.height(X).tobytes().hex(), r.slope(X).tobytes().hex())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    assert out == [road.height(X).tobytes().hex(), road.slope(X).tobytes().hex()]


def test_class_or_gd0():
    assert ISO8608Road().road_class == "C" and ISO8608Road("c") == ISO8608Road("C")
    r = ISO8608Road(Gd0=1e-4)
    assert r.road_class is None and r.Gd0 == 1e-4 and r.Gd_n0 == 1e-4
    assert r == ISO8608Road(None, Gd0=1e-4)
    assert road_from_dict(r.to_dict()) == r
    for c, g in ISO8608_CLASSES.items():
        assert ISO8608Road(c, n_harmonics=3).Gd_n0 == g
        assert ISO8608Road(c, n_harmonics=3).variance == pytest.approx(
            ISO8608Road(None, Gd0=g, n_harmonics=3).variance, rel=1e-15)
    assert "class C" in ISO8608Road().describe() and "cycles/m" in ISO8608Road().describe()
    # neighbouring classes differ by 4x in G_d, i.e. 2x in rms
    assert ISO8608Road("D").rms / ISO8608Road("C").rms == pytest.approx(2.0, rel=1e-14)


@pytest.mark.parametrize("kw, match", [
    ({"road_class": "I"}, "road_class = 'I' is invalid: must be one of A, B, C, D, E, F, G, H"),
    ({"road_class": ""}, "road_class = '' is invalid"),
    ({"road_class": 3}, "road_class = 3 is invalid"),
    ({"road_class": None}, "road_class = None is invalid"),
    ({"road_class": "D", "Gd0": 1e-4}, "were both given"),
    ({"Gd0": 0.0}, r"Gd0 = 0.0 \[m\^3\] is invalid: must be finite and > 0"),
    ({"Gd0": -1e-4}, "Gd0 = -0.0001"),
    ({"Gd0": np.inf}, "Gd0 = inf"),
    ({"Gd0": "x"}, "Gd0 = 'x'"),
    ({"seed": 1.0}, "seed = 1.0 is invalid: must be an integer >= 0"),
    ({"seed": True}, "seed = True is invalid"),
    ({"seed": np.bool_(True)}, "seed = np.True_ is invalid"),
    ({"seed": "3"}, "seed = '3' is invalid"),
    ({"seed": -1}, "seed = -1 is invalid"),
    ({"seed": None}, "seed = None is invalid"),
    ({"n_min": 0.0}, r"n_min = 0.0 \[cycles/m\] is invalid"),
    ({"n_min": -0.1}, "n_min = -0.1"),
    ({"n_max": -1.0}, "n_max = -1.0"),
    ({"n_min": 2.0, "n_max": 1.0}, r"n_min = 2.0 must be < n_max = 1.0 \[cycles/m\]"),
    ({"n_min": 1.0, "n_max": 1.0}, "n_min = 1.0 must be < n_max = 1.0"),
    ({"n_max": np.inf}, "n_max = inf"),
    ({"n_min": np.nan}, "n_min = nan"),
    ({"n_harmonics": 0}, "n_harmonics = 0 is invalid: must be an integer >= 1"),
    ({"n_harmonics": 10.0}, "n_harmonics = 10.0 is invalid"),
    ({"n_harmonics": True}, "n_harmonics = True is invalid"),
])
def test_bad_input(kw, match):
    with pytest.raises(ParameterError, match=match):
        ISO8608Road(**kw)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 63), n_min=st.floats(0.01, 2.0), width=st.floats(0.1, 20.0),
       N=st.integers(1, 400), cls=st.sampled_from(sorted(ISO8608_CLASSES)))
def test_random_roads_are_consistent(seed, n_min, width, N, cls):
    r = ISO8608Road(cls, seed=seed, n_min=n_min, n_max=n_min + width, n_harmonics=N)
    assert road_from_dict(r.to_dict()) == r
    assert 0 < r.realised_variance <= r.variance * (1 + 1e-12)
    X = np.linspace(-5, 5, 7)
    h = 1e-6
    fd = (r.height(X + h) - r.height(X - h)) / (2 * h)
    assert np.max(np.abs(fd - r.slope(X))) <= 1e-6 * np.sum(r.amplitudes * 2 * np.pi
                                                            * r.frequencies)
