"""The design page's latency: pinmm.apps.design.panels and the page's update path per parameter
change, and the background time-domain run behind the 3D animation.

* ``panels``: 100 random parameter changes (one Params field at a time, drawn from the
  page's controls: the value uniform in [0.7, 1.3] times Table I's, clipped to the field's
  design range), each through :func:`pinmm.apps.design.panels` with the page's speed grid
  (300 speeds + the current one), with and without interaction: modes, frequency response,
  margins and banners. Target: median < 20 ms, 95th percentile < 50 ms.
* ``update path``: the same 100 changes through :meth:`DesignSession.set_value` -- what a
  control's event calls -- on a running :class:`DesignServer`: validation, panels, and the
  messages of the nine plots, the modes table and the banners queued on viser's websocket
  buffer (the session is drawn through the server's shared GUI; its background run thread
  runs as on the page). Same targets.
* ``background run``: :meth:`DesignSession.run_now` -- pinmm.simulate for the 10 s
  animation (dt = 0.02 s, unilateral contact) and the per-sample poses of every visual, in
  the server's worker process as on the page (so the time includes handing the inputs and
  the poses between processes) -- repeated 7 times at Table I. Target: median < 0.3 s.

Prints a table, writes benchmarks/results/bench_design.json (or ``--out FILE``), exits 1 when
a target is missed (the test suite asserts no wall-clock time).

Usage: python benchmarks/bench_design.py [--out FILE] [--changes N] [--seed S]
"""

from __future__ import annotations

import argparse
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
from pinmm.apps.design.server import DesignServer  # noqa: E402
from pinmm.apps.design.session import DesignSession  # noqa: E402
from pinmm.apps.design.panels import FIELD_RANGES, speed_grid  # noqa: E402
from pinmm.errors import PinmmError  # noqa: E402
from pinmm.params import Params  # noqa: E402

TARGET_MEDIAN_MS, TARGET_P95_MS, TARGET_RUN_S = 20.0, 50.0, 0.3
#: The fields a random change touches (g and v_f are left at Table I: v_f = v keeps the linear
#: panels' operating point).
FIELDS = ("m_B", "I_G", "a", "b", "k1", "k2", "c1", "c2", "c", "e", "l1", "l2", "m1", "m2",
          "U0", "wavelength", "v")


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"
                                         / "bench_design.json"))
    ap.add_argument("--changes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=2001)
    args = ap.parse_args()
    todo = changes(args.changes, args.seed)

    # panels alone (each change applied to Table I, as one slider move from the start)
    panels()  # warm-up (imports, caches)
    t_panels = []
    for name, value in todo:
        p = Params().replace(**{name: value})
        grid = np.union1d(speed_grid(p), [p.v])
        start = time.perf_counter()
        panels(p, speeds=grid)
        t_panels.append(1e3 * (time.perf_counter() - start))

    # the page's update path, on a running server (shared GUI), background runs on
    with DesignServer(port=0) as server:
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
            t_run = []
            for _ in range(7):
                start = time.perf_counter()
                sd = session.run_now()
                t_run.append(time.perf_counter() - start)
            samples = int(sd.t.size)
        finally:
            session.close()

    res = {"panels": stats(t_panels), "update_path": stats(t_update),
           "background_run": {"n": len(t_run), "median_s": float(np.median(t_run)),
                              "max_s": float(max(t_run)), "samples": samples,
                              "t_end_s": 10.0}}
    ok = {"panels": res["panels"]["median_ms"] < TARGET_MEDIAN_MS
          and res["panels"]["p95_ms"] < TARGET_P95_MS,
          "update_path": res["update_path"]["median_ms"] < TARGET_MEDIAN_MS
          and res["update_path"]["p95_ms"] < TARGET_P95_MS,
          "background_run": res["background_run"]["median_s"] < TARGET_RUN_S}
    print(f"{'what':<16} {'n':>4} {'median':>10} {'p95':>10} {'max':>10}  target")
    for key in ("panels", "update_path"):
        r = res[key]
        print(f"{key:<16} {r['n']:>4} {r['median_ms']:>7.1f} ms {r['p95_ms']:>7.1f} ms "
              f"{r['max_ms']:>7.1f} ms  median < {TARGET_MEDIAN_MS:g} ms, p95 < "
              f"{TARGET_P95_MS:g} ms: {'PASS' if ok[key] else 'FAIL'}")
    r = res["background_run"]
    print(f"{'background_run':<16} {r['n']:>4} {r['median_s']:>8.3f} s {'':>10} "
          f"{r['max_s']:>8.3f} s  median < {TARGET_RUN_S:g} s ({r['samples']} samples, 10 s): "
          f"{'PASS' if ok['background_run'] else 'FAIL'}")
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    write_json({"benchmark": "bench_design", "results": res, "target": ok,
                "targets": {"median_ms": TARGET_MEDIAN_MS, "p95_ms": TARGET_P95_MS,
                            "run_s": TARGET_RUN_S},
                "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                            "load_average": load}}, args.out)
    return 0 if all(ok.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
