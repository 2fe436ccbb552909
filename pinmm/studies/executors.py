"""Where the runs of a study execute: serially, on a local process pool, or on Dask.

:func:`executor_for` turns the ``executor`` argument of :meth:`pinmm.Study.run` into a
``concurrent.futures.Executor`` (or None: serial, in this process):

- ``None`` or ``"process"`` (default): a ``ProcessPoolExecutor`` over this machine's cores
  (serial when there is one core or one run);
- ``"serial"``: every run in this process, one after the other;
- any ``concurrent.futures.Executor`` (yours: not shut down by the study);
- a ``dask.distributed.Client`` (its ``get_executor(pure=False)``);
- a scheduler address ``"tcp://HOST:PORT"``: a Client connected to that running cluster
  (:func:`connect`, closed at the end).

The workers of the local process pool end when the process that started them dies, however
it dies (SIGKILL included): on Linux by a parent-death signal (``prctl(PR_SET_PDEATHSIG)``),
everywhere by a thread in each worker that watches its parent (:func:`die_with_parent`).

Dask (``pip install pinmm[dask]``) is optional: it is imported only when asked for. The workers
of a remote cluster must have the same pinmm installed. :func:`local_cluster` starts a local
Dask cluster (the command line's ``--workers N``).
"""

from __future__ import annotations

import asyncio
import contextlib
import ctypes
import os
import signal
import socket
import sys
import threading
import time
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from importlib.util import find_spec
from urllib.parse import urlsplit

from ..errors import InputError

__all__ = ["executor_for", "connected", "connect", "local_cluster", "die_with_parent",
           "SCHEDULER_TIMEOUT", "HAVE_DASK", "PARENT_POLL"]

#: Seconds to wait for a Dask scheduler before giving up (the TCP check and the handshake each).
SCHEDULER_TIMEOUT = 4.0
#: True when dask.distributed is installed.
HAVE_DASK = find_spec("distributed") is not None

#: Interval [s] at which a pool worker checks that its parent is alive.
PARENT_POLL = 0.25
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent() -> None:
    """Make this process (a pool worker) end when its parent process dies, however it dies:
    on Linux the kernel sends it SIGKILL (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon
    thread checks every :data:`PARENT_POLL` s that the parent is still the one it started
    with (an orphan is re-parented) and ends the process otherwise. The initializer of the
    study's process pool."""
    parent = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the watcher thread does it
            pass
    if parent == 1:  # the parent died before this worker started
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="pinmm-parent-watch", daemon=True).start()


_NO_DASK = ("Dask is not installed: pip install 'pinmm[dask]' (or 'dask[distributed]') to run "
            "studies on a Dask cluster")


def _require_dask():
    if not HAVE_DASK:
        raise InputError(_NO_DASK)
    import distributed  # noqa: PLC0415 (an optional dependency, imported when asked for)
    import distributed.core  # noqa: PLC0415
    return distributed


def _is_client(obj) -> bool:
    return type(obj).__module__.split(".")[0] == "distributed" and \
        callable(getattr(obj, "get_executor", None))


def connect(address: str, timeout: float = SCHEDULER_TIMEOUT):
    """A ``dask.distributed.Client`` connected to the scheduler at ``address``
    (``tcp://HOST:PORT``).

    Raises:
        InputError: the address is malformed, nothing answers there within ``timeout`` s, or
            what answers is not a Dask scheduler (each message names the address); also when
            Dask is not installed.
    """
    distributed = _require_dask()
    if not isinstance(address, str) or "://" not in address:
        raise InputError(f"scheduler address {address!r} is invalid: give tcp://HOST:PORT")
    parts = urlsplit(address)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if parts.scheme not in ("tcp", "tls") or not host or port is None:
        raise InputError(f"scheduler address {address!r} is invalid: give tcp://HOST:PORT "
                         "(e.g. tcp://127.0.0.1:8786)")
    try:  # a fast, clear answer for a closed port or an unknown host
        with socket.create_connection((host, port), timeout=timeout):
            pass
    except OSError as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address}: "
                         f"{exc.strerror or exc} (is a scheduler running there? start one "
                         "with `dask scheduler`, or use --workers N for a local cluster)") \
            from None
    # what answers must speak Dask's protocol and say it is a scheduler (a Client would
    # otherwise hang or fail obscurely on another service)
    with ThreadPoolExecutor(1) as pool:  # asyncio.run needs a thread without a running loop
        try:
            info = pool.submit(asyncio.run, _identity(distributed, address, timeout)).result()
        except Exception as exc:  # noqa: BLE001 (any failure means: not a usable scheduler)
            info = f"{type(exc).__name__}: {exc}"
    kind = info.get("type") if isinstance(info, dict) else None
    if kind != "Scheduler":
        raise InputError(f"cannot connect to the Dask scheduler at {address}: what answers "
                         f"there is not a Dask scheduler ({str(info)[:200]})")
    try:
        return distributed.Client(address, timeout=f"{timeout}s", set_as_default=False)
    except Exception as exc:  # noqa: BLE001
        raise InputError(f"cannot connect to the Dask scheduler at {address} within "
                         f"{timeout:g} s: {type(exc).__name__}: {exc}") from None


async def _identity(distributed, address: str, timeout: float):
    """The scheduler's identity() reply (a dict with "type": "Scheduler"), within timeout."""
    r = distributed.core.rpc(address, timeout=timeout)
    try:
        return await asyncio.wait_for(r.identity(), timeout)
    finally:
        await r.close_rpc()


@contextlib.contextmanager
def local_cluster(n_workers: int, threads_per_worker: int = 1):
    """Context manager: a Dask ``LocalCluster`` of ``n_workers`` processes of
    ``threads_per_worker`` threads each and a Client to it (yielded); both are closed on
    exit."""
    distributed = _require_dask()
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1:
        raise InputError(f"n_workers = {n_workers!r} is invalid: must be an integer >= 1")
    cluster = distributed.LocalCluster(n_workers=n_workers,
                                       threads_per_worker=threads_per_worker,
                                       processes=True, dashboard_address=None)
    try:
        client = distributed.Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


_BAD_EXECUTOR = ("is invalid: give 'serial', 'process', a scheduler address tcp://HOST:PORT, a "
                 "dask.distributed.Client or a concurrent.futures.Executor")


@contextlib.contextmanager
def connected(executor):
    """Context manager: check the ``executor`` argument before anything runs; a scheduler
    address is connected to here (the Client is yielded, and closed on exit), anything else is
    yielded unchanged."""
    if executor is None or executor in ("serial", "process"):
        yield executor
        return
    if isinstance(executor, str):
        if "://" not in executor:
            raise InputError(f"executor = {executor!r} {_BAD_EXECUTOR}")
        client = connect(executor)
        try:
            yield client
        finally:
            client.close()
        return
    if not (_is_client(executor) or isinstance(executor, Executor)
            or callable(getattr(executor, "submit", None))):
        raise InputError(f"executor = {executor!r} {_BAD_EXECUTOR}")
    yield executor


@contextlib.contextmanager
def executor_for(executor, n_jobs: int, max_workers: int | None = None):
    """Context manager yielding the ``concurrent.futures.Executor`` for ``executor`` (see the
    module docstring), or None for serial execution, for ``n_jobs`` runs (a default process
    pool has min(n_jobs, max_workers or the number of cores) workers); what it created, it
    shuts down."""
    if max_workers is not None and (isinstance(max_workers, bool) or
                                    not isinstance(max_workers, int) or max_workers < 1):
        raise InputError(f"max_workers = {max_workers!r} is invalid: must be an integer >= 1")
    if executor is None or executor == "process":
        workers = min(max_workers or os.cpu_count() or 1, max(n_jobs, 1))
        if workers <= 1:
            yield None
            return
        pool = ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent)
        try:
            yield pool
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    if executor == "serial":
        yield None
        return
    if isinstance(executor, str):  # a scheduler address: its Client, closed on exit
        with connected(executor) as client, executor_for(client, n_jobs, max_workers) as ex:
            yield ex
        return
    if _is_client(executor):
        ex = executor.get_executor(pure=False)
        try:
            yield ex
        finally:
            ex.shutdown(wait=False)
        return
    if isinstance(executor, Executor) or callable(getattr(executor, "submit", None)):
        yield executor
        return
    raise InputError(f"executor = {executor!r} {_BAD_EXECUTOR}")
