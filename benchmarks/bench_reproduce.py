"""The README's main job, ``pinmm reproduce --out DIR`` (what ``bash tools/reproduce.sh`` runs
after installing), timed as a whole and section by section.

* Whole run: ``python -m pinmm reproduce --out DIR --quiet`` in a subprocess, as a user runs
  it (its own process pool over this machine's cores, HTML animations included): wall time
  and CPU time (user + system of the process and of its pool workers, from the
  children's resource usage), and its stage wall times (``numbers.json``, ``timings_s``).
* Sections: the same report with ``executor="serial"`` (every run in one process, one after
  the other), so that each stage's CPU time is that section's whole cost:
  ``example3`` (the UR5's runs), ``simulations`` (Examples 1 and 2, Example 2 to its end, the two time-domain sweeps),
  ``control_queue``, ``linear`` (linear sweeps and modes), ``real_roads`` (the lift-off map
  and the ISO 8608 random response), ``control`` (the controller comparison and its limit
  sweep), ``design`` (the suspension design study's batch), ``files`` (figures, HTML
  animations, CSV and JSON, Example 3's numbers and figures); ``total`` includes the numbers, claims and report.md.
  ``--no-sections`` skips this part. With ``--baseline`` the baseline's serial run is made
  too (just before this tree's) and the table shows its CPU per section and the ratio.
* ``--repeat N``: N whole runs (in turn with the baseline's); the smallest wall and CPU
  times count (the least disturbed by other work on a shared machine), all are recorded.
  The serial section runs are repeated N times too (in turn with the baseline's), the
  smallest time of each stage counting.
* Targets (2 cores): the whole run within ``TARGET_CPU_S`` = 30 CPU-s and ``TARGET_WALL_S``
  = 15 s wall. The machine may be shared: CPU time is the steadier measure of the work
  done; the load average at the start and the end is recorded.
* Same numbers: with ``--reference OLD/numbers.json`` the whole run's numbers.json is
  compared with it by ``tools/compare_numbers.py --rtol 1e-9`` (a difference is a miss).
* A baseline on a shared machine: with ``--baseline CHECKOUT`` (another source tree of
  pinmm, e.g. the main branch) the same whole run of that tree is timed just before this
  one, so that the two stand under the same load; its numbers.json is the reference when
  ``--reference`` is not given.

Prints a table with PASS / FAIL per target, writes benchmarks/results/bench_reproduce.json
(or ``--out FILE``) and exits 1 when a target is missed (the test suite asserts no timing).

Usage: python benchmarks/bench_reproduce.py [--reference FILE] [--baseline CHECKOUT]
       [--repeat N] [--no-sections] [--keep DIR] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import write_json  # noqa: E402

TARGET_CPU_S = 30.0
TARGET_WALL_S = 15.0
#: Relative tolerance of the numbers check against ``--reference``.
NUMBERS_RTOL = 1e-9
#: The report's stages (:class:`pinmm.apps.report.ReproduceResult` ``timings``).
SECTIONS = ("example3", "simulations", "control_queue", "linear", "real_roads", "control", "design",
            "files", "total")

_SERIAL = """
import json, sys
from pinmm.apps.report import reproduce
r = reproduce(sys.argv[1], progress=False, executor="serial")
print(json.dumps({"cpu": r.cpu_times, "wall": r.timings}))
"""


def _env(root: Path = ROOT) -> dict:
    """The environment of the subprocesses: the checkout ``root`` first on the path, Agg
    figures."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(root)] + [p for p in
                                                       env.get("PYTHONPATH", "").split(
                                                           os.pathsep) if p])
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _timed(cmd: list, root: Path = ROOT) -> tuple[float, float, str]:
    """(wall [s], CPU [s] of the process and its children, stdout) of ``cmd`` with the
    checkout ``root`` first on the path, run in ``root`` (``python -m`` puts the working
    folder before PYTHONPATH: run elsewhere, a baseline would import another tree's pinmm)."""
    c0, w0 = _children_cpu(), time.perf_counter()
    done = subprocess.run(cmd, env=_env(root), cwd=root, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - w0, _children_cpu() - c0
    if done.returncode not in (0, 3):  # 3: an example run stopped early (still a report)
        sys.stderr.write(done.stdout + done.stderr)
        raise SystemExit(f"{' '.join(cmd[:4])} ... failed with exit code {done.returncode}")
    return wall, cpu, done.stdout


def _sections(out: Path, root: Path = ROOT) -> dict:
    """The serial run of the checkout ``root`` into ``out``: {"cpu": stage -> CPU [s],
    "wall": stage -> wall [s], "process_cpu_s": the process's CPU with its start-up}."""
    _, cpu, text = _timed([sys.executable, "-c", _SERIAL, str(out)], root)
    sections = json.loads(text.strip().splitlines()[-1])
    sections["process_cpu_s"] = cpu
    return sections


def _least(runs: list) -> dict:
    """The smallest CPU and wall time of each stage (and of the process) over the serial
    ``runs`` of :func:`_sections` (the least disturbed by other work)."""
    return {"cpu": {k: min(r["cpu"][k] for r in runs) for k in runs[0]["cpu"]},
            "wall": {k: min(r["wall"][k] for r in runs) for k in runs[0]["wall"]},
            "process_cpu_s": min(r["process_cpu_s"] for r in runs)}


def _compare(reference: Path, new: Path) -> dict:
    """tools/compare_numbers.py at NUMBERS_RTOL: {"same": bool, "summary": its last line}."""
    done = subprocess.run([sys.executable, str(ROOT / "tools" / "compare_numbers.py"),
                           str(reference), str(new), "--rtol", f"{NUMBERS_RTOL:g}"],
                          capture_output=True, text=True)
    lines = (done.stdout + done.stderr).strip().splitlines()
    return {"same": done.returncode == 0, "summary": lines[-1] if lines else "",
            "differences": lines[:-1][:20]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", type=Path, default=None,
                    help="numbers.json of an earlier run: the new one must agree to 1e-9")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="another pinmm checkout: its whole run is timed first, under the "
                    "same load")
    ap.add_argument("--repeat", type=int, default=1,
                    help="whole runs of each tree (the smallest wall and CPU time count)")
    ap.add_argument("--no-sections", dest="sections", action="store_false",
                    help="time the whole run only (no serial run per section)")
    ap.add_argument("--keep", type=Path, default=None,
                    help="write the whole run's report into this folder (kept)")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"
                                         / "bench_reproduce.json"))
    args = ap.parse_args(argv)
    load_start = os.getloadavg()[0]
    print(f"pinmm reproduce (Table I, 20 sweep speeds, HTML on); {os.cpu_count()} CPUs, load "
          f"average {load_start:.2f} at the start")
    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        out_dir = args.keep or Path(tmp) / "reproduce"
        base = None
        runs, base_runs = [], []
        for _ in range(max(1, args.repeat)):  # the baseline first, then this tree, in turn
            if args.baseline is not None:
                base_runs.append(_timed([sys.executable, "-m", "pinmm", "reproduce", "--out",
                                         str(Path(tmp) / "baseline"), "--quiet"],
                                        args.baseline.resolve())[:2])
            runs.append(_timed([sys.executable, "-m", "pinmm", "reproduce", "--out",
                                str(out_dir), "--quiet"])[:2])
        wall, cpu = min(w for w, _ in runs), min(c for _, c in runs)
        if base_runs:
            base = {"checkout": str(args.baseline), "wall_s": min(w for w, _ in base_runs),
                    "cpu_s": min(c for _, c in base_runs), "runs": base_runs,
                    "reference_of_numbers": args.reference is None}
            if args.reference is None:
                args.reference = Path(tmp) / "baseline" / "numbers.json"
        numbers = json.loads((Path(out_dir) / "numbers.json").read_text())
        stage_wall = numbers.get("timings_s", {})
        check = _compare(args.reference, Path(out_dir) / "numbers.json") \
            if args.reference else None
        sections = base_sections = None
        if args.sections:
            mine, theirs = [], []
            for _ in range(max(1, args.repeat)):  # in turn, the baseline's first, as above
                if args.baseline is not None:
                    theirs.append(_sections(Path(tmp) / "serial_baseline",
                                            args.baseline.resolve()))
                mine.append(_sections(Path(tmp) / "serial"))
            sections = _least(mine)
            base_sections = _least(theirs) if theirs else None
    load_end = os.getloadavg()[0]

    ok_cpu, ok_wall = cpu <= TARGET_CPU_S, wall <= TARGET_WALL_S
    ok_numbers = check is None or check["same"]
    print(f"\n{'whole run (process pool)':<34} {'wall [s]':>9} {'cpu [s]':>9} {'target':>18}")
    print(f"{'pinmm reproduce --out DIR':<34} {wall:9.2f} {cpu:9.2f} "
          f"{f'<= {TARGET_CPU_S:g} CPU-s':>18} {'PASS' if ok_cpu else 'FAIL'}")
    print(f"{'':<34} {'':9} {'':9} {f'<= {TARGET_WALL_S:g} s wall':>18} "
          f"{'PASS' if ok_wall else 'FAIL'}")
    if base is not None:
        print(f"{'baseline ' + str(args.baseline):<34} {base['wall_s']:9.2f} "
              f"{base['cpu_s']:9.2f} {'(same load)':>18}")
        print(f"{'this run / baseline':<34} {wall / base['wall_s']:9.2f} "
              f"{cpu / base['cpu_s']:9.2f}")
    print("stage wall times of the whole run [s]: "
          + ", ".join(f"{k} {v:.2f}" for k, v in stage_wall.items()))
    if sections is not None:
        nan = float("nan")
        head = f"\n{'section (serial run)':<34} {'wall [s]':>9} {'cpu [s]':>9}"
        if base_sections is not None:
            head += f" {'base cpu':>9} {'cpu/base':>9}"
        print(head)
        for k in SECTIONS:
            row = (f"{k:<34} {sections['wall'].get(k, nan):9.2f} "
                   f"{sections['cpu'].get(k, nan):9.2f}")
            if base_sections is not None:
                b = base_sections["cpu"].get(k, nan)
                row += f" {b:9.2f} {sections['cpu'].get(k, nan) / b if b else nan:9.2f}"
            print(row)
        row = f"{'(process, with start-up)':<34} {'':9} {sections['process_cpu_s']:9.2f}"
        if base_sections is not None:
            b = base_sections["process_cpu_s"]
            row += f" {b:9.2f} {sections['process_cpu_s'] / b:9.2f}"
        print(row)
    if check is not None:
        print(f"\nnumbers.json against {args.reference} (rtol {NUMBERS_RTOL:g}): "
              f"{check['summary']} {'PASS' if ok_numbers else 'FAIL'}")
    print(f"load average at the end {load_end:.2f}")

    import numpy as np
    import pinocchio as pin
    result = {
        "benchmark": "bench_reproduce",
        "case": "python -m pinmm reproduce --out DIR --quiet: Table I, 20 sweep speeds, HTML "
                "animations; its own process pool",
        "wall_s": wall, "cpu_s": cpu, "runs": runs, "stage_wall_s": stage_wall,
        "target_cpu_s": TARGET_CPU_S, "target_wall_s": TARGET_WALL_S,
        "target_cpu_met": bool(ok_cpu), "target_wall_met": bool(ok_wall),
        "sections_serial": None if sections is None else {
            k: {"wall_s": sections["wall"].get(k), "cpu_s": sections["cpu"].get(k)}
            for k in SECTIONS},
        "serial_process_cpu_s": None if sections is None else sections["process_cpu_s"],
        "baseline_sections_serial": None if base_sections is None else {
            k: {"wall_s": base_sections["wall"].get(k), "cpu_s": base_sections["cpu"].get(k)}
            for k in SECTIONS},
        "baseline_serial_process_cpu_s": None if base_sections is None
        else base_sections["process_cpu_s"],
        "baseline": None if base is None else {
            **base, "wall_ratio": wall / base["wall_s"], "cpu_ratio": cpu / base["cpu_s"]},
        "numbers_check": None if check is None else {
            "reference": str(args.reference), "rtol": NUMBERS_RTOL, **check},
        "load_average_start_end": [load_start, load_end],
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "pinocchio": pin.__version__},
    }
    write_json(result, args.out)
    return 0 if ok_cpu and ok_wall and ok_numbers else 1


if __name__ == "__main__":
    raise SystemExit(main())
