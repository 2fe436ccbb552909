"""The meshcat viewer: exported HTML checked in a real browser, the server's life cycle and its
errors, the command-line functions.

Browser tests drive Debian's chromium (/usr/bin/chromium) with Playwright, headless, WebGL
through SwiftShader, offline. They skip (with the reason) only when chromium is missing.
"""

from __future__ import annotations

import argparse
import colorsys
import io
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from pinmm.errors import InputError, ViewerError
from pinmm.system.model import MobileManipulator
from pinmm.simulate import simulate
from pinmm.tasks import example_task
from pinmm import viz

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
VIEWPORT = {"width": 1280, "height": 720}
EE_NODE = ["meshcat", "pinmm", "robot", "visuals", "end_effector_0"]
ROOT = ["meshcat", "pinmm"]
REPO = Path(__file__).resolve().parent.parent


def _need_chromium():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"chromium not installed: {CHROMIUM} is missing (apt-get install chromium)")


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def result():
    return simulate(example_task(1), t_end=2.0)


@pytest.fixture(scope="module")
def html_path(result, tmp_path_factory):
    return viz.export_html(result, tmp_path_factory.mktemp("viz") / "example1.html")


@pytest.fixture(scope="module")
def browser():
    _need_chromium()
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=30_000)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def static_page(browser, html_path):
    """The exported page, opened from file:// with every non-local request blocked."""
    page = browser.new_page(viewport=VIEWPORT)
    page.set_default_timeout(20_000)
    requests, errors = [], []
    page.on("pageerror", lambda e: errors.append(str(e)))

    def route(r):
        requests.append(r.request.url)
        if r.request.url.startswith(("file:", "data:", "blob:")):
            r.continue_()
        else:
            r.abort()

    page.route("**/*", route)
    page.goto(html_path.as_uri())
    page.wait_for_function("window.pinmm && window.pinmm.ready === true")
    page.evaluate("() => viewer.animator.pause()")
    page.requests, page.errors = requests, errors
    yield page
    page.close()


def _seek(page, t):
    """Pause the animation at time t [s] and wait for two rendered frames."""
    page.evaluate("""async (t) => {
        viewer.animator.pause(); viewer.animator.seek(t); viewer.animator.display_progress(t);
        await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
    }""", t)


def _node_in_s(page, path):
    """Position of a scene node's origin in {S} (relative to pinmm's root node) [m]."""
    return page.evaluate("""([path, root]) => {
        const T = MeshCat.THREE;
        const o = viewer.scene_tree.find(path).object, r = viewer.scene_tree.find(root).object;
        viewer.scene.updateMatrixWorld(true);
        const p = new T.Vector3().setFromMatrixPosition(o.matrixWorld);
        return r.worldToLocal(p).toArray();
    }""", [path, ROOT])


def _pinmm_servers() -> set[int]:
    """pids of running pinmm meshcat servers (children of this process or not)."""
    out = set()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes()
            state = (d / "stat").read_text().split(")")[-1].split()[0]
        except OSError:
            continue
        if b"pinmm_clients" in cmd and state != "Z":
            out.add(int(d.name))
    return out


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as in /proc/net/tcp*) of sockets listening on ``port``."""
    found = []
    for name in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(name).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            addr, p = f[1].rsplit(":", 1)
            if f[3] == "0A" and int(p, 16) == port:
                found.append(addr)
    return found


def _port(url: str) -> int:
    return int(re.search(r":(\d+)(/|$)", url.split("//", 1)[1]).group(1))


def _hsv_mask(img: np.ndarray, rgb, hue_tol=12.0, s_min=0.35, v_min=0.2) -> np.ndarray:
    h0 = colorsys.rgb_to_hsv(*rgb)[0] * 360.0
    x = img[..., :3].astype(float) / 255.0
    mx, mn = x.max(axis=-1), x.min(axis=-1)
    d = mx - mn
    s = np.where(mx > 0, d / np.maximum(mx, 1e-9), 0.0)
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    dd = np.maximum(d, 1e-9)
    h = np.select([mx == r, mx == g], [((g - b) / dd) % 6, (b - r) / dd + 2], (r - g) / dd + 4)
    h = h * 60.0
    dh = np.abs((h - h0 + 180.0) % 360.0 - 180.0)
    return (dh < hue_tol) & (s > s_min) & (mx > v_min) & (d > 1e-6)


# ----------------------------------------------------------------------------- static HTML
def test_export_html_is_self_contained(html_path):
    text = html_path.read_text(encoding="utf-8")
    assert len(text) > 500_000  # meshcat's viewer (three.js) is embedded
    assert "MeshCat.Viewer" in text and "handle_command_bytearray" in text
    # nothing is loaded from elsewhere: no external script, stylesheet, import or fetch
    assert not re.search(r"<script[^>]+src=", text, re.I)
    assert not re.search(r"<link[^>]+href=", text, re.I)
    assert not re.search(r"@import|url\(\s*['\"]?https?:", text, re.I)
    assert "fetch(\"data:" not in text  # commands are decoded synchronously, not fetched


def test_export_needs_no_server(result, tmp_path):
    before = _pinmm_servers()
    path = viz.export_html(result, tmp_path / "sub" / "a.html", follow=False, title="T<1>")
    assert path.is_file() and "T&lt;1&gt;" in path.read_text(encoding="utf-8")
    assert _pinmm_servers() == before


def test_export_errors(result, tmp_path):
    with pytest.raises(InputError, match="SimulationResult"):
        viz.export_html(object(), tmp_path / "x.html")
    with pytest.raises(InputError, match="directory"):
        viz.export_html(result, tmp_path)
    with pytest.raises(InputError, match="MobileManipulator"):
        viz.export_html(result, tmp_path / "y.html", model="robot")


@pytest.mark.browser
def test_page_loads_offline(static_page):
    assert static_page.errors == []
    assert static_page.requests and all(u.startswith(("file:", "data:", "blob:"))
                                        for u in static_page.requests), static_page.requests
    title = static_page.inner_text("#pinmm-title")
    assert "Example 1" in title and "interaction" in title
    legend = static_page.inner_text("#pinmm-legend")
    for word in ("vehicle", "link 1", "link 2", "end effector", "desired line", "spring", "road"):
        assert word in legend


@pytest.mark.browser
def test_animation_has_one_key_per_sample(static_page, result):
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


@pytest.mark.browser
@pytest.mark.parametrize("i", [0, 37, 100, 163, 200])
def test_end_effector_node_matches_pinocchio(static_page, result, i):
    mm = MobileManipulator(result.params)
    _seek(static_page, float(result.t[i]))
    pos = np.array(_node_in_s(static_page, EE_NODE))
    want = mm.end_effector(result.q[i])
    assert np.abs(pos[:2] - want).max() < 1e-6, (pos, want)
    assert abs(pos[2]) < 1e-6
    # the vehicle node sits at the CoM placement of Pinocchio's visual geometry
    veh = np.array(_node_in_s(static_page, EE_NODE[:-1] + ["vehicle_0"]))
    com = mm.frame_positions(result.q[i])["com"]
    psi = result.q[i, 2]
    cx = 0.5 * result.params.a - result.params.b  # body box centre at (a/2 - b, 0) in {B}
    centre = com + cx * np.array([np.cos(psi), np.sin(psi)])
    assert np.abs(veh[:2] - centre).max() < 1e-6


@pytest.mark.browser
def test_screenshot_shows_the_system(static_page, result, tmp_path):
    i = 100
    _seek(static_page, float(result.t[i]))
    static_page.evaluate("() => document.getElementById('pinmm-overlay').style.display = 'none'")
    png = tmp_path / "view.png"
    try:
        static_page.screenshot(path=str(png))
    finally:
        static_page.evaluate("() => document.getElementById('pinmm-overlay').style.display = ''")
    from PIL import Image
    img = np.asarray(Image.open(png).convert("RGB"))
    assert img.shape[:2] == (VIEWPORT["height"], VIEWPORT["width"])
    counts = {name: int(_hsv_mask(img, viz.COLORS[name]).sum())
              for name in ("vehicle", "link1", "link2", "end_effector", "trace")}
    # the body is ~1.2 m x 0.16 m, the links 0.7 m x 0.05 m, the sphere 0.09 m across
    assert counts["vehicle"] > 15_000, counts
    assert counts["link1"] > 2_000 and counts["link2"] > 2_000, counts
    assert counts["end_effector"] > 300, counts
    assert counts["trace"] > 300, counts
    # the red pixels are where the camera projects Pinocchio's end effector
    ys, xs = np.nonzero(_hsv_mask(img, viz.COLORS["end_effector"]))
    px = static_page.evaluate("""(path) => {
        const T = MeshCat.THREE, o = viewer.scene_tree.find(path).object;
        const p = new T.Vector3().setFromMatrixPosition(o.matrixWorld).project(viewer.camera);
        return [(p.x + 1) / 2 * innerWidth, (1 - p.y) / 2 * innerHeight];
    }""", EE_NODE)
    assert abs(xs.mean() - px[0]) < 6 and abs(ys.mean() - px[1]) < 6, (xs.mean(), ys.mean(), px)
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


# ----------------------------------------------------------------------------- server
def test_server_listens_on_loopback_only():
    with viz.Viewer(port=0) as v:
        web, zmq_port = _port(v.url), _port(v.zmq_url)
        assert v.url.startswith("http://127.0.0.1:")
        for port in (web, zmq_port):
            addrs = _listening(port)
            assert addrs and all(a == "0100007F" for a in addrs), (port, addrs)
        with socket.create_connection(("127.0.0.1", web), timeout=5):
            pass
        # from a non-loopback address of this machine the port is closed
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.connect(("10.254.254.254", 9))  # no packet is sent
            own = s.getsockname()[0]
        except OSError:
            own = None
        finally:
            s.close()
        if own and not own.startswith("127."):
            with pytest.raises(OSError):
                socket.create_connection((own, web), timeout=3).close()


def test_close_stops_the_server():
    v = viz.Viewer(port=0)
    pid = v.pid
    assert pid in _pinmm_servers()
    v.close()
    v.close()  # idempotent
    assert not Path(f"/proc/{pid}").exists()
    with pytest.raises(ViewerError, match="closed"):
        v.browser_count()
    with viz.Viewer(port=0) as w:
        pid2 = w.pid
        assert w.browser_count() == 0
    assert not Path(f"/proc/{pid2}").exists()


def test_port_taken_is_a_clear_error():
    before = _pinmm_servers()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        t0 = time.monotonic()
        with pytest.raises(ViewerError, match=f"port {port} on 127.0.0.1 is already in use"):
            viz.Viewer(port=port)
        assert time.monotonic() - t0 < 10
    assert _pinmm_servers() == before


def test_server_start_timeout_is_a_clear_error():
    before = _pinmm_servers()
    with pytest.raises(ViewerError, match="did not come up within"):
        viz.Viewer(start_timeout=0.001)
    assert _pinmm_servers() == before


def test_no_browser_timeout():
    with viz.Viewer(port=0) as v:
        t0 = time.monotonic()
        with pytest.raises(ViewerError, match="no browser connected .* within 0.4 s"):
            v.wait_for_browser(0.4)
        assert 0.35 < time.monotonic() - t0 < 3.0
        with pytest.raises(InputError):
            v.wait_for_browser(-1)
        pid = v.pid
    assert not Path(f"/proc/{pid}").exists()


def test_bad_arguments():
    before = _pinmm_servers()
    with pytest.raises(InputError, match="loopback"):
        viz.Viewer(host="0.0.0.0")
    with pytest.raises(InputError, match="port"):
        viz.Viewer(port=70000)
    with pytest.raises(InputError, match="MobileManipulator"):
        viz.Viewer(model=3)
    assert _pinmm_servers() == before


def test_unreachable_zmq_url_times_out():
    t0 = time.monotonic()
    with socket.socket() as s:  # a free port nobody answers on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ViewerError, match="did not answer"):
        viz.Viewer(zmq_url=f"tcp://127.0.0.1:{port}", timeout=0.5)
    assert time.monotonic() - t0 < 5


@pytest.mark.parametrize("url", ["garbage", "tcp://", "tcp://127.0.0.1", "tcp://127.0.0.1:x",
                                 "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999",
                                 "http://127.0.0.1:6000", "tcp://127.0.0.1:6000/path", "", 6000])
def test_malformed_zmq_url_is_a_viewer_error(url):
    before = _pinmm_servers()
    t0 = time.monotonic()
    with pytest.raises(ViewerError) as info:
        viz.Viewer(zmq_url=url, timeout=0.5)
    msg = str(info.value)
    assert f"zmq_url = {url!r} is invalid" in msg and "tcp://127.0.0.1:PORT" in msg
    assert "1..65535" in msg
    assert time.monotonic() - t0 < 2  # refused before any connection attempt
    assert _pinmm_servers() == before


def test_zmq_connect_failure_is_a_viewer_error():
    """An address that zmq itself refuses at connect() gives a ViewerError naming the URL and
    the expected form, not a raw zmq.ZMQError (the client window is used directly: Viewer's
    own URL check already rejects this one)."""
    with pytest.raises(ViewerError, match=r"cannot connect to the meshcat server at zmq_url = "
                                          r"'tcp://-a:6000'.*tcp://127\.0\.0\.1:PORT"):
        viz._ServerWindow("tcp://-a:6000", 0.5)


@pytest.mark.browser
def test_live_viewer_in_browser(browser, result):
    mm = MobileManipulator(result.params)
    with viz.Viewer(port=0) as v:
        page = browser.new_page(viewport=VIEWPORT)
        try:
            page.goto(v.url)
            v.wait_for_browser(15)
            assert v.browser_count() == 1
            v.animate(result, play=False)
            page.wait_for_function("""(p) => viewer.animator.actions.length > 0 &&
                viewer.scene_tree.find(p).object.children.length > 0""", arg=EE_NODE,
                                   timeout=15_000)
            # animation loaded with play=False: start it, then scrub
            page.evaluate("() => viewer.animator.play()")
            _seek(page, float(result.t[150]))
            pos = np.array(_node_in_s(page, EE_NODE))
            assert np.abs(pos[:2] - mm.end_effector(result.q[150])).max() < 1e-6
        finally:
            page.close()
        pid = v.pid
    assert not Path(f"/proc/{pid}").exists()


# ----------------------------------------------------------------------------- saved results
def test_load_result_round_trip(result, tmp_path):
    path = result.to_json(tmp_path / "r.json")
    back = viz.load_result(path)
    assert np.array_equal(back.t, result.t) and np.array_equal(back.q, result.q)
    assert np.array_equal(back.ee, result.ee)
    assert np.allclose(back.desired, result.desired, atol=1e-12)
    assert back.params == result.params and back.elbow == result.elbow
    assert back.task.alpha == result.task.alpha and back.task.beta == result.task.beta
    assert np.array_equal(back.wheel_loads, result.wheel_loads)


def test_load_result_errors(tmp_path):
    missing = tmp_path / "none.json"
    with pytest.raises(InputError, match=f"result file not found: {re.escape(repr(str(missing)))}"):
        viz.load_result(missing)
    with pytest.raises(InputError, match="is not a file"):
        viz.load_result(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="JSON"):
        viz.load_result(bad)
    bad.write_text(json.dumps({"inputs": {}}))
    with pytest.raises(InputError, match="'arrays'"):
        viz.load_result(bad)
    bad.write_text(json.dumps({"inputs": {}, "arrays": {"t": [0.0]}}))
    with pytest.raises(InputError, match="lack"):
        viz.load_result(bad)
    bad.write_text(json.dumps([1, 2]))
    with pytest.raises(InputError, match="not a pinmm result"):
        viz.load_result(bad)


def _corrupt(result, tmp_path, edit):
    """A saved result with ``edit(dict)`` applied, written as JSON (NaN allowed)."""
    d = json.loads(result.to_json(tmp_path / "good.json").read_text())
    edit(d)
    path = tmp_path / "corrupt.json"
    path.write_text(json.dumps(d))
    return path


def _set(*keys, value=None, delete=False):
    def edit(d):
        for k in keys[:-1]:
            d = d[k]
        if delete:
            del d[keys[-1]]
        else:
            d[keys[-1]] = value
    return edit


def _set_sample(name, i, value):
    def edit(d):
        d["arrays"][name][i] = value
    return edit


@pytest.mark.parametrize("edit,match", [
    (_set_sample("psi", 3, float("nan")), r"arrays\.psi has 1 non-finite value\(s\) \(psi\[3\] = nan\)"),
    (_set_sample("tau1", 0, float("inf")), r"arrays\.tau1 has 1 non-finite .*tau1\[0\] = inf"),
    (_set_sample("y", 2, None), r"arrays\.y = .* is invalid: must be a flat list of numbers"),
    (_set_sample("x", 1, "1.0"), r"arrays\.x = .* must be a flat list of numbers"),
    (_set("arrays", "theta1", value=[0.1, 0.2]), r"arrays\.theta1 has shape \(2,\), expected \(201,\)"),
    (_set("arrays", "N1", value=[[1.0]] * 201), r"arrays\.N1 = .* must be a flat list"),
    (_set("arrays", "ee_Y", delete=True), r"arrays lack \['ee_Y'\]"),
    (_set("arrays", "t", value=[0.0] * 201), r"arrays\.t must be strictly increasing \[s\]: t\[0\]"),
    (_set("inputs", "elbow", value=7), r"inputs\.elbow = 7 is invalid: must be \+1 or -1"),
    (_set("inputs", "elbow", value=True), r"inputs\.elbow = True is invalid"),
    (_set("inputs", "task", value="garbage"), r"inputs\.task = 'garbage' is invalid: expected a straight line"),
    (_set("inputs", "task", "alpha", value=float("nan")), r"inputs\.task\.alpha = nan is invalid: must be a finite number"),
    (_set("inputs", "task", "beta", value="1.2"), r"inputs\.task\.beta = '1\.2' is invalid"),
    (_set("inputs", "task", "v_f", value=-1.0), r"inputs\.task\.v_f = -1\.0 is invalid.*>= 0 m/s"),
    (_set("inputs", "task", delete=True), r"inputs lack 'task'"),
    (_set("inputs", "params", delete=True), r"inputs lack 'params'"),
    (_set("inputs", "params", "k1", value=-5.0), r"inputs\.params is invalid: k1 = -5\.0 \[N/m\] is invalid: must be > 0"),
    (_set("inputs", "params", "zeta", value=1.0), r"inputs\.params is invalid: .*zeta"),
    (_set("inputs", "params", value=[1, 2]), r"inputs\.params = \[1, 2\] is invalid"),
    (_set("inputs", "interaction", value="yes"), r"inputs\.interaction = 'yes' is invalid: must be true or false"),
    (_set("inputs", "method", value="rk4"), r"inputs\.method = 'rk4' is invalid"),
    (_set("inputs", "dt", value=0.0), r"inputs\.dt = 0\.0 is invalid: must be a finite number > 0 \[s\]"),
    (_set("inputs", "rtol", value=float("nan")), r"inputs\.rtol = nan is invalid"),
    (_set("inputs", "y0", value=[0.0, 0.0]), r"inputs\.y0 = \[0\.0, 0\.0\] is invalid: must be 4 finite numbers"),
    (_set("lift_off", value="soon"), r"lift_off = 'soon' is invalid"),
])
def test_load_result_validates_the_fields(result, tmp_path, edit, match):
    path = _corrupt(result, tmp_path, edit)
    with pytest.raises(InputError, match=match) as info:
        viz.load_result(path)
    assert repr(str(path)) in str(info.value)  # names the file too


def test_load_result_keeps_valid_optional_fields(result, tmp_path):
    path = _corrupt(result, tmp_path, lambda d: [d["inputs"].pop(k) for k in
                                                 ("elbow", "interaction", "dt", "y0")])
    back = viz.load_result(path)
    assert back.elbow == 1 and back.interaction is True and back.dt == pytest.approx(0.01)
    assert np.array_equal(back.y0, np.zeros(4))
    path = _corrupt(result, tmp_path, _set("inputs", "elbow", value=-1))
    assert viz.load_result(path).elbow == -1


# ----------------------------------------------------------------------------- CLI functions
def _parse(adder, argv):
    return adder(argparse.ArgumentParser()).parse_args(argv)


def test_cli_animate_writes_html_and_leaves_no_server(tmp_path, result, capsys):
    before = _pinmm_servers()
    out = tmp_path / "a.html"
    args = _parse(viz.add_animate_arguments, ["--example", "2", "--t-end", "0.5", "--elbow",
                                              "1", "--set", "k1=1500", "--html", str(out)])
    assert viz.cli_animate(args) == 0
    text = out.read_text(encoding="utf-8")
    assert "Example 2" in text and "MeshCat.Viewer" in text
    assert f"wrote {out}" in capsys.readouterr().out
    saved = result.to_json(tmp_path / "r.json")
    args = _parse(viz.add_animate_arguments, ["--result", str(saved), "--html",
                                              str(tmp_path / "b.html"), "--no-interaction"])
    assert viz.cli_animate(args) == 0 and (tmp_path / "b.html").is_file()
    args = _parse(viz.add_animate_arguments, ["--result", str(saved), "--set", "k1=1"])
    with pytest.raises(InputError, match="--set"):
        viz.cli_animate(args)
    assert _pinmm_servers() == before


def _no_simulation(monkeypatch):
    """Make any simulation fail loudly: the options must be rejected before it."""
    import pinmm.simulate  # noqa: F401  (pinmm.simulate the attribute is the function)

    def boom(*a, **k):
        raise AssertionError("simulate() was called before the options were validated")
    monkeypatch.setattr(sys.modules["pinmm.simulate"], "simulate", boom)


@pytest.mark.parametrize("argv,match", [
    (["view", "--port", "99999"], r"--port 99999 is invalid: must be a TCP port in 1\.\.65535"),
    (["view", "--port", "-3"], r"--port -3 is invalid"),
    (["view", "--timeout", "0"], r"--timeout = 0\.0 is invalid: must be a positive number"),
    (["view", "--timeout", "nan"], r"--timeout = nan is invalid"),
    (["view", "--html", "{tmp}"], r"--html = '{tmp}' is invalid: it is a directory"),
    (["animate", "--html", "{tmp}"], r"--html = '{tmp}' is invalid: it is a directory"),
    (["animate", "--html", "{tmp}/no/such/dir/a.html"],
     r"its folder '{tmp}/no/such/dir' does not exist"),
    (["animate", "--html", "{tmp}/file.txt/a.html"], r"'{tmp}/file.txt' is not a folder"),
])
def test_cli_rejects_bad_options_before_simulating(argv, match, tmp_path, monkeypatch, capsys):
    from pinmm.cli import main
    _no_simulation(monkeypatch)
    (tmp_path / "file.txt").write_text("x")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    t0 = time.monotonic()
    assert main(argv) == 2
    assert time.monotonic() - t0 < 5
    err = capsys.readouterr().err
    assert err.startswith(f"pinmm {argv[0]}: error: "), err
    assert re.search(match.replace("{tmp}", re.escape(str(tmp_path))), err), err
    assert "Traceback" not in err


def test_cli_rejects_an_unwritable_html_path(tmp_path, monkeypatch):
    """(Permissions cannot be denied to root, so os.access is stubbed for the folder.)"""
    _no_simulation(monkeypatch)
    real = os.access
    monkeypatch.setattr(viz.os, "access",
                        lambda p, mode: False if Path(p) == tmp_path else real(p, mode))
    args = _parse(viz.add_animate_arguments, ["--html", str(tmp_path / "a.html")])
    with pytest.raises(InputError, match=r"the folder .* is not writable"):
        viz.cli_animate(args)
    args = _parse(viz.add_view_arguments, ["--html", str(tmp_path / "a.html")])
    with pytest.raises(InputError, match=r"is not writable"):
        viz.cli_view(args, out=io.StringIO())


def test_import_is_cheap():
    """``import pinmm.viz`` (and building the CLI parser, which imports it) loads neither
    meshcat nor its dependencies: they are imported inside the functions that draw."""
    code = ("import sys, pinmm.viz, pinmm.cli; pinmm.cli.build_parser(); "
            "print([m for m in ('meshcat', 'zmq', 'tornado', 'umsgpack', 'pinocchio.visualize',"
            " 'matplotlib') if m in sys.modules])")
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=env, cwd=REPO, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout


def test_cli_view_without_browser_stops_server():
    before = _pinmm_servers()
    args = _parse(viz.add_view_arguments, ["--t-end", "0.2", "--port", "0", "--timeout", "0.5"])
    with pytest.raises(ViewerError, match="no browser connected"):
        viz.cli_view(args, out=io.StringIO())
    assert _pinmm_servers() == before


@pytest.mark.browser
def test_cli_view_end_to_end(browser):
    """``python -m pinmm.viz view``: prints the URL, serves a browser, stops on Ctrl-C."""
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-u", "-m", "pinmm.viz", "view", "--t-end", "0.5",
                             "--port", "0", "--timeout", "30"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env, cwd=REPO)
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout), daemon=True)
    reader.start()
    page = None
    try:
        deadline = time.monotonic() + 30
        url = None
        while url is None and time.monotonic() < deadline and proc.poll() is None:
            for line in list(lines):
                m = re.search(r"(http://127\.0\.0\.1:\d+/static/)", line)
                if m:
                    url = m.group(1)
            time.sleep(0.05)
        assert url, lines
        servers = _pinmm_servers()
        assert servers
        page = browser.new_page(viewport=VIEWPORT)
        page.goto(url)
        while time.monotonic() < deadline and not any("browser connected" in x for x in lines):
            time.sleep(0.05)
        assert any("browser connected" in x for x in lines), lines
        page.wait_for_function("() => viewer.animator.actions.length > 0", timeout=15_000)
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=15) == 0, lines
        reader.join(timeout=5)
        assert any("stopping the viewer" in x for x in lines), lines
        assert not _listening(_port(url))
        time.sleep(0.2)
        assert not (servers & _pinmm_servers())
    finally:
        if page is not None:
            page.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=5)


def test_animate_accepts_the_simulate_task_options(tmp_path, capsys):
    from pinmm.cli import main
    out = tmp_path / "line.html"
    assert main(["animate", "--alpha", "0.1", "--beta", "1.1", "--t-end", "0.3",
                 "--method", "paper", "--html", str(out)]) == 0
    assert out.stat().st_size > 100_000
    assert "Y = 0.1 X + 1.1 m" in out.read_text()


def test_animate_rejects_an_empty_or_unwritable_html_path(tmp_path, capsys, monkeypatch):
    from pinmm.cli import main
    monkeypatch.chdir(tmp_path)
    assert main(["animate", "--t-end", "0.2", "--html", ""]) == 2
    assert "must name an HTML file" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
    assert main(["animate", "--t-end", "0.2", "--html", "/proc/pinmm.html"]) == 2
    assert "cannot write there" in capsys.readouterr().err


def test_load_result_rejects_non_paths_and_huge_integers(tmp_path):
    with pytest.raises(InputError, match="must be a file path"):
        viz.load_result(5)
    r = simulate(example_task(1), t_end=0.05)
    path = r.to_json(tmp_path / "r.json")
    text = path.read_text().replace('"psi": [0.0', '"psi": [' + "1" * 400, 1)
    path.write_text(text)
    with pytest.raises(InputError, match="arrays.psi"):
        viz.load_result(path)
