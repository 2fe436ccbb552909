"""Shared fixtures and helpers of the viewer tests (tests/test_viz_*.py); no tests here.

Browser tests drive Debian's chromium (/usr/bin/chromium) with Playwright, headless, WebGL
through SwiftShader, offline. They skip (with the reason) only when chromium is missing.
"""

from __future__ import annotations

import base64
import colorsys
import http.client
import os
import re
import socket
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
VIEWPORT = {"width": 1280, "height": 720}
ROBOT = ["meshcat", "pinmm", "robot", "visuals"]
EE_NODE = ROBOT + ["end_effector_0"]
ROOT = ["meshcat", "pinmm"]
REPO = Path(__file__).resolve().parent.parent


def need_chromium():
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"chromium not installed: {CHROMIUM} is missing (apt-get install chromium)")


# The fixtures ``result`` (Example 1, 2 s) and ``browser`` (one headless chromium) are in
# tests/conftest.py, session-scoped: built once per test process for every file that uses them.


def open_offline(browser, html_path):
    """The exported page, opened from file:// with every non-local request blocked; the page
    gets ``requests`` (every URL asked for) and ``errors`` (page errors)."""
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
    page.goto(Path(html_path).as_uri())
    page.wait_for_function("window.pinmm && window.pinmm.ready === true")
    page.evaluate("() => viewer.animator.pause()")
    page.requests, page.errors = requests, errors
    return page


# ----------------------------------------------------------------------------- page helpers
def seek(page, t):
    """Pause the animation at time t [s] and wait for two rendered frames."""
    page.evaluate("""async (t) => {
        viewer.animator.pause(); viewer.animator.seek(t); viewer.animator.display_progress(t);
        await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
    }""", t)


def node_in_s(page, path):
    """Position of a scene node's origin in {S} (relative to pinmm's root node) [m]."""
    return page.evaluate("""([path, root]) => {
        const T = MeshCat.THREE;
        const o = viewer.scene_tree.find(path).object, r = viewer.scene_tree.find(root).object;
        viewer.scene.updateMatrixWorld(true);
        const p = new T.Vector3().setFromMatrixPosition(o.matrixWorld);
        return r.worldToLocal(p).toArray();
    }""", [path, ROOT])


def project(page, points_s):
    """Page pixel coordinates (k, 2) of points (k, 3) given in {S} [m], through the camera."""
    return np.array(page.evaluate("""([pts, root]) => {
        const T = MeshCat.THREE, r = viewer.scene_tree.find(root).object;
        viewer.scene.updateMatrixWorld(true);
        viewer.camera.updateMatrixWorld(true);
        const rect = viewer.renderer.domElement.getBoundingClientRect();
        return pts.map(p => {
            const v = r.localToWorld(new T.Vector3(p[0], p[1], p[2])).project(viewer.camera);
            return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
        });
    }""", [[list(map(float, p)) for p in points_s], ROOT]))


def rect(page, selector):
    """(left, top, right, bottom) of an element in page pixels."""
    r = page.evaluate("""(sel) => { const b = (sel === 'canvas' ?
        viewer.renderer.domElement : document.querySelector(sel)).getBoundingClientRect();
        return [b.left, b.top, b.right, b.bottom]; }""", selector)
    return tuple(float(v) for v in r)


def screenshot(page, path) -> np.ndarray:
    """The page as an RGB array (H, W, 3)."""
    from PIL import Image
    page.screenshot(path=str(path))
    return np.asarray(Image.open(path).convert("RGB"))


def set_visible(page, path, visible: bool) -> None:
    page.evaluate("""async ([p, v]) => { viewer.scene_tree.find(p).object.visible = v;
        viewer.set_dirty();
        await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r))); }""",
                  [path, visible])


def hsv_mask(img: np.ndarray, rgb, hue_tol=12.0, s_min=0.35, v_min=0.2) -> np.ndarray:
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


# ----------------------------------------------------------------------------- processes
def pinmm_servers() -> set[int]:
    """pids of running pinmm meshcat servers started by this test process, directly or not
    (children, orphans of its subprocesses): those whose environment carries this process's
    PINMM_TEST_TAG (set in conftest.py; other pytest-xdist workers have their own)."""
    tag = ("PINMM_TEST_TAG=" + os.environ.get("PINMM_TEST_TAG", "")).encode()
    out = set()
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes()
            state = (d / "stat").read_text().split(")")[-1].split()[0]
            env = (d / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"pinmm.viz.meshcat_server" in cmd and state != "Z" and tag in env:
            out.add(int(d.name))
    return out


def http_get(port: int, host: str, origin: str | None = None, path: str = "/",
             timeout: float = 10.0):
    """(status, body) of a GET of ``path`` from 127.0.0.1:``port`` with the Host header
    ``host`` (and an Origin header when given), ``timeout`` [s] a hang guard."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    headers = {"Host": host}
    if origin is not None:
        headers["Origin"] = origin
    conn.request("GET", path, headers=headers)
    r = conn.getresponse()
    body = r.read()
    conn.close()
    return r.status, body


def listening(port: int) -> list[str]:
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


def port_of(url: str) -> int:
    return int(re.search(r":(\d+)(/|$)", url.split("//", 1)[1]).group(1))


def decode(messages) -> list[dict]:
    """The meshcat commands (msgpack bytes) as dicts."""
    import umsgpack
    return [umsgpack.unpackb(m) for m in messages]


def animation_tracks(messages) -> dict[str, dict[str, list]]:
    """{node path: {track name (".position", ...): [values in key order]}} of the recorded
    set_animation command."""
    anims = [c for c in decode(messages) if c["type"] == "set_animation"]
    assert len(anims) == 1
    out = {}
    for a in anims[0]["animations"]:
        out[a["path"]] = {tr["name"]: [k["value"] for k in tr["keys"]]
                          for tr in a["clip"]["tracks"]}
    return out


def raw_http(port: int, host: str | None, path: str = "/static/", extra: str = "",
          version: str = "1.1") -> str:
    """The status line of a raw HTTP GET to 127.0.0.1:port with the given Host header."""
    head = f"GET {path} HTTP/{version}\r\n" + (f"Host: {host}\r\n" if host is not None else "")
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall((head + extra + "Connection: close\r\n\r\n").encode())
        data = b""
        while b"\r\n" not in data:
            chunk = s.recv(4096)
            if not chunk:
                break
            data += chunk
    return data.split(b"\r\n", 1)[0].decode("latin-1")


def ws_upgrade(origin: str) -> str:
    """The headers of a websocket upgrade request from ``origin`` (for :func:`raw_http`)."""
    key = base64.b64encode(os.urandom(16)).decode()
    return (f"Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
            f"Sec-WebSocket-Version: 13\r\nOrigin: {origin}\r\n")
