"""The meshcat server pinmm runs for :class:`pinmm.viz.Viewer`:
``python -m pinmm.viz.meshcat_server HOST PORT PARENT_PID``.

meshcat's ZMQWebSocketBridge, but its web server bound to the given loopback host only
(meshcat's own ``app.listen(port)`` listens on all interfaces) and its ZMQ socket on a free
port of the same host. PORT > 0: that port; 0: any free port; < 0: the first free one in
7000-7099. It prints one line ``PINMM_SERVER <json>`` (zmq_url, web_url, port, pid) or
``PINMM_SERVER_ERROR <json>`` (kind, message) and exits 2, answers the extra ZMQ request
``pinmm_clients`` with the number of connected browsers, and exits when its parent dies.
Every request, the page and the websocket alike, passes :func:`pinmm.viz.guard.refusal`
(Host a loopback name or address with the server's port, Origin, when sent, ``http://`` one
of these) before any handler runs; anything else gets 403.
"""

from __future__ import annotations

import errno
import json
import os
import sys

from .guard import refusal

__all__ = ["main", "serve"]


def _fail(kind: str, message: str):
    print("PINMM_SERVER_ERROR " + json.dumps({"kind": kind, "message": message}), flush=True)
    sys.exit(2)


def serve(host: str, port: int, parent: int) -> None:
    """Run the server until the parent process ``parent`` dies (or SIGINT).

    Args:
        host: the loopback address to listen on (checked by the Viewer).
        port: the web port: > 0 that port, 0 any free port, < 0 the first free in 7000-7099.
        parent: process id whose death stops the server.
    """
    try:
        import tornado.httpserver
        import tornado.ioloop
        import tornado.netutil
        import tornado.web
        import zmq
        from meshcat.servers.tree import SceneTree
        from meshcat.servers.zmqserver import (VIEWER_HTML, VIEWER_ROOT,
                                               StaticFileHandlerNoCache, WebSocketHandler,
                                               ZMQWebSocketBridge)
    except ImportError as exc:
        _fail("import", f"{type(exc).__name__}: {exc}")

    class GuardedApplication(tornado.web.Application):
        """Serves only the requests :func:`refusal` lets through; anything else, websocket
        upgrades included, gets 403 before any handler runs."""
        port = 0

        def find_handler(self, request, **kwargs):
            bad = refusal(request.headers.get("Host"), request.headers.get("Origin"),
                          self.port)
            if bad is not None:
                sys.stderr.write(f"pinmm viewer: refused a request with {bad}\n")
                return self.get_handler_delegate(request, tornado.web.ErrorHandler,
                                                 {"status_code": 403})
            return tornado.web.Application.find_handler(self, request, **kwargs)

    class OriginCheckedSocket(WebSocketHandler):
        def check_origin(self, origin):  # the application checked it (tornado's own check
            return True                  # compares it with Host, which refusal did already)

    class Bridge(ZMQWebSocketBridge):
        def make_app(self):
            return GuardedApplication([
                (r"/static/(.*)", StaticFileHandlerNoCache,
                 {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
                (r"/", OriginCheckedSocket, {"bridge": self})])

        def __init__(self, host, port):
            self.host = host
            self.websocket_pool = set()
            self.app = self.make_app()
            self.ioloop = tornado.ioloop.IOLoop.current()
            ports = [port] if port > 0 else (list(range(7000, 7100)) if port < 0 else [0])
            sockets, last = None, None
            for p in ports:
                try:
                    sockets = tornado.netutil.bind_sockets(p, address=host)
                    break
                except OSError as exc:
                    last = exc
            if sockets is None:
                if last is not None and last.errno == errno.EADDRINUSE:
                    _fail("port_in_use", "port %s on %s is already in use" % (
                        port if port > 0 else "7000-7099", host))
                _fail("bind", f"cannot listen on {host} port {port}: {last}")
            server = tornado.httpserver.HTTPServer(self.app)
            server.add_sockets(sockets)
            self.fileserver_port = sockets[0].getsockname()[1]
            self.app.port = self.fileserver_port
            zhost = f"[{host}]" if ":" in host else host
            try:
                self.zmq_socket, self.zmq_stream, _ = self.setup_zmq(f"tcp://{zhost}:*")
            except zmq.error.ZMQError as exc:
                _fail("bind", f"cannot bind the ZMQ socket on {host}: {exc}")
            self.zmq_url = self.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
            self.web_url = "http://%s:%d/static/" % (zhost, self.fileserver_port)
            self.tree = SceneTree()

        def handle_zmq(self, frames):
            if frames and frames[0] == b"pinmm_clients":
                self.zmq_socket.send(str(len(self.websocket_pool)).encode())
                return
            ZMQWebSocketBridge.handle_zmq(self, frames)

    bridge = Bridge(host, port)
    print("PINMM_SERVER " + json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url,
                                        "port": bridge.fileserver_port, "pid": os.getpid()}),
          flush=True)
    sys.stdout = sys.stderr

    def watch_parent():
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


def main(argv=None) -> None:
    """``python -m pinmm.viz.meshcat_server HOST PORT PARENT_PID``.

    Args:
        argv: the three arguments (default: ``sys.argv[1:]``).
    """
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        _fail("usage", "usage: python -m pinmm.viz.meshcat_server HOST PORT PARENT_PID")
    serve(args[0], int(args[1]), int(args[2]))


if __name__ == "__main__":
    main()
