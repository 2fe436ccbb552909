"""Benchmark: export of the HTML animation of a 10 s Example 1 run.

Times the simulation and the export separately (wall clock, best of ``--repeat``) and writes
them to benchmarks/results/bench_viz.json. With ``--screenshot PNG`` it also renders the exported
page in headless Debian chromium (Playwright) at 1280x720, paused at ``--at`` seconds, e.g. the
picture in docs/screenshot.png:

    python benchmarks/bench_viz.py --screenshot docs/screenshot.png
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from pinmm.simulate import simulate  # noqa: E402
from pinmm.tasks import example_task  # noqa: E402
from pinmm.viz import export_html  # noqa: E402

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
            png.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(png))
        finally:
            browser.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0, help="simulated duration [s]")
    ap.add_argument("--repeat", type=int, default=3, help="timing repetitions (best is kept)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "bench_viz.json"))
    ap.add_argument("--screenshot", metavar="PNG", help="also render the page to this PNG")
    ap.add_argument("--at", type=float, default=4.0, help="time [s] shown in the screenshot")
    args = ap.parse_args(argv)

    sim_times, export_times = [], []
    with tempfile.TemporaryDirectory() as tmp:
        html = Path(tmp) / "example1.html"
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            result = simulate(example_task(1), t_end=args.t_end)
            t1 = time.perf_counter()
            export_html(result, html)
            t2 = time.perf_counter()
            sim_times.append(t1 - t0)
            export_times.append(t2 - t1)
        size = html.stat().st_size
        if args.screenshot:
            screenshot(html, Path(args.screenshot), args.at)
    record = {
        "benchmark": "export_html of Example 1",
        "t_end_s": args.t_end,
        "samples": int(result.t.size),
        "simulation_s": min(sim_times),
        "export_s": min(export_times),
        "simulation_runs_s": sim_times,
        "export_runs_s": export_times,
        "html_bytes": size,
        "status": result.status,
        "python": platform.python_version(),
        "machine": platform.machine(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"Example 1, t_end = {args.t_end:g} s ({record['samples']} samples): "
          f"simulation {record['simulation_s']:.3f} s, HTML export {record['export_s']:.3f} s, "
          f"file {size / 1e6:.2f} MB -> {out}")
    if args.screenshot:
        print(f"screenshot: {args.screenshot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
