"""Measured road profiles: spline accuracy, extent, CSV files and bad samples."""

import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pinmm import InputError, ParameterError, PinmmError
from pinmm.road import MeasuredRoad, road_from_dict


def _f(X):
    return 0.03 * np.sin(2 * np.pi * X / 1.7) + 0.01 * np.cos(2 * np.pi * X / 0.6 + 0.4)


def _df(X):
    return (0.03 * 2 * np.pi / 1.7 * np.cos(2 * np.pi * X / 1.7)
            - 0.01 * 2 * np.pi / 0.6 * np.sin(2 * np.pi * X / 0.6 + 0.4))


def _errors(h):
    """Max |height error| [m] and |slope error| away from the ends (0.5 m) and overall, for
    samples every h [m] over [0, 10] m."""
    Xs = np.arange(0.0, 10.0 + h / 2, h)
    r = MeasuredRoad(Xs, _f(Xs))
    X = np.linspace(0.0, 10.0, 20011)
    inner = (X > 0.5) & (X < 9.5)
    eh, es = np.abs(r.height(X) - _f(X)), np.abs(r.slope(X) - _df(X))
    return eh[inner].max(), es[inner].max(), eh.max(), es.max(), r, Xs


def test_reproduces_a_smooth_function():
    # samples every h = 0.01 m of a profile with wavelengths 1.7 m and 0.6 m (|U| <= 0.04 m,
    # |U'| <= 0.2): away from the ends the cubic spline's error is within the textbook bounds
    # 5/384 h^4 max|U''''| (1.6e-8 m) in height and h^3/24 max|U''''| (5e-6) in slope; the
    # not-a-knot ends are within 10x those. Halving h cuts the errors by the 4th and 3rd
    # order (16x and 8x; >= 12x and >= 6x checked).
    u4 = 0.03 * (2 * np.pi / 1.7) ** 4 + 0.01 * (2 * np.pi / 0.6) ** 4   # max |U''''|
    h = 0.01
    ih, is_, eh, es, r, Xs = _errors(h)
    assert ih < 5 / 384 * h ** 4 * u4 and is_ < h ** 3 / 24 * u4
    assert eh < 10 * 5 / 384 * h ** 4 * u4 and es < 10 * h ** 3 / 24 * u4
    ih2, is2, eh2, es2, _, _ = _errors(h / 2)
    assert ih / ih2 > 12 and eh / eh2 > 12 and is_ / is2 > 6 and es / es2 > 6
    # at the samples the spline interpolates exactly
    assert np.allclose(r.height(Xs), _f(Xs), rtol=0, atol=1e-17)
    assert r.extent == (0.0, 10.0)


def test_c2_at_the_knots():
    Xs = np.array([0.0, 0.7, 1.1, 2.0, 2.2, 3.5])
    r = MeasuredRoad(Xs, [0.0, 0.02, -0.01, 0.03, 0.0, 0.01])
    for k in Xs[1:-1]:
        e = np.array([k - 1e-10, k + 1e-10])
        for f in (r.height, r.slope, r.curvature):
            assert abs(np.diff(f(e))[0]) < 1e-7


def test_outside_is_an_error():
    r = MeasuredRoad([0.0, 1.0, 2.0, 3.0], [0.0, 0.1, 0.0, 0.1])
    for f in (r.height, r.slope, r.curvature, r.height_slope):
        with pytest.raises(InputError, match=r"X = 3.5 m is outside .* X = \[0, 3\] m"):
            f(np.array([1.0, 3.5]))
        with pytest.raises(InputError, match=r"X = -0.1 m is outside"):
            f(-0.1)
    assert np.isfinite(r.height(np.array([0.0, 3.0]))).all()
    r.require(0.0, 3.0)
    with pytest.raises(InputError, match=r"needs the road over X = \[-1, 2\] m \(a distance "
                                         r"of 3 m\).*covers X = \[0, 3\] m \(a distance of 3 m"):
        r.require(-1.0, 2.0)


def test_csv_round_trip(tmp_path):
    Xs = np.linspace(-2.0, 5.0, 71)
    r = MeasuredRoad(Xs, _f(Xs) + 1e-3 * np.random.default_rng(0).normal(size=71))
    p = tmp_path / "sub" / "profile.csv"
    p.parent.mkdir()
    r.to_csv(p)
    assert p.read_text().splitlines()[0] == "X [m],U [m]"
    back = MeasuredRoad.from_csv(p)
    assert back == r and np.array_equal(back.height(Xs), r.height(Xs))
    assert MeasuredRoad.from_csv(str(p)) == r
    assert road_from_dict(r.to_dict()) == r
    assert pickle.loads(pickle.dumps(r)) == r
    assert "71 samples" in r.describe() and "71 samples" in repr(r)


def test_csv_formats(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("# measured on site\n\n0, 0.0\n1 0.01\n2\t0.0\n\n3;0.02\n")
    r = MeasuredRoad.from_csv(p)
    assert r.X == (0.0, 1.0, 2.0, 3.0) and r.U == (0.0, 0.01, 0.0, 0.02)
    p.write_text("distance,height\n0,0\n1,1\n2,0\n3,1\n")
    assert MeasuredRoad.from_csv(p).U == (0.0, 1.0, 0.0, 1.0)


@pytest.mark.parametrize("text, match", [
    ("X,U\n0,0\n1,x\n2,0\n3,1\n", "line 3: expected two numbers 'X,U'"),
    ("0,0\n1,1,1\n2,0\n3,1\n", "line 2: expected two numbers"),
    ("X,U\n", "holds no samples"),
    ("", "holds no samples"),
    ("0,0\n1,1\n2,0\n", "at least 4 samples"),
    ("0,0\n1,1\n1,0\n3,1\n", r"X\[2\] = 1.0 m duplicates X\[1\] = 1.0 m"),
    ("0,0\n2,1\n1,0\n3,1\n", r"X\[2\] = 1.0 m is smaller than X\[1\] = 2.0 m"),
    ("0,0\n1,nan\n2,0\n3,1\n", r"U\[1\] = nan m is invalid: samples must be finite"),
])
def test_bad_csv(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(PinmmError, match=match):
        MeasuredRoad.from_csv(p)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        MeasuredRoad.from_csv(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="cannot read"):
        MeasuredRoad.from_csv(tmp_path)
    with pytest.raises(InputError, match="must be a str or os.PathLike"):
        MeasuredRoad.from_csv(3)


@pytest.mark.parametrize("X, U, match", [
    ([0, 1, 2], [0, 0, 0], "at least 4 samples"),
    ([0, 1, 2, 3], [0, 0, 0], "as many samples"),
    ([0, 1, 1, 3], [0, 0, 0, 0], r"X\[2\] = 1.0 m duplicates X\[1\]"),
    ([0, 2, 1, 3], [0, 0, 0, 0], r"X\[2\] = 1.0 m is smaller than X\[1\] = 2.0 m"),
    ([0, 1, np.inf, 3], [0, 0, 0, 0], r"X\[2\] = inf m is invalid"),
    ([0, 1, 2, 3], [0, np.nan, 0, 0], r"U\[1\] = nan m is invalid"),
    ([[0, 1], [2, 3]], [0, 0, 0, 0], "one-dimensional"),
    ("abcd", [0, 0, 0, 0], "sequence of numbers"),
    ([0, 1, "a", 3], [0, 0, 0, 0], "sequence of numbers"),
])
def test_bad_samples(X, U, match):
    with pytest.raises(ParameterError, match=match):
        MeasuredRoad(X, U)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-0.1, 0.1), min_size=4, max_size=40),
       st.floats(-100, 100), st.floats(0.01, 2.0))
def test_random_profiles(U, x0, step):
    X = x0 + step * np.arange(len(U))
    r = MeasuredRoad(X, U)
    assert np.allclose(r.height(X), U, rtol=0, atol=1e-12)
    assert road_from_dict(r.to_dict()) == r
    x = np.linspace(X[0], X[-1], 50)[1:-1]
    h = 1e-6 * step
    fd = (r.height(x + h) - r.height(x - h)) / (2 * h)
    assert np.max(np.abs(fd - r.slope(x))) <= 1e-6 * (np.max(np.abs(r.slope(x))) + 1e-3)


def test_a_profile_starting_at_the_cog_names_the_rear_wheel():
    """A profile measured from X = 0 is refused because the rear wheel starts at X = -b (it
    used to be refused by comparing distances)."""
    import pinmm
    X = np.linspace(0.0, 5.0, 51)
    road = MeasuredRoad(X, 0.01 * np.sin(X))
    p = pinmm.Params()  # b = 0.4 m
    with pytest.raises(InputError, match=r"rear wheel starts at X = -b = -0.4 m .* at X = 0 m: "
                                         r"begin the profile at X <= -0.4 m"):
        pinmm.simulate(pinmm.example_task(1), p, t_end=1.0, road=road, progress=False)
    shifted = MeasuredRoad(X - p.b, 0.01 * np.sin(X))
    r = pinmm.simulate(pinmm.example_task(1), p, t_end=1.0, road=shifted, progress=False)
    assert r.finished and r.t[-1] == 1.0
