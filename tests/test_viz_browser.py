"""The exported HTML page in a real browser: it loads offline, the animation has one key per
sample, the nodes sit where Pinocchio puts them, and the picture shows the body, the arm-base
column, the arm, the wheels on the road, a user's extra visual (the page is drawn from a
user's URDF with one more visual), and a legend that covers nothing of the scene."""

from __future__ import annotations

import numpy as np
import pytest

from pinmm import viz
from pinmm.system.model import MobileManipulator
from pinmm.system.urdf import BODY_HEIGHT, WHEEL_RADIUS

from test_viz import _urdf_with_extra_visual
from test_viz_common import (EE_NODE, ROBOT, ROOT, hsv_mask, node_in_s, open_offline,
                             project, rect, screenshot, seek, set_visible)

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def html_path(result, tmp_path_factory):  # noqa: F811
    """Example 1 drawn from a user's URDF: the generated one plus a magenta box on link 2
    (one page serves every test: opening a page costs ~1-2 s)."""
    folder = tmp_path_factory.mktemp("viz")
    urdf = folder / "user.urdf"
    urdf.write_text(_urdf_with_extra_visual(result.params))
    mm = MobileManipulator(result.params, urdf=urdf)
    return viz.export_html(result, folder / "example1.html", model=mm)


@pytest.fixture(scope="module")
def static_page(browser, html_path):  # noqa: F811
    page = open_offline(browser, html_path)
    yield page
    page.close()


def _canvas(img, page):
    """The part of the screenshot that shows the 3D view, and its (left, top) offset."""
    left, top, right, bottom = (int(round(v)) for v in rect(page, "canvas"))
    return img[top:bottom, left:right], (left, top)


def test_page_loads_offline(static_page):
    assert static_page.errors == []
    assert static_page.requests and all(u.startswith(("file:", "data:", "blob:"))
                                        for u in static_page.requests), static_page.requests
    title = static_page.inner_text("#pinmm-title")
    assert "Example 1" in title and "interaction" in title
    legend = static_page.inner_text("#pinmm-legend")
    for word in ("vehicle", "arm base", "link 1", "link 2", "end effector", "desired line",
                 "spring", "road", "wheels"):
        assert word in legend


def test_animation_has_one_key_per_sample(static_page, result):  # noqa: F811
    info = static_page.evaluate("""(path) => {
        const a = viewer.animator;
        const obj = viewer.scene_tree.find(path).object;
        const act = a.actions.find(x => x.getRoot() === obj);
        const tr = act.getClip().tracks.find(k => k.name.endsWith(".position"));
        return {n: a.actions.length, duration: a.duration, scrubber: a.time_scrubber !== null,
                keys: tr.times.length, first: tr.times[0], last: tr.times[tr.times.length - 1],
                timeScale: a.mixer.timeScale};
    }""", EE_NODE)
    assert info["scrubber"] and info["n"] > 6
    assert info["keys"] == result.t.size
    assert info["first"] == pytest.approx(0.0) and info["last"] == pytest.approx(result.t[-1])
    assert info["duration"] == pytest.approx(result.t[-1], abs=1e-6)
    assert info["timeScale"] == 1.0  # real time


@pytest.mark.parametrize("i", [0, 37, 100, 163, 200])
def test_nodes_match_pinocchio(static_page, result, i):  # noqa: F811
    mm = MobileManipulator(result.params)
    seek(static_page, float(result.t[i]))
    pos = np.array(node_in_s(static_page, EE_NODE))
    want = mm.end_effector(result.q[i])
    assert np.abs(pos[:2] - want).max() < 1e-6, (pos, want)
    assert abs(pos[2]) < 1e-6
    # the vehicle node sits at the CoM placement of Pinocchio's visual geometry
    veh = np.array(node_in_s(static_page, ROBOT + ["vehicle_0"]))
    com = mm.frame_positions(result.q[i])["com"]
    psi = result.q[i, 2]
    cx = 0.5 * result.params.a - result.params.b  # body box centre at (a/2 - b, 0) in {B}
    centre = com + cx * np.array([np.cos(psi), np.sin(psi)])
    assert np.abs(veh[:2] - centre).max() < 1e-6
    # each wheel's centre is one radius above the drawn road at its nominal position
    p = result.params
    for name, X in (("rear", result.q[i, 0] - p.b), ("front", result.q[i, 0] + p.a - p.b)):
        wheel = np.array(node_in_s(static_page, ROBOT + [f"{name}_wheel_0"]))
        road = p.U0 * np.sin(2 * np.pi * X / p.wavelength) - viz.GROUND_OFFSET
        assert abs(wheel[0] - X) < 1e-6 and abs(wheel[1] - WHEEL_RADIUS - road) < 1e-6


def test_screenshot_shows_the_system(static_page, result, tmp_path):  # noqa: F811
    i = 100
    seek(static_page, float(result.t[i]))
    full = screenshot(static_page, tmp_path / "view.png")
    assert full.shape[:2] == (720, 1280)
    img, (left, top) = _canvas(full, static_page)
    counts = {name: int(hsv_mask(img, viz.COLORS[name]).sum())
              for name in ("vehicle", "link1", "link2", "end_effector", "trace")}
    # the body is ~1.2 m x 0.16 m, the links 0.7 m x 0.05 m, the sphere 0.09 m across
    assert counts["vehicle"] > 15_000, counts
    assert counts["link1"] > 2_000 and counts["link2"] > 2_000, counts
    assert counts["end_effector"] > 300, counts
    assert counts["trace"] > 300, counts
    # the red pixels are where the camera projects Pinocchio's end effector
    ys, xs = np.nonzero(hsv_mask(img, viz.COLORS["end_effector"]))
    mm = MobileManipulator(result.params)
    px = project(static_page, [[*mm.end_effector(result.q[i]), 0.0]])[0]
    assert abs(xs.mean() + left - px[0]) < 6 and abs(ys.mean() + top - px[1]) < 6, (xs.mean(),
                                                                                    ys.mean(), px)
    # side-on: the camera looks along -Z of {S} with Y of {S} up on screen
    axes = static_page.evaluate("""(root) => {
        const T = MeshCat.THREE, r = viewer.scene_tree.find(root).object;
        const q = r.getWorldQuaternion(new T.Quaternion()).invert();
        const d = viewer.camera.getWorldDirection(new T.Vector3()).applyQuaternion(q);
        const up = new T.Vector3(0, 1, 0).applyQuaternion(viewer.camera.getWorldQuaternion(
            new T.Quaternion())).applyQuaternion(q);
        return [d.toArray(), up.toArray()];
    }""", ROOT)
    assert np.allclose(axes[0], [0, 0, -1], atol=1e-3) and np.allclose(axes[1], [0, 1, 0],
                                                                       atol=1e-3)


def _dark(img):
    """Wheel pixels: the wheels' near-black (38, 38, 38); the road line is (77, 71, 64)."""
    return img.max(axis=-1) < 60


@pytest.mark.parametrize("i", [0, 60, 130, 200])
def test_wheels_touch_the_road_on_screen(static_page, result, i, tmp_path):  # noqa: F811
    """In the picture, straight below each wheel's centre the wheel ends where the road is."""
    p = result.params
    seek(static_page, float(result.t[i]))
    img = screenshot(static_page, tmp_path / "wheels.png")
    dark = _dark(img)
    for X in (result.q[i, 0] - p.b, result.q[i, 0] + p.a - p.b):
        road = p.U0 * np.sin(2 * np.pi * X / p.wavelength) - viz.GROUND_OFFSET
        (cx, cy), (_, ground) = project(static_page, [[X, road + WHEEL_RADIUS, 0.0],
                                                      [X, road, 0.0]])
        col = dark[:, int(round(cx))]
        rows = np.nonzero(col[int(cy):int(ground) + 40])[0] + int(cy)
        assert rows.size > 10, "no wheel pixels below the wheel's centre"
        # the wheel's lowest pixel is on the road line (its ribbon is 0.012 m wide)
        assert abs(rows.max() - ground) <= 3.0, (X, rows.max(), ground)


def test_arm_base_column_is_drawn(static_page, result, tmp_path):  # noqa: F811
    """The URDF's ``arm_base`` column (from the body's top up to joint 1) is on screen: the
    pixels it changes lie between the body's top and joint 1."""
    names = static_page.evaluate("() => window.pinmm.scene.visual_names")
    column = [g for g, v in names.items() if v == "arm_base"]
    assert len(column) == 1, names
    i = 100
    seek(static_page, float(result.t[i]))
    with_column = screenshot(static_page, tmp_path / "with.png").astype(int)
    set_visible(static_page, ROBOT + [column[0]], False)
    try:
        without = screenshot(static_page, tmp_path / "without.png").astype(int)
    finally:
        set_visible(static_page, ROBOT + [column[0]], True)
    changed = np.abs(with_column - without).sum(axis=-1) > 40
    ys, xs = np.nonzero(changed)
    mm = MobileManipulator(result.params)
    joint1 = mm.frame_positions(result.q[i])["joint1"]
    x, y, psi = result.q[i, :3]
    p = result.params
    h = BODY_HEIGHT / 2  # the body box's top in {B}
    body_top = np.array([x + p.c * np.cos(psi) - h * np.sin(psi),
                         y + p.c * np.sin(psi) + h * np.cos(psi)])
    (jx, jy), (bx, by) = project(static_page, [[*joint1, 0.0], [*body_top, 0.0]])
    height = by - jy
    assert height > 20 and ys.size > 0.25 * height * 8, (ys.size, height)  # >= 8 px wide
    assert ys.min() >= jy - 6 and ys.max() <= by + 6, (ys.min(), ys.max(), jy, by)
    assert abs(np.median(xs) - jx) < 6, (np.median(xs), jx)


def test_legend_covers_nothing_of_the_scene(static_page, result):  # noqa: F811
    """The legend is a column beside the 3D view: it never overlaps the canvas, and the start
    of the end-effector path (projected at the start, middle and end) is never under it."""
    panel = rect(static_page, "#pinmm-panel")
    legend = rect(static_page, "#pinmm-legend")
    canvas = rect(static_page, "canvas")
    assert panel[2] <= canvas[0] + 0.5, (panel, canvas)
    assert legend[2] <= canvas[0] + 0.5
    start = [*result.ee[0], -0.06]
    for k, i in enumerate((0, 100, 200)):
        seek(static_page, float(result.t[i]))
        px, py = project(static_page, [start])[0]
        assert not (panel[0] <= px <= panel[2] and panel[1] <= py <= panel[3]), (i, px, py)
        if k == 0:  # at the start, the start of the path is in view
            assert canvas[0] < px < canvas[2] and canvas[1] < py < canvas[3], (px, py, canvas)


def test_users_extra_visual_appears(static_page, result, tmp_path):  # noqa: F811
    """The visual that the user's URDF adds (a magenta box on link 2) is drawn where
    Pinocchio places it."""
    names = static_page.evaluate("() => window.pinmm.scene.visual_names")
    assert names.get("link2_1") == "camera", names
    seek(static_page, float(result.t[80]))
    img, (left, top) = _canvas(screenshot(static_page, tmp_path / "user.png"), static_page)
    ys, xs = np.nonzero(hsv_mask(img, (1.0, 0.0, 1.0)))
    assert xs.size > 150, xs.size
    px = project(static_page, [node_in_s(static_page, ROBOT + ["link2_1"])])[0]
    assert abs(xs.mean() + left - px[0]) < 8 and abs(ys.mean() + top - px[1]) < 8
