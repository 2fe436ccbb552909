"""The design page's latency: pinmm.apps.design.panels and the page's update path per parameter
change, the background time-domain run behind the 3D animation, and the time from the first
request to a complete page in headless Chromium.

* ``panels``: 100 random parameter changes (one Params field at a time, drawn from the
  page's controls: the value uniform in [0.7, 1.3] times Table I's, clipped to the field's
  design range), each through :func:`pinmm.apps.design.panels` with the page's speed grid
  (300 speeds + the current one), with and without interaction: modes, frequency response,
  margins and banners. The process's model cache is warm (as on a page that has been used),
  the panels are computed anew for every change. Target: median <= 10 ms, 95th percentile
  <= 20 ms.
* ``update path``: the same 100 changes through :meth:`DesignSession.set_value` -- what a
  control's event calls -- on a running :class:`DesignServer`: validation, panels, and the
  messages of the nine plots, the modes table and the banners queued on viser's websocket
  buffer (the session is drawn through the server's shared GUI; its background run thread
  runs as on the page). Each change starts from Table I ("reset"). Target: 95th percentile
  <= 50 ms.
* ``background run``: :meth:`DesignSession.run_now` -- pinmm.simulate for the 10 s
  animation (dt = 0.02 s, unilateral contact) and the per-sample poses of every visual, in
  the server's worker process as on the page (so the time includes handing the inputs and
  the poses between processes) -- repeated 7 times at Table I, the process's store of runs
  emptied before each (a run not computed before). The time to its first part (the first
  second, streamed) is reported too. Target: median < 0.3 s.
* ``page``: ``--pages`` times, a new :class:`DesignServer` (as ``pinmm design`` starts it:
  12 frames/s, its worker process) and a new page in headless
  Debian Chromium (/usr/bin/chromium through Playwright, WebGL in SwiftShader, 1600 x 900,
  the browser already running): the time from the request to the page being complete --
  every control (19 sliders), the nine plots with their curves (the eight amplitude plots
  titled with their value at the current speed, the margin plot and its text; seen in the
  page's DOM by a MutationObserver), and the 3D view showing the vehicle (its WebGL canvas
  read back every 50 ms once the vehicle's node is in the client's scene, until the
  vehicle's colour covers 500 pixels; a screenshot of the complete page must show it too,
  and the time it returned is reported: the page as shown, at the latest). Also when the
  controls, the plots and the 3D view each appeared. The server is started
  and ready (:meth:`DesignServer.wait_ready`: it has computed the first page) before the
  request. Target: median <= 3 s (on an idle machine; the load average is recorded).

Prints a table, writes benchmarks/results/bench_design.json (or ``--out FILE``), exits 1 when
a target is missed (the test suite asserts no wall-clock time).

Usage: python benchmarks/bench_design.py [--out FILE] [--changes N] [--seed S] [--pages N]
"""

from __future__ import annotations

import argparse
import colorsys
import io
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

try:
    import pinmm  # noqa: F401 (is pinmm importable?)
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    import pinmm  # noqa: F401

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_json  # noqa: E402

from pinmm.apps.design import panels  # noqa: E402
from pinmm.apps.design.inputs import forget  # noqa: E402
from pinmm.apps.design.panels import FIELD_RANGES, speed_grid  # noqa: E402
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.errors import PinmmError  # noqa: E402
from pinmm.params import Params  # noqa: E402
from pinmm.viz import COLORS  # noqa: E402

#: The issue's targets: panels median and 95th percentile [ms], the update path's 95th
#: percentile [ms], the background run's median [s], the complete page's median [s].
TARGET_PANELS_MEDIAN_MS, TARGET_PANELS_P95_MS = 10.0, 20.0
TARGET_UPDATE_P95_MS = 50.0
TARGET_RUN_S = 0.3
TARGET_PAGE_S = 3.0
#: The fields a random change touches (g and v_f are left at Table I: v_f = v keeps the linear
#: panels' operating point).
FIELDS = ("m_B", "I_G", "a", "b", "k1", "k2", "c1", "c2", "c", "e", "l1", "l2", "m1", "m2",
          "U0", "wavelength", "v")
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
VIEW = {"width": 1600, "height": 900}
#: The 3D view between the control panel and the linear model's panel, as screen fractions.
VIEW_X = (0.27, 0.70)
#: Pixels of the vehicle's colour that make the 3D view "drawn".
VEHICLE_PIXELS = 500
#: Installed in the page before it loads (with the vehicle's hue in degrees as HUE):
#: records in ``window.__pinmmTimes`` the time (performance.now(), ms from the request) when
#: the DOM first holds every control (19 sliders) and when it first holds the nine plots with
#: their curves (the eight amplitude plots titled with their value at the current speed, the
#: margin plot and its text), both seen by a MutationObserver; and when the 3D view's WebGL
#: canvas first shows the vehicle: once the vehicle's node is in the client's scene, every
#: 50 ms its drawing buffer (kept by viser: preserveDrawingBuffer) is read back and the pixels
#: of the vehicle's colour (hue within 14 deg, saturation > 0.3, value > 0.2) are counted.
_PAGE_TIMES = """((hue, needed) => {
  const times = window.__pinmmTimes = {};
  const check = () => {
    const now = performance.now();
    if (!times.controls && document.querySelectorAll('.mantine-Slider-root').length >= 19)
      times.controls = now;
    if (!times.plots) {
      const titles = [...document.querySelectorAll('.u-title')].map(e => e.textContent);
      if (titles.filter(t => t.includes(' at v = ')).length >= 8
          && titles.some(t => t.startsWith('wheel-load margin'))
          && document.querySelector('#pinmm-margin') !== null)
        times.plots = now;
    }
  };
  new MutationObserver(check).observe(document, {subtree: true, childList: true,
                                                 characterData: true});
  const vehicle = (gl) => {
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let n = 0;
    for (let i = 0; i < px.length; i += 4) {
      const r = px[i] / 255, g = px[i + 1] / 255, b = px[i + 2] / 255;
      const mx = Math.max(r, g, b), d = mx - Math.min(r, g, b);
      if (mx <= 0.2 || d < 1e-6 || d / mx <= 0.3) continue;
      let hh = mx === r ? ((g - b) / d) % 6 : mx === g ? (b - r) / d + 2 : (r - g) / d + 4;
      hh = (hh * 60 + 360) % 360;
      if (Math.abs(((hh - hue + 540) % 360) - 180) < 14) n++;
    }
    return n;
  };
  const look = () => {
    const tree = window.__viserSceneTree;
    if (tree && Object.keys(tree.getState()).some(k => k.startsWith('/pinmm/robot/vehicle'))) {
      for (const c of document.querySelectorAll('canvas')) {
        const gl = c.width > 0 && c.getContext('webgl2');
        if (gl && vehicle(gl) >= needed) { times.scene = performance.now(); return; }
      }
    }
    setTimeout(look, 50);
  };
  setTimeout(look, 50);
})(HUE, NEEDED);"""


def changes(n: int, seed: int):
    """``n`` (name, value) pairs, each valid on its own at Table I."""
    rng = np.random.default_rng(seed)
    base = Params().to_dict()
    out = []
    while len(out) < n:
        name = FIELDS[rng.integers(len(FIELDS))]
        lo, hi, _ = FIELD_RANGES[name]
        value = float(np.clip(base[name] * rng.uniform(0.7, 1.3), lo, hi))
        try:
            Params(**{name: value})
        except PinmmError:
            continue
        out.append((name, value))
    return out


def stats(ms) -> dict:
    ms = np.asarray(ms)
    return {"n": int(ms.size), "median_ms": float(np.median(ms)),
            "p95_ms": float(np.percentile(ms, 95)), "max_ms": float(ms.max())}


def _vehicle_pixels(png: bytes) -> int:
    """Pixels of the vehicle's colour (hue within 14 deg, saturation > 0.3, value > 0.2) in
    the screenshot ``png``."""
    from PIL import Image
    x = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255.0
    mx, mn = x.max(axis=-1), x.min(axis=-1)
    d = np.maximum(mx - mn, 1e-9)
    r, g, b = x[..., 0], x[..., 1], x[..., 2]
    h = 60.0 * np.select([mx == r, mx == g], [((g - b) / d) % 6, (b - r) / d + 2],
                         (r - g) / d + 4)
    h0 = colorsys.rgb_to_hsv(*COLORS["vehicle"])[0] * 360.0
    near = np.abs((h - h0 + 180.0) % 360.0 - 180.0) < 14.0
    return int((near & ((mx - mn) / np.maximum(mx, 1e-9) > 0.3) & (mx > 0.2)).sum())


def _screenshot(cdp, clip: dict) -> bytes:
    """The page's picture in ``clip`` (PNG), straight from Chromium's DevTools protocol
    (Playwright's own screenshot restyles the page first, which costs a software-rendered page
    seconds)."""
    import base64
    shot = cdp.send("Page.captureScreenshot", {"format": "png", "clip": {**clip, "scale": 1}})
    return base64.b64decode(shot["data"])


def page_times(browser, timeout: float = 60.0) -> dict:
    """A new DesignServer, once it is ready (:meth:`DesignServer.wait_ready`), and a new page
    of it in ``browser``: seconds from the request until the controls, the plots and the 3D
    view appeared (:data:`_PAGE_TIMES`), until all three ("complete"), and the server's start
    until ready. Raises SystemExit when the page is not complete after ``timeout`` seconds or
    a screenshot of the complete page does not show the vehicle."""
    clip = {"x": VIEW_X[0] * VIEW["width"], "y": 0.0,
            "width": (VIEW_X[1] - VIEW_X[0]) * VIEW["width"], "height": VIEW["height"]}
    hue = colorsys.rgb_to_hsv(*COLORS["vehicle"])[0] * 360.0
    t0 = time.perf_counter()
    with DesignServer(port=0) as server:
        server.wait_ready(60.0)
        ready = time.perf_counter() - t0
        page = browser.new_page(viewport=VIEW)
        page.add_init_script(_PAGE_TIMES.replace("HUE", f"{hue:.6f}")
                             .replace("NEEDED", str(VEHICLE_PIXELS)))
        try:
            start = time.perf_counter()
            page.goto(server.url, wait_until="commit")
            while True:
                times = page.evaluate("() => window.__pinmmTimes || {}")
                if len(times) == 3:
                    break
                if time.perf_counter() - start > timeout:
                    raise SystemExit(f"the page was not complete after {timeout:g} s: "
                                     f"only {sorted(times)}")
                page.wait_for_timeout(50)
            shot = _screenshot(page.context.new_cdp_session(page), clip)
            if _vehicle_pixels(shot) < VEHICLE_PIXELS:
                raise SystemExit("the complete page's screenshot does not show the vehicle")
            out = {k: v / 1e3 for k, v in times.items()}
            out["complete"] = max(out.values())
            out["screenshot"] = time.perf_counter() - start  # the page as shown, at the latest
            out["server_ready"] = ready
            return out
        finally:
            page.close()


def measure_pages(n: int) -> dict:
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                     timeout=30_000)
        try:
            blank = browser.new_page(viewport=VIEW)  # the browser's own start-up, not ours
            blank.goto("about:blank")
            blank.close()
            runs = [page_times(browser) for _ in range(n)]
        finally:
            browser.close()
    out = {"n": n}
    for key in ("controls", "plots", "scene", "complete", "screenshot", "server_ready"):
        t = [r[key] for r in runs]
        out[key] = {"median_s": float(np.median(t)), "max_s": float(max(t)),
                    "all_s": [round(x, 3) for x in t]}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"
                                         / "bench_design.json"))
    ap.add_argument("--changes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=2001)
    ap.add_argument("--pages", type=int, default=5, help="page loads in Chromium")
    args = ap.parse_args()
    todo = changes(args.changes, args.seed)
    load_before = os.getloadavg()

    # panels alone (each change applied to Table I, as one slider move from the start)
    panels()  # warm-up (imports)
    for name, value in todo:  # the model cache, as on a page in use
        panels(Params().replace(**{name: value}))
    t_panels = []
    for name, value in todo:
        p = Params().replace(**{name: value})
        grid = np.union1d(speed_grid(p), [p.v])
        start = time.perf_counter()
        panels(p, speeds=grid)
        t_panels.append(1e3 * (time.perf_counter() - start))

    # the page's update path, on a running server (shared GUI), background runs on
    with DesignServer(port=0) as server:
        # the warm-up's run first: a run_now during it waits for that run (computed once),
        # which shows no first part of its own
        server.wait_ready(120.0)
        session = DesignSession(server.viser.gui, server.viser.scene, animate=False,
                                worker=server.worker)
        try:
            t_update = []
            for name, value in todo:
                session.reset()
                start = time.perf_counter()
                session.set_value(name, value)
                t_update.append(1e3 * (time.perf_counter() - start))
                if session.error is not None:
                    raise SystemExit(f"unexpected error for {name} = {value}: {session.error}")
            session.reset()
            session._run_wanted.clear()
            t_run, t_first = [], []
            for _ in range(7):
                forget()
                start = time.perf_counter()
                sd = session.run_now()
                t_run.append(time.perf_counter() - start)
                t_first.append(session.run_first_wall)
            samples = int(sd.t.size)
        finally:
            session.close()

    page = measure_pages(args.pages) if args.pages > 0 else None

    res = {"panels": stats(t_panels), "update_path": stats(t_update),
           "background_run": {"n": len(t_run), "median_s": float(np.median(t_run)),
                              "max_s": float(max(t_run)), "samples": samples,
                              "t_end_s": 10.0, "first_part_median_s": float(np.median(t_first))},
           "page": page}
    ok = {"panels": res["panels"]["median_ms"] <= TARGET_PANELS_MEDIAN_MS
          and res["panels"]["p95_ms"] <= TARGET_PANELS_P95_MS,
          "update_path": res["update_path"]["p95_ms"] <= TARGET_UPDATE_P95_MS,
          "background_run": res["background_run"]["median_s"] < TARGET_RUN_S}
    if page is not None:
        ok["page"] = page["complete"]["median_s"] <= TARGET_PAGE_S
    print(f"{'what':<16} {'n':>4} {'median':>10} {'p95':>10} {'max':>10}  target")
    r = res["panels"]
    print(f"{'panels':<16} {r['n']:>4} {r['median_ms']:>7.1f} ms {r['p95_ms']:>7.1f} ms "
          f"{r['max_ms']:>7.1f} ms  median <= {TARGET_PANELS_MEDIAN_MS:g} ms, p95 <= "
          f"{TARGET_PANELS_P95_MS:g} ms: {'PASS' if ok['panels'] else 'FAIL'}")
    r = res["update_path"]
    print(f"{'update_path':<16} {r['n']:>4} {r['median_ms']:>7.1f} ms {r['p95_ms']:>7.1f} ms "
          f"{r['max_ms']:>7.1f} ms  p95 <= {TARGET_UPDATE_P95_MS:g} ms: "
          f"{'PASS' if ok['update_path'] else 'FAIL'}")
    r = res["background_run"]
    print(f"{'background_run':<16} {r['n']:>4} {r['median_s']:>8.3f} s {'':>10} "
          f"{r['max_s']:>8.3f} s  median < {TARGET_RUN_S:g} s ({r['samples']} samples, 10 s; "
          f"first second shown after {r['first_part_median_s']:.3f} s): "
          f"{'PASS' if ok['background_run'] else 'FAIL'}")
    if page is not None:
        for key in ("controls", "plots", "scene", "complete", "screenshot"):
            r = page[key]
            target = (f"median <= {TARGET_PAGE_S:g} s: {'PASS' if ok['page'] else 'FAIL'}"
                      if key == "complete" else "")
            print(f"{'page ' + key:<16} {page['n']:>4} {r['median_s']:>8.3f} s {'':>10} "
                  f"{r['max_s']:>8.3f} s  {target}")
    load = os.getloadavg()
    print(f"load average before {load_before[0]:.2f}, after {load[0]:.2f} (2 cores: the page "
          "target is for an idle machine)")
    write_json({"benchmark": "bench_design", "results": res, "target": ok,
                "targets": {"panels_median_ms": TARGET_PANELS_MEDIAN_MS,
                            "panels_p95_ms": TARGET_PANELS_P95_MS,
                            "update_p95_ms": TARGET_UPDATE_P95_MS, "run_s": TARGET_RUN_S,
                            "page_s": TARGET_PAGE_S},
                "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                            "load_average_before": load_before, "load_average": load}},
               args.out)
    return 0 if all(ok.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
