"""Road profiles."""

import numpy as np
import pytest

from pinmm import FlatRoad, HarmonicRoad, HarmonicSumRoad, ParameterError


def test_harmonic_road_values_and_slope():
    r = HarmonicRoad(0.03, 0.3)
    X = np.linspace(-1, 2, 101)
    assert np.allclose(r.height(X), 0.03 * np.sin(2 * np.pi * X / 0.3), rtol=0, atol=1e-15)
    h = 1e-6
    fd = (r.height(X + h) - r.height(X - h)) / (2 * h)
    assert np.max(np.abs(fd - r.slope(X))) < 1e-8


def test_harmonic_sum_equals_single_harmonic():
    r1 = HarmonicRoad(0.02, 0.7, phase=0.3)
    r2 = HarmonicSumRoad((0.02,), (0.7,), (0.3,))
    X = np.linspace(0, 3, 50)
    assert np.array_equal(r1.height(X), r2.height(X)) or \
        np.max(np.abs(r1.height(X) - r2.height(X))) < 1e-17
    assert np.max(np.abs(r1.slope(X) - r2.slope(X))) < 1e-15


def test_flat_road():
    assert np.all(FlatRoad().height(np.arange(3.0)) == 0)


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
    import pinmm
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
    from pinmm import InputError
    r = HarmonicRoad(0.03, 0.3)
    with pytest.raises(InputError, match="positions in metres"):
        r.height("abc")
    with pytest.raises(InputError, match="finite positions"):
        r.slope([0.0, np.nan])
