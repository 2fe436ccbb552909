"""The design page's worker process: it computes the time-domain runs behind the 3D view, so
that they do not hold the server process's GIL against the page's updates.

:class:`RunWorker` starts ``python -m pinmm.apps.design.worker`` (a subprocess the page owns; no
multiprocessing, so a user's script needs no ``if __name__ == "__main__"`` guard) and talks to
it through its standard input and output: length-prefixed pickles of a request
``(function name, args)`` and of the answer ``("ok", value)`` or ``("error", exception)``.
A function that is a generator streams: each value it yields goes back at once as
``("part", value)`` (the caller's ``on_part`` gets it while the function goes on), and its
return value is the answer.
The worker ignores Ctrl-C (the page stops it) and exits when its input closes, so it never
outlives the page. The functions it runs are named in :data:`FUNCTIONS`.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pickle
import signal
import struct
import subprocess
import sys
import threading
from pathlib import Path

from ...errors import SimulationError

__all__ = ["RunWorker", "FUNCTIONS", "drain", "main"]

#: The folder that holds this pinmm package.
_ROOT = str(Path(__file__).resolve().parents[3])
#: Functions the worker may run: name -> "module:function".
FUNCTIONS = {"compute_run": "pinmm.apps.design.run:compute_run",
             "run_stages": "pinmm.apps.design.run:run_stages", "pid": "os:getpid"}
_HEAD = struct.Struct("!Q")


def _send(stream, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEAD.pack(len(data)) + data)
    stream.flush()


def _receive(stream):
    head = stream.read(_HEAD.size)
    if len(head) < _HEAD.size:
        raise EOFError("the stream closed")
    (n,) = _HEAD.unpack(head)
    data = stream.read(n)
    if len(data) < n:
        raise EOFError("the stream closed mid-message")
    return pickle.loads(data)


def drain(stream, on_part):
    """Run the generator ``stream`` to its end: each value it yields goes to ``on_part`` at
    once (a part of the answer); returns the generator's return value (the answer).

    Args:
        stream: a generator.
        on_part: ``on_part(value)`` for each yielded value.
    """
    while True:
        try:
            part = next(stream)
        except StopIteration as stop:
            return stop.value
        on_part(part)


class RunWorker:
    """A worker process that runs :data:`FUNCTIONS` on request, one call at a time.

    :meth:`call` blocks until the answer comes back (handing a streaming function's parts to
    ``on_part`` as they come) and re-raises the worker's exception; a worker found dead
    before a call is restarted, one that dies during a call makes that call raise
    SimulationError. :meth:`close` ends the process (and waits for it)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._proc: subprocess.Popen | None = None
        self._closed = False
        self._start()

    def _start(self) -> None:
        # run in this pinmm's folder: ``-m`` puts the current folder first on sys.path, and
        # another pinmm there (a checkout) would be run instead
        self._proc = subprocess.Popen([sys.executable, "-m", "pinmm.apps.design.worker"],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      close_fds=True, cwd=_ROOT)

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self._proc.pid

    def call(self, name: str, *args, on_part=None):
        """Run ``FUNCTIONS[name](*args)`` in the worker and return its value.

        Args:
            name: a key of :data:`FUNCTIONS`.
            args: its arguments (pickled).
            on_part: ``on_part(value)`` for each part a streaming (generator) function sends
                before its answer, called in this thread as the part arrives; None drops them.
        """
        with self._lock:
            if self._closed:
                raise SimulationError("the design page's worker process was stopped")
            if self._proc.poll() is not None:
                self._start()
            try:
                _send(self._proc.stdin, (name, args))
                status, value = _receive(self._proc.stdout)
                while status == "part":
                    if on_part is not None:
                        on_part(value)
                    status, value = _receive(self._proc.stdout)
            except (BrokenPipeError, EOFError, OSError) as exc:
                code = self._proc.poll()
                raise SimulationError(f"the design page's worker process (pid {self.pid}) "
                                      f"ended unexpectedly (exit status {code}): {exc}") \
                    from None
        if status == "error":
            raise value
        return value

    def close(self) -> None:
        """End the worker process: close its input (it exits) and wait; kill it after 5 s."""
        with self._lock:
            self._closed = True
            proc = self._proc
            if proc is None or proc.poll() is not None:
                return
            try:
                proc.stdin.close()
            except OSError:  # pragma: no cover - already gone
                pass
            try:
                proc.wait(5.0)
            except subprocess.TimeoutExpired:  # pragma: no cover - a run still going
                proc.kill()
                proc.wait()
            proc.stdout.close()


def main() -> int:
    """The worker's loop (``python -m pinmm.apps.design.worker``)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed goes to stderr, not into the protocol
    inp = sys.stdin.buffer
    for target in FUNCTIONS.values():  # import now, while the page loads: the first run is fast
        importlib.import_module(target.partition(":")[0])
    funcs = {}
    while True:
        try:
            name, args = _receive(inp)
        except EOFError:
            return 0
        try:
            if name not in funcs:
                module, _, attr = FUNCTIONS[name].partition(":")
                funcs[name] = getattr(importlib.import_module(module), attr)
            value = funcs[name](*args)
            if inspect.isgenerator(value):  # a stream: its parts at once, then its answer
                value = drain(value, lambda part: _send(out, ("part", part)))
            answer = ("ok", value)
        except Exception as exc:  # sent back and re-raised by RunWorker.call
            try:
                pickle.dumps(exc)
            except Exception:
                exc = SimulationError(f"{type(exc).__name__}: {exc}")
            answer = ("error", exc)
        _send(out, answer)


if __name__ == "__main__":  # pragma: no cover - the subprocess
    sys.exit(main())
