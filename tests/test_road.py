"""Road profiles: the protocol, harmonic roads, bumps, ramps, sums, dicts and text specs.

ISO 8608 roads are tested in test_road_iso8608.py, measured profiles in test_road_measured.py.
"""

import json
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pinmm
from pinmm import InputError, ParameterError
from pinmm.road import FlatRoad, HarmonicRoad, HarmonicSumRoad
from pinmm.road import (ROAD_TYPES, Bump, ISO8608Road, MeasuredRoad, Ramp, Road, RoadSum,
                        check_road, road_from_dict, road_from_spec)


def _measured():
    X = np.linspace(-5.0, 40.0, 451)
    return MeasuredRoad(X, 0.02 * np.sin(0.7 * X) + 0.005 * np.cos(2.3 * X))


def _every_road():
    """One instance of every road type (and a nested sum)."""
    return [HarmonicRoad(0.03, 0.3, phase=0.4), HarmonicSumRoad((0.01, -0.02), (0.5, 1.7),
                                                                (0.1, 2.0)),
            FlatRoad(), ISO8608Road("D", seed=7, n_harmonics=300),
            ISO8608Road(None, seed=2, n_min=0.1, n_max=5.0, n_harmonics=50, Gd0=3e-5),
            _measured(), Bump(0.05, 0.5, at=2.0), Ramp(-0.04, 0.8, at=1.0),
            HarmonicRoad(0.01, 0.9) + Bump(0.02, 0.3, at=1.5) + ISO8608Road("A", seed=1,
                                                                            n_harmonics=40)]


def _ids(roads):
    return [type(r).__name__ + str(i) for i, r in enumerate(roads)]


# -- harmonic roads (kept bit-for-bit) --------------------------------------------------------
def test_harmonic_road_values_and_slope():
    r = HarmonicRoad(0.03, 0.3)
    X = np.linspace(-1, 2, 101)
    assert np.allclose(r.height(X), 0.03 * np.sin(2 * np.pi * X / 0.3), rtol=0, atol=1e-15)
    h = 1e-6
    fd = (r.height(X + h) - r.height(X - h)) / (2 * h)
    assert np.max(np.abs(fd - r.slope(X))) < 1e-8


def test_harmonic_road_is_bit_for_bit_the_paper_formula():
    # simulate's scalar fast path (keyed on type(road) is HarmonicRoad) computes
    # U0 sin(k X + phase) with k = 2 pi / wavelength: the vectorised road must agree exactly
    r = HarmonicRoad(0.03, 0.3, phase=0.2)
    assert type(r) is HarmonicRoad and isinstance(r, Road)
    k = 2.0 * math.pi / 0.3
    assert r.wavenumber == k and (r.U0, r.wavelength, r.phase) == (0.03, 0.3, 0.2)
    X = np.linspace(-3, 7, 257)
    assert np.array_equal(r.height(X), 0.03 * np.sin(k * X + 0.2))
    assert np.array_equal(r.slope(X), 0.03 * k * np.cos(k * X + 0.2))
    assert all(float(r.height(x)) == 0.03 * math.sin(k * x + 0.2) for x in X[:20])


def test_harmonic_sum_equals_single_harmonic():
    r1 = HarmonicRoad(0.02, 0.7, phase=0.3)
    r2 = HarmonicSumRoad((0.02,), (0.7,), (0.3,))
    X = np.linspace(0, 3, 50)
    assert np.max(np.abs(r1.height(X) - r2.height(X))) < 1e-17
    assert np.max(np.abs(r1.slope(X) - r2.slope(X))) < 1e-15
    assert np.max(np.abs(r1.curvature(X) - r2.curvature(X))) < 1e-13


def test_flat_road():
    r = FlatRoad()
    X = np.arange(3.0)
    assert np.all(r.height(X) == 0) and np.all(r.slope(X) == 0) and np.all(r.curvature(X) == 0)


@pytest.mark.parametrize("kw, match", [({"U0": -1, "wavelength": 1}, "U0 = -1.0"),
                                       ({"U0": 0.1, "wavelength": 0}, "wavelength = 0.0"),
                                       ({"U0": np.nan, "wavelength": 1}, "U0 = nan")])
def test_road_errors(kw, match):
    with pytest.raises(ParameterError, match=match):
        HarmonicRoad(**kw)


def test_sum_road_errors():
    with pytest.raises(ParameterError, match="equal lengths"):
        HarmonicSumRoad((1, 2), (1,), (0, 0))
    with pytest.raises(ParameterError, match="wavelengths"):
        HarmonicSumRoad((1,), (-1,), (0,))


def test_custom_roads_are_checked():
    with pytest.raises(ParameterError, match="callable height"):
        pinmm.MobileManipulator(road=5)

    class Broken:
        def height(self, X):
            return np.full_like(X, np.nan)

        def slope(self, X):
            return np.zeros_like(X)

    with pytest.raises(ParameterError, match="finite height and slope"):
        pinmm.MobileManipulator(road=Broken())
    with pytest.raises(ParameterError, match="U0 = 'a'"):
        HarmonicRoad("a", 0.3)
    # any object with the interface works, e.g. a flat road: no suspension input at all
    mm = pinmm.MobileManipulator(road=FlatRoad())
    assert mm.suspension_forces(np.array([0.3, 0, 0, 1, 1.0]), np.array([0.3, 0, 0, 0, 0.0])) \
        == (0.0, 0.0)


def test_road_positions_are_checked():
    r = HarmonicRoad(0.03, 0.3)
    with pytest.raises(InputError, match="positions in metres"):
        r.height("abc")
    with pytest.raises(InputError, match="finite positions"):
        r.slope([0.0, np.nan])


@pytest.mark.parametrize("road", _every_road(), ids=_ids(_every_road()))
def test_every_road_refuses_bad_positions(road):
    for f in (road.height, road.slope, road.curvature, road.height_slope):
        with pytest.raises(InputError, match="finite positions"):
            f(np.array([1.0, np.inf]))
        with pytest.raises(InputError, match="positions in metres"):
            f("abc")


# -- the protocol for every road ----------------------------------------------------------
def _grid(road, n=401):
    """Positions inside the road's extent, away from the bump/ramp/sum kinks by > 1e-4 m."""
    lo, hi = road.extent
    lo, hi = (max(lo, -2.0), min(hi, 30.0))
    X = np.linspace(lo + 2e-3, hi - 2e-3, n) + 1e-3 * math.sqrt(2)
    kinks = []
    for p in (road.parts if isinstance(road, RoadSum) else (road,)):
        if isinstance(p, (Bump, Ramp)):
            kinks += [p.at, p.at + p.length]
    for k in kinks:
        X = X[np.abs(X - k) > 1e-4]
    return X


@pytest.mark.parametrize("road", _every_road(), ids=_ids(_every_road()))
def test_slope_and_curvature_are_derivatives(road):
    # central differences with h = 1e-6 m: truncation (2 pi n h)^2 / 6 < 1e-9 relative for
    # every spatial frequency here (n <= 10 cycles/m), rounding ~ 1e-16 U / h
    X, h = _grid(road), 1e-6
    S = road.slope(X)
    fd = (road.height(X + h) - road.height(X - h)) / (2 * h)
    scale = max(np.max(np.abs(S)), 1e-300)
    assert np.max(np.abs(fd - S)) <= 1e-8 * scale or np.max(np.abs(S)) == 0 == np.max(
        np.abs(fd))
    C = road.curvature(X)
    fdc = (road.slope(X + h) - road.slope(X - h)) / (2 * h)
    assert np.max(np.abs(fdc - C)) <= 1e-6 * max(np.max(np.abs(C)), 1e-300) or \
        np.max(np.abs(C)) == 0 == np.max(np.abs(fdc))


@pytest.mark.parametrize("road", _every_road(), ids=_ids(_every_road()))
def test_shapes_scalars_and_height_slope(road):
    lo, hi = road.extent
    X = np.linspace(max(lo, -2.0), min(hi, 30.0), 24).reshape(2, 3, 4)
    U, S = road.height(X), road.slope(X)
    assert U.shape == S.shape == road.curvature(X).shape == (2, 3, 4)
    HU, HS = road.height_slope(X)
    assert np.array_equal(HU, U) and np.array_equal(HS, S)
    x = float(X[1, 2, 3])
    assert np.shape(road.height(x)) == () and float(road.height(x)) == U[1, 2, 3]
    assert float(road.slope(x)) == S[1, 2, 3]
    two = X[0, 0, :2]
    assert np.array_equal(road.height(two), U[0, 0, :2])
    assert check_road(road) is road


@pytest.mark.parametrize("road", _every_road(), ids=_ids(_every_road()))
def test_dict_round_trip_describe_pickle(road):
    d = road.to_dict()
    assert d["type"] in ROAD_TYPES
    back = road_from_dict(json.loads(json.dumps(d, allow_nan=False)))
    assert back == road and type(back) is type(road) and hash(back) == hash(road)
    X = _grid(road, 50)
    assert np.array_equal(back.height(X), road.height(X))
    assert np.array_equal(back.slope(X), road.slope(X))
    p = pickle.loads(pickle.dumps(road))
    assert p == road and np.array_equal(p.height(X), road.height(X))
    text = road.describe()
    assert isinstance(text, str) and "\n" not in text and " m" in text


@settings(max_examples=40, deadline=None)
@given(U0=st.floats(0, 0.2), wl=st.floats(0.05, 20), ph=st.floats(-10, 10),
       h=st.floats(-0.3, 0.3), L=st.floats(0.01, 5), at=st.floats(-50, 50),
       ramp=st.booleans())
def test_dict_round_trip_random(U0, wl, ph, h, L, at, ramp):
    feature = (Ramp if ramp else Bump)(h, L, at=at)
    for road in (HarmonicRoad(U0, wl, ph), feature, HarmonicRoad(U0, wl, ph) + feature):
        back = road_from_dict(json.loads(json.dumps(road.to_dict())))
        assert back == road


# -- bump and ramp ---------------------------------------------------------------------------
def test_bump_shape():
    b = Bump(0.05, 0.5, at=2.0)
    assert b.rise == 0.05 and (b.length, b.at) == (0.5, 2.0)
    X = np.array([1.0, 2.0, 2.125, 2.25, 2.375, 2.5, 3.0])
    assert np.allclose(b.height(X), [0, 0, 0.025, 0.05, 0.025, 0, 0], rtol=0, atol=1e-17)
    assert np.allclose(b.slope(X), [0, 0, math.pi * 0.05 / 0.5, 0, -math.pi * 0.05 / 0.5, 0, 0],
                       rtol=0, atol=1e-15)
    # C1: height and slope continuous across both ends, curvature jumps
    for end in (2.0, 2.5):
        e = np.array([end - 1e-9, end + 1e-9])
        assert np.max(np.abs(np.diff(b.height(e)))) < 1e-12
        assert np.max(np.abs(np.diff(b.slope(e)))) < 1e-7
    assert b.curvature(2.0) == pytest.approx(2 * math.pi ** 2 * 0.05 / 0.25)
    assert b.curvature(1.999) == 0


def test_ramp_shape():
    r = Ramp(0.1, 2.0, at=-1.0)
    assert np.array_equal(r.height(np.array([-5.0, -1.0, 1.0, 9.0])), [0, 0, 0.1, 0.1])
    assert float(r.height(0.0)) == pytest.approx(0.05, abs=1e-16)
    assert float(r.slope(0.0)) == pytest.approx(15 / 8 * 0.1 / 2.0)
    # C2: slope and curvature vanish at both ends
    for end in (-1.0, 1.0):
        e = np.array([end - 1e-9, end, end + 1e-9])
        assert np.max(np.abs(r.slope(e))) < 1e-15
        assert np.max(np.abs(r.curvature(e))) < 1e-7
    X = np.linspace(-1, 1, 1001)
    assert np.all(np.diff(r.height(X)) >= 0)


@settings(max_examples=40, deadline=None)
@given(h=st.floats(-0.5, 0.5), L=st.floats(0.05, 5), at=st.floats(-20, 20),
       ramp=st.booleans(), s=st.floats(0.001, 0.999))
def test_features_slope_random(h, L, at, ramp, s):
    road = (Ramp if ramp else Bump)(h, L, at=at)
    x, dx = at + s * L, 1e-6 * L
    fd = (float(road.height(x + dx)) - float(road.height(x - dx))) / (2 * dx)
    assert abs(fd - float(road.slope(x))) <= 1e-7 * (abs(h) / L) + 1e-12


@pytest.mark.parametrize("cls", [Bump, Ramp])
@pytest.mark.parametrize("kw, match", [
    ({"height": np.nan, "length": 1}, "height = nan"),
    ({"height": 0.1, "length": 0}, "length = 0.0"),
    ({"height": 0.1, "length": -1}, "length = -1.0"),
    ({"height": 0.1, "length": np.inf}, "length = inf"),
    ({"height": 0.1, "length": 1, "at": np.inf}, "at = inf"),
    ({"height": "x", "length": 1}, "height = 'x'"),
    ({"height": True, "length": 1}, "height = True"),
])
def test_feature_errors(cls, kw, match):
    with pytest.raises(ParameterError, match=match):
        cls(**kw)


# -- sums --------------------------------------------------------------------------------------
def test_sums():
    a, b, c = HarmonicRoad(0.02, 0.4), Bump(0.05, 0.5, at=1.0), Ramp(0.01, 1.0, at=0.5)
    s = a + b + c
    assert isinstance(s, RoadSum) and s.parts == (a, b, c)
    assert sum([a, b, c]) == s and 0 + a is a and a + 0 is a and sum([a]) is a
    assert (a + (b + c)).parts == (a, b, c)
    X = np.linspace(-1, 3, 77)
    assert np.array_equal(s.height(X), a.height(X) + b.height(X) + c.height(X))
    assert np.array_equal(s.slope(X), a.slope(X) + b.slope(X) + c.slope(X))
    with pytest.raises(TypeError):
        a + 1
    with pytest.raises(TypeError):
        a + "flat"
    with pytest.raises(ParameterError, match="at least one road"):
        RoadSum(())
    with pytest.raises(ParameterError, match=r"parts\[1\]"):
        RoadSum((a, 3))
    m1 = MeasuredRoad([0.0, 1.0, 2.0, 3.0], [0.0, 0.1, 0.0, 0.1])
    m2 = MeasuredRoad([5.0, 6.0, 7.0, 8.0], [0.0, 0.1, 0.0, 0.1])
    with pytest.raises(ParameterError, match=r"must overlap.*\[5, 3\] m"):
        m1 + a + m2


def test_require_and_extent():
    r = HarmonicRoad(0.03, 0.3)
    assert r.extent == (-math.inf, math.inf)
    assert r.require(-1e6, 1e6) is None
    m = _measured()
    assert m.extent == (-5.0, 40.0)
    m.require(-5.0, 40.0)
    with pytest.raises(InputError, match=r"distance of 50 m.*distance of 45 m"):
        m.require(-6.0, 44.0)
    s = r + m + Bump(0.1, 1.0, at=100.0)
    assert s.extent == (-5.0, 40.0)
    with pytest.raises(InputError, match="measured road profile"):
        s.require(0.0, 41.0)
    for bad, match in (((1.0, 0.0), "X_lo = 1.0 m must be <= X_hi"),
                       ((np.nan, 1.0), "X_lo = nan"), (("a", 1.0), "X_lo = 'a'"),
                       ((0.0, np.inf), "X_hi = inf")):
        with pytest.raises(InputError, match=match):
            r.require(*bad)
        with pytest.raises(InputError, match=match):
            m.require(*bad)


def test_model_accepts_pinmm_roads():
    # a measured profile that does not cover X = 0 passes the model's check (probed at its
    # ends) and an ISO road gives finite suspension forces
    X = np.linspace(5.0, 15.0, 101)
    m = MeasuredRoad(X, 0.01 * np.sin(X))
    mm = pinmm.MobileManipulator(road=m)
    assert mm.road is m
    mm = pinmm.MobileManipulator(road=ISO8608Road("C", seed=1))
    F = mm.suspension_forces(np.array([0.3, 0, 0, 1, 1.0]), np.array([0.3, 0, 0, 0, 0.0]))
    assert np.all(np.isfinite(F)) and F != (0.0, 0.0)


# -- text specifications ------------------------------------------------------------------------
def test_specs():
    assert road_from_spec("iso8608:C:seed=3") == ISO8608Road("C", seed=3)
    assert road_from_spec("iso8608") == ISO8608Road()
    assert road_from_spec("iso8608:d:n_harmonics=10") == ISO8608Road("D", n_harmonics=10)
    assert road_from_spec("iso8608:Gd0=1e-4:seed=1:n_max=5") == \
        ISO8608Road(None, seed=1, n_max=5.0, Gd0=1e-4)
    assert road_from_spec("harmonic:U0=0.03:wavelength=0.3") == HarmonicRoad(0.03, 0.3)
    assert road_from_spec("harmonic:wavelength=0.3:U0=0.03:phase=1") == \
        HarmonicRoad(0.03, 0.3, 1.0)
    assert road_from_spec(" flat ") == FlatRoad()
    assert road_from_spec("bump:height=0.05:length=0.5:at=2") == Bump(0.05, 0.5, at=2.0)
    assert road_from_spec("ramp:height=-5e-2:length=1e+0") == Ramp(-0.05, 1.0)
    assert road_from_spec("harmonic:U0=0.03:wavelength=0.3 + bump:height=0.05:length=0.5:at=2"
                          "+flat") == HarmonicRoad(0.03, 0.3) + Bump(0.05, 0.5, 2.0) + FlatRoad()


def test_csv_spec(tmp_path):
    m = _measured()
    p = tmp_path / "a+b profile.csv"
    m.to_csv(p)
    assert road_from_spec(f"csv:{p}") == m
    assert road_from_spec(f"csv:{p}+bump:height=0.1:length=1") == m + Bump(0.1, 1.0)


@pytest.mark.parametrize("spec, match", [
    ("", "empty"),
    ("   ", "empty"),
    ("nope:1", "unknown road kind 'nope'; allowed kinds: flat, harmonic, iso8608"),
    ("iso8608:Z", "road class 'Z' is not one of A, B, C, D, E, F, G, H"),
    ("iso8608:C:seed=1.5", "seed = '1.5' is not an integer"),
    ("iso8608:C:seed=-1", "seed = -1 is invalid"),
    ("iso8608:C:seed=x", "seed = 'x' is not an integer"),
    ("iso8608:C:Gd0=1e-4", "give a road class or Gd0, not both"),
    ("iso8608:C:n_min=5:n_max=1", "n_min = 5.0 must be < n_max"),
    ("iso8608:C:n_harmonics=0", "n_harmonics = 0 is invalid"),
    ("iso8608:Gd0=-1", "Gd0 = -1.0"),
    ("iso8608:C:D", "option 'D' is not key=value"),
    ("iso8608:C:", "empty option"),
    ("iso8608:C:colour=red", "unknown key 'colour'; iso8608 takes an optional class"),
    ("harmonic:U0=0.03", "missing wavelength; harmonic takes keys U0=<number m>"),
    ("harmonic:U0=x:wavelength=1", "U0 = 'x' is not a number"),
    ("harmonic:U0=nan:wavelength=1", "U0 = 'nan' is not finite"),
    ("harmonic:U0=0.1:wavelength=-1", r"wavelength = -1.0 \[m\] is invalid"),
    ("harmonic::U0=1:wavelength=1", "empty option"),
    ("flat:x=1", "unknown key 'x'; flat takes no options"),
    ("flat:", "nothing after ':'"),
    ("bump:height=1:length=1:at=2:at=3", "key 'at' given twice"),
    ("bump:height=1", "missing length"),
    ("harmonic:U0=0.03:wavelength=0.3+", "part 2 of 2 is empty"),
    ("flat++flat", "part 2 of 3 is empty"),
    ("+flat", "part 1 of 2 is empty"),
    ("flat+bump:height=1", r"part 'bump:height=1' of 'flat\+bump:height=1': missing length"),
    ("csv:", "needs a path"),
    ("csv:/nonexistent/profile.csv", "'/nonexistent/profile.csv' does not exist"),
])
def test_bad_specs(spec, match):
    with pytest.raises(InputError, match=match):
        road_from_spec(spec)


def test_bad_spec_types():
    with pytest.raises(InputError, match="must be a string"):
        road_from_spec(5)


@pytest.mark.parametrize("d, match", [
    (5, "must be a dict with a 'type' key"),
    ({"U0": 1}, "must be a dict with a 'type' key"),
    ({"type": "spiral"}, "type 'spiral' is unknown; known types: harmonic"),
    ({"type": "harmonic", "U0": 1}, "wrong keys for type 'harmonic'"),
    ({"type": "harmonic", "U0": 1, "wavelength": 1, "colour": 2}, "wrong keys"),
    ({"type": "harmonic", "U0": -1, "wavelength": 1}, "U0 = -1.0"),
    ({"type": "sum", "parts": 3}, "exactly a list 'parts'"),
    ({"type": "sum", "parts": [{"type": "spiral"}]}, "type 'spiral' is unknown"),
])
def test_bad_dicts(d, match):
    with pytest.raises(InputError, match=match):
        road_from_dict(d)
