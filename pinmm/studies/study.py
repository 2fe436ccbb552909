"""Parameter studies: a grid of runs, executed anywhere, tabulated in a pandas DataFrame.

>>> import numpy as np, pinmm
>>> study = pinmm.studies.Study(pinmm.example_task(1), grid={"v": [0.2, 0.3]}, t_end=4.0,
...                             window=1.0, outputs=["amplitude:y", "min:load_margin"])
>>> study.n_runs, list(study.columns)
(2, ['run', 'v', 'amplitude:y', 'min:load_margin', 'status', 'message'])

A study is defined by a task, a grid of swept inputs (fields of :class:`pinmm.Params`, ``v``
(v and v_f together), ``seed`` (the road's), ``elbow``, ``interaction``), a base ``params``, a
``road``, ``t_end``, the ``outputs`` (:mod:`pinmm.studies.outputs`: ``statistic:signal`` over
the steady-state window, or run-level quantities), the ``window`` and any other keyword of
:func:`pinmm.simulate`; :mod:`pinmm.studies.spec` checks it all before anything runs.
:meth:`Study.run` executes the missing runs (serially, on a process pool, or on Dask:
:mod:`pinmm.studies.executors`), appends each finished run to the results file at once
(:mod:`pinmm.studies.storage`) and returns the table, one row per run. Every run's inputs,
its road seed included, come from the spec: a resumed, distributed or batched study gives the
same numbers as a serial one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import contextlib
import importlib
import sys
import time
import tomllib
from concurrent.futures import as_completed
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path

from tqdm import tqdm

from ..errors import InputError, ParameterError, PinmmError
from ..params import Params
from ..simulate import simulate
from .executors import connected, executor_for
from .outputs import ALWAYS
from .runner import row_of, run_one, simulate_keywords
from .spec import (MAX_RUNS, SIMULATE_KEYWORDS, Run, StudySpec, check_plot_table,
                   spec_from_mapping, spec_hash)
from .storage import StudyFile, table_columns, to_frame

if TYPE_CHECKING:  # pandas itself is imported on first use (start-up cost)
    import pandas

__all__ = ["Study", "StudySummary", "DEFAULT_OUTPUTS", "BATCH_MODULE"]

#: Outputs of a study when none are given: the sweep's amplitudes.
DEFAULT_OUTPUTS = ("amplitude:y", "amplitude:psi", "amplitude:theta1", "amplitude:theta2",
                   "amplitude:tau1", "amplitude:tau2")
#: The module of batched simulation (``run(batch=True)``): ``run_batch(jobs)`` takes one dict
#: of pinmm.simulate keywords per run and returns one SimulationResult per job.
BATCH_MODULE = "pinmm.studies.batch"


@dataclass(frozen=True)
class StudySummary:
    """What the last :meth:`Study.run` did: ``resumed`` runs read from the file, ``computed``
    runs, ``wall_time`` [s], ``path`` and ``parquet`` (the files written, or None),
    ``dropped_partial`` (an incomplete last line of the file was dropped), ``statuses``
    {status: count} over all rows."""

    resumed: int
    computed: int
    wall_time: float
    path: Path | None
    parquet: Path | None
    dropped_partial: bool
    statuses: dict


class Study:
    """A parameter study (see the module docstring).

    Args:
        task: the :class:`pinmm.StraightLine` to track (its v_f follows a swept ``v``).
        grid: {key: values}; values a list or a range {"start", "stop", "num"[, "log"]}.
        params: the base :class:`pinmm.Params` (Table I by default).
        road: the road (default: simulate's harmonic road of each run's params); with a
            ``seed`` grid key, a road with a seed (:class:`pinmm.road.ISO8608Road`).
        t_end: duration of every run [s].
        outputs: output names (``"amplitude:y"``, ``"min:load_margin"``, ``"airborne_time"``,
            ...; :mod:`pinmm.studies.outputs`).
        window: the steady-state window [s], the last ``window`` seconds of each run (default:
            :func:`pinmm.studies.spec.default_window`: two road periods and at least 3 s on a
            harmonic road, max(3 s, t_end / 3) on any other road).
        max_runs: refuse a grid of more runs (None: no limit).
        arm: a URDF arm (:class:`pinmm.Arm`, ``pinmm.Arm.from_urdf(...)``: n = 2 or 3 joints)
            on the vehicle instead of the paper's; each run simulates
            ``MobileManipulator(run_params, arm=arm)`` on its road, with the study's
            ``deflection`` and ``forces``. The grid cannot sweep ``l1``, ``l2``, ``m1``, ``m2``
            (the arm ignores them). ``run(batch=True)`` hands these runs to
            :func:`pinmm.simulate` one by one (the batched integrator is for the paper's arm;
            issue 19), with the same rows as ``batch=False``.
        **simulate_kwargs: passed to :func:`pinmm.simulate` (contact, interaction, elbow, dt,
            rtol, atol, method, deflection, integrator, ...).

    Raises:
        InputError, ParameterError: naming the offending key, before anything runs.
    """

    def __init__(self, task, grid, *, params: Params | None = None, road=None,
                 t_end: float = 10.0, outputs=DEFAULT_OUTPUTS, window: float | None = None,
                 max_runs: int | None = MAX_RUNS, arm=None, **simulate_kwargs):
        self.spec = StudySpec(task, grid, params=params, road=road, t_end=t_end,
                              outputs=outputs, window=window, max_runs=max_runs,
                              simulate_kwargs=simulate_kwargs, arm=arm)
        self.canonical = self.spec.canonical()
        self.spec_hash = spec_hash(self.canonical)
        self.columns = {c.name: c for c in table_columns(self.spec.grid, self.spec.outputs)}
        self.plots: list = []
        self.last_run: StudySummary | None = None
        self._checked = False

    # ----------------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, d: dict, max_runs: int | None = MAX_RUNS, *, folder=None) -> "Study":
        """The study of a TOML-like mapping ``d`` (:func:`pinmm.studies.spec.spec_from_mapping`),
        refused beyond ``max_runs`` runs; its ``[[plot]]`` tables are kept in ``plots``.
        ``folder``: where a relative ``arm.urdf`` path is read from (None: the working
        directory)."""
        kw, plots = spec_from_mapping(d, folder)
        sim = kw.pop("simulate_kwargs")
        for key in sim:
            if key not in SIMULATE_KEYWORDS:
                raise InputError(f"simulate.{key}: {key!r} is not a keyword a study passes to "
                                 f"pinmm.simulate; valid: {', '.join(SIMULATE_KEYWORDS)}")
        study = cls(max_runs=max_runs, **kw, **sim)
        study.plots = [check_plot_table(study.grid, study.outputs, p, i)
                       for i, p in enumerate(plots)]
        return study

    @classmethod
    def from_toml(cls, path, max_runs: int | None = MAX_RUNS) -> "Study":
        """The study of the TOML file at ``path`` (see
        :func:`pinmm.studies.spec.spec_from_mapping`), refused beyond ``max_runs`` runs."""
        p = Path(path)
        try:
            with p.open("rb") as fh:
                d = tomllib.load(fh)
        except FileNotFoundError:
            raise InputError(f"the study spec {str(p)!r} does not exist") from None
        except OSError as exc:
            raise InputError(f"cannot read the study spec {str(p)!r}: {exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"the study spec {str(p)!r} is not valid TOML: {exc}") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"the study spec {str(p)!r} is not UTF-8 text (byte "
                             f"{exc.start} is {exc.object[exc.start:exc.start + 1]!r}): TOML "
                             "files are UTF-8") from None
        try:
            return cls.from_dict(d, max_runs=max_runs, folder=p.parent)
        except ParameterError as exc:
            raise ParameterError(f"{p.name}: {exc}") from None
        except InputError as exc:
            raise InputError(f"{p.name}: {exc}") from None

    # ----------------------------------------------------------------------- views
    @property
    def runs(self) -> list[Run]:
        """The runs, in grid order (the first grid key varies slowest)."""
        return self.spec.runs

    @property
    def n_runs(self) -> int:
        """Number of runs (the product of the grid's sizes)."""
        return self.spec.n_runs

    @property
    def grid(self) -> dict[str, tuple]:
        """The checked grid {key: values}."""
        return dict(self.spec.grid)

    @property
    def outputs(self) -> tuple[str, ...]:
        """The output columns."""
        return tuple(o.name for o in self.spec.outputs)

    @property
    def units(self) -> dict[str, str]:
        """SI unit of each grid key and output ("" for text and flags, "-" for counts)."""
        pu = Params.units()
        out = {k: pu.get(k, "") for k in self.spec.grid}
        out.update({o.name: o.unit for o in self.spec.outputs})
        return out

    def to_dict(self) -> dict:
        """The canonical spec (JSON-safe), whose hash is ``spec_hash``."""
        return dict(self.canonical)

    def __repr__(self) -> str:
        sizes = " x ".join(f"{k}: {len(v)}" for k, v in self.spec.grid.items())
        return (f"Study({self.n_runs} runs ({sizes}), t_end={self.spec.t_end:g} s, "
                f"outputs={list(self.outputs)}, hash={self.spec_hash})")

    # ----------------------------------------------------------------------- checks
    def check(self) -> None:
        """Check the simulate keywords by a short run of the first grid point (a few samples;
        once per study). A keyword simulate refuses raises here, before the study runs; a
        grid point that cannot run (e.g. unreachable) is not an error of the spec: its row
        says so."""
        if self._checked:
            return
        run = self.runs[0]
        dt = run.simulate.get("dt", 0.01)
        try:
            simulate(progress=False,
                     **simulate_keywords(run, t_end=min(run.t_end, 2 * float(dt))))
        except (InputError, ParameterError) as exc:
            raise type(exc)(f"simulate: {exc}") from None
        except TypeError as exc:  # a keyword's value of the wrong type that simulate missed
            raise InputError(f"simulate: {exc}") from None
        except PinmmError:
            pass
        self._checked = True

    # ----------------------------------------------------------------------- run
    def run(self, executor=None, path=None, batch: bool = False, *,
            max_workers: int | None = None, progress: bool = True,
            parquet: bool = True) -> "pandas.DataFrame":
        """Run the study (only the runs missing from ``path``) and return its table.

        Args:
            executor: None or "process" (a local process pool, the default), "serial", a
                ``concurrent.futures.Executor``, a ``dask.distributed.Client`` or a scheduler
                address "tcp://HOST:PORT" (:mod:`pinmm.studies.executors`).
            path: the results CSV file (its folder must exist), a plain table that
                ``pandas.read_csv`` reads; its spec goes beside it (``path`` + ``.json``).
                Each finished run is appended at once, and the table is sorted by run at the
                end; an existing file of the same spec is resumed (only the missing runs
                run); a file of a different spec is refused, naming the differing keys. With
                pyarrow, a Parquet copy is written beside it (``parquet=False``: none).
            batch: run the missing runs through batched simulation
                (``pinmm.studies.batch.run_batch``) instead of one simulate per run.
            max_workers: size of the default process pool.
            progress: a progress bar (tqdm) on stderr with the estimated time left.

        Returns:
            A DataFrame indexed by ``run`` (the grid order), a column per grid key and per
            output, then ``status`` and ``message``. Outputs that could not be computed are
            pandas NA, and ``message`` says why. ``last_run`` summarises what was done.
        """
        start = time.perf_counter()
        run_batch = _batch_function() if batch else None
        if max_workers is not None and (isinstance(max_workers, bool) or
                                        not isinstance(max_workers, int) or max_workers < 1):
            raise InputError(f"max_workers = {max_workers!r} is invalid: must be an integer "
                             ">= 1")
        self.check()
        cols = list(self.columns.values())
        with contextlib.ExitStack() as stack:
            if run_batch is None:  # a scheduler address is connected to before any file
                executor = stack.enter_context(connected(executor))
            store = StudyFile(path, self.spec_hash, self.canonical, cols, self.runs,
                              parquet=parquet) if path is not None else None
            done = store.load() if store is not None else {}
            resumed = len(done)
            parquet_path = self._execute(run_batch, executor, max_workers, store, done,
                                         progress)
        rows = _sorted(done)
        df = to_frame(rows, cols)
        statuses: dict[str, int] = {}
        for row in rows:
            statuses[row["status"]] = statuses.get(row["status"], 0) + 1
        self.last_run = StudySummary(resumed, len(rows) - resumed,
                                     time.perf_counter() - start,
                                     store.path if store is not None else None, parquet_path,
                                     store.dropped_partial if store is not None else False,
                                     statuses)
        return df

    def _execute(self, run_batch, executor, max_workers, store, done: dict,
                 progress: bool):
        """Run the runs missing from ``done`` (adding their rows to it and to ``store``);
        return the Parquet copy's path (or None)."""
        todo = [r for r in self.runs if r.index not in done]
        bar = tqdm(total=self.n_runs, initial=len(done), desc="study", unit="run",
                   disable=not progress, file=sys.stderr, mininterval=0.5, smoothing=0.05,
                   dynamic_ncols=True)

        def record(row: dict) -> None:
            done[row["run"]] = row
            if store is not None:
                store.append(row)
                store.write_parquet(lambda: _sorted(done))
            bar.update(1)

        parquet_path = None
        try:
            if run_batch is not None:
                for row in _checked_batch(run_batch, todo, self.outputs):
                    record(row)
            else:
                with executor_for(executor, len(todo), max_workers) as ex:
                    if ex is None:
                        for r in todo:
                            record(run_one(r))
                    else:
                        futures = [ex.submit(run_one, r) for r in todo]
                        try:
                            for fut in as_completed(futures):
                                record(fut.result())
                        except BaseException:
                            for fut in futures:
                                fut.cancel()
                            raise
        finally:
            bar.close()
            if store is not None:
                store.sort(lambda: _sorted(done))
                if done:
                    parquet_path = store.write_parquet(lambda: _sorted(done), force=True)
        return parquet_path


def _sorted(done: dict) -> list[dict]:
    return [done[i] for i in sorted(done)]


def _batch_function():
    if find_spec(BATCH_MODULE) is None:
        raise InputError(f"batched simulation is not available: this pinmm has no "
                         f"{BATCH_MODULE} module (run with batch=False)")
    # an optional module that may be absent: imported only when batch=True asks for it
    fn = getattr(importlib.import_module(BATCH_MODULE), "run_batch", None)
    if not callable(fn):
        raise InputError(f"batched simulation is not available: {BATCH_MODULE} has no "
                         "run_batch(runs)")
    return fn


def _checked_batch(run_batch, todo: list[Run], outputs) -> list[dict]:
    """The rows of ``todo`` from ``run_batch(jobs)``: ``jobs`` holds one dict of
    :func:`pinmm.simulate` keywords per run (task, params, t_end, road and the study's simulate
    keywords), and ``run_batch`` returns one :class:`pinmm.SimulationResult` per job, in order
    (reduced to a row here, as a single run's), or one dict of the outputs, "status" and
    "message"."""
    if not todo:
        return []
    jobs = [simulate_keywords(r) for r in todo]
    results = list(run_batch(jobs))
    if len(results) != len(todo):
        raise PinmmError(f"{BATCH_MODULE}.run_batch returned {len(results)} results for "
                         f"{len(todo)} runs")
    rows = []
    for run, out in zip(todo, results):
        if not isinstance(out, dict):
            rows.append(row_of(run, out))
            continue
        missing = [k for k in (*outputs, *ALWAYS) if k not in out]
        if missing:
            raise PinmmError(f"{BATCH_MODULE}.run_batch: the result of run {run.index} lacks "
                             f"{missing}")
        rows.append({"run": run.index, **run.point, **{k: out[k] for k in outputs},
                     "status": out["status"], "message": out["message"]})
    return rows
