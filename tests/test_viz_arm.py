"""The viewers with a real arm from a URDF (pinmm.viz.arm_visuals, SceneTrack, the meshcat scene
and its HTML export), MODEL.md "Real arms from a URDF".

The placements are compared with yourdfpy's own forward kinematics of the mounted URDF text
(its parser and its transforms, not Pinocchio's), composed in this file with the vehicle's
pose (x, y, psi) and each visual's <origin>; the simple shapes' ends with the joints' origins
from the same computation. The runs are trajectories built here (q over time, the end
effector from the model), not simulations. The UR5 of example-robot-data runs in a slow test
(skipped with a reason when the package is missing).
"""

from __future__ import annotations

import io
import math
import re
import types
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pinmm import Arm, InputError, MobileManipulator, ModelFileNotFoundError, Params
from pinmm.road import HarmonicRoad
from pinmm.system.arm import example_robot_urdf
from pinmm.viz import ROBOT_NODE, ROOT_NODE, SceneTrack
from pinmm.viz.arm_visuals import (FALLBACK_RADIUS, FALLBACK_SUFFIX, ArmVisualWarning,
                                   visual_geometry)
from pinmm.viz.export import export_html, record_scene, scene_html

from test_viz_common import (ROBOT, animation_tracks, decode, node_in_s, open_offline,
                             pinmm_servers, seek)

DATA = Path(__file__).parent / "data"
ARM3R = DATA / "arm3r.urdf"
LOCKED3 = {"base_yaw": 0.0, "wrist_roll": 0.7}
ARM3R_ARGS = dict(joints=("shoulder", "elbow", "wrist"), end_effector="tool", locked=LOCKED3,
                  mount_rpy=(-math.pi / 2, 0.0, 0.0))
ARM2R_ARGS = dict(joints=("shoulder", "elbow"), end_effector="tool",
                  locked={"base_yaw": 0.0, "wrist": 0.2, "wrist_roll": -0.4},
                  mount_rpy=(-math.pi / 2, 0.0, 0.0))
FIELD = Params(m_B=60, I_G=8, a=1.0, b=0.5, c=0.1, e=0.25, k1=6000, k2=6000, c1=300, c2=300)
UR5 = dict(joints=("shoulder_lift_joint", "elbow_joint", "wrist_1_joint"), end_effector="tool0",
           locked={"shoulder_pan_joint": 0.0, "wrist_2_joint": 0.4, "wrist_3_joint": -0.3},
           mount_rpy=(-math.pi / 2, 0.0, 0.0))


# ------------------------------------------------------------------ independent kinematics
def vehicle_pose(x, y, psi):
    """{S} <- {B}: translation (x, y, 0), rotation psi about Z (the PX-PY-RZ root)."""
    c, s = math.cos(psi), math.sin(psi)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = x, y
    return T


def yourdfpy_model(mm):
    import yourdfpy
    return yourdfpy.URDF.load(io.BytesIO(mm.urdf_text.encode("utf-8")), load_meshes=False,
                              build_collision_scene_graph=False)


def link_poses(urdf, mm, q):
    """{link: {S} <- link (4, 4)} by yourdfpy's forward kinematics of the mounted URDF at the
    arm angles q[3:] and the locked values, composed with the vehicle's pose."""
    cfg = dict(mm.arm.locked)
    cfg.update(zip(mm.arm.joints, q[3:]))
    urdf.update_cfg(cfg)
    S_B = vehicle_pose(*q[:3])
    return {name: S_B @ urdf.get_transform(name, "vehicle") for name in urdf.link_map}


def visual_poses(urdf, mm, q):
    """{Pinocchio geometry name (<link>_<k>): {S} <- visual (4, 4)} of the URDF's visuals."""
    links = link_poses(urdf, mm, q)
    out = {}
    for name, link in urdf.link_map.items():
        for k, vis in enumerate(link.visuals):
            origin = np.eye(4) if vis.origin is None else vis.origin
            out[f"{name}_{k}"] = links[name] @ origin
    return out


def random_states(rng, n, count):
    for _ in range(count):
        yield np.concatenate([rng.uniform(-2, 2, 1), rng.uniform(-0.2, 0.2, 1),
                              rng.uniform(-0.5, 0.5, 1), rng.uniform(-np.pi, np.pi, n)])


def trajectory(mm, N=41, t_end=2.0):
    """A run-like object of the model: q over time (the vehicle heaving and pitching, the arm
    swinging), the end effector from the model, on the paper's road."""
    t = np.linspace(0.0, t_end, N)
    n = mm.model.nq - 3
    q = np.column_stack([0.4 * t, 0.02 * np.sin(5 * t), 0.05 * np.sin(3 * t),
                         *[0.4 + 0.3 * k + 0.2 * np.sin((k + 1) * t) for k in range(n)]])
    ee = np.array([mm.end_effector(qi) for qi in q])
    task = types.SimpleNamespace(alpha=0.0, beta=1.0, name="arm test",
                                 describe=lambda: "Y = 1 m")
    return types.SimpleNamespace(t=t, q=q, ee=ee, desired=ee.copy(), params=mm.params, task=task,
                                 road=HarmonicRoad(0.01, 0.5), interaction=True, elbow=1,
                                 contact=None, status="finished", message="")


def assert_poses(track, expected, i, tol=1e-12):
    """Each visual of ``track`` named in ``expected`` is at its expected pose at sample i."""
    names = [v.name for v in track.visuals]
    for name, T in expected.items():
        k = names.index(name)
        np.testing.assert_allclose(track.positions[i, k], T[:3, 3], rtol=0, atol=tol,
                                   err_msg=name)
        np.testing.assert_allclose(track.rotations[i, k], T[:3, :3], rtol=0, atol=tol,
                                   err_msg=name)


def arm_visual_names(mm):
    return {f"{link.get('name')}_{k}" for link in ET.fromstring(mm.arm.text).findall("link")
            for k, _ in enumerate(link.findall("visual"))}


@pytest.fixture(scope="module")
def arm3r():
    return MobileManipulator(FIELD, arm=Arm.from_urdf(ARM3R, **ARM3R_ARGS))


# ------------------------------------------------------------------ the test arm (no meshes)
def test_the_test_arms_own_shapes_are_drawn_without_a_message(arm3r):
    """arm3r.urdf has no meshes: its cylinders and boxes are drawn as the URDF gives them
    (kinds and sizes read here from the file), with no simple shape added and no message."""
    geometry = visual_geometry(arm3r)
    assert geometry.notes == () and geometry.fallbacks == ()
    track = SceneTrack.from_configurations(arm3r, np.zeros(1), np.zeros((1, 6)))
    kinds = {v.name: (v.kind, v.size) for v in track.visuals}
    for link in ET.parse(ARM3R).getroot().findall("link"):
        for k, vis in enumerate(link.findall("visual")):
            shape = vis.find("geometry")[0]
            kind, size = kinds[f"{link.get('name')}_{k}"]
            assert kind == shape.tag
            if kind == "box":
                assert size == pytest.approx([float(v) for v in shape.get("size").split()],
                                             abs=1e-15)
            else:
                assert size == pytest.approx((float(shape.get("radius")),
                                              float(shape.get("length"))), abs=1e-15)
    assert set(track.points) >= {"joint1", "joint2", "joint3", "end_effector"}


@pytest.mark.parametrize("args", [ARM3R_ARGS, ARM2R_ARGS], ids=["3R", "2R"])
def test_visuals_are_at_yourdfpys_placements(args):
    """Every visual (the arm's, the locked links' at their locked angle, the vehicle's body)
    equals yourdfpy's forward kinematics of the mounted URDF at random q, to 1e-12 m / 1e-12;
    the recorded meshcat animation keys are those poses too."""
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(ARM3R, **args))
    urdf = yourdfpy_model(mm)
    rng = np.random.default_rng(19)
    qs = np.array(list(random_states(rng, mm.model.nq - 3, 12)))
    track = SceneTrack.from_configurations(mm, np.arange(len(qs), dtype=float), qs)
    arm_names = arm_visual_names(mm)
    for i, q in enumerate(qs):
        expected = {k: v for k, v in visual_poses(urdf, mm, q).items()
                    if k in arm_names or k.startswith("vehicle")}
        assert arm_names <= set(expected)
        assert_poses(track, expected, i)
        # the joints' and the end effector's points are yourdfpy's too
        links = link_poses(urdf, mm, q)
        for j, name in enumerate(mm.arm.links, start=1):
            np.testing.assert_allclose(track.points[f"joint{j}"][i], links[name][:2, 3],
                                       rtol=0, atol=1e-12)
        np.testing.assert_allclose(track.points["end_effector"][i],
                                   links[mm.arm.end_effector][:2, 3], rtol=0, atol=1e-12)
    # the locked angles move the locked links: the hand with wrist_roll at 0.7 is not at 0
    if "wrist_roll" in args["locked"] and args["locked"]["wrist_roll"]:
        other = dict(args, locked={**args["locked"], "wrist_roll": 0.0})
        mm0 = MobileManipulator(FIELD, arm=Arm.from_urdf(ARM3R, **other))
        t0 = SceneTrack.from_configurations(mm0, np.zeros(1), qs[:1])
        k = [v.name for v in track.visuals].index("hand_0")
        assert np.max(np.abs(t0.rotations[0, k] - track.rotations[0, k])) > 0.1

    run = trajectory(mm)
    messages, info = record_scene(run, model=mm)
    assert info["notes"] == [] and info["arm"]["joints"] == list(args["joints"])
    tracks = animation_tracks(messages)
    drawn = SceneTrack.from_configurations(mm, run.t, run.q)
    for i in (0, len(run.t) // 2, len(run.t) - 1):
        for name, T in visual_poses(urdf, mm, run.q[i]).items():
            if name not in arm_names:
                continue
            pos = np.array(tracks[f"{ROOT_NODE}/{ROBOT_NODE}/{name}"][".position"])
            np.testing.assert_allclose(pos[i], T[:3, 3], rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(drawn.ee[i], run.ee[i], rtol=0, atol=1e-12)


# ------------------------------------------------------------------ visuals that do not load
def broken_arm(tmp_path: Path) -> Path:
    """arm3r.urdf with visuals that cannot load: upper_arm's mesh file is missing, forearm's
    has a format meshcat does not read, wrist_link's is not a mesh at all, the hand's is a
    package:// file of no folder, and base_link and turret (the links fixed to the mount)
    lose their visuals."""
    (tmp_path / "notes.xyz").write_text("not a mesh\n")
    (tmp_path / "corrupt.stl").write_bytes(b"\x00garbage, not an STL file\x01" * 3)
    root = ET.parse(ARM3R).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    for name, filename in (("upper_arm", "missing.stl"), ("forearm", "notes.xyz"),
                           ("wrist_link", "corrupt.stl"),
                           ("hand", "package://no_such_pkg/meshes/hand.stl")):
        geometry = links[name].find("visual/geometry")
        for child in list(geometry):
            geometry.remove(child)
        ET.SubElement(geometry, "mesh", filename=filename)
    for name in ("base_link", "turret"):
        for vis in links[name].findall("visual"):
            links[name].remove(vis)
    path = tmp_path / "broken.urdf"
    ET.ElementTree(root).write(path)
    return path


def test_visuals_that_do_not_load_are_simple_shapes_with_a_message(tmp_path):
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(broken_arm(tmp_path), **ARM3R_ARGS))
    geometry = visual_geometry(mm)
    notes = "\n".join(geometry.notes)
    assert "arm link 'upper_arm': mesh file 'missing.stl' not found" in notes
    assert str(tmp_path) in notes  # where it was looked for
    assert re.search(r"arm link 'forearm': mesh format '\.xyz' of .*notes\.xyz' is not one the "
                     r"viewers load \(\.dae, \.obj, \.stl\)", notes)
    assert re.search(r"arm link 'wrist_link': mesh file .*corrupt\.stl' (could not be read|"
                     r"has no triangles)", notes)
    assert re.search(r"arm link 'hand': mesh file 'package://no_such_pkg/meshes/hand\.stl' "
                     r"not found \(no folder 'no_such_pkg'", notes)
    assert "arm links 'base_link', 'turret': no visual in the URDF; drawn as a simple " \
           "cylinder from the arm base (c, e) to joint 'shoulder'" in notes
    assert "drawn as a simple cylinder from joint 'shoulder' to joint 'elbow'" in notes
    assert "drawn as a simple cylinder from joint 'wrist' to the end effector 'tool'" in notes
    assert len(geometry.notes) == 5  # one per visual lost, one for the bodies without any
    assert set(geometry.fallbacks) == {f"{n}{FALLBACK_SUFFIX}" for n in
                                       ("base_link", "upper_arm", "forearm", "wrist_link")}

    # each simple shape spans its two joints (yourdfpy's), at random q
    urdf = yourdfpy_model(mm)
    rng = np.random.default_rng(3)
    qs = np.array(list(random_states(rng, 3, 6)))
    track = SceneTrack.from_configurations(mm, np.arange(6.0), qs)
    assert track.notes == geometry.notes
    ends = {"base_link": (None, "upper_arm"), "upper_arm": ("upper_arm", "forearm"),
            "forearm": ("forearm", "wrist_link"), "wrist_link": ("wrist_link", "tool")}
    index = {v.name: k for k, v in enumerate(track.visuals)}
    for i, q in enumerate(qs):
        links = link_poses(urdf, mm, q)
        S_B = vehicle_pose(*q[:3])
        for body, (a, b) in ends.items():
            k = index[body + FALLBACK_SUFFIX]
            v = track.visuals[k]
            assert v.kind == "cylinder" and v.size[0] == FALLBACK_RADIUS
            start = (S_B @ [mm.params.c, mm.params.e, 0.0, 1.0])[:3] if a is None \
                else links[a][:3, 3]
            end = links[b][:3, 3]
            axis = track.rotations[i, k][:, 2] * v.size[1] / 2
            np.testing.assert_allclose(track.positions[i, k] - axis, start, rtol=0, atol=1e-12)
            np.testing.assert_allclose(track.positions[i, k] + axis, end, rtol=0, atol=1e-12)

    # the meshcat scene draws them and says why, as a warning and in the page
    run = trajectory(mm, N=11)
    with pytest.warns(ArmVisualWarning) as caught:
        messages, info = record_scene(run, model=mm)
    assert [str(w.message) for w in caught] == list(geometry.notes)
    assert info["notes"] == list(geometry.notes)
    objects = {c["path"] for c in decode(messages) if c["type"] == "set_object"}
    for name in geometry.fallbacks:
        assert f"{ROOT_NODE}/{ROBOT_NODE}/{name}" in objects
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmVisualWarning)
        page = scene_html(run, model=mm)
    assert "mesh file &#x27;missing.stl&#x27; not found" in page


# ------------------------------------------------------------------ which model draws a run
def test_a_urdf_arms_run_needs_its_model(arm3r):
    run = trajectory(arm3r, N=5)
    with pytest.raises(InputError, match=r"result\.q has 6 columns: a run of a URDF arm of 3 "
                                         r"joints; pass its model"):
        record_scene(run)
    two = MobileManipulator(FIELD, arm=Arm.from_urdf(ARM3R, **ARM2R_ARGS))
    with pytest.raises(InputError, match=r"result\.q has 6 columns .* the model has 5"):
        record_scene(run, model=two)
    with pytest.raises(InputError, match=r"result\.q has 6 columns .* the model has 5"):
        record_scene(run, model=MobileManipulator(FIELD))
    # a model with other parameters: the result's parameters with the model's arm
    other = MobileManipulator(Params(), arm=arm3r.arm)
    _, info = record_scene(run, model=other)
    assert info["arm"]["file"] == "arm3r.urdf"


def test_the_paper_models_geometry_is_pinocchios_of_its_urdf():
    import pinocchio as pin
    mm = MobileManipulator(Params())
    g = visual_geometry(mm)
    ref = pin.buildGeomFromUrdfString(mm.model, mm.urdf_text, pin.VISUAL)
    assert g.notes == () and g.urdf_text == mm.urdf_text
    assert [o.name for o in g.gmodel.geometryObjects] == [o.name for o in ref.geometryObjects]
    for a, b in zip(g.gmodel.geometryObjects, ref.geometryObjects):
        assert a.placement == b.placement and a.parentJoint == b.parentJoint


# ------------------------------------------------------------------ the UR5's meshes
def _robot(name: str) -> Path:
    try:
        return example_robot_urdf(name)
    except ModelFileNotFoundError as exc:
        pytest.skip(f"example-robot-data is not installed (pip install 'pinmm[robots]'): {exc}")


@pytest.mark.slow
def test_the_ur5s_meshes_load_and_are_placed_like_yourdfpys():
    """The UR5 of example-robot-data: every link's .dae mesh loads (no message, no simple
    shape; yourdfpy's own loader reads each one), meshcat gets each as a mesh file, and every
    visual is at yourdfpy's placement at random q with wrist_2 and wrist_3 locked off zero."""
    import yourdfpy
    path = _robot("ur_description/urdf/ur5_robot.urdf")
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(path, **UR5))
    geometry = visual_geometry(mm)
    assert geometry.notes == () and geometry.fallbacks == ()
    names = arm_visual_names(mm)
    assert len(names) == 7
    loaded = yourdfpy.URDF.load(io.BytesIO(mm.urdf_text.encode("utf-8")), load_meshes=True,
                                build_collision_scene_graph=False)
    meshes = {o.name: o for o in geometry.gmodel.geometryObjects if o.name in names}
    assert set(meshes) == names
    # yourdfpy's loader reads triangles from each of the seven .dae files
    read = {k.split(".dae")[0] for k, g in loaded.scene.geometry.items()
            if ".dae" in k and len(g.faces) > 0}
    assert read == {Path(o.meshPath).stem for o in meshes.values()}
    assert all(o.meshPath.endswith(".dae") for o in meshes.values())
    urdf = yourdfpy_model(mm)
    rng = np.random.default_rng(7)
    qs = np.array(list(random_states(rng, 3, 8)))
    track = SceneTrack.from_configurations(mm, np.arange(8.0), qs)
    for i, q in enumerate(qs):
        assert_poses(track, {k: v for k, v in visual_poses(urdf, mm, q).items() if k in names},
                     i)
    run = trajectory(mm, N=11)
    before = pinmm_servers()
    messages, info = record_scene(run, model=mm)
    assert pinmm_servers() == before and info["notes"] == []
    files = {c["path"]: c["object"] for c in decode(messages) if c["type"] == "set_object"}
    for name in names:
        obj = files[f"{ROOT_NODE}/{ROBOT_NODE}/{name}"]
        assert obj["object"]["type"] == "_meshfile_object"
        assert obj["object"]["format"] == "dae"
        assert obj["object"]["data"] == Path(meshes[name].meshPath).read_text(encoding="utf-8")


# ------------------------------------------------------------------ the command line
def test_pinmm_animate_draws_the_arm_of_the_model_options(tmp_path, monkeypatch, capsys):
    """``pinmm animate --arm ...`` builds the arm from its options, runs with it (simulate
    replaced here by a trajectory of the model it is given) and draws it; each visual drawn
    as a simple shape is a ``note:`` line."""
    import argparse
    import sys as _sys
    import pinmm.cli.view as view
    import pinmm.simulate  # noqa: F401  (the attribute pinmm.simulate is the function)
    seen = {}

    def fake_simulate(task, params, **kw):
        seen.update(kw, params=params)
        return trajectory(kw["model"], N=7)
    monkeypatch.setattr(_sys.modules["pinmm.simulate"], "simulate", fake_simulate)
    out = tmp_path / "arm.html"
    argv = ["--arm", str(broken_arm(tmp_path)), "--joints", "shoulder,elbow,wrist",
            "--lock", "base_yaw=0,wrist_roll=0.7", "--mount-rpy=-1.5707963267948966,0,0",
            "--end-effector", "tool", "--set", "m_B=60", "--t-end", "1", "--html", str(out)]
    args = view.add_animate_arguments(argparse.ArgumentParser()).parse_args(argv)
    assert view.cli_animate(args) == 0
    mm = seen["model"]
    assert mm.arm.joints == ("shoulder", "elbow", "wrist") and mm.arm.locked == LOCKED3
    assert seen["params"].m_B == 60 and mm.params.m_B == 60
    printed = capsys.readouterr().out
    notes = [line for line in printed.splitlines() if line.startswith("note: arm link")]
    assert notes == [f"note: {n}" for n in visual_geometry(mm).notes] and len(notes) == 5
    page = out.read_text(encoding="utf-8")
    assert "upper_arm_fallback" in page and "broken.urdf" in page


# ------------------------------------------------------------------ in a browser
def _triangles(page, path):
    """The number of vertices of the meshes three.js holds under a scene node."""
    return page.evaluate("""(path) => {
        let n = 0;
        viewer.scene_tree.find(path).object.traverse(o => {
            if (o.isMesh && o.geometry && o.geometry.attributes.position)
                n += o.geometry.attributes.position.count;
        });
        return n;
    }""", path)


@pytest.mark.browser
def test_the_arms_page_in_a_browser(browser, tmp_path):  # noqa: F811
    """The exported page of the arm with visuals that do not load: it loads offline without
    errors, the simple shapes are meshes in three.js, every arm node sits where the track
    (hence yourdfpy, above) puts it, and the panel shows the messages."""
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(broken_arm(tmp_path), **ARM3R_ARGS))
    run = trajectory(mm, N=21)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmVisualWarning)
        path = export_html(run, tmp_path / "arm.html", model=mm)
    page = open_offline(browser, path)
    try:
        assert page.errors == []
        panel = page.inner_text("#pinmm-panel")
        for note in visual_geometry(mm).notes:
            assert note in panel
        track = SceneTrack.from_configurations(mm, run.t, run.q)
        names = [v.name for v in track.visuals]
        arm = [n for n in names if n in arm_visual_names(mm) or n.endswith(FALLBACK_SUFFIX)]
        assert len(arm) == 4  # every arm visual is lost: the four bodies are simple shapes
        for name in arm:
            assert _triangles(page, ROBOT + [name]) > 0, name
        for i in (0, 10, 20):
            seek(page, float(run.t[i]))
            for name in arm:
                pos = np.array(node_in_s(page, ROBOT + [name]))
                np.testing.assert_allclose(pos, track.positions[i, names.index(name)], rtol=0,
                                           atol=2e-6, err_msg=name)
    finally:
        page.close()


@pytest.mark.slow
@pytest.mark.browser
def test_the_ur5s_meshes_load_in_a_browser(browser, tmp_path):  # noqa: F811
    """The UR5's .dae meshes, embedded in the page, are parsed by three.js: each of the seven
    arm nodes holds triangles, and the page logs no error."""
    path = _robot("ur_description/urdf/ur5_robot.urdf")
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(path, **UR5))
    page = open_offline(browser, export_html(trajectory(mm, N=5), tmp_path / "ur5.html",
                                             model=mm))
    try:
        assert page.errors == []
        for name in sorted(arm_visual_names(mm)):
            assert _triangles(page, ROBOT + [name]) > 100, name
    finally:
        page.close()


# ------------------------------------------------------------------ the live viewer
def test_the_live_viewer_shows_and_animates_an_arm(arm3r, tmp_path):
    """Viewer(model=...) of a URDF arm: show(q) takes its 3 + n coordinates (5 are refused),
    animate sends every arm visual, export_html writes the same scene; the server it started
    is gone afterwards."""
    from pinmm import viz
    before = pinmm_servers()
    run = trajectory(arm3r, N=9)
    with viz.Viewer(model=arm3r, port=0) as v:
        with pytest.raises(InputError, match="q"):
            v.show(np.zeros(5))
        v.show(run.q[3])
        shown = {c["path"] for c in decode(v._recorder.messages) if c["type"] == "set_object"}
        for name in arm_visual_names(arm3r):
            assert f"{ROOT_NODE}/{ROBOT_NODE}/{name}" in shown
        v.animate(run)
        tracks = animation_tracks(v._recorder.messages)
        urdf = yourdfpy_model(arm3r)
        expected = visual_poses(urdf, arm3r, run.q[5])
        for name in arm_visual_names(arm3r):
            pos = tracks[f"{ROOT_NODE}/{ROBOT_NODE}/{name}"][".position"][5]
            np.testing.assert_allclose(pos, expected[name][:3, 3], rtol=0, atol=1e-12)
        path = v.export_html(run, tmp_path / "live.html")
        assert "shoulder, elbow, wrist" in path.read_text(encoding="utf-8")
    assert pinmm_servers() == before


def test_a_mesh_loads_and_its_scale_reaches_meshcat(tmp_path):
    """A link whose visual is an STL file beside the URDF with <mesh scale="2 3 4">: it loads
    (no message), is a mesh visual at yourdfpy's placement, and meshcat scales it by (2, 3, 4)
    (the animation's scale keys), as Pinocchio's own display does."""
    import pinocchio as pin
    import trimesh
    trimesh.creation.box(extents=(0.05, 0.05, 0.3)).export(tmp_path / "arm.stl")
    root = ET.parse(ARM3R).getroot()
    link = next(el for el in root.findall("link") if el.get("name") == "upper_arm")
    geometry = link.find("visual/geometry")
    for child in list(geometry):
        geometry.remove(child)
    ET.SubElement(geometry, "mesh", filename="arm.stl", scale="2 3 4")
    ET.ElementTree(root).write(tmp_path / "scaled.urdf")
    mm = MobileManipulator(FIELD, arm=Arm.from_urdf(tmp_path / "scaled.urdf", **ARM3R_ARGS))
    assert visual_geometry(mm).notes == ()
    run = trajectory(mm, N=5)
    track = SceneTrack.from_configurations(mm, run.t, run.q)
    k = [v.name for v in track.visuals].index("upper_arm_0")
    v = track.visuals[k]
    assert v.kind == "mesh" and v.size == (str(tmp_path / "arm.stl"), (2.0, 3.0, 4.0))
    urdf = yourdfpy_model(mm)
    assert_poses(track, {"upper_arm_0": visual_poses(urdf, mm, run.q[2])["upper_arm_0"]}, 2)
    messages, _ = record_scene(run, model=mm)
    keys = animation_tracks(messages)[f"{ROOT_NODE}/{ROBOT_NODE}/upper_arm_0"]
    np.testing.assert_allclose(keys[".scale"], np.tile([2.0, 3.0, 4.0], (5, 1)), rtol=0, atol=0)
    q = np.array(keys[".quaternion"][2])  # x, y, z, w: the rotation alone, not the scale
    R = pin.Quaternion(q[3], *q[:3]).matrix()
    np.testing.assert_allclose(R, track.rotations[2, k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(keys[".position"][2], track.positions[2, k], rtol=0, atol=1e-12)
