"""Benchmark of the meshcat viewer: HTML export, server start, and how long each of its error
paths takes (the test suite asserts no wall-clock time; the timings live here).

Measured (wall clock, ``--repeat`` repetitions, best and median reported):

* ``simulation``: the 10 s Example 1 run that is exported (``--t-end``);
* ``export_html``: writing it as the self-contained HTML animation;
* ``viewer_start`` / ``viewer_close``: ``Viewer(port=0)`` until its server answers, and close();
* ``port_taken_error``: ``Viewer(port=P)`` with P already in use, until the ViewerError;
* ``no_browser_wait_0.4s``: ``wait_for_browser(0.4)`` with no browser, until the ViewerError
  (the timeout's accuracy: should be a little over 0.4 s);
* ``unreachable_zmq_0.5s``: ``Viewer(zmq_url=<nobody>, timeout=0.5)`` until the ViewerError;
* ``malformed_zmq_url``: ``Viewer(zmq_url="garbage")`` until the ViewerError (no connection);
* ``foreign_host_403``: one raw HTTP request with a foreign Host header, until the 403;
* ``cli_bad_option``: ``pinmm view --port 99999`` until exit status 2 (before simulating).

With ``--screenshot PNG`` it also renders the exported page in headless Debian chromium
(Playwright) at 1280x720, paused at ``--at`` seconds, e.g. the picture in docs/screenshot.png:

    python benchmarks/bench_viz.py --screenshot docs/screenshot.png

Prints a table and writes benchmarks/results/bench_viz.json (or ``--out FILE``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import platform
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _common import write_json  # noqa: E402
from pinmm.errors import ViewerError  # noqa: E402
from pinmm.simulate import simulate  # noqa: E402
from pinmm.tasks import example_task  # noqa: E402
from pinmm.viz import Viewer, export_html  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def screenshot(html: Path, png: Path, at: float, width: int = 1280, height: int = 720) -> None:
    """Render ``html`` paused at time ``at`` [s] into ``png`` (offline, file:// URL)."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                     timeout=30_000)
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            page.route("**/*", lambda r: r.continue_() if r.request.url.startswith(
                ("file:", "data:", "blob:")) else r.abort())
            page.goto(html.resolve().as_uri())
            page.wait_for_function("window.pinmm && window.pinmm.ready === true",
                                   timeout=30_000)
            page.evaluate("""async (t) => {
                viewer.animator.pause(); viewer.animator.seek(t);
                viewer.animator.display_progress(t);
                await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
            }""", at)
            page.screenshot(path=str(png))
        finally:
            browser.close()


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _expect_error(fn, kind=ViewerError):
    def run():
        try:
            fn()
        except kind:
            return
        raise AssertionError(f"{fn} did not raise {kind.__name__}")
    return run


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _foreign_host(port: int) -> None:
    with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
        s.sendall(f"GET /static/ HTTP/1.1\r\nHost: evil.example:{port}\r\n"
                  "Connection: close\r\n\r\n".encode())
        status = s.recv(4096).split(b"\r\n", 1)[0]
    if b" 403 " not in status + b" ":
        raise AssertionError(f"expected 403, got {status!r}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0, help="simulated duration [s]")
    ap.add_argument("--repeat", type=int, default=5, help="timing repetitions")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "bench_viz.json"))
    ap.add_argument("--screenshot", metavar="PNG", help="also render the page to this PNG")
    ap.add_argument("--at", type=float, default=4.0, help="time [s] shown in the screenshot")
    args = ap.parse_args(argv)
    n = max(1, args.repeat)
    runs: dict[str, list[float]] = {}

    def record(name, fn):
        runs.setdefault(name, []).append(_timed(fn))

    with tempfile.TemporaryDirectory() as tmp:
        html = Path(tmp) / "example1.html"
        holder = {}
        for _ in range(n):
            record("simulation", lambda: holder.update(r=simulate(example_task(1),
                                                                   t_end=args.t_end)))
            record("export_html", lambda: export_html(holder["r"], html))
        result = holder["r"]
        size = html.stat().st_size
        for _ in range(n):
            record("viewer_start", lambda: holder.update(v=Viewer(port=0)))
            v = holder["v"]
            port = int(v.url.rsplit(":", 1)[1].split("/")[0])
            record("no_browser_wait_0.4s", _expect_error(lambda: v.wait_for_browser(0.4)))
            record("foreign_host_403", lambda: _foreign_host(port))
            record("viewer_close", v.close)
            with socket.socket() as s:
                s.bind(("127.0.0.1", 0))
                s.listen()
                taken = s.getsockname()[1]
                record("port_taken_error", _expect_error(lambda: Viewer(port=taken)))
            nobody = _free_port()
            record("unreachable_zmq_0.5s", _expect_error(
                lambda: Viewer(zmq_url=f"tcp://127.0.0.1:{nobody}", timeout=0.5)))
            record("malformed_zmq_url", _expect_error(lambda: Viewer(zmq_url="garbage")))
            from pinmm.cli import main as cli_main
            with contextlib.redirect_stderr(io.StringIO()):
                record("cli_bad_option", lambda: cli_main(["view", "--port", "99999"]))
        if args.screenshot:
            png = Path(args.screenshot)
            if not png.parent.is_dir():
                raise SystemExit(f"the folder {str(png.parent)!r} does not exist")
            screenshot(html, png, args.at)

    timings = {k: {"best_s": min(v), "median_s": statistics.median(v), "runs_s": v}
               for k, v in runs.items()}
    record_ = {
        "benchmark": "meshcat viewer: export of Example 1, server start, error paths",
        "t_end_s": args.t_end,
        "samples": int(result.t.size),
        "html_bytes": size,
        "status": result.status,
        "repeat": n,
        "timings": timings,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    print(f"Example 1, t_end = {args.t_end:g} s ({record_['samples']} samples), HTML "
          f"{size / 1e6:.2f} MB, {n} repetitions")
    print(f"{'what':24s} {'best [s]':>10s} {'median [s]':>11s}")
    for k, v in timings.items():
        print(f"{k:24s} {v['best_s']:10.3f} {v['median_s']:11.3f}")
    write_json(record_, args.out)
    if args.screenshot:
        print(f"screenshot: {args.screenshot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
