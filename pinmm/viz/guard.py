"""The one Host/Origin check of pinmm's local servers (the meshcat viewer and the design page).

A page of another site can reach a server on 127.0.0.1 through DNS rebinding (its own host
name then resolves to 127.0.0.1, and the browser sends that name as Host) or through a
websocket opened from its own origin (the browser sends that origin). So a request is served
only when its ``Host`` header names this server, a loopback name or address with the
server's own port (``localhost:PORT``, ``127.x.y.z:PORT`` for any address of 127.0.0.0/8,
``[::1]:PORT``), and its ``Origin`` header, when it has one (browsers send it on every
websocket and on cross-origin requests), is ``http://`` one of these.

:func:`refusal` is the check; the meshcat server (:mod:`pinmm.viz.meshcat_server`) calls it
before any handler runs, and :class:`HostGuard` is a TCP front that calls it for a server
that offers no hook of its own (viser, under the design page).
"""

from __future__ import annotations

import asyncio
import ipaddress
import sys
import threading

from ..errors import ViewerError

__all__ = ["loopback_host", "refusal", "HostGuard"]


def loopback_host(hostport: str, port: int) -> bool:
    """True when ``hostport`` (a Host header's value, or an origin without its scheme) is a
    loopback name or address with the port ``port``: ``localhost:PORT``, ``127.x.y.z:PORT``
    (any address of 127.0.0.0/8) or ``[::1]:PORT``; case and surrounding spaces are ignored.

    Args:
        hostport: "HOST:PORT" (an IPv6 address in brackets).
        port: the server's own TCP port (1..65535).
    """
    text = hostport.strip().lower()
    host, sep, tail = text.rpartition(":")
    if not sep or not tail.isdigit() or int(tail) != int(port):
        return False
    if host == "localhost":
        return True
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
        if "." in host:  # an IPv4-mapped form is not a name a browser sends for ::1
            return False
    elif ":" in host:  # an IPv6 address must be in brackets
        return False
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def refusal(host: str | None, origin: str | None, port: int) -> str | None:
    """Why a request with the headers ``host`` and ``origin`` is not for the server on
    ``port``, or None when it may be served.

    Args:
        host: the request's Host header (None when it has none: refused).
        origin: the request's Origin header (None when it has none: no check).
        port: the server's own TCP port (1..65535).

    Returns:
        None, or "Host '...'" / "Origin '...'" naming the header that is refused.
    """
    if host is None or not loopback_host(host, port):
        return f"Host {host!r}"
    if origin is not None:
        scheme, sep, rest = origin.strip().lower().partition("://")
        if scheme != "http" or not sep or "/" in rest or not loopback_host(rest, port):
            return f"Origin {origin!r}"
    return None


class HostGuard:
    """A TCP front for a local HTTP/websocket server that refuses a foreign Host or Origin.

    Listens on ``host`` (a loopback address) at ``port`` (0: any free port) and forwards each
    accepted connection to 127.0.0.1:``backend_port``. A connection whose first request head
    fails :func:`refusal` (with the guard's own port) gets ``HTTP/1.1 403`` and is closed; the
    backend never sees it. (viser's HTTP server answers one request per connection, so the
    first head is the only one.)

    Args:
        backend_port: the TCP port of the server behind the guard, on 127.0.0.1.
        host: the loopback address to listen on.
        port: the port to listen on (0: any free port).
        log: called with a line for each refused request (default: print it on stderr).
        name: the server's name in those lines (e.g. "pinmm design").
    """

    def __init__(self, backend_port: int, host: str = "127.0.0.1", port: int = 0,
                 log=None, name: str = "pinmm design"):
        self.backend_port = int(backend_port)
        self.host = host
        self.port = int(port)
        self.name = name
        self.refused = 0
        self._log = log if log is not None else (lambda text: print(text, file=sys.stderr))
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._stop: asyncio.Event | None = None
        self._error: BaseException | None = None

    def start(self) -> "HostGuard":
        """Listen (in a thread of its own); returns self. ViewerError when the port cannot
        be bound."""
        ready = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(ready,), daemon=True,
                                        name="pinmm-host-guard")
        self._thread.start()
        ready.wait(10.0)
        if self._error is not None:
            raise ViewerError(f"cannot listen on {self.host} port {self.port}: {self._error}")
        return self

    def _run(self, ready: threading.Event) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop

        async def main():
            self._stop = asyncio.Event()
            try:
                server = await asyncio.start_server(self._handle, self.host, self.port)
            except OSError as exc:
                self._error = exc
                ready.set()
                return
            self.port = server.sockets[0].getsockname()[1]
            ready.set()
            async with server:
                await self._stop.wait()

        try:
            loop.run_until_complete(main())
        finally:
            loop.close()

    def stop(self) -> None:
        """Stop listening and end the guard's thread."""
        if self._loop is not None and self._stop is not None and not self._loop.is_closed():
            try:
                self._loop.call_soon_threadsafe(self._stop.set)
            except RuntimeError:  # loop already closed
                pass
        if self._thread is not None:
            self._thread.join(5.0)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter):
        try:
            head = await asyncio.wait_for(reader.readuntil(b"\r\n\r\n"), 30.0)
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, asyncio.TimeoutError,
                ConnectionError):
            writer.close()
            return
        headers = {}
        for line in head.decode("latin-1").split("\r\n")[1:]:
            name, sep, value = line.partition(":")
            if sep:
                headers[name.strip().lower()] = value.strip()
        bad = refusal(headers.get("host"), headers.get("origin"), self.port)
        if bad is not None:
            self.refused += 1
            self._log(f"{self.name}: refused a request with {bad} (expected a loopback name "
                      f"or address with port {self.port})")
            body = f"403 Forbidden: {bad} is not this server\n".encode()
            writer.write(b"HTTP/1.1 403 Forbidden\r\nContent-Type: text/plain\r\n"
                         b"Connection: close\r\nContent-Length: " + str(len(body)).encode()
                         + b"\r\n\r\n" + body)
            try:
                await writer.drain()
            except ConnectionError:
                pass
            writer.close()
            return
        try:
            br, bw = await asyncio.open_connection("127.0.0.1", self.backend_port)
        except OSError:
            writer.close()
            return
        bw.write(head)

        async def pipe(src: asyncio.StreamReader, dst: asyncio.StreamWriter):
            try:
                while True:
                    data = await src.read(65536)
                    if not data:
                        break
                    dst.write(data)
                    await dst.drain()
            except (ConnectionError, asyncio.CancelledError):
                pass
            finally:
                try:
                    dst.close()
                except RuntimeError:  # pragma: no cover - loop closing
                    pass

        await asyncio.gather(pipe(reader, bw), pipe(br, writer))
