"""The design page with a real arm from a URDF (``pinmm design --arm ...``): the 3D view draws
the arm (its URDF shapes, simple shapes where its visuals do not load, named in the status
line), the paper arm's sliders are left out, and the linear panels say they do not support it
yet. Without a browser (the viser nodes are read back)."""

from __future__ import annotations

import argparse
import warnings

import numpy as np
import pytest

pytest.importorskip("viser")

from pinmm import (Arm, InputError, MobileManipulator, Params, StraightLine,  # noqa: E402
                   example_task)
from pinmm.apps.design.run import arm_at_start, compute_run  # noqa: E402
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.cli.design import add_design_arguments, cli_design  # noqa: E402
from pinmm.road import HarmonicRoad  # noqa: E402
from pinmm.viz.arm_visuals import FALLBACK_SUFFIX, ArmVisualWarning  # noqa: E402

from test_viz_arm import ARM3R, ARM3R_ARGS, broken_arm  # noqa: E402
from test_viz_common import browser  # noqa: E402,F401


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    return Arm.from_urdf(broken_arm(tmp_path_factory.mktemp("arm")), **ARM3R_ARGS)


@pytest.fixture(scope="module")
def server(arm):
    s = DesignServer(port=0, arm=arm)
    try:
        yield s
    finally:
        s.stop()


@pytest.fixture(scope="module")
def session(server, arm):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmVisualWarning)
        s = DesignSession(server.viser.gui, server.viser.scene, animate=False,
                          background=False, arm=arm)
    yield s
    s.close()


def test_the_page_draws_the_arm_and_says_what_it_does_not_do(session, arm):
    for name in ("l1", "l2", "m1", "m2"):
        assert name not in session._controls
    assert {"c", "e", "m_B", "k1"} <= set(session._controls)
    assert session.error is not None and "do not support a URDF arm yet" in session.error
    session.set_value("example", "Example 2: Y = 0.35 X + 0.4 m")  # in the arm's reach
    track = session.run_now()
    assert track is not None
    mm = MobileManipulator(session.params, arm=arm)
    if track.status == "not simulated":  # simulate refuses a URDF arm (for now)
        assert track.t.size == 1 and "simulate" in track.message
        assert track.message.startswith("the arm at the start of the line")
        X, Y = session.task.desired(0.0)[0]
        np.testing.assert_allclose(mm.end_effector(track.q[0]), (X, Y), rtol=0, atol=1e-9)
        assert abs(mm.tool_angle(track.q[0])) < 1e-9  # the tool level
    else:
        assert track.q.shape[1] == 6
    np.testing.assert_allclose([mm.end_effector(q) for q in track.q], track.ee, rtol=0,
                               atol=1e-12)
    # every simple shape is drawn, and named in the run's line
    names = [v.name for v in track.visuals]
    fallbacks = [n for n in names if n.endswith(FALLBACK_SUFFIX)]
    assert len(fallbacks) == 4 and len(track.notes) == 5
    for note in track.notes:
        assert note in session.run_text
    view = session.view
    view.draw(track)
    view.pose(0)
    for k, v in enumerate(track.visuals):
        np.testing.assert_allclose(view._nodes[v.name].position, track.positions[0, k],
                                   atol=1e-6)
        np.testing.assert_allclose(view._nodes[v.name].wxyz, track.wxyz[0, k], atol=1e-6)


def test_a_line_out_of_reach_shows_the_arm_at_zero_angles():
    mm = MobileManipulator(Params(), arm=Arm.from_urdf(ARM3R, **ARM3R_ARGS))
    track = arm_at_start(mm, StraightLine(0.0, 5.0), 1,
                         HarmonicRoad(0.01, 0.5), "no run")
    assert track.message.startswith("the arm at zero joint angles") and "no run" in track.message
    np.testing.assert_array_equal(track.q, np.zeros((1, 6)))


def test_compute_run_keeps_the_paper_arms_errors():
    """Without an arm nothing changes: simulate's own errors come through."""
    p = Params()
    track = compute_run(p, example_task(1), 1, True, "unilateral", HarmonicRoad(p.U0,
                                                                                  p.wavelength),
                        None, 0.2)
    assert track.status == "finished" and track.q.shape == (11, 5)


def test_pinmm_design_refuses_a_whole_model():
    parser = argparse.ArgumentParser()
    add_design_arguments(parser)
    args = parser.parse_args(["--urdf", str(ARM3R), "--port", "0"])
    with pytest.raises(InputError, match="pinmm design takes a real arm"):
        cli_design(args)


@pytest.mark.slow
@pytest.mark.browser
def test_the_arm_page_in_a_browser(browser, arm, tmp_path):  # noqa: F811
    """The design page with the arm whose visuals do not load, in headless Chromium: the
    status line names the simple shapes, the page logs no error, and the 3D view shows the
    simple shapes of joint 1 and joint 2 in their colours (orange, green)."""
    from pinmm.viz.arm_visuals import _FALLBACK_RGB
    from test_viz_common import hsv_mask, screenshot
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmVisualWarning)
        server = DesignServer(port=0, fps=4.0, arm=arm)
    try:
        page = browser.new_page(viewport={"width": 1600, "height": 900})
        page.set_default_timeout(60_000)
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(server.url)
        page.wait_for_selector("text=not simulated")
        assert page.get_by_text("drawn as a simple cylinder", exact=False).count() > 0
        page.wait_for_timeout(1500)
        img = screenshot(page, tmp_path / "arm.png")
        view = img[:, int(0.27 * img.shape[1]):int(0.70 * img.shape[1])]
        for rgb in _FALLBACK_RGB[1:3]:
            n = int(hsv_mask(view, rgb, hue_tol=14.0, s_min=0.3).sum())
            assert n > 150, (rgb, n)
        assert errors == []
        page.close()
    finally:
        server.stop()
