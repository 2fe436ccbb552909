"""The design page with a real arm from a URDF (``pinmm design --arm ...``): the 3D view draws
the arm (its URDF shapes, simple shapes where its visuals do not load, named in the status
line), the paper arm's sliders are left out, the background run simulates it and the linear
panels are the arm's (n = 2 and 3) -- checked against the eigenvalues of central finite
differences of the nonlinear servo right-hand side, the total weight on the wheels (the
URDF's masses as Pinocchio reads them) and, for n = 3, the wrist torque that the held tool
angle keeps constant. Without a browser (the viser nodes are read back)."""

from __future__ import annotations

import argparse
import warnings

import numpy as np
import pytest

import pinmm

pytest.importorskip("viser")

from pinmm import (Arm, InputError, MobileManipulator, Params, StraightLine,  # noqa: E402
                   example_task)
from pinmm.apps.design.panels import curve_outputs, panels  # noqa: E402
from pinmm.apps.design.run import compute_run  # noqa: E402
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.cli.design import add_design_arguments, cli_design  # noqa: E402
from pinmm.road import HarmonicRoad  # noqa: E402
from pinmm.viz.arm_visuals import FALLBACK_SUFFIX, ArmVisualWarning  # noqa: E402

from test_arm import ARM2R_ARGS, FIELD  # noqa: E402
from test_linear_arm import _check_equilibrium, _fd_state_matrix  # noqa: E402
from test_viz_arm import ARM3R, ARM3R_ARGS, broken_arm  # noqa: E402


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


def test_the_page_draws_the_arm_runs_it_and_shows_its_panels(session, arm):
    for name in ("l1", "l2", "m1", "m2"):
        assert name not in session._controls
    assert {"c", "e", "m_B", "k1"} <= set(session._controls)
    assert session.error is None
    # Example 1 (Y = 1.2 m) is out of the 3R arm's reach: the panels say so
    assert session.last is not None and session.last.arm is arm
    assert [k for k, _ in session.last.banners] == ["reach"]
    assert set(session.plots) == set(curve_outputs(3))
    session.set_value("example", "Example 2: Y = 0.35 X + 0.4 m")  # in the arm's reach
    track = session.run_now()
    # simulated (on Table I's soft vehicle the 3R arm meets an impasse within the 10 s)
    assert track is not None and track.status in ("finished", "impasse") and track.t[-1] > 1.0
    assert track.q.shape[1] == 6
    mm = MobileManipulator(session.params, arm=arm)
    np.testing.assert_allclose([mm.end_effector(q) for q in track.q], track.ee, rtol=0,
                               atol=1e-12)
    X, Y = np.array([session.task.desired(t)[0] for t in track.t]).T  # on the line
    np.testing.assert_allclose(track.ee, np.column_stack([X, Y]), rtol=0, atol=1e-6)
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


#: the field vehicle at the speed of Example 3, a level tray on Y = 1.0 m (in reach)
SPEED = FIELD.replace(v=0.5, v_f=0.5)
TASKS = {"3": StraightLine(0.0, 1.0, tool_angle=0.0), "2": StraightLine(0.0, 1.0)}


@pytest.mark.parametrize("which", ["3", "2"])
def test_the_linear_panels_of_an_arm(which):
    """The panels of a URDF arm: its modes are the eigenvalues of the finite-difference A of
    the nonlinear servo right-hand side at an operating point checked to be an equilibrium;
    the static wheel loads carry the whole weight, vehicle and the URDF's links (Pinocchio's
    masses), with interaction and the vehicle's alone without; the held tool angle keeps the
    wrist's subtree in uniform translation, so tau3 does not vary; the curves are the
    model's frequency response."""
    arm = Arm.from_urdf(ARM3R, **(ARM3R_ARGS if which == "3" else ARM2R_ARGS))
    task = TASKS[which]
    speeds = np.linspace(0.1, 2.0, 12)
    d = panels(SPEED, task, arm=arm, speeds=speeds)
    assert d.outputs == curve_outputs(int(which)) and d.arm is arm
    assert set(d.amplitudes) == {"with", "without"} and d.modes is not None
    mm = MobileManipulator(SPEED, arm=arm)
    lm = pinmm.linearize(task, model=mm)
    prob, x0 = _check_equilibrium(mm, lm, task)
    eig = np.linalg.eigvals(_fd_state_matrix(prob, x0))
    got = d.modes.eigenvalues.ravel()
    for lam in eig:  # each eigenvalue of the finite-difference A is a mode's
        # measured 4e-11 (n = 2), the differences' truncation error
        assert np.min(np.abs(got - lam)) < 1e-9 * np.max(np.abs(eig)), lam
    masses = sum(inertia.mass for inertia in mm.model.inertias)
    assert abs(sum(d.static_loads["with"]) - masses * SPEED.g) < 1e-9 * masses * SPEED.g
    assert abs(sum(d.static_loads["without"]) - SPEED.m_B * SPEED.g) < 1e-9 * masses * SPEED.g
    if which == "3":
        assert np.max(d.amplitudes["with"]["tau3"]) < 1e-9 * np.max(d.amplitudes["with"]["tau1"])
        assert np.max(d.amplitudes["with"]["theta3"]) > 0.0
    fr = pinmm.frequency_response(speeds, task, SPEED, model=mm, outputs=d.outputs)
    for name in d.outputs:
        np.testing.assert_allclose(d.amplitudes["with"][name], fr.amplitudes[name],
                                   rtol=1e-12, atol=0)
    csv_head = d.csv().splitlines()[0].split(",")
    assert len(csv_head) == 1 + 2 * (len(d.outputs) + 1)


def test_the_panels_refuse_what_is_not_an_arm():
    with pytest.raises(InputError, match=r"arm must be a pinmm.Arm .* or None .*, got 'ur5'"):
        panels(SPEED, TASKS["2"], arm="ur5")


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
        page.wait_for_selector("text=drawn as a simple cylinder")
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
