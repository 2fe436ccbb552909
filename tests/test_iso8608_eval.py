"""The ISO 8608 road's fast evaluation (pinmm.road.iso8608's factorised sum, the batch's
_IsoRoads) against the plain sum of harmonics written here:
U(X) = sum_k A_k cos(2 pi n_k X + phi_k), dU/dX = -sum_k A_k 2 pi n_k sin(...),
d^2U/dX^2 = -sum_k A_k (2 pi n_k)^2 cos(...), at many positions, on several roads."""

from __future__ import annotations

import numpy as np
import pytest

from pinmm.road import ISO8608Road
from pinmm.road.iso8608 import serial_product
from pinmm.studies._batch_servo import _IsoRoads

#: Relative agreement asked of the fast evaluation: the error over the scale of each sum
#: (sum_k |coefficient_k|, the largest value the sum can take).
RTOL = 1e-12


def plain(road, X):
    """(U, dU/dX, d^2U/dX^2) by the direct sum over the harmonics (long double phases are not
    needed: each phase is formed once in float64)."""
    X = np.asarray(X, dtype=float)
    w = 2.0 * np.pi * road.frequencies
    a = np.multiply.outer(X, w) + road.phases
    A = road.amplitudes
    return (np.cos(a) @ A, -(np.sin(a) @ (A * w)), -(np.cos(a) @ (A * w * w)))


def scales(road):
    w = 2.0 * np.pi * road.frequencies
    A = road.amplitudes
    return (A.sum(), (A * w).sum(), (A * w * w).sum())


def assert_close(got, want, scale):
    err = np.max(np.abs(np.asarray(got) - want)) / scale
    assert err <= RTOL, err


ROADS = [ISO8608Road("C", seed=3), ISO8608Road("D", seed=0, n_min=0.02, n_max=4.0),
         ISO8608Road("A", seed=11, n_harmonics=97)]
POSITIONS = np.concatenate([[0.0, 1e-3, -0.7], np.random.default_rng(5).uniform(-30, 120, 61)])


@pytest.mark.parametrize("road", ROADS, ids=lambda r: r.describe()[:24])
def test_road_methods_equal_the_plain_sum(road):
    U, S, K = plain(road, POSITIONS)
    sc = scales(road)
    assert_close(road.height(POSITIONS), U, sc[0])
    assert_close(road.slope(POSITIONS), S, sc[1])
    assert_close(road.curvature(POSITIONS), K, sc[2])
    h, s = road.height_slope(POSITIONS)
    assert_close(h, U, sc[0])
    assert_close(s, S, sc[1])
    for i in (0, 7, 40):  # one position, two positions (the simulation's calls)
        for X in (POSITIONS[i:i + 1], POSITIONS[i:i + 2]):
            h, s = road.height_slope(X)
            assert_close(h, U[i:i + X.size], sc[0])
            assert_close(s, S[i:i + X.size], sc[1])


def test_batch_roads_equal_the_plain_sum():
    roads = [ISO8608Road("C", seed=s) for s in (0, 3, 0, 7)]
    iso = _IsoRoads(roads)
    rng = np.random.default_rng(2)
    for m in (1, 3, 8):
        ids = rng.integers(0, len(roads), m)
        X = rng.uniform(-5, 60, (m, 2))
        U, S, K = iso.height_slope(ids, X)
        for r in range(m):
            want = plain(roads[ids[r]], X[r])
            for got, w, sc in zip((U[r], S[r], K[r]), want, scales(roads[ids[r]])):
                assert_close(got, w, sc)


def test_batch_of_one_road_equals_the_plain_sum():
    road = ISO8608Road("C", seed=0)
    iso = _IsoRoads([road] * 5)
    X = np.random.default_rng(9).uniform(0, 40, (5, 2))
    U, S, K = iso.height_slope(np.arange(5), X)
    for got, want, sc in zip((U, S, K), plain(road, X), scales(road)):
        assert_close(got, want, sc)


def test_repeated_positions_give_the_same_values_and_fresh_arrays():
    """The values kept for recent calls: the same bits as a first evaluation on a new road,
    arrays the caller may change without changing later answers."""
    road = ISO8608Road("C", seed=3)
    X = np.array([2.5, 3.1])
    h, s = road.height_slope(X)
    want = ISO8608Road("C", seed=3).height_slope(X.copy())
    h[:] = 7.0  # the caller's array is its own
    s += 1.0
    for _ in range(3):
        again = road.height_slope(X)
        assert all(np.array_equal(a, b) for a, b in zip(again, want))
        assert all(a.flags.writeable for a in again)
    for other in ([2.5], [3.1], [0.4, 2.5]):  # other positions in between
        U, S, _ = plain(road, np.array(other))
        assert_close(road.height(np.array(other)), U, scales(road)[0])
    assert np.array_equal(road.height(X), want[0]) and np.array_equal(road.slope(X), want[1])
    assert np.array_equal(road.curvature(X), ISO8608Road("C", seed=3).curvature(X))
    U, S, K = plain(road, X)
    assert_close(road.curvature(X), K, scales(road)[2])


@pytest.mark.parametrize("m", [1, 2, 15, 16, 17, 300])
def test_serial_product_is_the_matrix_product(m):
    """The blocked product against the sum over k written out, for row counts around and
    beyond the block size (16 rows for the default road's 45 x 90 coefficients)."""
    rng = np.random.default_rng(m)
    z = rng.normal(size=(m, 45)) + 1j * rng.normal(size=(m, 45))
    mat = rng.normal(size=(45, 90)) + 1j * rng.normal(size=(45, 90))
    got = serial_product(z, mat)
    want = (z[:, :, None] * mat[None, :, :]).sum(axis=1)
    assert got.shape == (m, 90)
    assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))
    blocks = [serial_product(z[i:i + 1], mat) for i in range(m)]  # a row alone: same row
    assert np.max(np.abs(np.concatenate(blocks) - want)) <= 1e-13 * np.max(np.abs(want))
