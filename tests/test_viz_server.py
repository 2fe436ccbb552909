"""The live viewer's meshcat server: loopback only, Host header checked (DNS rebinding), its
life cycle and its errors, and a browser connected to it."""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

from pinmm import viz
from pinmm.errors import InputError, ViewerError
from pinmm.system.model import MobileManipulator
from pinmm.viz.server import ServerWindow

from test_viz_common import (EE_NODE, VIEWPORT, listening, node_in_s, pinmm_servers,
                             port_of, raw_http, seek, ws_upgrade)


@pytest.fixture(scope="module")
def viewer():
    with viz.Viewer(port=0) as v:
        yield v


# ----------------------------------------------------------------------------- Host header
@pytest.mark.parametrize("host", ["evil.example:{port}", "evil.example", "127.0.0.1.evil.example:{port}",
                                  "192.168.1.5:{port}", "127.0.0.1:{other}", "localhost", ""])
def test_a_foreign_host_header_gets_403_for_the_page(viewer, host):
    """DNS rebinding: a page of evil.example whose name now resolves to 127.0.0.1 sends
    Host: evil.example:PORT. The server must refuse it (before the fix it served the page)."""
    port = port_of(viewer.url)
    status = raw_http(port, host.format(port=port, other=port + 1))
    assert status.startswith("HTTP/1.1 403"), status


def test_a_foreign_host_header_gets_403_for_the_websocket(viewer):
    port = port_of(viewer.url)
    host = f"evil.example:{port}"
    status = raw_http(port, host, "/", ws_upgrade(f"http://{host}"))
    assert status.startswith("HTTP/1.1 403"), status
    assert viewer.browser_count() == 0


def test_a_request_without_host_is_refused(viewer):
    """HTTP/1.0 may leave out Host: refused too (HTTP/1.1 without Host is a 400 already)."""
    port = port_of(viewer.url)
    assert raw_http(port, None, version="1.0").split()[1] == "403"
    assert raw_http(port, None).startswith("HTTP/1.1 400")


@pytest.mark.parametrize("name", ["127.0.0.1", "localhost", "LOCALHOST", "[::1]"])
def test_the_loopback_names_are_served(viewer, name):
    port = port_of(viewer.url)
    host = f"{name}:{port}"
    assert raw_http(port, host).startswith("HTTP/1.1 200"), host
    status = raw_http(port, host, "/", ws_upgrade(f"http://{host}"))
    assert status.startswith("HTTP/1.1 101"), (host, status)


# ----------------------------------------------------------------------------- life cycle
def test_server_listens_on_loopback_only():
    with viz.Viewer(port=0) as v:
        web, zmq_port = port_of(v.url), port_of(v.zmq_url)
        assert v.url.startswith("http://127.0.0.1:")
        for port in (web, zmq_port):
            addrs = listening(port)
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
    assert pid in pinmm_servers()
    v.check_running()
    v.close()
    v.close()  # idempotent
    assert not Path(f"/proc/{pid}").exists()
    with pytest.raises(ViewerError, match="closed"):
        v.browser_count()
    with pytest.raises(ViewerError, match="closed"):
        v.check_running()
    with viz.Viewer(port=0) as w:
        pid2 = w.pid
        assert w.browser_count() == 0
    assert not Path(f"/proc/{pid2}").exists()


def test_port_taken_is_a_clear_error():
    before = pinmm_servers()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ViewerError, match=f"port {port} on 127.0.0.1 is already in use"):
            viz.Viewer(port=port, start_timeout=30)
    assert pinmm_servers() == before


def test_server_start_timeout_is_a_clear_error():
    before = pinmm_servers()
    with pytest.raises(ViewerError, match="did not come up within"):
        viz.Viewer(start_timeout=0.001)
    assert pinmm_servers() == before


def test_no_browser_timeout():
    with viz.Viewer(port=0) as v:
        with pytest.raises(ViewerError, match="no browser connected .* within 0.4 s"):
            v.wait_for_browser(0.4)
        with pytest.raises(InputError):
            v.wait_for_browser(-1)
        pid = v.pid
    assert not Path(f"/proc/{pid}").exists()


def test_bad_arguments():
    before = pinmm_servers()
    with pytest.raises(InputError, match="loopback"):
        viz.Viewer(host="0.0.0.0")
    with pytest.raises(InputError, match="port"):
        viz.Viewer(port=70000)
    with pytest.raises(InputError, match="MobileManipulator"):
        viz.Viewer(model=3)
    assert pinmm_servers() == before


def test_unreachable_zmq_url_times_out():
    with socket.socket() as s:  # a free port nobody answers on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ViewerError, match="did not answer"):
        viz.Viewer(zmq_url=f"tcp://127.0.0.1:{port}", timeout=0.5)


@pytest.mark.parametrize("url", ["garbage", "tcp://", "tcp://127.0.0.1", "tcp://127.0.0.1:x",
                                 "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999",
                                 "http://127.0.0.1:6000", "tcp://127.0.0.1:6000/path", "", 6000])
def test_malformed_zmq_url_is_a_viewer_error(url):
    before = pinmm_servers()
    with pytest.raises(ViewerError) as info:
        viz.Viewer(zmq_url=url, timeout=0.5)
    msg = str(info.value)
    assert f"zmq_url = {url!r} is invalid" in msg and "tcp://127.0.0.1:PORT" in msg
    assert "1..65535" in msg
    assert pinmm_servers() == before


def test_zmq_connect_failure_is_a_viewer_error():
    """An address that zmq itself refuses at connect() gives a ViewerError naming the URL and
    the expected form, not a raw zmq.ZMQError (the client window is used directly: Viewer's
    own URL check already rejects this one)."""
    with pytest.raises(ViewerError, match=r"cannot connect to the meshcat server at zmq_url = "
                                          r"'tcp://-a:6000'.*tcp://127\.0\.0\.1:PORT"):
        ServerWindow("tcp://-a:6000", 0.5)


@pytest.mark.browser
@pytest.mark.slow
def test_live_viewer_in_browser(browser, result):  # noqa: F811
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
            seek(page, float(result.t[150]))
            pos = np.array(node_in_s(page, EE_NODE))
            assert np.abs(pos[:2] - mm.end_effector(result.q[150])).max() < 1e-6
        finally:
            page.close()
        pid = v.pid
    assert not Path(f"/proc/{pid}").exists()


@pytest.mark.browser
@pytest.mark.slow
def test_a_browser_connecting_after_animate_gets_the_animation(browser, result):  # noqa: F811
    """``pinmm view`` sends the animation at once and serves it to whoever connects later."""
    with viz.Viewer(port=0) as v:
        v.animate(result)
        page = browser.new_page(viewport=VIEWPORT)
        try:
            page.goto(v.url)
            page.wait_for_function("() => viewer.animator.actions.length > 0", timeout=15_000)
            assert v.browser_count() == 1
        finally:
            page.close()


def test_the_server_runs_this_pinmm_whatever_the_current_folder(tmp_path, monkeypatch):
    """``python -m`` puts the current folder first on sys.path: another pinmm there (a
    checkout without the server module) must not be the one the server runs."""
    (tmp_path / "pinmm").mkdir()
    (tmp_path / "pinmm" / "__init__.py").write_text("raise ImportError('the wrong pinmm')\n")
    monkeypatch.chdir(tmp_path)
    with viz.Viewer(port=0) as v:
        assert v.browser_count() == 0 and raw_http(port_of(v.url), f"127.0.0.1:"
                                                   f"{port_of(v.url)}").split()[1] == "200"
