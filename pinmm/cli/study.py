"""``pinmm study SPEC.toml --out DIR``: a parameter study from a TOML spec.

The spec (all of it is checked before anything runs; an error names the offending key)::

    t_end = 15.0                     # [s], every run
    outputs = ["amplitude:y", "rms:psi", "max_abs:tau1", "min:load_margin",
               "airborne_time", "max:ee_error"]
    # window = 5.0                   # [s], the last seconds of each run (default: see below)
    road = "iso8608:C"               # or a table: [road] type = "iso8608", road_class = "C"
    [task]
    example = 1                      # or alpha = 0.0, beta = 1.2 (v_f = ...)
    [params]                         # Table I overrides [SI]
    c1 = 100.0
    [grid]                           # swept: Params fields, v (v and v_f), seed, elbow, interaction
    v = {start = 0.05, stop = 1.0, num = 20}
    k1 = [900, 1200, 1500]
    seed = [0, 1, 2]
    [simulate]                       # keywords of pinmm.simulate
    contact = "unilateral"
    [[plot]]                         # optional figures: a heat map (x, y) or lines
    output = "amplitude:y"
    x = "v"
    y = "k1"

The default window is two road periods, at least 3 s, on the harmonic road, and the last
max(3 s, t_end / 3) on other roads. Results go to DIR/study.csv (a plain CSV table, one
row per run: pandas.read_csv reads it; appended run by run, sorted by run at the end; a
second run of the same spec resumes it, a different spec is refused), its spec to
DIR/study.csv.json, DIR/study.parquet when pyarrow is installed, and DIR/plot_N_<output>.png. Runs execute on a local process pool
(default), ``--serial``, a Dask ``LocalCluster`` of ``--workers N``, or an existing Dask
cluster (``--scheduler tcp://HOST:8786``). Exit status 3 when some run did not finish.
"""

from __future__ import annotations

import argparse
import contextlib
import re
from pathlib import Path

from ..errors import OutputError
from ..studies.executors import connect, local_cluster
from ..studies.spec import MAX_RUNS, check_plot_table
from ..studies.storage import spec_path
from ..studies.study import Study
from .options import positive_int

__all__ = ["add_study_arguments", "cli_study"]


def _plot_option(text: str) -> dict:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) not in (2, 3) or not all(parts):
        raise argparse.ArgumentTypeError(f"{text!r} is invalid: give OUTPUT,X or OUTPUT,X,Y "
                                         "(e.g. amplitude:y,v,k1)")
    return {"output": parts[0], "x": parts[1], "y": parts[2] if len(parts) == 3 else None}


def add_study_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``pinmm study`` to the argparse ``parser`` (its --help shows the
    spec format)."""
    parser.description = __doc__.replace("``", "")
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("spec", metavar="SPEC.toml", help="the study spec (TOML)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output folder (created if missing; its parent must exist)")
    g = parser.add_argument_group("where the runs execute (default: a local process pool)")
    ex = g.add_mutually_exclusive_group()
    ex.add_argument("--serial", action="store_true", help="one run after the other, here")
    ex.add_argument("--processes", type=positive_int, default=None, metavar="N",
                    help="size of the local process pool [default: the number of cores]")
    ex.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help="start a Dask LocalCluster of N worker processes (needs pinmm[dask])")
    ex.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="connect to a running Dask scheduler (needs pinmm[dask])")
    ex.add_argument("--batch", action="store_true",
                    help="batched simulation (pinmm.studies.batch) instead of one run each")
    g = parser.add_argument_group("limits and output")
    g.add_argument("--max-runs", dest="max_runs", type=positive_int, default=MAX_RUNS,
                   metavar="N", help=f"refuse a spec of more than N runs [default {MAX_RUNS}]")
    g.add_argument("--yes", action="store_true", help="run however many runs the spec has")
    g.add_argument("--plot", action="append", type=_plot_option, default=[],
                   metavar="OUTPUT,X[,Y]",
                   help="also plot OUTPUT over the grid key X (and Y: a heat map); repeatable")
    g.add_argument("--no-parquet", dest="parquet", action="store_false",
                   help="no Parquet copy of the table")
    g.add_argument("--quiet", action="store_true", help="no progress bar")


def _check_out_dir(text: str) -> Path:
    """The --out folder as a Path: an existing folder, or a missing one whose parent exists
    (nothing is created here)."""
    d = Path(text)
    if d.exists() and not d.is_dir():
        raise OutputError(f"--out {text!r} is a file, not a folder")
    if not d.exists() and not d.parent.is_dir():
        raise OutputError(f"--out {text!r}: the folder {str(d.parent)!r} does not exist "
                          "(pinmm creates the output folder only, not its parents)")
    return d


def _out_dir(text: str) -> Path:
    """The --out folder, created when missing (its parent must exist)."""
    d = _check_out_dir(text)
    if not d.exists():
        try:
            d.mkdir()
        except OSError as exc:
            raise OutputError(f"cannot create the output folder {text!r}: {exc}") from exc
    return d


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def cli_study(args) -> int:
    """Run the study of ``args.spec`` into ``args.out``; print a summary. Exit status 0, or 3
    when some run did not finish (their count by status and the first few reasons)."""
    study = Study.from_toml(args.spec, max_runs=None if args.yes else args.max_runs)
    # the spec's [[plot]] tables are checked by Study.from_toml; the --plot options here
    plots = list(study.plots) + [check_plot_table(study.grid, study.outputs, p, i)
                                 for i, p in enumerate(args.plot, start=len(study.plots))]
    _check_out_dir(args.out)
    with contextlib.ExitStack() as stack:
        # the scheduler is reached (or the local cluster started) before the folder exists:
        # a study that cannot run leaves nothing behind
        if args.scheduler is not None:
            client = connect(args.scheduler)
            stack.callback(client.close)
            executor = client
        elif args.workers is not None:
            executor = stack.enter_context(local_cluster(args.workers))
        else:
            executor = "serial" if args.serial else None
        out = _out_dir(args.out)
        path = out / "study.csv"
        print(f"# {study!r}")
        df = study.run(executor, path=path, batch=args.batch, max_workers=args.processes,
                       progress=not args.quiet, parquet=args.parquet)
    s = study.last_run
    print(f"# {s.resumed} runs resumed from {path}, {s.computed} computed in "
          f"{s.wall_time:.1f} s" + ("; an incomplete last line was dropped"
                                    if s.dropped_partial else ""))
    print(f"# wrote {path} (its spec: {spec_path(path)})"
          + (f" and {s.parquet}" if s.parquet else ""))
    if plots:  # matplotlib is loaded here, once the study has run (start-up cost)
        from ..plots import save_figure  # noqa: PLC0415
        from ..studies.plots import plot_study  # noqa: PLC0415
    for i, p in enumerate(plots):
        fig = plot_study(df, p["output"], p["x"], p.get("y"), kind=p.get("kind"),
                         where=p.get("where"), aggregate=p.get("aggregate", "mean"))
        name = "_".join(_slug(v) for v in (p["output"], p["x"], p.get("y")) if v)
        print(f"# wrote {save_figure(fig, out / f'plot_{i}_{name}.png')}")
    print("# status: " + ", ".join(f"{k} {v}" for k, v in sorted(s.statuses.items())))
    bad = df[df["status"] != "finished"]
    for run, row in bad.head(5).iterrows():
        point = ", ".join(f"{k} = {row[k]}" for k in study.grid)
        print(f"# run {run} ({point}): {row['status']}: {row['message']}")
    if len(bad) > 5:
        print(f"# ... and {len(bad) - 5} more runs that did not finish (see {path})")
    return 3 if len(bad) else 0
