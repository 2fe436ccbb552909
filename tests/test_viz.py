"""The viewer's scene and its offline HTML export, checked on the meshcat commands pinmm
sends (no browser: see test_viz_browser.py for what a browser shows).

The wheels: the model's wheels are weightless and follow the road (MODEL.md), so in every
frame each wheel's bottom must be on the drawn road, U(X_i) - GROUND_OFFSET at its nominal
position X_i, or at the wheel heights of the result's contact record when it has one.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from pinmm import viz
from pinmm.errors import InputError, OutputError
from pinmm.results import ContactRecord
from pinmm.system.model import MobileManipulator
from pinmm.system.urdf import BODY_HEIGHT, WHEEL_RADIUS, generate_urdf
from pinmm.viz.export import record_scene

from test_viz_common import REPO, animation_tracks, pinmm_servers

WHEELS = {"rear_wheel_0": 0, "front_wheel_0": 1}


@pytest.fixture(scope="module")
def html_path(result, tmp_path_factory):  # noqa: F811
    return viz.export_html(result, tmp_path_factory.mktemp("viz") / "example1.html")


@pytest.fixture(scope="module")
def recorded(result):  # noqa: F811
    return record_scene(result)


def _road(params, X):
    """The paper's road, computed here from its definition: U0 sin(2 pi X / lambda) [m]."""
    return params.U0 * np.sin(2.0 * np.pi * np.asarray(X) / params.wavelength)


def _nominal_wheel_x(params, q):
    return np.column_stack([q[:, 0] - params.b, q[:, 0] + params.a - params.b])


def _with_wheel_heights(result, Z):  # noqa: F811
    """``result`` with a contact record of wheel heights Z (N, 2) [m] (as an airborne-wheel run
    under unilateral contact has)."""
    n = result.t.size
    return dataclasses.replace(result, contact=ContactRecord(np.ones((n, 2), bool), Z, (),
                                                             np.zeros(2)))


# ----------------------------------------------------------------------------- HTML file
def test_export_html_is_self_contained(html_path):
    text = html_path.read_text(encoding="utf-8")
    assert len(text) > 500_000  # meshcat's viewer (three.js) is embedded
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    # nothing is loaded from elsewhere: no external script, stylesheet, import or fetch
    assert not re.search(r"<script[^>]+src=", text, re.I)
    assert not re.search(r"<link[^>]+href=", text, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?https?:", text, re.I)
    assert "fetch(\"data:" not in text  # commands are decoded synchronously, not fetched


def test_export_needs_no_server(result, tmp_path):  # noqa: F811
    before = pinmm_servers()
    path = viz.export_html(result, tmp_path / "a.html", follow=False, title="T<1>")
    assert path.is_file() and "T&lt;1&gt;" in path.read_text(encoding="utf-8")
    assert pinmm_servers() == before


def test_export_errors(result, tmp_path):  # noqa: F811
    with pytest.raises(InputError, match="SimulationResult"):
        viz.export_html(object(), tmp_path / "x.html")
    with pytest.raises(InputError, match="MobileManipulator"):
        viz.export_html(result, tmp_path / "y.html", model="robot")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("bad", [123, 1.5, None, ["a.html"]])
def test_export_path_of_the_wrong_type_is_an_input_error(result, bad):  # noqa: F811
    import pinmm
    for export in (viz.export_html, pinmm.export_html):
        with pytest.raises(InputError, match=r"path = .* is invalid: must be a str or "
                                             r"os\.PathLike naming the HTML file"):
            export(result, bad)


def test_export_follows_the_output_path_rule(result, tmp_path):  # noqa: F811
    """One rule for every file pinmm writes: no folder is created; a missing folder is an
    OutputError naming it (the first missing one); an empty path an InputError; a folder
    given as the file an OutputError."""
    with pytest.raises(OutputError, match=re.escape(f"the folder {str(tmp_path / 'no')!r} "
                                                    "does not exist")):
        viz.export_html(result, tmp_path / "no" / "such" / "a.html")
    assert not (tmp_path / "no").exists()
    with pytest.raises(InputError, match="empty"):
        viz.export_html(result, "")
    with pytest.raises(OutputError, match="folder"):
        viz.export_html(result, tmp_path)
    assert not list(tmp_path.iterdir())


# ----------------------------------------------------------------------------- scene data
def test_wheels_sit_on_the_road_in_every_frame(result, recorded):  # noqa: F811
    messages, info = recorded
    p = result.params
    assert info["wheels"] == WHEELS
    tracks = animation_tracks(messages)
    X_nominal = _nominal_wheel_x(p, result.q)
    for name, w in WHEELS.items():
        pos = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/{name}"][".position"])
        assert pos.shape == (result.t.size, 3)
        # at the nominal wheel position, its bottom (centre - radius) on the drawn road
        assert np.abs(pos[:, 0] - X_nominal[:, w]).max() < 1e-9
        bottom = pos[:, 1] - WHEEL_RADIUS
        road = _road(p, pos[:, 0]) - viz.GROUND_OFFSET
        assert np.abs(bottom - road).max() < 1e-9
    # the road does move under the wheels (a rigid wheel on the body would not follow it)
    U = _road(p, X_nominal)
    assert np.ptp(U[:, 0]) > 1.5 * p.U0


def test_wheels_follow_the_results_wheel_heights(result):  # noqa: F811
    """A result with ``contact.wheel_heights`` (N, 2) [m] (airborne wheels) puts the wheels
    there."""
    p = result.params
    X = _nominal_wheel_x(p, result.q)
    Z = _road(p, X)
    Z[:, 0] += 0.04 * np.clip(np.sin(2 * np.pi * result.t), 0.0, None)  # rear wheel hops
    messages, info = record_scene(_with_wheel_heights(result, Z))
    tracks = animation_tracks(messages)
    for name, w in WHEELS.items():
        pos = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/{name}"][".position"])
        assert np.abs(pos[:, 1] - WHEEL_RADIUS - (Z[:, w] - viz.GROUND_OFFSET)).max() < 1e-9
    rear = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/rear_wheel_0"][".position"])
    assert (rear[:, 1] - WHEEL_RADIUS - (_road(p, X[:, 0]) - viz.GROUND_OFFSET)).max() > 0.035


def test_wheel_heights_are_checked(result):  # noqa: F811
    with pytest.raises(InputError, match=r"wheel_heights has shape \(3, 2\), expected \(201, 2\)"):
        record_scene(_with_wheel_heights(result, np.zeros((3, 2))))
    Z = np.zeros((result.t.size, 2))
    Z[5, 1] = np.nan
    with pytest.raises(InputError, match="wheel_heights contains non-finite"):
        record_scene(_with_wheel_heights(result, Z))


def _rotate_z(quat, v):
    """v (3,) rotated by the unit quaternion [x, y, z, w]."""
    x, y, z, w = quat
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return R @ v


def test_springs_join_wheel_centre_and_axle_point(result, recorded):  # noqa: F811
    messages, _ = recorded
    tracks = animation_tracks(messages)
    mm = MobileManipulator(result.params)
    for w, name in enumerate(("rear", "front")):
        tr = tracks[f"{viz.ROOT_NODE}/springs/{name}"]
        wheel = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/{name}_wheel_0"][".position"])
        for i in range(0, result.t.size, 20):
            start = np.array(tr[".position"][i])
            end = start + _rotate_z(tr[".quaternion"][i], np.array([0.0, tr[".scale"][i][1], 0]))
            assert np.abs(start[:2] - wheel[i, :2]).max() < 1e-9
            axle = mm.frame_positions(result.q[i])[f"{name}_axle"]
            assert np.abs(end[:2] - axle).max() < 1e-9


def test_scene_has_the_arm_base_column(recorded, result):  # noqa: F811
    """The URDF's ``arm_base`` visual (on link ``vehicle``, from the body's top up to {0}) is
    one of the drawn geometries, rigid with the body."""
    messages, info = recorded
    names = [g for g, v in info["visual_names"].items() if v == "arm_base"]
    assert len(names) == 1 and names[0].startswith("vehicle_"), info["visual_names"]
    tracks = animation_tracks(messages)
    pos = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/{names[0]}"][".position"])
    p = result.params
    for i in (0, 100, 200):
        x, y, psi = result.q[i, :3]
        mid = 0.5 * (BODY_HEIGHT / 2 + p.e)  # the column's centre in {B}: x = c
        want = np.array([x + p.c * math.cos(psi) - mid * math.sin(psi),
                         y + p.c * math.sin(psi) + mid * math.cos(psi)])
        assert np.abs(pos[i, :2] - want).max() < 1e-9


def _urdf_with_extra_visual(params) -> str:
    """The generated URDF plus a user's magenta box on link 2 (visual only)."""
    text = generate_urdf(params)
    extra = ('    <visual name="camera">\n'
             '      <origin xyz="0.35 0.07 0" rpy="0 0 0"/>\n'
             '      <geometry><box size="0.14 0.08 0.08"/></geometry>\n'
             '      <material name="camera_magenta"><color rgba="1 0 1 1"/></material>\n'
             '    </visual>\n')
    i = text.index('<link name="link2">')
    j = text.index("</link>", i)
    return text[:j] + extra + "  " + text[j:]


def test_users_extra_visual_is_in_the_scene(result, tmp_path):  # noqa: F811
    urdf = tmp_path / "user.urdf"
    urdf.write_text(_urdf_with_extra_visual(result.params))
    mm = MobileManipulator(result.params, urdf=urdf)
    messages, info = record_scene(result, model=mm)
    names = [g for g, v in info["visual_names"].items() if v == "camera"]
    assert names == ["link2_1"], info["visual_names"]
    pos = np.array(animation_tracks(messages)[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/link2_1"]
                   [".position"])
    for i in (0, 150):
        T = mm.homogeneous_transforms(result.q[i])["S_3"]  # end effector: l2 along link 2
        joint2 = mm.frame_positions(result.q[i])["joint2"]
        ux = (T[:2, 3] - joint2) / result.params.l2          # link 2's x axis in {S}
        uy = np.array([-ux[1], ux[0]])
        assert np.abs(pos[i, :2] - (joint2 + 0.35 * ux + 0.07 * uy)).max() < 1e-9


def test_import_is_cheap():
    """``import pinmm.viz`` (and building the CLI parser, which imports pinmm.cli.view) loads
    neither meshcat nor its dependencies: they are imported inside the functions that draw."""
    code = ("import sys, pinmm.viz, pinmm.cli; pinmm.cli.build_parser(); "
            "print([m for m in ('meshcat', 'zmq', 'tornado', 'umsgpack', 'pinocchio.visualize',"
            " 'matplotlib') if m in sys.modules])")
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env, cwd=REPO, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


def test_wheels_of_a_renamed_urdf_are_found_by_their_axles(result, tmp_path):  # noqa: F811
    """A user's URDF with other link names: the wheels are the visuals below the axle links
    the model names (``axles=``), whatever they are called."""
    text = generate_urdf(result.params)
    for old, new in (("rear_axle", "hub_r"), ("front_axle", "hub_f"),
                     ("rear_wheel", "tyre_r"), ("front_wheel", "tyre_f")):
        text = text.replace(f'"{old}', f'"{new}')
    urdf = tmp_path / "renamed.urdf"
    urdf.write_text(text)
    mm = MobileManipulator(result.params, urdf=urdf, axles=("hub_r", "hub_f"))
    messages, info = record_scene(result, model=mm)
    assert info["wheels"] == {"tyre_r_0": 0, "tyre_f_0": 1}
    tracks = animation_tracks(messages)
    X = _nominal_wheel_x(result.params, result.q)
    for name, w in info["wheels"].items():
        pos = np.array(tracks[f"{viz.ROOT_NODE}/{viz.ROBOT_NODE}/{name}"][".position"])
        road = _road(result.params, X[:, w]) - viz.GROUND_OFFSET
        assert np.abs(pos[:, 1] - WHEEL_RADIUS - road).max() < 1e-9
