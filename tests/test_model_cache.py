"""The model cache (pinmm.system.cache): a MobileManipulator built through it gives exactly the
numbers of a model built afresh by build_model (validated, uncached), shares no mutable state
with another one, and the cache hits only where the built model cannot differ."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from pinmm import MobileManipulator, ModelError, Params
from pinmm.system.build import build_model
from pinmm.system.cache import MODEL_CACHE, RIGID_FIELDS, ModelCache, cached_model
from pinmm.system.urdf import generate_urdf


@pytest.fixture
def cache():
    """The process's cache, emptied before and after the test."""
    MODEL_CACHE.clear()
    yield MODEL_CACHE
    MODEL_CACHE.clear()


def _states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-2, 2, 5), rng.uniform(-3, 3, 5)


def _same_numbers(model: pin.Model, ref: pin.Model, seed: int = 0) -> None:
    """M (CRBA), the nonlinear effects and every frame's placement of ``model`` equal those of
    ``ref`` exactly at random states (each model with its own data)."""
    d, dr = model.createData(), ref.createData()
    assert model.nframes == ref.nframes and list(model.names) == list(ref.names)
    for q, v in _states(20, seed):
        np.testing.assert_array_equal(pin.crba(model, d, q), pin.crba(ref, dr, q))
        np.testing.assert_array_equal(pin.nonLinearEffects(model, d, q, v),
                                      pin.nonLinearEffects(ref, dr, q, v))
        pin.framesForwardKinematics(model, d, q)
        pin.framesForwardKinematics(ref, dr, q)
        for k in range(model.nframes):
            np.testing.assert_array_equal(d.oMf[k].homogeneous, dr.oMf[k].homogeneous)


def test_cached_models_equal_an_uncached_build(cache):
    rng = np.random.default_rng(3)
    for _ in range(4):
        p = Params(m_B=rng.uniform(10, 30), l1=rng.uniform(0.5, 1.2), c=rng.uniform(-0.3, 0.3),
                   g=rng.uniform(5, 15))
        ref = build_model(p)  # generated, validated, never cached
        for _ in range(2):  # a miss, then a hit
            mm = MobileManipulator(p)
            assert mm.model == ref.model
            _same_numbers(mm.model, ref.model)
            np.testing.assert_array_equal(mm.model.gravity.linear, [0.0, -p.g, 0.0])
            assert mm.urdf_text == ref.text and mm.urdf_source == ref.source
            assert mm.urdf_names == ref.names
            assert mm._fid == ref.frame_ids
    assert cache.hits == 4 and cache.misses == 4


def test_two_manipulators_from_the_cache_share_no_mutable_state(cache):
    p = Params()
    ref = build_model(p)
    a, b = MobileManipulator(p), MobileManipulator(p)
    assert cache.hits == 1
    assert a.model is not b.model and a.data is not b.data
    assert a._model0 is not b._model0 and a._data0 is not b._data0
    assert a.urdf_names is not b.urdf_names and a._fid is not b._fid
    q = np.array([0.1, -0.02, 0.05, 1.1, -0.7])
    qd = np.array([0.4, 0.1, -0.3, 0.8, 0.2])
    M_b, h_b, ee_b = b.mass_matrix(q), b.bias_forces(q, qd), b.end_effector(q)
    # change everything mutable of a: its model (inertia, placement, gravity), its dicts
    a.model.inertias[2] = pin.Inertia.Random()
    a.model.jointPlacements[3] = pin.SE3.Random()
    a.model.gravity = pin.Motion.Zero()
    a.urdf_names["link1"] = "x"
    a._fid["end_effector"] = 0
    a.mass_matrix(q)  # writes a's data
    np.testing.assert_array_equal(b.mass_matrix(q), M_b)
    np.testing.assert_array_equal(b.bias_forces(q, qd), h_b)
    np.testing.assert_array_equal(b.end_effector(q), ee_b)
    c = MobileManipulator(p)  # a third from the cache: as built, not as a changed it
    assert cache.hits == 2
    assert c.model == ref.model and c.urdf_names == ref.names
    _same_numbers(c.model, ref.model)
    np.testing.assert_array_equal(c.mass_matrix(q), M_b)


def test_only_a_rigid_body_field_or_gravity_misses(cache):
    p = Params()
    MobileManipulator(p)
    for name in ("k1", "k2", "c1", "c2", "U0", "wavelength", "v", "v_f"):
        MobileManipulator(dataclasses.replace(p, **{name: getattr(p, name) * 1.1}))
    assert cache.misses == 1 and cache.hits == 8
    fields = {f.name for f in dataclasses.fields(Params)}
    assert set(RIGID_FIELDS) < fields
    for name in RIGID_FIELDS + ("g",):
        q = dataclasses.replace(p, **{name: getattr(p, name) * 1.05})
        mm = MobileManipulator(q)
        assert mm.model == build_model(q).model, name
    assert cache.misses == 1 + len(RIGID_FIELDS) + 1


def test_the_generated_urdf_enters_the_rigid_body_fields_only():
    """Why the key holds RIGID_FIELDS: the URDF text does not change with the other fields."""
    p = Params()
    text = generate_urdf(p)
    for f in dataclasses.fields(Params):
        if f.name in RIGID_FIELDS:
            continue
        q = dataclasses.replace(p, **{f.name: getattr(p, f.name) * 1.1 + 0.01})
        assert generate_urdf(q) == text, f.name


def test_signed_zero_gives_its_own_urdf(cache):
    a = MobileManipulator(Params(c=0.0))
    b = MobileManipulator(Params(c=-0.0))
    assert cache.misses == 2
    assert a.urdf_text == build_model(Params(c=0.0)).text
    assert b.urdf_text == build_model(Params(c=-0.0)).text


def test_a_urdf_file_is_read_on_every_call(cache, tmp_path):
    path = tmp_path / "mm.urdf"
    path.write_text(generate_urdf(Params()))
    a = MobileManipulator(urdf=path)
    MobileManipulator(urdf=path)
    assert cache.misses == 1 and cache.hits == 1
    assert a.urdf_source == str(path) and a.model == build_model(Params(), urdf=path).model
    # the file now holds other masses: built anew, and checked against params
    path.write_text(generate_urdf(Params(m1=5.0)))
    with pytest.raises(ModelError, match="m1"):
        MobileManipulator(urdf=path)
    mm = MobileManipulator(Params(m1=5.0), urdf=path)
    assert mm.model == build_model(Params(m1=5.0), urdf=path).model
    # the generated model and the file's are different entries (their sources differ)
    assert MobileManipulator().urdf_source == build_model(Params()).source


def test_errors_are_those_of_build_model_and_nothing_bad_is_cached(cache, tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'>")
    for _ in range(2):
        with pytest.raises(ModelError) as got:
            cached_model(Params(), bad)
        with pytest.raises(ModelError) as want:
            build_model(Params(), bad)
        assert str(got.value) == str(want.value)
    # the generated URDF with names it does not have is validated (no cache shortcut)
    with pytest.raises(ModelError) as got:
        cached_model(Params(), joints=("shoulder", "elbow"))
    with pytest.raises(ModelError) as want:
        build_model(Params(), joints=("shoulder", "elbow"))
    assert str(got.value) == str(want.value)
    assert len(cache) == 0


def test_least_recently_used_goes_first():
    c = ModelCache(maxsize=2)
    p1, p2, p3 = Params(m1=1.0), Params(m1=2.0), Params(m1=3.0)
    c.model(p1), c.model(p2), c.model(p1), c.model(p3)  # p2 is the least recently used
    assert (c.hits, c.misses, len(c)) == (1, 3, 2)
    c.model(p1)
    assert c.hits == 2
    c.model(p2)
    assert c.misses == 4
    with pytest.raises(ValueError, match="maxsize"):
        ModelCache(0)
