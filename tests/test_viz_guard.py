"""The one Host/Origin check of both local servers (pinmm.viz.guard): a table of Host and
Origin headers, each served or refused as the rule says (a loopback name or address with the
server's own port; an Origin, when sent, ``http://`` one of these), by the check itself and
by both live servers: the meshcat viewer's and the design page's, for the page and for the
websocket alike."""

from __future__ import annotations

import pytest

from pinmm import viz
from pinmm.viz import refusal
from pinmm.viz.guard import loopback_host

from test_viz_common import port_of, raw_http, ws_upgrade

#: (Host, Origin, served?) with {p} the server's port and {q} another port. The expected
#: answers are the rule's, written out by hand.
TABLE = [
    ("127.0.0.1:{p}", None, True),
    ("localhost:{p}", None, True),
    ("LOCALHOST:{p}", None, True),
    ("[::1]:{p}", None, True),
    ("127.1.2.3:{p}", None, True),           # any address of 127.0.0.0/8
    ("127.255.255.254:{p}", None, True),
    ("127.0.0.1", None, False),              # no port
    ("localhost", None, False),
    ("127.0.0.1:{q}", None, False),          # another port
    ("[::1]", None, False),
    ("::1:{p}", None, False),                # IPv6 without brackets
    ("128.0.0.1:{p}", None, False),          # outside 127.0.0.0/8
    ("0.0.0.0:{p}", None, False),
    ("192.168.1.5:{p}", None, False),
    ("evil.example:{p}", None, False),       # DNS rebinding
    ("127.0.0.1.evil.example:{p}", None, False),
    ("localhost.evil.example:{p}", None, False),
    ("[::ffff:127.0.0.1]:{p}", None, False),
    ("127.0.0.1:{p}", "http://127.0.0.1:{p}", True),
    ("127.0.0.1:{p}", "http://localhost:{p}", True),
    ("localhost:{p}", "http://[::1]:{p}", True),
    ("127.0.0.1:{p}", "http://127.0.0.2:{p}", True),
    ("127.0.0.1:{p}", "http://evil.example", False),
    ("127.0.0.1:{p}", "http://evil.example:{p}", False),
    ("127.0.0.1:{p}", "https://127.0.0.1:{p}", False),   # another scheme
    ("127.0.0.1:{p}", "http://127.0.0.1:{q}", False),    # another port
    ("127.0.0.1:{p}", "http://127.0.0.1", False),
    ("127.0.0.1:{p}", "null", False),                    # a sandboxed or file: page
    ("127.0.0.1:{p}", "http://127.0.0.1:{p}/x", False),
]


def _rows(port: int):
    other = port + 1 if port < 65535 else port - 1
    for host, origin, ok in TABLE:
        yield (host.format(p=port, q=other),
               None if origin is None else origin.format(p=port, q=other), ok)


@pytest.mark.parametrize("port", [8080, 7000, 65535])
def test_the_check_follows_the_rule(port):
    for host, origin, ok in _rows(port):
        why = refusal(host, origin, port)
        assert (why is None) == ok, (host, origin, why)
        if not ok:
            assert why == (f"Origin {origin!r}" if loopback_host(host, port)
                           else f"Host {host!r}")
    assert refusal(None, None, port) == "Host None"  # no Host header: refused


def _check_server(port: int, page: str, socket_path: str):
    """Each row of the table against the live server on ``port``: the page (GET ``page``)
    and a websocket upgrade at ``socket_path`` (its Origin the row's, or the host's own)."""
    wrong = []
    for host, origin, ok in _rows(port):
        extra = "" if origin is None else f"Origin: {origin}\r\n"
        status = raw_http(port, host, page, extra).split()[1]
        if (status == "200") != ok or (not ok and status != "403"):
            wrong.append(("page", host, origin, status))
        ws_origin = origin if origin is not None else f"http://{host}"
        ws_ok = ok and refusal(host, ws_origin, port) is None
        status = raw_http(port, host, socket_path, ws_upgrade(ws_origin)).split()[1]
        if (status == "101") != ws_ok or (not ws_ok and status != "403"):
            wrong.append(("websocket", host, ws_origin, status))
    assert not wrong


def test_the_meshcat_viewer_follows_the_table():
    with viz.Viewer(port=0) as v:
        _check_server(port_of(v.url), "/static/", "/")


def test_the_design_page_follows_the_table(design_server):
    s = design_server  # the test run's (conftest.py)
    before = s.guard.refused
    _check_server(s.port, "/", "/")
    # each refused row twice (page and websocket), and nothing else
    assert s.guard.refused - before == 2 * sum(not ok for _, _, ok in _rows(s.port))
