"""Result objects: named arrays with their inputs, export to and import from CSV/JSON, plots.

Column names, units and plot labels come from the signal registry (:mod:`pinmm.signals`).
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._checks import output_path
from .errors import InputError, ParameterError
from .params import Params
from .signals import CSV_SIGNALS, SIGNALS, SWEEP_SIGNALS, signal
from .tasks import StraightLine

__all__ = ["SimulationResult", "SweepResult"]

_METHODS = ("exact", "paper")
#: Signals every saved result must hold (the optional ones may be absent).
_REQUIRED = tuple(n for n in CSV_SIGNALS if not SIGNALS[n].optional)


def _task_dict(task) -> dict | str:
    if hasattr(task, "alpha"):
        return {"alpha": task.alpha, "beta": task.beta, "v_f": task.v_f,
                "name": getattr(task, "name", "")}
    return repr(task)


@dataclass
class SimulationResult:
    """A simulated run, sampled every ``dt``.

    Arrays (N samples): ``t`` [s]; ``q``, ``qd``, ``qdd`` (N, 5) in the minimal coordinates
    [x, y, psi, theta1, theta2] [m, rad and their rates]; ``tau1``, ``tau2`` actuator torques
    [N m]; ``traction`` rear-axle traction f [N]; ``fx``, ``fy`` the force of the base on link 1
    at {0} in {0} [N] (the interaction torque equals ``tau1``); ``suspension_forces`` (N, 2)
    F1, F2 [N]; ``wheel_loads`` (N, 2) N1, N2 [N] including the preload; ``ee`` (N, 2) end
    effector in {S} [m]; ``desired`` (N, 2) [m]; ``ee_error`` |ee - desired| [m]; ``work``
    (N,) work of the external forces + traction + actuators since t = 0 [J]; ``energy`` (N,)
    kinetic + link gravity energy [J]; ``servo_margin`` (N,) det S / det S(0) of the
    servo-constrained system [-] (None without interaction). Every array is also a signal of
    :data:`pinmm.signals.SIGNALS` (``result.signal("N1")``).

    Contact (MODEL.md, "Wheel contact"): ``contact`` ("unilateral" or "bilateral"),
    ``in_contact`` (N, 2) bool, ``wheel_heights`` (N, 2) Z [m] in {S} (the road height in
    contact), ``contact_events`` [(t [s], "rear" | "front", "lift-off" | "touchdown")],
    ``airborne_time`` (2,) [s] per wheel; the signal ``load_margin`` 2 min(N1, N2) / (N1 + N2)
    [-] and :meth:`min_load_margin`.

    Under a controller (``simulate(..., controller=...)``): ``controller`` (its description),
    ``controller_dict`` (``pinmm.control.controller_from_dict`` rebuilds a built-in),
    ``torque_limits`` [N m], ``tau_commanded`` (N, 2) before the limits [N m], ``saturated``
    (N, 2) bool, ``ee_error_line`` (N, 2) the end-effector error along and across the line
    (across = +90 deg from the direction of travel) [m], ``theta_d`` (N, 2) the desired joint
    angles [rad], ``switches`` [(t [s], joint, "on" | "off")] of located limit switches; and
    :meth:`tracking_error` (RMS and maximum over a steady window).

    Scalars: ``lift_off`` (first time [s] a wheel load is <= 0, or None), ``status``
    ("finished", "impasse", "left workspace", ...), ``message``, ``stop_time`` (the located
    time [s] of a stopping event, or None), ``nfev`` (RHS evaluations), ``wall_time`` [s],
    ``nonconverged_steps`` (paper method: steps whose iteration hit the cap), and the inputs
    (``params``, ``task``, ``interaction``, ``elbow``, ``method``, ``dt``, ``rtol``, ``atol``,
    ``work_atol``, ``y0``, ``t_end``, ``road`` (the profile object), ``deflection``,
    ``integrator`` (exact method), ``epsilon`` (paper method), ``impasse_tol``, ``forces``
    (descriptions of the user's force elements)).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau1: np.ndarray
    tau2: np.ndarray
    traction: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    suspension_forces: np.ndarray
    wheel_loads: np.ndarray
    ee: np.ndarray
    desired: np.ndarray
    ee_error: np.ndarray
    work: np.ndarray
    energy: np.ndarray
    params: Params
    task: object
    interaction: bool
    elbow: int
    method: str
    dt: float
    t_end: float
    rtol: float
    atol: float
    y0: np.ndarray
    status: str = "finished"
    message: str = ""
    lift_off: float | None = None
    nfev: int = 0
    wall_time: float = 0.0
    road: object = None
    deflection: str = "small_angle"
    integrator: str = ""
    epsilon: float | None = None
    work_atol: float | None = None
    servo_margin: np.ndarray | None = None
    stop_time: float | None = None
    impasse_tol: float | None = None
    nonconverged_steps: int | None = None
    forces: tuple = ()
    contact: str = "bilateral"
    in_contact: np.ndarray | None = None
    wheel_heights: np.ndarray | None = None
    contact_events: list = field(default_factory=list)
    airborne_time: np.ndarray | None = None
    controller: str | None = None
    controller_dict: dict | None = None
    torque_limits: tuple | None = None
    tau_commanded: np.ndarray | None = None
    saturated: np.ndarray | None = None
    ee_error_line: np.ndarray | None = None
    theta_d: np.ndarray | None = None
    switches: tuple = ()

    # named views -------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """Forward position of the vehicle CoM [m]."""
        return self.q[:, 0]

    @property
    def y(self) -> np.ndarray:
        """Heave of the CoM from the vehicle-alone static equilibrium [m]."""
        return self.q[:, 1]

    @property
    def psi(self) -> np.ndarray:
        """Pitch [rad], nose up positive."""
        return self.q[:, 2]

    @property
    def theta1(self) -> np.ndarray:
        """Link 1 angle from the vehicle x-axis [rad]."""
        return self.q[:, 3]

    @property
    def theta2(self) -> np.ndarray:
        """Link 2 angle relative to link 1 [rad]."""
        return self.q[:, 4]

    @property
    def finished(self) -> bool:
        """True when the run reached t_end."""
        return self.status == "finished"

    def tracking_error(self, window: float | None = None) -> dict:
        """RMS and maximum of the end-effector error [m] over the last ``window`` seconds
        (default: the last 4 s, or the whole run if shorter): keys "rms", "max" (of the norm),
        "rms_along", "rms_across" (of the components along and across the line; the servo
        run's error is ~0 in both)."""
        t = self.t
        window = min(4.0, float(t[-1] - t[0])) if window is None else float(window)
        if not 0.0 < window <= float(t[-1] - t[0]) + 1e-12:
            raise InputError(f"window = {window} s is invalid: must lie in (0, "
                             f"{float(t[-1] - t[0]):g}] s (the length of the record)")
        sel = t >= t[-1] - window - 1e-12
        e = self.ee_error[sel]
        out = {"window": window, "rms": float(np.sqrt(np.mean(e * e))), "max": float(np.max(e))}
        if self.ee_error_line is not None:
            el = self.ee_error_line[sel]
            out["rms_along"] = float(np.sqrt(np.mean(el[:, 0] ** 2)))
            out["rms_across"] = float(np.sqrt(np.mean(el[:, 1] ** 2)))
        return out

    def min_load_margin(self) -> tuple[float, float]:
        """(smallest wheel-load margin 2 min(N1, N2) / (N1 + N2) [-], its time [s])."""
        m = self.signal("load_margin")
        i = int(np.argmin(m))
        return float(m[i]), float(self.t[i])

    def signal(self, name: str) -> np.ndarray:
        """The samples (N,) of the registry signal ``name`` in its SI unit."""
        v = signal(name).values(self)
        if v is None:
            raise InputError(f"this result has no {name!r} ({SIGNALS[name].description})")
        return v

    def __repr__(self) -> str:
        return (f"SimulationResult(method={self.method!r}, interaction={self.interaction}, "
                f"elbow={self.elbow:+d}, samples={self.t.size}, t=[0, {self.t[-1]:.4g}] s, "
                f"status={self.status!r}, max ee_error={np.max(self.ee_error):.3g} m)")

    # export ------------------------------------------------------------------------------
    def _columns(self) -> dict[str, np.ndarray]:
        cols = {}
        for name in CSV_SIGNALS:
            v = SIGNALS[name].values(self)
            if v is not None:
                cols[name] = v
        return cols

    def to_csv(self, path) -> Path:
        """Write the sampled arrays as CSV, one column per signal of the registry; the header
        gives each column's unit, e.g. ``psi [rad]``.

        path: the file to write (its folder must exist).
        """
        cols = self._columns()
        with output_path(path, "CSV file") as path, path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([SIGNALS[name].header for name in cols])
            data = np.column_stack(list(cols.values()))
            for row in data:
                w.writerow([repr(float(v)) for v in row])
        return path

    def to_dict(self) -> dict:
        """A JSON-serialisable dict of the inputs, status and arrays (lists)."""
        road = self.road
        road_d = road.to_dict() if callable(getattr(road, "to_dict", None)) else repr(road)
        cols = self._columns()
        return {
            "inputs": {"params": self.params.to_dict(), "task": _task_dict(self.task),
                       "interaction": self.interaction, "elbow": self.elbow,
                       "method": self.method, "dt": self.dt, "t_end": self.t_end,
                       "rtol": self.rtol, "atol": self.atol, "work_atol": self.work_atol,
                       "y0": list(map(float, self.y0)), "road": road_d,
                       "deflection": self.deflection, "integrator": self.integrator,
                       "epsilon": self.epsilon, "impasse_tol": self.impasse_tol,
                       "forces": list(self.forces)},
            "status": self.status, "message": self.message, "lift_off": self.lift_off,
            "stop_time": self.stop_time, "nonconverged_steps": self.nonconverged_steps,
            "contact": self.contact, "contact_events": [list(e) for e in self.contact_events],
            "controller": self.controller, "controller_dict": self.controller_dict,
            "torque_limits": None if self.torque_limits is None else list(self.torque_limits),
            "switches": [list(sw) for sw in self.switches],
            "airborne_time": (None if self.airborne_time is None
                              else [float(v) for v in self.airborne_time]),
            "nfev": self.nfev, "wall_time": self.wall_time,
            "units": {name: SIGNALS[name].unit for name in cols},
            "arrays": {k: np.asarray(v).tolist() for k, v in cols.items()},
        }

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON; :meth:`from_json` reads it back.

        path: the file to write (its folder must exist).
        """
        with output_path(path, "JSON file") as path:
            path.write_text(json.dumps(self.to_dict()))
        return path

    @classmethod
    def from_json(cls, path) -> "SimulationResult":
        """Read a result written by :meth:`to_json`, validating every field first.

        Raises:
            InputError: the file is missing or not a file, is not JSON, or a field is missing
                or invalid (the message names the path and the field, e.g. ``arrays.psi`` or
                ``inputs.elbow``, with the offending value and the rule).
        """
        p, where = _existing_file(path)
        try:
            d = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError(f"cannot read the result file {where} as JSON: {exc}") from None
        return _from_saved(d, where)

    @classmethod
    def from_csv(cls, path, *, params: Params | None = None, task=None,
                 interaction: bool = True, elbow: int = 1, method: str = "exact",
                 road=None) -> "SimulationResult":
        """Read the arrays written by :meth:`to_csv` (a CSV holds no inputs: pass them; the
        defaults are Table I, Example 1, with interaction, elbow +1, the exact method).

        Raises:
            InputError: the file is missing, a column is missing, a value is not a finite
                number, or ``t`` is not increasing (the message names the column and row).

        path: the CSV file; params: the Params of the run (Table I by default); task: its task
        (Example 1 by default); interaction, elbow, method: the run's options; road: its road
        object (kept as given).
        """
        from .tasks import example_task
        p, where = _existing_file(path)
        try:
            with p.open(newline="", encoding="utf-8") as fh:
                rows = list(csv.reader(fh))
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"cannot read the CSV file {where}: {exc}") from None
        if not rows:
            raise InputError(f"{where} is empty: expected a header row of 'name [unit]' cells")
        names = [cell.split(" [", 1)[0].strip() for cell in rows[0]]
        arrays: dict[str, list] = {n: [] for n in names}
        for i, row in enumerate(rows[1:], start=2):
            if len(row) != len(names):
                raise InputError(f"{where}: row {i} has {len(row)} cells, the header "
                                 f"{len(names)}")
            for n, cell in zip(names, row):
                try:
                    arrays[n].append(float(cell))
                except ValueError:
                    raise InputError(f"{where}: column {n!r}, row {i}: {cell!r} is not a "
                                     "number") from None
        params = params if params is not None else Params()
        task = task if task is not None else example_task(1)
        d = {"inputs": {"params": params.to_dict(), "task": _task_dict(task.resolved(params)
                                                                       if isinstance(
                                                                           task, StraightLine)
                                                                       else task),
                        "interaction": interaction, "elbow": elbow, "method": method},
             "arrays": arrays}
        r = _from_saved(d, where)
        r.road = road
        return r

    def plot(self, axes=None, quantities=("y", "psi", "theta1", "theta2"), **style):
        """Plot the chosen signals against time (one axis each); returns the axes.

        Angles are drawn in degrees, lengths in metres (the registry's display units).

        Args: axes: matplotlib Axes, one per quantity (default a new figure); quantities: signal
        names of pinmm.signals.SIGNALS; style: matplotlib line options (label= sets the legend).
        """
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(len(quantities), 1, sharex=True,
                                   figsize=(7, 2.2 * len(quantities)), squeeze=False)
            axes = axes[:, 0]
        label = style.pop("label", "with interaction" if self.interaction else "without")
        for ax, name in zip(axes, quantities):
            sig = signal(name)
            ax.plot(self.t, sig.display(self), label=label, **style)
            ax.set_ylabel(sig.label)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        axes[0].legend(loc="best")
        return axes


def _existing_file(path) -> tuple[Path, str]:
    try:
        p = Path(os.fspath(path))
    except TypeError:
        raise InputError(f"path = {path!r} is invalid: must be a file path (str or "
                         "os.PathLike)") from None
    where = repr(str(p))
    if not p.exists():
        raise InputError(f"result file not found: {where}")
    if not p.is_file():
        raise InputError(f"result path {where} is not a file (a directory?)")
    return p, where


def _is_number(v) -> bool:
    """A JSON number representable as a float (an integer too large for one is not; NaN and
    inf are numbers here and are reported by the finiteness checks)."""
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        return False
    try:
        float(v)
    except OverflowError:
        return False
    return True


def _short(value, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _from_saved(d, where: str) -> SimulationResult:
    """A SimulationResult from the dict of :meth:`SimulationResult.to_dict` (validated)."""

    def bad(field_name: str, why: str) -> InputError:
        return InputError(f"{where}: {field_name} {why}")

    if not isinstance(d, dict) or not isinstance(d.get("inputs"), dict) or \
            not isinstance(d.get("arrays"), dict):
        raise InputError(f"{where} is not a pinmm result: expected the keys 'inputs' and "
                         "'arrays' (objects) written by SimulationResult.to_json")
    inputs, arrays = d["inputs"], d["arrays"]
    # ------------------------------------------------------------------ arrays
    missing = [k for k in _REQUIRED if k not in arrays]
    if missing:
        raise bad("arrays", f"lack {missing} (required: {list(_REQUIRED)}; files written by "
                            "pinmm before the signal registry lack work and energy)")
    loaded: dict[str, np.ndarray] = {}
    for name in CSV_SIGNALS:
        if name not in arrays:
            continue
        raw = arrays[name]
        if not isinstance(raw, list) or not all(_is_number(x) for x in raw):
            raise bad(f"arrays.{name}", f"= {_short(raw)} is invalid: must be a flat list of "
                                        "numbers")
        a = np.asarray(raw, dtype=float)
        bad_idx = np.flatnonzero(~np.isfinite(a))
        if bad_idx.size:
            i = int(bad_idx[0])
            raise bad(f"arrays.{name}", f"has {bad_idx.size} non-finite value(s) ({name}[{i}] "
                                        f"= {float(a[i])!r}): every sample must be finite")
        loaded[name] = a
    t = loaded["t"]
    N = t.size
    if N < 1:
        raise bad("arrays.t", "is empty: a result needs at least one sample")
    for name, a in loaded.items():
        if a.shape != (N,):
            raise bad(f"arrays.{name}", f"has shape {a.shape}, expected ({N},) like arrays.t")
    if N > 1 and not np.all(np.diff(t) > 0):
        i = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise bad("arrays.t", f"must be strictly increasing [s]: t[{i}] = {t[i]!r}, "
                              f"t[{i + 1}] = {t[i + 1]!r}")
    # ------------------------------------------------------------------ inputs
    for key in ("params", "task"):
        if key not in inputs:
            raise bad("inputs", f"lack {key!r} (required: ['params', 'task'])")
    if not isinstance(inputs["params"], dict):
        raise bad("inputs.params", f"= {_short(inputs['params'])} is invalid: must be an "
                                   "object of Params fields")
    try:
        params = Params(**inputs["params"])
    except (TypeError, ParameterError) as exc:
        raise bad("inputs.params", f"is invalid: {exc}") from None
    task_d = inputs["task"]
    if not isinstance(task_d, dict) or "alpha" not in task_d or "beta" not in task_d:
        raise bad("inputs.task", f"= {_short(task_d)} is invalid: expected a straight line "
                                 "{'alpha', 'beta', 'v_f', 'name'} (results of other task "
                                 "objects cannot be loaded)")
    for key in ("alpha", "beta"):
        v = task_d[key]
        if not _is_number(v) or not math.isfinite(v):
            raise bad(f"inputs.task.{key}", f"= {v!r} is invalid: must be a finite number "
                                            f"({'[m/m]' if key == 'alpha' else '[m]'})")
    v_f = task_d.get("v_f")
    if v_f is not None and (not _is_number(v_f) or not math.isfinite(v_f) or v_f < 0):
        raise bad("inputs.task.v_f", f"= {v_f!r} is invalid: must be null or a finite speed "
                                     ">= 0 m/s")
    name = task_d.get("name", "")
    if not isinstance(name, str):
        raise bad("inputs.task.name", f"= {name!r} is invalid: must be a string")
    task = StraightLine(task_d["alpha"], task_d["beta"], v_f, name)
    elbow = inputs.get("elbow", 1)
    if not _is_number(elbow) or elbow not in (1, -1):
        raise bad("inputs.elbow", f"= {elbow!r} is invalid: must be +1 or -1")
    interaction = inputs.get("interaction", True)
    if not isinstance(interaction, bool):
        raise bad("inputs.interaction", f"= {interaction!r} is invalid: must be true or false")
    method = inputs.get("method", "exact")
    if method not in _METHODS:
        raise bad("inputs.method", f"= {method!r} is invalid: must be one of {list(_METHODS)}")

    def scalar(key, default, rule, unit):
        v = inputs.get(key, default)
        if v is None and rule == "optional":
            return None
        ok = _is_number(v) and math.isfinite(v) and (
            rule in ("finite", "optional") or (rule == "> 0" and v > 0)
            or (rule == ">= 0" and v >= 0))
        if not ok:
            raise bad(f"inputs.{key}", f"= {v!r} is invalid: must be a finite number "
                                       f"{'' if rule in ('finite', 'optional') else rule + ' '}"
                                       f"[{unit}]")
        return float(v)

    dt = scalar("dt", float(np.median(np.diff(t))) if N > 1 else 0.01, "> 0", "s")
    t_end = scalar("t_end", float(t[-1]), ">= 0", "s")
    rtol = scalar("rtol", 1e-9, "> 0", "-")
    atol = scalar("atol", 1e-12, "> 0", "-")
    work_atol = scalar("work_atol", None, "optional", "J")
    impasse_tol = scalar("impasse_tol", None, "optional", "-")
    epsilon = scalar("epsilon", None, "optional", "-")
    y0 = inputs.get("y0", [0.0] * 4)
    if not isinstance(y0, list) or len(y0) != 4 or not all(
            _is_number(x) and math.isfinite(x) for x in y0):
        raise bad("inputs.y0", f"= {_short(y0)} is invalid: must be 4 finite numbers "
                               "(y [m], psi [rad], dy [m/s], dpsi [rad/s])")
    for key in ("status", "message"):
        if key in d and not isinstance(d[key], str):
            raise bad(key, f"= {_short(d[key])} is invalid: must be a string")
    for key in ("lift_off", "stop_time"):
        v = d.get(key)
        if v is not None and (not _is_number(v) or not math.isfinite(v)):
            raise bad(key, f"= {v!r} is invalid: must be null or a time [s]")
    for key in ("nfev", "nonconverged_steps"):
        v = d.get(key, 0) or 0
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            raise bad(key, f"= {v!r} is invalid: must be an integer >= 0")
    wall = d.get("wall_time", 0.0) or 0.0
    if not _is_number(wall) or not math.isfinite(wall) or wall < 0:
        raise bad("wall_time", f"= {wall!r} is invalid: must be a finite time >= 0 s")

    def cols(*names):
        return np.column_stack([loaded[n] for n in names])

    coords = ("x", "y", "psi", "theta1", "theta2")
    return SimulationResult(
        t=t, q=cols(*coords), qd=cols(*("d" + n for n in coords)),
        qdd=cols(*("dd" + n for n in coords)), tau1=loaded["tau1"], tau2=loaded["tau2"],
        traction=loaded["traction"], fx=loaded["fx"], fy=loaded["fy"],
        suspension_forces=cols("F1", "F2"), wheel_loads=cols("N1", "N2"),
        ee=cols("ee_X", "ee_Y"), desired=cols("desired_X", "desired_Y"),
        ee_error=loaded["ee_error"], work=loaded["work"], energy=loaded["energy"],
        params=params, task=task, interaction=interaction, elbow=int(elbow), method=method,
        dt=dt, t_end=t_end, rtol=rtol, atol=atol, y0=np.asarray(y0, dtype=float),
        status=str(d.get("status", "finished")), message=str(d.get("message", "")),
        lift_off=d.get("lift_off"), nfev=d.get("nfev", 0) or 0, wall_time=float(wall),
        deflection=str(inputs.get("deflection", "small_angle")),
        integrator=str(inputs.get("integrator", "")), epsilon=epsilon, work_atol=work_atol,
        servo_margin=loaded.get("servo_margin"), stop_time=d.get("stop_time"),
        impasse_tol=impasse_tol, nonconverged_steps=d.get("nonconverged_steps"),
        forces=tuple(inputs.get("forces", ())), contact=str(d.get("contact", "bilateral")),
        in_contact=(cols("contact1", "contact2") > 0.5 if "contact1" in loaded else None),
        wheel_heights=cols("Z1", "Z2") if "Z1" in loaded else None,
        contact_events=[tuple(e) for e in d.get("contact_events", [])],
        controller=d.get("controller"), controller_dict=d.get("controller_dict"),
        torque_limits=(None if d.get("torque_limits") is None else tuple(d["torque_limits"])),
        tau_commanded=cols("tau1_cmd", "tau2_cmd") if "tau1_cmd" in loaded else None,
        saturated=(cols("saturated1", "saturated2") > 0.5 if "saturated1" in loaded else None),
        ee_error_line=(cols("ee_error_along", "ee_error_across") if "ee_error_along" in loaded
                       else None),
        theta_d=cols("theta1_d", "theta2_d") if "theta1_d" in loaded else None,
        switches=tuple(tuple(sw) for sw in d.get("switches", [])),
        airborne_time=(None if d.get("airborne_time") is None
                       else np.asarray(d["airborne_time"], dtype=float)))


@dataclass
class SweepResult:
    """Steady-state amplitudes against travel speed (the paper's Figs. 13-16; v_f = v).

    Attributes:
        speeds: travel speeds v [m/s], shape (K,).
        amplitudes: dict of arrays (K,), keyed by signal name (units from
            :data:`pinmm.signals.SIGNALS`: "y" [m], "psi", "theta1", "theta2" [rad], "tau1",
            "tau2" [N m], "N1", "N2" [N], "ee_error" [m]), half peak-to-peak in steady state.
        interaction: the setting the sweep was run with.
        method: "time" (simulations) or "linear" (frequency response).
        window: the longest steady-state window [s] of the time method (None for "linear").
        windows: the window of each speed [s] (time method; None for "linear").
        t_settle: settling time before the window [s] (time method; None for "linear").
        status: per speed, "finished" or why that speed has no amplitude.
        params, task, elbow: the inputs.
        phasors: complex steady-state phasors per output (linear method; None otherwise).
        wall_time: [s].
    """

    speeds: np.ndarray
    amplitudes: dict
    interaction: bool
    method: str
    params: Params
    task: object = None
    elbow: int = 1
    window: float | None = None
    status: list | None = None
    wall_time: float = 0.0
    windows: np.ndarray | None = None
    t_settle: float | None = None
    phasors: dict | None = None

    def __post_init__(self) -> None:
        if self.status is None:
            self.status = ["finished"] * len(self.speeds)

    def __repr__(self) -> str:
        return (f"SweepResult(method={self.method!r}, interaction={self.interaction}, "
                f"speeds={self.speeds.size} in [{self.speeds.min():g}, {self.speeds.max():g}] m/s"
                f", outputs={sorted(self.amplitudes)})")

    @staticmethod
    def unit(name: str) -> str:
        """SI unit of the amplitude ``name`` (from the signal registry)."""
        return signal("ee_error" if name.startswith("ee_error") else name).unit

    def to_dict(self) -> dict:
        """JSON-serialisable dict (amplitudes in SI units, ``units`` naming each)."""
        return {"speeds": self.speeds.tolist(), "interaction": self.interaction,
                "method": self.method, "window": self.window, "elbow": self.elbow,
                "windows": None if self.windows is None else np.asarray(self.windows).tolist(),
                "t_settle": self.t_settle,
                "status": list(self.status), "wall_time": self.wall_time,
                "params": self.params.to_dict(), "task": _task_dict(self.task),
                "units": {k: self.unit(k) for k in self.amplitudes},
                "amplitudes": {k: np.asarray(v).tolist() for k, v in self.amplitudes.items()}}

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON.

        path: the file to write (its folder must exist).
        """
        with output_path(path, "JSON file") as path:
            path.write_text(json.dumps(self.to_dict()))
        return path

    def to_csv(self, path) -> Path:
        """Write one row per speed: ``v [m/s]``, each amplitude with its unit, ``status``.

        path: the file to write (its folder must exist).
        """
        names = list(self.amplitudes)
        with output_path(path, "CSV file") as path, path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["v [m/s]"] + [f"{n} [{self.unit(n)}]" for n in names] + ["status"])
            for i, v in enumerate(self.speeds.tolist()):
                w.writerow([repr(v)] + [repr(float(self.amplitudes[n][i])) for n in names]
                           + [self.status[i]])
        return path

    def plot(self, axes=None, quantities=("y", "psi", "theta1", "theta2"), **style):
        """Amplitude of each quantity against speed (one axis each); returns the axes.
        Angles are drawn in degrees.

        Args: axes: matplotlib Axes, one per quantity (default a new figure); quantities:
        amplitude names; style: matplotlib line options.
        """
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(len(quantities), 1, sharex=True,
                                   figsize=(7, 2.2 * len(quantities)), squeeze=False)
            axes = axes[:, 0]
        label = style.pop("label", f"{self.method}, "
                          f"{'with' if self.interaction else 'without'} interaction")
        for ax, name in zip(axes, quantities):
            sig = signal(name)
            a = sig.display_scale * np.asarray(self.amplitudes[name])
            ax.plot(self.speeds, a, label=label, **style)
            ax.set_ylabel(sig.amplitude_label)
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("v [m/s]")
        axes[0].legend(loc="best")
        return axes


#: Signals a time-domain sweep can give (re-exported for the studies).
SWEEP_QUANTITIES = {n: SIGNALS[n].unit for n in SWEEP_SIGNALS}
