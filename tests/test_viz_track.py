"""The backend-neutral scene track (pinmm.viz.track) against the model's own kinematics:
the wheel centres on the road, the end effector where MobileManipulator.end_effector puts
it, the springs from the wheel centres to the axle points, the visuals where Pinocchio places
them; and both viewers draw that track (meshcat's recorded animation keys are its poses)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pinmm
from pinmm.viz import GROUND_OFFSET, Z_SPRING, SceneTrack


@pytest.fixture(scope="module")
def run():
    r = pinmm.simulate(pinmm.example_task(2), t_end=1.5, dt=0.01, progress=False)
    mm = pinmm.MobileManipulator(r.params)
    return r, mm, SceneTrack.from_result(r, mm)


def test_the_end_effector_is_the_models(run):
    r, mm, track = run
    expected = np.array([mm.end_effector(q) for q in r.q])
    np.testing.assert_allclose(track.ee, expected, rtol=0, atol=1e-12)
    k = [v.name for v in track.visuals].index("end_effector_0")  # the sphere's centre
    np.testing.assert_allclose(track.positions[:, k, :2], expected, rtol=0, atol=1e-12)


def test_the_wheel_centres_are_on_the_road(run):
    r, mm, track = run
    p = r.params
    road = pinmm.HarmonicRoad(p.U0, p.wavelength)  # the run's road, built independently
    X = np.column_stack([r.q[:, 0] - p.b, r.q[:, 0] + p.a - p.b])
    np.testing.assert_allclose(track.wheel_x, X, rtol=0, atol=1e-12)
    np.testing.assert_allclose(track.wheel_z, road.height(X.ravel()).reshape(X.shape),
                               rtol=0, atol=1e-9)
    wheels = [(k, v) for k, v in enumerate(track.visuals) if v.wheel is not None]
    assert sorted(v.wheel for _, v in wheels) == [0, 1]
    for k, v in wheels:  # the generated URDF's wheels: cylinders of radius WHEEL_RADIUS
        assert v.kind == "cylinder" and v.bottom == v.size[0]
        centre = track.positions[:, k, :2]
        Xi = X[:, v.wheel]
        np.testing.assert_allclose(centre[:, 0], Xi, rtol=0, atol=1e-12)
        np.testing.assert_allclose(centre[:, 1] - v.size[0] + GROUND_OFFSET, road.height(Xi),
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(track.spring_start[:, v.wheel], centre, rtol=0, atol=1e-12)


def test_the_springs_end_at_the_axle_points(run):
    r, mm, track = run
    for w, name in enumerate(("rear", "front")):
        axle = np.array([mm.frame_positions(q)[f"{name}_axle"] for q in r.q])
        np.testing.assert_allclose(track.spring_end[:, w], axle, rtol=0, atol=1e-12)
    # the pose maps the unit segment (0, 0)-(0, 1) along +Y onto start-end
    pos, wxyz, scale = track.spring_poses()
    for i in (0, 57, len(r.t) - 1):
        for w in (0, 1):
            R = pin.Quaternion(*wxyz[i, w]).toRotationMatrix()  # (w, x, y, z)
            top = pos[i, w] + R @ (scale[i, w] * np.array([0.0, 1.0, 0.0]))
            np.testing.assert_allclose(top[:2], track.spring_end[i, w], rtol=0, atol=1e-12)
            assert pos[i, w, 2] == Z_SPRING and top[2] == pytest.approx(Z_SPRING, abs=1e-15)


def test_the_visuals_are_where_pinocchio_places_them(run):
    r, mm, track = run
    gmodel = pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL)
    gdata, data = gmodel.createData(), mm.model.createData()
    i = 91
    pin.framesForwardKinematics(mm.model, data, r.q[i])
    pin.updateGeometryPlacements(mm.model, data, gmodel, gdata)
    T = track.homogeneous(i)
    for k, v in enumerate(track.visuals):
        M = gdata.oMg[k]
        np.testing.assert_allclose(T[k, :3, :3], M.rotation, rtol=0, atol=1e-15)
        quat = pin.Quaternion(*track.wxyz[i, k]).toRotationMatrix()
        np.testing.assert_allclose(quat, M.rotation, rtol=0, atol=1e-12)
        if v.wheel is None:
            np.testing.assert_allclose(T[k, :3, 3], M.translation, rtol=0, atol=1e-15)


def test_the_target_line_and_the_trace(run):
    r, mm, track = run
    line = track.target_line(-1.0, 3.0)
    np.testing.assert_allclose(line[:, 1], 0.35 * line[:, 0] + 0.4, rtol=0, atol=1e-15)
    b = track.trace_bounds(40)
    assert b[0] == 0 and b[-1] == len(r.t) - 1 and len(b) == 41 and np.all(np.diff(b) > 0)
    road = track.road_polyline(0.0, 1.0)
    p = r.params
    np.testing.assert_allclose(road[:, 1] + GROUND_OFFSET,
                               p.U0 * np.sin(2 * math.pi * road[:, 0] / p.wavelength),
                               rtol=0, atol=1e-12)
    assert road[1, 0] - road[0, 0] == pytest.approx(min(0.02, p.wavelength / 48), abs=1e-15)


def test_airborne_wheels_are_drawn_at_their_own_heights(run):
    r, mm, track = run
    Z = track.wheel_z + np.array([0.03, 0.0])  # the rear wheel 3 cm above the road
    up = SceneTrack.from_configurations(mm, r.t, r.q, road=r.road, wheel_z=Z)
    k = next(k for k, v in enumerate(up.visuals) if v.wheel == 0)
    np.testing.assert_allclose(up.positions[:, k, 1] - track.positions[:, k, 1], 0.03,
                               rtol=0, atol=1e-12)


def test_meshcat_animates_the_tracks_poses(run):
    """The meshcat scene's animation keys are the track's poses: the end-effector sphere's
    transform at each sample is the track's, hence MobileManipulator.end_effector's."""
    pytest.importorskip("meshcat")
    import umsgpack
    from pinmm.viz.export import record_scene
    r, mm, track = run
    messages, info = record_scene(r)
    anim = [umsgpack.unpackb(m) for m in messages]
    anim = [m for m in anim if m.get("type") == "set_animation"]
    assert len(anim) == 1
    clips = anim[0]["animations"]
    ee = next(c for c in clips if c["path"].endswith("visuals/end_effector_0"))
    tracks = ee["clip"]["tracks"]
    pos = next(tk for tk in tracks if tk["name"] == ".position")
    values = np.array([key["value"] for key in pos["keys"]])
    assert values.shape == (len(r.t), 3)
    np.testing.assert_allclose(values[:, :2], track.ee, rtol=0, atol=1e-12)


def test_the_drawn_model_of_other_params_keeps_the_models_system():
    """A model whose params are not the result's is built again with the result's params and
    keeps what it is (its deflection law and its user's force elements); a model with the
    result's params is drawn as it is."""
    from pinmm.system.forces import SpringDamper
    from pinmm.viz.track import drawn_model

    r = pinmm.simulate(pinmm.example_task(1), t_end=0.05, progress=False)
    extra = SpringDamper(300.0, 10.0, 0.1, pinmm.HarmonicRoad(0.03, 0.3), name="extra spring")
    mm = pinmm.MobileManipulator(pinmm.Params(l1=0.8), deflection="exact", forces=[extra])
    drawn = drawn_model(r, mm)
    assert drawn.params == r.params and drawn.deflection == "exact"
    assert [e.name for e in drawn.forces.user] == ["extra spring"]
    same = pinmm.MobileManipulator(r.params)
    assert drawn_model(r, same) is same
