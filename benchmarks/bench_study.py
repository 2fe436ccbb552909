"""Parameter study throughput: serial, local process pool, Dask LocalCluster (and batched).

The study (``--road``): Example 1 (Y = 1.2 m), with interaction, unilateral contact, t_end =
15 s, ``runs`` runs (1000 by default), outputs amplitude:y, rms:psi, max_abs:tau1,
min:load_margin, airborne_time, max:ee_error over the default window (the last
max(3 s, t_end / 3) = 5 s), on

* ``harmonic`` (the default, the issue's case): the paper's road U0 sin(2 pi X / lambda),
  ``runs`` speeds v = v_f from 0.05 to 1 m/s;
* ``iso8608``: an ISO 8608 class C road (band 0.05-10 cycles/m, 2000 harmonics), 20 speeds
  from 0.05 to 1 m/s times ``runs / 20`` road seeds.

* Single-run path: ``pinmm.simulate`` called directly on ``--single`` grid points (wall time
  per run, the reference cost).
* Serial: ``Study.run("serial")``: runs per second and cost per run against the single-run
  path (the study's own overhead: outputs, table, file).
* Process pool: ``Study.run(None, max_workers=2)``.
* Dask: a two-worker ``LocalCluster`` (processes, one thread each; its start-up time is
  excluded and reported separately). Target: within ``DASK_TARGET`` = 1.3 x the process
  pool's wall time (printed PASS / FAIL, recorded in the JSON, exit status 1 when missed).
* Batched (``Study.run(batch=True)``), when ``pinmm.studies.batch`` exists (its numbers come
  from another integrator: the largest difference from the serial table per output, relative
  to the output's largest value, is reported). Target: at least ``BATCH_TARGET`` = 10 x the
  serial study's speed (PASS / FAIL, exit status 1 when missed; needs the serial study).
The process pool's and Dask's tables must equal the serial one exactly (checked; exit status 1
otherwise).

Usage: python benchmarks/bench_study.py [--runs N] [--road harmonic|iso8608] [--repeat R]
[--single N] [--skip-serial] [--out FILE]

``--repeat R`` alternates the pool and the Dask study R times and keeps each one's best wall
time (the workers' CPU time, from getrusage of the finished children, is recorded too: it
does not grow when other jobs take the cores, the wall time does).

The machine's load matters (other jobs share the cores): the CPU count and the load average
are recorded with the numbers.
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import sys
import time
from importlib.util import find_spec
from pathlib import Path

import numpy as np

try:
    import pinmm  # noqa: F401
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import pandas as pd

import pinmm
from pinmm.road import ISO8608Road
from pinmm.studies import Study

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_json  # noqa: E402

DASK_TARGET = 1.3
BATCH_TARGET = 10.0
OUTPUTS = ["amplitude:y", "rms:psi", "max_abs:tau1", "min:load_margin", "airborne_time",
           "max:ee_error"]


def make_study(runs: int, road: str = "harmonic") -> Study:
    """The benchmark's study of ``runs`` runs on the ``road`` ("harmonic" or "iso8608")."""
    if road == "harmonic":
        return Study(pinmm.example_task(1), grid={"v": np.linspace(0.05, 1.0, runs)},
                     t_end=15.0, outputs=OUTPUTS, max_runs=None)
    n_v = min(20, runs)
    n_seeds = max(1, runs // n_v)
    return Study(pinmm.example_task(1), grid={"v": np.linspace(0.05, 1.0, n_v),
                                              "seed": list(range(n_seeds))},
                 road=ISO8608Road("C"), t_end=15.0, outputs=OUTPUTS, max_runs=None)


def children_cpu() -> float:
    """CPU time [s] (user + system) of this process's finished child processes (the pool's
    and the LocalCluster's workers, once they have exited)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--road", choices=("harmonic", "iso8608"), default="harmonic")
    ap.add_argument("--single", type=int, default=5, help="direct simulate calls timed")
    ap.add_argument("--repeat", type=int, default=1,
                    help="alternate pool and Dask this many times; the best wall time counts")
    ap.add_argument("--skip-serial", action="store_true",
                    help="no serial study (its cost is estimated from the single-run path)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_study.json"))
    args = ap.parse_args(argv)
    study = make_study(args.runs, args.road)
    n = study.n_runs
    print(f"{study!r}")
    out = {"runs": n, "road": args.road, "t_end_s": 15.0, "cpus": os.cpu_count(), "load_avg": os.getloadavg(),
           "python": platform.python_version(), "dask_target": DASK_TARGET}

    # the single-run path
    picks = [study.runs[i] for i in np.linspace(0, n - 1, min(args.single, n)).astype(int)]
    walls = []
    for r in picks:
        _, w = timed(lambda r=r: pinmm.simulate(r.task, r.params, t_end=r.t_end, road=r.road,
                                                progress=False))
        walls.append(w)
    single = float(np.mean(walls))
    out["single_run_s"] = single
    print(f"single-run path: {single:.3f} s per run ({len(walls)} runs: "
          f"{', '.join(f'{w:.2f}' for w in walls)})")
    rows = []
    reference = None
    if not args.skip_serial:
        reference, w = timed(lambda: study.run("serial", progress=False))
        rows.append(("serial", w))
    have_dask = find_spec("distributed") is not None
    if have_dask:
        from pinmm.studies.executors import local_cluster
    ok = True
    pool_walls, dask_walls, pool_cpu, dask_cpu, startups = [], [], [], [], []
    pool_df = dask_df = None
    for _ in range(args.repeat):  # alternated, so that a change of load hits both
        c0 = children_cpu()
        pool_df, w = timed(lambda: study.run(None, max_workers=2, progress=False))
        pool_walls.append(w)
        pool_cpu.append(children_cpu() - c0)
        if have_dask:
            c0 = children_cpu()
            start = time.perf_counter()
            with local_cluster(2) as client:
                startups.append(time.perf_counter() - start)
                dask_df, w = timed(lambda: study.run(client, progress=False))
            dask_walls.append(w)
            dask_cpu.append(children_cpu() - c0)
    reference = pool_df if reference is None else reference
    w_pool = min(pool_walls)
    rows.append(("process pool (2)", w_pool))
    out["pool_walls_s"], out["pool_worker_cpu_s"] = pool_walls, pool_cpu
    if not pool_df.equals(reference):
        print("FAIL: the process pool's table differs from the serial one")
        ok = False
    if have_dask:
        w_dask = min(dask_walls)
        rows.append(("dask LocalCluster (2)", w_dask))
        out["dask_walls_s"], out["dask_worker_cpu_s"] = dask_walls, dask_cpu
        out["dask_startup_s"] = startups
        try:
            pd.testing.assert_frame_equal(dask_df, reference)
        except AssertionError as exc:
            print(f"FAIL: the Dask table differs from the serial one: {exc}")
            ok = False
        ratio = w_dask / w_pool
        out["dask_over_pool"] = ratio
        out["dask_over_pool_cpu"] = min(dask_cpu) / min(pool_cpu)
        passed = ratio <= DASK_TARGET
        out["dask_target_met"] = passed
        print(f"walls [s]: pool {', '.join(f'{w:.1f}' for w in pool_walls)}; Dask "
              f"{', '.join(f'{w:.1f}' for w in dask_walls)} (cluster start-up "
              f"{', '.join(f'{w:.1f}' for w in startups)} s, not counted)")
        print(f"worker CPU [s]: pool {', '.join(f'{w:.1f}' for w in pool_cpu)}; Dask "
              f"{', '.join(f'{w:.1f}' for w in dask_cpu)} (start-up included)")
        print(f"Dask / process pool wall time (best of {args.repeat}): {ratio:.3f} (target <= "
              f"{DASK_TARGET}): {'PASS' if passed else 'FAIL'}")
        ok = ok and passed
    else:
        print("dask.distributed is not installed: no Dask timing")
    if find_spec("pinmm.studies.batch") is not None:
        batch_df, w_batch = timed(lambda: study.run(batch=True, progress=False))
        rows.append(("batched", w_batch))
        num = [c for c in OUTPUTS if c in batch_df]
        a = batch_df[num].to_numpy(dtype=float, na_value=np.nan)
        b = reference[num].to_numpy(dtype=float, na_value=np.nan)
        scale = np.nanmax(np.abs(b), axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = np.nanmax(np.abs(a - b) / np.where(scale > 0, scale, 1.0), axis=0)
        out["batch_max_diff_over_column_max"] = dict(zip(num, map(float, rel)))
        # absolute too: max:ee_error is rounding noise (~1e-15 m) under the servo constraint
        out["batch_max_abs_diff"] = dict(zip(num, map(float, np.nanmax(np.abs(a - b), axis=0))))
        out["batch_same_status"] = bool((batch_df["status"] == reference["status"]).all())
        print("batched vs serial, max |difference| / column max: " +
              ", ".join(f"{k} {v:.2g}" for k, v in zip(num, rel)))
        serial = dict(rows).get("serial")
        if serial is not None:
            speedup = serial / w_batch
            out["batch_speedup_over_serial"] = speedup
            out["batch_target"] = BATCH_TARGET
            out["batch_target_met"] = speedup >= BATCH_TARGET
            print(f"batched / serial speed: {speedup:.1f} x (target >= {BATCH_TARGET:g}): "
                  f"{'PASS' if speedup >= BATCH_TARGET else 'FAIL'}")
            ok = ok and speedup >= BATCH_TARGET
    print(f"{'executor':<24}{'wall [s]':>10}{'runs/s':>10}{'cost/run [s]':>14}"
          f"{'x single':>10}")
    out["executors"] = {}
    for name, w in rows:
        per = w / n
        print(f"{name:<24}{w:>10.2f}{n / w:>10.3f}{per:>14.4f}{per / single:>10.3f}")
        out["executors"][name] = {"wall_s": w, "runs_per_s": n / w, "cost_per_run_s": per,
                                  "cost_over_single_run": per / single}
    write_json(out, args.out)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
