"""The definition of a parameter study: validation, the runs of its grid, its canonical form.

A study is a task, a base :class:`pinmm.Params`, a road, a grid of swept inputs, t_end, the
outputs, the steady-state window and the keywords passed to :func:`pinmm.simulate`. This module
checks all of it before anything runs (each error names the offending key, e.g. ``grid.k1``),
expands the grid into :class:`Run` objects (the cartesian product, the first key varying
slowest) and gives the canonical, JSON-safe form of the spec whose hash identifies a results
file (:func:`spec_hash`, :func:`spec_diff`).

Grid keys:

- any field of :class:`pinmm.Params` (SI units, e.g. ``k1`` [N/m]);
- ``v`` [m/s]: the travel speed v and the tracking speed v_f together (as :func:`pinmm.sweep`);
- ``seed``: the seed of the road (a road with a seed, e.g. :class:`pinmm.road.ISO8608Road`):
  each run's road is the study's road with the run's seed;
- ``elbow`` (+1, -1) and ``interaction`` (true, false): passed to :func:`pinmm.simulate`.

Grid values: a list of values, or a range ``{"start": a, "stop": b, "num": n}`` (n evenly
spaced values from a to b inclusive; ``"log": true`` for geometric spacing). A range's values
are the shortest decimals within 4 ulp of the evenly spaced ones (``0.7``, not
``0.7000000000000001``), and ``num`` is refused beyond ``max_runs`` before any value is made.

Window (the last ``window`` seconds of each run, over which the statistics are taken): by
default, for the harmonic road (the default road, or any road with a ``wavelength``), the
window of :func:`pinmm.studies.steady_window`, two road periods and at least 3 s; for any other
road (e.g. ISO 8608 random roads, where a wavelength means nothing) the last max(3 s, t_end / 3).
It must fit in every run: window <= t_end.
"""

from __future__ import annotations

import hashlib
import inspect
import itertools
import json
import math
import numbers
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

import numpy as np

from .._checks import check_size
from ..errors import InputError, ParameterError, PinmmError
from ..params import Params
from ..road import road_from_dict, road_from_spec
from ..simulate import BYTES_PER_SAMPLE, MAX_SAMPLES, simulate
from ..system.arm import Arm, example_robot_urdf
from ..tasks import StraightLine, example_task
from .outputs import Output, parse_outputs
from .sweep import steady_window

__all__ = ["Run", "StudySpec", "arm_dict", "ARM_IGNORED", "ARM_KEYS", "GRID_KEYS", "MAX_RUNS", "SIMULATE_KEYWORDS", "spec_hash",
           "spec_diff", "spec_from_mapping", "default_window", "PINMM_VERSION", "check_plot",
           "check_plot_table", "PLOT_KINDS", "AGGREGATES"]

#: Default limit on the number of runs of one study (``max_runs``; ``--yes`` on the command
#: line): a larger grid must be asked for explicitly.
MAX_RUNS = 10_000
#: Memory per run of a grid before any runs (its Run and parameters, measured) [bytes].
_BYTES_PER_RUN = 1000
#: Grid keys besides the fields of Params.
GRID_KEYS = ("v", "seed", "elbow", "interaction")
#: The keywords of :func:`pinmm.simulate` a study may set (task, params, t_end, road are the
#: study's own; model cannot follow a swept parameter; progress is the study's bar).
SIMULATE_KEYWORDS = tuple(n for n in inspect.signature(simulate).parameters
                          if n not in ("task", "params", "t_end", "road", "model", "progress"))
#: Minimum and default fraction of the record in the window for non-harmonic roads.
_MIN_WINDOW = 3.0


def _version() -> str:
    try:
        return metadata.version("pinmm")
    except metadata.PackageNotFoundError:  # a source checkout that is not installed
        return "unknown"


#: The pinmm version recorded in a study's spec (a results file of another version is not
#: resumed).
PINMM_VERSION = _version()


@dataclass(frozen=True)
class Run:
    """One run of a study: its ``index`` in the grid, its grid ``point`` {key: value}, and the
    inputs of :func:`pinmm.simulate` (``task``, ``params``, ``road`` (None: simulate's
    harmonic road of the run's params), ``t_end`` [s], ``simulate`` keywords), the ``outputs``
    and the steady-state ``window`` [s] (the last ``window`` seconds of the run), and the
    study's ``arm`` (a :class:`pinmm.Arm`, or None for the paper's arm)."""

    index: int
    point: dict
    task: StraightLine
    params: Params
    road: object
    t_end: float
    window: float
    outputs: tuple[Output, ...]
    simulate: dict = field(default_factory=dict)
    #: the study's URDF arm (:class:`pinmm.Arm`), or None for the paper's arm
    arm: object = None


def default_window(road, params: Params, t_end: float) -> float:
    """The default steady-state window [s] of a run on ``road`` (None: the harmonic road of
    ``params``) with ``params`` and duration ``t_end`` [s] (see the module docstring)."""
    wavelength = params.wavelength if road is None else getattr(road, "wavelength", None)
    if wavelength is not None and params.v > 0:
        return steady_window(params.v, float(wavelength))
    return max(_MIN_WINDOW, t_end / 3.0)


def _number(where: str, value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{where} = {value!r} is invalid: must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{where} = {value!r} is invalid: must be finite")
    return x


def _as_given(x: float) -> float:
    """The shortest decimal within 4 ulp of ``x`` (``0.7`` for ``0.7000000000000001``, the
    rounding of an evenly spaced grid), as a float; ``x`` itself when there is none."""
    tol = 4.0 * math.ulp(x)
    for digits in range(1, 18):
        y = float(f"{x:.{digits}g}")
        if abs(y - x) <= tol:
            return y
    return x


def _range(where: str, spec: dict, max_runs: int | None) -> list:
    unknown = sorted(set(spec) - {"start", "stop", "num", "log"})
    if unknown or not {"start", "stop", "num"} <= set(spec):
        raise InputError(f"{where} = {spec!r} is invalid: a range has the keys start, stop, "
                         f"num (and optionally log)" + (f"; unknown {unknown}" if unknown else ""))
    a, b = _number(f"{where}.start", spec["start"]), _number(f"{where}.stop", spec["stop"])
    num = spec["num"]
    if isinstance(num, bool) or not isinstance(num, numbers.Integral) or num < 1:
        raise InputError(f"{where}.num = {num!r} is invalid: must be an integer >= 1")
    check_size(num, max_runs, "runs", limit_name="max_runs", cli="--yes or --max-runs N",
               subject="the grid", detail=f"{where}.num = {num}", bytes_each=_BYTES_PER_RUN)
    log = spec.get("log", False)
    if not isinstance(log, (bool, np.bool_)):
        raise InputError(f"{where}.log = {log!r} is invalid: must be true or false")
    if log:
        if not (a > 0 and b > 0):
            raise InputError(f"{where}: a log range needs start > 0 and stop > 0, got "
                             f"{a:g} and {b:g}")
        return [_as_given(float(x)) for x in np.geomspace(a, b, int(num))]
    return [_as_given(float(x)) for x in np.linspace(a, b, int(num))]


def _values(key: str, raw, max_runs: int | None) -> tuple:
    where = f"grid.{key}"
    if isinstance(raw, dict):
        vals = _range(where, raw, max_runs)
    elif isinstance(raw, (str, bytes)) or not hasattr(raw, "__iter__"):
        raise InputError(f"{where} = {raw!r} is invalid: give a list of values or a range "
                         "{start, stop, num} (a fixed value belongs in params)")
    else:
        vals = list(np.asarray(raw, dtype=object).ravel()) if isinstance(raw, np.ndarray) \
            else list(raw)
    if not vals:
        raise InputError(f"{where} is empty: give at least one value")
    out = []
    for i, v in enumerate(vals):
        w = f"{where}[{i}]"
        if key == "seed":
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral) or v < 0:
                raise InputError(f"{w} = {v!r} is invalid: a road seed is an integer >= 0")
            out.append(int(v))
        elif key == "elbow":
            if isinstance(v, (bool, np.bool_)) or v not in (1, -1):
                raise InputError(f"{w} = {v!r} is invalid: must be +1 or -1")
            out.append(int(v))
        elif key == "interaction":
            if not isinstance(v, (bool, np.bool_)):
                raise InputError(f"{w} = {v!r} is invalid: must be true or false")
            out.append(bool(v))
        else:
            out.append(_number(w, v))
    seen: set = set()
    dup = sorted({repr(v) for v in out if v in seen or seen.add(v)})
    if dup:
        raise InputError(f"{where} lists the value(s) {', '.join(dup)} more than once: each "
                         "grid point must be one run")
    return tuple(out)


def _check_grid(grid, max_runs: int | None) -> dict[str, tuple]:
    if not isinstance(grid, dict):
        raise InputError(f"grid must be a dict {{key: values}}, got {grid!r}")
    if not grid:
        raise InputError("grid is empty: give at least one swept key (a field of Params, "
                         f"or one of {', '.join(GRID_KEYS)}); a single run is pinmm.simulate")
    valid = Params.field_names() + GRID_KEYS
    for key in grid:
        if key not in valid:
            raise InputError(f"grid.{key}: unknown grid key {key!r}; valid keys are the fields "
                             f"of Params ({', '.join(Params.field_names())}) and "
                             f"{', '.join(GRID_KEYS)}")
    if "v" in grid and "v_f" in grid:
        raise InputError("grid.v and grid.v_f are both given: v sets v and v_f together; "
                         "sweep v_f alone, or v")
    return {key: _values(key, grid[key], max_runs) for key in grid}


def _canon_value(value):
    """A JSON-safe canonical form of a keyword's value (for the spec hash): what defines it,
    never its ``repr`` (which may hold a memory address, so that two identical specs would
    hash differently and never resume). An object is hashed by its ``to_dict()``; one without
    (a function controller, a user's force element) is refused with InputError."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_canon_value(v) for v in list(value)]
    if isinstance(value, dict):
        return {str(k): _canon_value(v) for k, v in value.items()}
    if callable(getattr(value, "to_dict", None)):
        return {"type": type(value).__name__, "value": _canon_value(value.to_dict())}
    raise InputError(
        f"{value!r} (a {type(value).__name__}) cannot be part of a study: the study's hash, "
        "which lets a results file resume, needs what defines it and it has no to_dict(). Give "
        "a built-in (pinmm.control.ComputedTorque or PDGravity, "
        "pinmm.system.forces.SpringDamper) or give the object a to_dict() method returning "
        "the JSON-safe values that define it")


def _task_dict(task: StraightLine) -> dict:
    d = {"alpha": task.alpha, "beta": task.beta, "v_f": task.v_f, "name": task.name}
    if getattr(task, "tool_angle", None) is not None:  # only then (the spec hashes kept)
        d["tool_angle"] = task.tool_angle
    return d


#: The fields of :class:`pinmm.Params` that a URDF arm ignores (its links come from the URDF).
ARM_IGNORED = Arm.IGNORED_PARAMS


def arm_dict(arm) -> dict:
    """The canonical description of a URDF arm (:class:`pinmm.Arm`): its URDF (file name and
    the SHA-256 of its text: a moved file resumes its study), active and locked joints, end
    effector, mount and tool offset."""
    return {"urdf": Path(str(arm.source)).name, "sha256": hashlib.sha256(arm.text.encode()).hexdigest(),
            "joints": list(arm.joints), "end_effector": arm.end_effector,
            "locked": {k: float(v) for k, v in sorted(dict(arm.locked).items())},
            "mount_rpy": [float(v) for v in arm.mount_rpy],
            "tool_offset": [float(v) for v in arm.tool_offset]}


class StudySpec:
    """A checked study definition (see the module docstring); :class:`pinmm.Study` wraps it.

    Args:
        task, grid, params, road, t_end, outputs, window, max_runs: as :class:`pinmm.Study`.
        simulate_kwargs: the keywords passed to :func:`pinmm.simulate` (a dict).
        arm: a URDF arm (:class:`pinmm.Arm`) on the vehicle, or None (the paper's arm).

    Raises:
        InputError / ParameterError naming the offending key (``grid.k1``, ``outputs[2]``,
        ``window``, ``simulate.contact``, ...).
    """

    def __init__(self, task, grid, *, params=None, road=None, t_end=10.0, outputs=(),
                 window=None, max_runs: int | None = MAX_RUNS, simulate_kwargs=None,
                 arm=None):
        self.arm = Arm.check(arm)
        if not isinstance(task, StraightLine):
            raise InputError(f"task must be a pinmm.StraightLine (e.g. pinmm.example_task(1)), "
                             f"got {task!r}")
        params = Params() if params is None else params
        if not isinstance(params, Params):
            raise InputError(f"params must be a pinmm.Params, got {params!r}")
        if road is not None and not (callable(getattr(road, "to_dict", None))
                                     and callable(getattr(road, "height", None))):
            raise InputError(f"road must be a pinmm road (pinmm.road: with to_dict()), got "
                             f"{road!r}")
        self.task, self.params, self.road = task, params, road
        self.t_end = _number("t_end", t_end)
        if not self.t_end > 0:
            raise InputError(f"t_end = {t_end!r} [s] is invalid: must be > 0")
        self.outputs = parse_outputs(outputs)
        self.window = None if window is None else _number("window", window)
        if self.window is not None and not 0 < self.window <= self.t_end:
            raise InputError(f"window = {window!r} s is invalid: must lie in (0, t_end = "
                             f"{self.t_end:g}] s")
        kwargs = dict(simulate_kwargs or {})
        for key in kwargs:
            if key not in SIMULATE_KEYWORDS:
                extra = (" (it is the study's own argument)" if key in
                         ("task", "params", "t_end", "road") else
                         " (a prebuilt model cannot follow a swept parameter)" if key == "model"
                         else " (the study has its own progress bar)" if key == "progress"
                         else "")
                raise InputError(f"simulate.{key}: {key!r} is not a keyword a study passes to "
                                 f"pinmm.simulate{extra}; valid: {', '.join(SIMULATE_KEYWORDS)}")
        self.simulate_kwargs = kwargs
        if max_runs is not None and (isinstance(max_runs, bool) or
                                     not isinstance(max_runs, numbers.Integral) or max_runs < 1):
            raise InputError(f"max_runs = {max_runs!r} is invalid: must be an integer >= 1 "
                             "or None")
        self.grid = _check_grid(grid, max_runs)
        ignored = [k for k in self.grid if k in ARM_IGNORED] if arm is not None else []
        if ignored:
            raise InputError(f"grid.{ignored[0]}: a study of a URDF arm ({arm!r}) cannot sweep "
                             f"{', '.join(ignored)}: the arm's links come from its URDF, and "
                             f"params.{', params.'.join(ARM_IGNORED)} are ignored")
        for key in ("elbow", "interaction"):
            if key in self.grid and key in kwargs:
                raise InputError(f"grid.{key} and simulate.{key} are both given: give one")
        if "seed" in self.grid:
            if road is None or "seed" not in road.to_dict():
                raise InputError(f"grid.seed needs a road with a seed (e.g. pinmm.road."
                                 f"ISO8608Road), but the study's road is "
                                 f"{'the default harmonic road' if road is None else road!r}")
        self.n_runs = math.prod(len(v) for v in self.grid.values())
        sizes = " x ".join(f"{k}: {len(v)}" for k, v in self.grid.items())
        check_size(self.n_runs, max_runs, "runs", limit_name="max_runs",
                   cli="--yes or --max-runs N", subject="the grid", detail=sizes,
                   bytes_each=_BYTES_PER_RUN)
        dt = kwargs.get("dt", inspect.signature(simulate).parameters["dt"].default)
        max_samples = kwargs.get("max_samples", MAX_SAMPLES)
        try:
            n_samples = float(self.t_end) / float(dt) + 1
        except (TypeError, ValueError, ZeroDivisionError):
            raise InputError(f"simulate.dt = {dt!r} is invalid: must be a number > 0 [s]") \
                from None
        if isinstance(max_samples, numbers.Integral) and not isinstance(max_samples, bool):
            check_size(n_samples, max_samples, "samples", limit_name="simulate.max_samples",
                       subject="each run", detail=f"t_end / dt = {self.t_end:g} / {dt!r} s",
                       bytes_each=BYTES_PER_SAMPLE, alternative=" or dt")
        self.runs = self._expand(float(dt))

    # ----------------------------------------------------------------------- the runs
    def _expand(self, dt: float) -> list[Run]:
        keys = list(self.grid)
        base_road = self.road.to_dict() if self.road is not None else None
        roads: dict[int, object] = {}
        runs = []
        for index, combo in enumerate(itertools.product(*self.grid.values())):
            point = dict(zip(keys, combo))
            changes = {k: v for k, v in point.items() if k in Params.field_names()}
            if "v" in point:
                changes["v_f"] = point["v"]
            try:
                params = self.params.replace(**changes)
            except ParameterError as exc:
                raise ParameterError(f"grid point {_fmt_point(point)}: {exc}") from None
            task = self.task
            if ("v" in point or "v_f" in point) and task.v_f is not None:
                task = task.with_speed(params.v_f)
            road = self.road
            if "seed" in point:
                seed = point["seed"]
                if seed not in roads:
                    try:
                        roads[seed] = road_from_dict({**base_road, "seed": seed})
                    except PinmmError as exc:
                        raise InputError(f"grid.seed = {seed}: {exc}") from None
                road = roads[seed]
            window = self.window if self.window is not None else \
                default_window(road, params, self.t_end)
            if window > self.t_end:
                raise InputError(
                    f"window: the default steady-state window of {window:.4g} s at grid point "
                    f"{_fmt_point(point)} is longer than t_end = {self.t_end:g} s: lengthen "
                    "t_end or give window [s]")
            if window < 2 * dt:
                raise InputError(f"window = {window:g} s is invalid: must hold at least 3 "
                                 f"samples (>= 2 dt = {2 * dt:g} s)")
            kw = dict(self.simulate_kwargs)
            for key in ("elbow", "interaction"):
                if key in point:
                    kw[key] = point[key]
            runs.append(Run(index, point, task, params, road, self.t_end, window,
                            self.outputs, kw, self.arm))
        return runs

    # ----------------------------------------------------------------------- canonical form
    def canonical(self) -> dict:
        """The JSON-safe canonical spec: task, params, grid (key order kept: it orders the
        runs), road, t_end, outputs, window, simulate keywords and the pinmm version."""
        out = {
            "pinmm": PINMM_VERSION,
            "task": _task_dict(self.task),
            "params": self.params.to_dict(),
            "grid": [[k, list(v)] for k, v in self.grid.items()],
            "road": None if self.road is None else _canon_value(self.road.to_dict()),
            "t_end": self.t_end,
            "outputs": [o.name for o in self.outputs],
            "window": self.window,
            "simulate": {k: _canon_value(v)
                         for k, v in sorted(self.simulate_kwargs.items())},
        }
        if self.arm is not None:  # only then: the paper's specs keep their hashes
            out["arm"] = arm_dict(self.arm)
        return out


def _fmt_point(point: dict) -> str:
    return "{" + ", ".join(f"{k} = {v!r}" for k, v in point.items()) + "}"


def spec_hash(canonical: dict) -> str:
    """A stable hash (16 hex digits of SHA-256) of a canonical spec."""
    text = json.dumps(canonical, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def spec_diff(old: dict, new: dict) -> list[str]:
    """The keys (dotted: ``grid.k1``, ``params.c1``, ``t_end``) where the canonical specs
    ``old`` and ``new`` differ."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if key == "grid" and isinstance(a, list) and isinstance(b, list):
            da, db = dict(map(tuple, a)), dict(map(tuple, b))
            sub = [f"grid.{k}" for k in sorted(set(da) | set(db)) if da.get(k) != db.get(k)]
            out += sub or ["grid (key order)"]
        elif isinstance(a, dict) and isinstance(b, dict):
            out += [f"{key}.{k}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
        else:
            out.append(key)
    return out


# ----------------------------------------------------------------------- from TOML / dicts
#: The top-level keys of a TOML (or dict) study spec.
SPEC_KEYS = ("task", "params", "grid", "road", "t_end", "outputs", "window", "simulate",
             "plot", "arm")
#: The keys of a spec's ``[arm]`` table (:meth:`pinmm.Arm.from_urdf`'s arguments; ``urdf`` a
#: path, relative to the spec's folder, or ``robot`` a URDF of example-robot-data).
ARM_KEYS = ("urdf", "robot", "joints", "end_effector", "locked", "mount_rpy", "tool_offset")


def _task_from(where: str, d) -> StraightLine:
    if isinstance(d, int) and not isinstance(d, bool):
        d = {"example": d}
    if not isinstance(d, dict):
        raise InputError(f"{where} = {d!r} is invalid: give {{example = 1}} or {{alpha = ..., "
                         "beta = ...}}")
    unknown = sorted(set(d) - {"example", "alpha", "beta", "v_f", "name", "tool_angle"})
    if unknown:
        raise InputError(f"{where}: unknown key(s) {unknown}; valid: example, alpha, beta, "
                         "v_f, name, tool_angle")
    if "example" in d:
        if set(d) - {"example"}:
            raise InputError(f"{where}: give example or alpha/beta, not both")
        try:
            return example_task(d["example"])
        except InputError as exc:
            raise InputError(f"{where}.example: {exc}") from None
    if not {"alpha", "beta"} <= set(d):
        raise InputError(f"{where}: give example = 1 or 2, or both alpha [-] and beta [m]")
    try:
        return StraightLine(d["alpha"], d["beta"], d.get("v_f"), d.get("name", "custom"),
                            **({"tool_angle": d["tool_angle"]} if "tool_angle" in d else {}))
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None


def _arm_from(d, folder) -> Arm:
    """The :class:`pinmm.Arm` of a spec's ``[arm]`` table (keys :data:`ARM_KEYS`); a relative
    ``urdf`` path is read from ``folder`` (the spec's; None: the working directory)."""
    if not isinstance(d, dict):
        raise InputError(f"arm = {d!r} is invalid: give a table with urdf (or robot), joints, "
                         "end_effector, locked, mount_rpy")
    unknown = sorted(set(d) - set(ARM_KEYS))
    if unknown:
        raise InputError(f"arm: unknown key(s) {unknown}; valid: {', '.join(ARM_KEYS)}")
    if ("urdf" in d) == ("robot" in d):
        raise InputError("arm: give urdf (a URDF file) or robot (a URDF of example-robot-data, "
                         "e.g. 'ur_description/urdf/ur5_robot.urdf'), one of them")
    if "joints" not in d:
        raise InputError("arm: joints is missing (the active joints, root to tip)")
    if "urdf" in d:
        path = Path(str(d["urdf"]))
        if not path.is_absolute() and folder is not None:
            path = Path(folder) / path
    else:
        path = example_robot_urdf(str(d["robot"]))
    kw = {k: d[k] for k in ("end_effector", "locked", "mount_rpy", "tool_offset") if k in d}
    try:
        return Arm.from_urdf(path, d["joints"], **kw)
    except PinmmError as exc:
        raise type(exc)(f"arm: {exc}") from None


#: Plot kinds of :func:`pinmm.studies.plots.plot_study`.
PLOT_KINDS = ("heatmap", "lines")
#: How :func:`pinmm.studies.plots.plot_study` reduces the runs that share a cell.
AGGREGATES = ("mean", "min", "max", "median")


def check_plot(grid_keys, outputs, output: str, x: str, y: str | None = None,
               kind: str | None = None, where: dict | None = None,
               aggregate: str = "mean") -> str:
    """Check a plot request (``output`` over ``x`` and ``y``, ``kind``, ``where``,
    ``aggregate``: see :func:`plot_study`) against a study's ``grid_keys`` and ``outputs``;
    returns the kind ("heatmap" by default with y, else "lines"). InputError names the bad
    argument."""
    grid_keys, outputs = list(grid_keys), list(outputs)
    if output not in outputs or output == "status":
        raise InputError(f"plot output {output!r} is not a numeric output of this study; its "
                         f"outputs are {[o for o in outputs if o != 'status']}")
    for name, key in (("x", x), ("y", y)):
        if key is None and name == "y":
            continue
        if key not in grid_keys:
            raise InputError(f"plot {name} = {key!r} is not a grid key of this study; its grid "
                             f"keys are {grid_keys}")
    if y is not None and x == y:
        raise InputError(f"plot x and y are both {x!r}: give two different grid keys")
    kind = kind or ("heatmap" if y is not None else "lines")
    if kind not in PLOT_KINDS:
        raise InputError(f"plot kind = {kind!r} is invalid: must be one of {PLOT_KINDS}")
    if kind == "heatmap" and y is None:
        raise InputError("a heat map needs two grid keys: give y")
    if aggregate not in AGGREGATES:
        raise InputError(f"plot aggregate = {aggregate!r} is invalid: must be one of "
                         f"{AGGREGATES}")
    if where is not None and not isinstance(where, dict):
        raise InputError(f"plot where = {where!r} is invalid: a table {{grid key: value}}")
    for key in (where or {}):
        if key not in grid_keys or key in (x, y):
            raise InputError(f"plot where: {key!r} is not another grid key of this study")
    return kind


def check_plot_table(grid_keys, outputs, plot: dict, i: int) -> dict:
    """``plot`` (the i-th ``[[plot]]`` table of a spec, or a ``--plot`` option) checked:
    the keys output and x (required), y, kind, where, aggregate, and their values against the
    study's ``grid_keys`` and ``outputs`` (:func:`check_plot`); returns it. InputError names
    the table as plot[i] and the bad key."""
    unknown = sorted(set(plot) - {"output", "x", "y", "kind", "where", "aggregate"})
    if unknown or "output" not in plot or "x" not in plot:
        raise InputError(f"plot[{i}]: a plot has output and x (and y, kind, where, "
                         f"aggregate)" + (f"; unknown {unknown}" if unknown else ""))
    try:
        check_plot(grid_keys, outputs, plot["output"], plot["x"], plot.get("y"),
                   plot.get("kind"), plot.get("where"), plot.get("aggregate", "mean"))
    except InputError as exc:
        raise InputError(f"plot[{i}]: {exc}") from None
    return plot


def spec_from_mapping(d: dict, folder=None) -> tuple[dict, list]:
    """The keyword arguments of :class:`pinmm.Study` for a TOML-like mapping ``d`` (task, params,
    grid, road, t_end, outputs, window, simulate, arm) and its list of ``plot`` tables.

    ``road`` is a road string (``"iso8608:C"``, :func:`pinmm.road.road_from_spec`) or a table
    (:func:`pinmm.road.road_from_dict`); ``task`` is ``{example = 1}`` or ``{alpha, beta}``
    (and ``tool_angle`` [rad] for a 3-joint arm); ``params`` overrides Table I; ``simulate``
    holds keywords of :func:`pinmm.simulate`; ``arm`` a URDF arm's table (:data:`ARM_KEYS`:
    ``urdf`` or ``robot``, ``joints``, ``end_effector``, ``locked``, ``mount_rpy``,
    ``tool_offset``, as :meth:`pinmm.Arm.from_urdf`), a relative ``urdf`` read from
    ``folder`` (the spec file's folder; None: the working directory).
    """
    if not isinstance(d, dict):
        raise InputError(f"a study spec must be a table, got {d!r}")
    unknown = sorted(set(d) - set(SPEC_KEYS))
    if unknown:
        raise InputError(f"unknown key(s) {unknown} in the study spec; valid keys: "
                         f"{', '.join(SPEC_KEYS)}")
    for key in ("task", "grid", "outputs", "t_end"):
        if key not in d:
            raise InputError(f"the study spec has no {key!r} (required: task, grid, t_end, "
                             "outputs)")
    kw: dict = {"task": _task_from("task", d["task"]), "grid": d["grid"],
                "t_end": d["t_end"], "outputs": d["outputs"]}
    p = d.get("params", {})
    if not isinstance(p, dict):
        raise InputError(f"params = {p!r} is invalid: a table of Params fields")
    try:
        kw["params"] = Params().replace(**p)
    except ParameterError as exc:
        raise ParameterError(f"params: {exc}") from None
    road = d.get("road")
    try:
        if isinstance(road, str):
            kw["road"] = road_from_spec(road)
        elif isinstance(road, dict):
            kw["road"] = road_from_dict(road)
        elif road is not None:
            raise InputError(f"{road!r} is not a road string (e.g. 'iso8608:C') or table")
    except PinmmError as exc:
        raise InputError(f"road: {exc}") from None
    if "window" in d:
        kw["window"] = d["window"]
    sim = d.get("simulate", {})
    if not isinstance(sim, dict):
        raise InputError(f"simulate = {sim!r} is invalid: a table of pinmm.simulate keywords")
    kw["simulate_kwargs"] = sim
    if "arm" in d:
        kw["arm"] = _arm_from(d["arm"], folder)
    plots = d.get("plot", [])
    if isinstance(plots, dict):
        plots = [plots]
    if not isinstance(plots, list) or not all(isinstance(p, dict) for p in plots):
        raise InputError(f"plot = {plots!r} is invalid: give [[plot]] tables with output, x "
                         "(and y, kind)")
    return kw, plots
