"""The design page in headless Chromium: it loads with no request leaving 127.0.0.1, moving
the k1 control changes the plotted heave curve and the modes table, the 3D canvas draws the
vehicle and the arm, an out-of-range typed value shows an error while the server keeps
serving, and two pages open at once each see their own changes."""

from __future__ import annotations

import pytest

pytest.importorskip("viser")

from pinmm import Params  # noqa: E402
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.viz import COLORS  # noqa: E402

from test_viz_common import hsv_mask, http_get, screenshot  # noqa: E402

pytestmark = pytest.mark.browser
VIEW = {"width": 1600, "height": 900}
#: A smaller page for the tests that only use the controls and panels: SwiftShader renders
#: the 3D view on the CPU, and two cores are shared.
SMALL = {"width": 1100, "height": 720}
_UNITS = Params.units()


@pytest.fixture(scope="module")
def server():
    # 4 frames/s instead of 12: SwiftShader draws every frame on the CPU, and these tests
    # look at the controls, the panels and one still of the scene
    s = DesignServer(port=0, fps=4.0)
    try:
        yield s
    finally:
        s.stop()


def open_page(browser, server, viewport=VIEW):  # noqa: F811
    """A page of the design server with every request to another address blocked; the page
    gets ``requests`` (every URL asked for, websockets included) and ``errors``."""
    page = browser.new_page(viewport=viewport)
    page.set_default_timeout(60_000)  # two cores shared with SwiftShader's WebGL
    local = (f"http://127.0.0.1:{server.port}/", f"ws://127.0.0.1:{server.port}",
             f"blob:http://127.0.0.1:{server.port}/", "data:")
    requests, errors = [], []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("websocket", lambda ws: requests.append(ws.url))

    def route(r):
        requests.append(r.request.url)
        if r.request.url.startswith(local):
            r.continue_()
        else:
            r.abort()

    page.route("**/*", route)
    page.goto(server.url)
    page.wait_for_selector("#pinmm-modes")
    page.requests, page.errors, page.local = requests, errors, local
    return page


def _modes_text(page) -> str:
    return page.inner_text("#pinmm-modes")


def _row(page, label: str):
    return page.get_by_text(label, exact=True).first.locator(
        "xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]")


def _box(page, name: str):
    """The number box of the slider of the Params field ``name`` (labelled "name [unit]")."""
    return _row(page, f"{name} [{_UNITS[name]}]").locator("input.mantine-NumberInput-input")


def _wait_for_new_modes(page, before: str) -> None:
    """Wait until the modes table's text differs from ``before``."""
    page.wait_for_function("(t) => document.querySelector('#pinmm-modes').innerText !== t",
                           arg=before)


def _plot(page, title_start: str):
    return page.locator(".uplot", has=page.locator(".u-title", has_text=title_start)).first


def _delivered(server, name: str, value: float, timeout: float = 20.0) -> bool:
    """Whether a session's ``name`` control (viser's handle, set before pinmm's callback
    runs) holds ``value`` within ``timeout`` seconds."""
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if any(s._controls[name].value == value for s in list(server.sessions.values())):
            return True
        time.sleep(0.05)
    return False


def _type(page, server, name: str, text: str) -> None:
    """Type ``text`` into the number box of the ``name`` control of ``page``. viser's client
    sends a control's value through one throttled slot that all controls share, and sends
    nothing while its socket reconnects: when no session's control holds the value after
    20 s, it is typed once more (what pinmm then does with the value is what the tests
    check)."""
    box = _box(page, name)
    box.fill(text)
    if not _delivered(server, name, float(text)):
        box.fill("")
        box.fill(text)


def _wait_for_status(page, server, text: str, name: str) -> None:
    """Wait until the control panel's status line (#pinmm-status) shows ``text`` (about the
    control ``name``); on a timeout fail with what the page and the server held (the box's
    value, the status line, the websockets the page opened, each session's parameter, viser
    control value and error)."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout
    try:
        page.wait_for_function(
            "(t) => { const e = document.querySelector('#pinmm-status');"
            " return e !== null && e.innerText.includes(t); }", arg=text)
    except PlaywrightTimeout:
        sessions = [(getattr(s.params, name), s._controls[name].value, s.error)
                    for s in list(server.sessions.values())]
        raise AssertionError(
            f"{text!r} not shown: box = {_box(page, name).input_value()!r}, status = "
            f"{page.inner_text('#pinmm-status')!r}, websockets = "
            f"{[u for u in page.requests if u.startswith('ws')]}, sessions ({name}, control, "
            f"error) = {sessions}") from None


@pytest.mark.slow
def test_page_loads_offline_with_the_panels(browser, server):  # noqa: F811
    page = open_page(browser, server)
    try:
        assert page.errors == []
        assert page.requests and all(u.startswith(page.local) for u in page.requests), \
            page.requests
        assert any(u.startswith("ws://127.0.0.1") for u in page.requests)
        text = _modes_text(page)
        assert "vehicle alone 1 (heave)" in text and "1.592" in text and "coupled 1" in text
        page.wait_for_selector("text=time-domain run finished")
    finally:
        page.close()


@pytest.mark.slow
def test_moving_k1_changes_the_heave_curve_and_the_modes(browser, server):  # noqa: F811
    page = open_page(browser, server, SMALL)
    try:
        heave = _plot(page, "heave y").locator("canvas").first
        heave.scroll_into_view_if_needed()
        before_img = heave.evaluate("c => c.toDataURL()")
        before = _modes_text(page)
        track = _row(page, "k1 [N/m]").locator(".mantine-Slider-track")
        box = track.bounding_box()
        page.mouse.click(box["x"] + 0.6 * box["width"], box["y"] + box["height"] / 2)
        _wait_for_new_modes(page, before)
        # the heave plot is redrawn with the new curve (its pixels change)
        page.wait_for_function("([c, u]) => c.toDataURL() !== u",
                               arg=[heave.element_handle(), before_img])
        value = float(_box(page, "k1").input_value())
        assert value > 5000
    finally:
        page.close()


@pytest.mark.slow
def test_3d_canvas_draws_the_vehicle_and_the_arm(browser, server, tmp_path):  # noqa: F811
    page = open_page(browser, server)
    try:
        page.wait_for_selector("text=time-domain run finished")
        page.wait_for_timeout(1500)
        img = screenshot(page, tmp_path / "page.png")
        W = img.shape[1]
        # the scene between the control panel (left) and the linear-model panel (right)
        view = img[:, int(0.27 * W):int(0.70 * W)]
        for part in ("vehicle", "link1", "link2", "end_effector"):
            n = int(hsv_mask(view, COLORS[part], hue_tol=14.0, s_min=0.3).sum())
            assert n > 150, (part, n)
    finally:
        page.close()


@pytest.mark.slow
def test_out_of_range_value_is_an_error_and_the_server_keeps_serving(browser, server):  # noqa: F811
    page = open_page(browser, server, SMALL)
    try:
        _type(page, server, "k1", "50000")
        message = "k1 = 50000 N/m is outside the design range [50, 20000] N/m"
        _wait_for_status(page, server, message, "k1")
        # the same error in the linear model's banner (a separate element, its own id)
        assert message in page.inner_text("#pinmm-linear-status")
        assert page.evaluate("document.querySelectorAll('#pinmm-status').length") == 1
        # the server keeps serving: the page to a new request, and this page's session
        assert http_get(server.port, f"127.0.0.1:{server.port}", timeout=30)[0] == 200
        before = _modes_text(page)
        _type(page, server, "k1", "2500")
        _wait_for_new_modes(page, before)
        assert "outside the design range" not in page.inner_text("#pinmm-status")
    finally:
        page.close()


@pytest.mark.slow
def test_two_pages_each_see_their_own_changes(browser, server):  # noqa: F811
    a, b = open_page(browser, server, SMALL), open_page(browser, server, SMALL)
    try:
        ta, tb = _modes_text(a), _modes_text(b)
        assert ta == tb
        _type(a, server, "k1", "4000")
        _wait_for_new_modes(a, ta)
        b.wait_for_timeout(1000)
        assert _modes_text(b) == tb
        assert _box(b, "k1").input_value() == "1200"
    finally:
        a.close()
        b.close()


@pytest.mark.slow
def test_exports_download_the_parameters_and_the_curves(browser, server, tmp_path):  # noqa: F811
    import tomllib
    page = open_page(browser, server, SMALL)
    try:
        before = _modes_text(page)
        _type(page, server, "k2", "950")
        _wait_for_new_modes(page, before)
        with page.expect_download() as info:
            page.get_by_role("button", name="export parameters (TOML)").click()
        path = tmp_path / "p.toml"
        info.value.save_as(path)
        data = tomllib.loads(path.read_text())
        assert data["params"]["k2"] == 950.0 and data["params"]["k1"] == 1200.0
        with page.expect_download() as info:
            page.get_by_role("button", name="export curves (CSV)").click()
        path = tmp_path / "c.csv"
        info.value.save_as(path)
        lines = path.read_text().splitlines()
        assert lines[0].startswith("v [m/s],y with interaction [m]") and len(lines) > 300
    finally:
        page.close()
