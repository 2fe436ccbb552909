"""Result objects: named arrays with their inputs, export to and import from CSV/JSON, plots.

Every result object (:class:`SimulationResult`, :class:`SweepResult`,
:class:`pinmm.linear.RandomResponse`, :class:`pinmm.linear.LinearModel`,
:class:`pinmm.linear.ClosedLoopModel`, :class:`pinmm.studies.liftoff.LiftOffMap`) has the
same verbs, given once by :class:`ResultIO` and driven by the signal registry
(:mod:`pinmm.signals`: every column's name, unit and plot label):

- ``table()``: the named arrays (one column per name, the index first) and ``column_units()``;
- ``to_pandas()``: that table as a pandas DataFrame (``df.attrs["units"]``);
- ``to_json(path)`` / ``from_json(path)``: everything, arrays and inputs (``to_dict`` /
  ``from_dict``; roads, force elements and controllers through their own ``to_dict``);
- ``to_csv(path)`` / ``from_csv(path, **inputs)``: the table, one ``name [unit]`` header row
  (a CSV holds no inputs: pass them);
- ``plot(outputs=None, axes=None)``: the chosen columns against the index, one axis each.

A simulation's optional parts are records (:mod:`pinmm.results.records`: ``contact``,
``controller``, ``servo``, ``paper``), None when the part does not apply; their arrays are
signals like the result's own. :meth:`SimulationResult.to_json` writes format :data:`FORMAT`
(2); files of format 1 (before the records) still load, a newer format is refused naming it.
"""

from __future__ import annotations

import csv
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._checks import output_path
from ..control import check_torque_limits, controller_from_dict, describe_controller
from ..errors import InputError, ParameterError
from ..formulations.servo import IMPASSE_TOL
from ..params import Params
from ..road import road_from_dict
from ..signals import (CSV_SIGNALS, JOINT3_SIGNALS, SIGNALS, SWEEP_SIGNALS, TEXT_QUANTITIES,
                       quantity, signal)
from ..system.forces import force_from_dict
from ..tasks import StraightLine
from .records import (RECORDS, ArmRecord, ContactRecord, ControllerRecord,  # noqa: F401
                      PaperRecord, ServoRecord)

__all__ = ["ResultIO", "SimulationResult", "SweepResult", "make_axes", "check_outputs",
           "ContactRecord", "ControllerRecord", "ServoRecord", "PaperRecord", "ArmRecord",
           "FORMAT",
           "read_csv_columns",
           "read_json", "read_params_task", "task_dict", "inputs_to_dict", "inputs_from_dict"]

_METHODS = ("exact", "paper")
#: The format of :meth:`SimulationResult.to_dict` (``"format"``): 2 since the records
#: (``contact``, ``controller``, ``servo``, ``paper``); 1 before (no ``"format"`` key).
FORMAT = 2
#: Signals every saved result must hold (the optional ones may be absent).
_REQUIRED = tuple(n for n in CSV_SIGNALS if not SIGNALS[n].optional)


def task_dict(task) -> dict | str:
    """The task as saved in a result file: a straight line's alpha [-], beta [m], v_f [m/s] and
    name (:func:`read_params_task` reads it back), or the description of another task."""
    if hasattr(task, "alpha"):
        out = {"alpha": task.alpha, "beta": task.beta, "v_f": task.v_f,
               "name": getattr(task, "name", "")}
        if getattr(task, "tool_angle", None) is not None:  # an arm of 3 joints' phi_d [rad]
            out["tool_angle"] = task.tool_angle
        return out
    return repr(task)


# ------------------------------------------------------------------------- inputs as dicts
def _object_dict(obj):
    """``obj.to_dict()`` if it has one, else its description (a string: it cannot be
    rebuilt)."""
    to_dict = getattr(obj, "to_dict", None)
    if callable(to_dict):
        try:
            return to_dict()
        except InputError:  # e.g. a spring-damper on a user's road
            pass
    return obj if isinstance(obj, str) else repr(obj)


def inputs_to_dict(road=None, forces=(), controller=None) -> dict:
    """The JSON-safe form of a result's input objects: ``road`` (its ``to_dict()``),
    ``forces`` (each element's ``to_dict()``) and ``controller`` (its ``to_dict()``); an object
    without ``to_dict()`` is kept as its description (a string) and cannot be rebuilt.

    road: the road object or None; forces: the user's force elements; controller: the
    controller's ``to_dict()`` (or None).
    """
    return {"road": None if road is None else _object_dict(road),
            "forces": [_object_dict(e) for e in forces],
            "controller": None if controller is None else _object_dict(controller)}


def inputs_from_dict(d: dict, where: str) -> dict:
    """The input objects of :func:`inputs_to_dict`'s output ``d``: road, forces (tuple),
    controller (a built-in of :mod:`pinmm.control`, or None); descriptions (strings) come back
    as they are, an old file's ``repr`` of a road as None.

    d: the dict; where: the file or field named in error messages.
    """
    def rebuild(value, build, what):
        if not isinstance(value, dict):
            return value
        try:
            return build(value)
        except (InputError, ParameterError) as exc:
            raise InputError(f"{where}: {what} is invalid: {exc}") from None

    road = d.get("road")
    road = rebuild(road, road_from_dict, "road") if isinstance(road, dict) else None
    forces = d.get("forces") or []
    if not isinstance(forces, list):
        raise InputError(f"{where}: forces = {_short(forces)} is invalid: must be a list")
    forces = tuple(rebuild(e, force_from_dict, f"forces[{i}]") for i, e in enumerate(forces))
    ctrl = rebuild(d.get("controller"), controller_from_dict, "controller")
    return {"road": road, "forces": forces, "controller": ctrl}


# ------------------------------------------------------------------------- shared verbs
def make_axes(axes, n: int):
    """``n`` matplotlib Axes: new ones (a figure of n rows) or the given ones (one per
    output; InputError otherwise).

    axes: None or n matplotlib Axes; n: how many are needed.
    """
    if axes is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(n, 1, sharex=True, figsize=(7, 2.2 * n + 0.8), squeeze=False)
        return ax[:, 0]
    arr = np.atleast_1d(np.asarray(axes, dtype=object)).ravel()
    if arr.size != n or not all(hasattr(a, "plot") for a in arr):
        raise InputError(f"axes must be {n} matplotlib Axes (one per output), got "
                         f"{_short(axes)}")
    return arr


def read_json(path) -> tuple[dict, str]:
    """(the JSON object in the file ``path``, the quoted path for messages); InputError when
    the file is missing, not a file or not JSON."""
    p, where = _existing_file(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read the result file {where} as JSON: {exc}") from None
    return d, where


def read_csv_columns(path) -> tuple[dict, str]:
    """(columns, the quoted path) of a CSV written by :meth:`ResultIO.to_csv`: name -> list of
    floats (text for the quantities of :data:`pinmm.signals.TEXT_QUANTITIES`); the header
    cells are ``name [unit]``.

    path: the CSV file.

    Raises:
        InputError: the file is missing or empty, a row has the wrong number of cells, or a
            value is not a number (the message names the column and the row).
    """
    p, where = _existing_file(path)
    try:
        with p.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the CSV file {where}: {exc}") from None
    if not rows:
        raise InputError(f"{where} is empty: expected a header row of 'name [unit]' cells")
    names = [cell.split(" [", 1)[0].strip() for cell in rows[0]]
    cols: dict[str, list] = {n: [] for n in names}
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(names):
            raise InputError(f"{where}: row {i} has {len(row)} cells, the header "
                             f"{len(names)}")
        for n, cell in zip(names, row):
            if n in TEXT_QUANTITIES:
                cols[n].append(cell)
                continue
            try:
                cols[n].append(float(cell))
            except ValueError:
                raise InputError(f"{where}: column {n!r}, row {i}: {cell!r} is not a "
                                 "number") from None
    return cols, where


def check_outputs(outputs, valid) -> tuple:
    """``outputs`` (a name or names) as a tuple, each one of ``valid``; InputError listing the
    valid names otherwise.

    outputs: the names asked for; valid: the names there are.
    """
    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)
    unknown = [o for o in outputs if o not in valid]
    if unknown or not outputs:
        raise InputError(f"unknown outputs {unknown or list(outputs)}; valid: {list(valid)}")
    return outputs


class ResultIO:
    """The verbs every result object shares (see the module docstring), from the signal
    registry: a subclass gives :meth:`table`, ``to_dict`` / ``from_dict`` and
    ``_from_columns``, and sets ``kind``, ``index`` and ``plot_outputs``."""

    #: The ``"kind"`` of ``to_dict()``.
    kind = "result"
    #: The index column of :meth:`table` (the x-axis of :meth:`plot`).
    index = "t"
    #: The default outputs of :meth:`plot`.
    plot_outputs: tuple = ()
    #: Words put before each plotted quantity's symbol (e.g. "amplitude of ").
    plot_prefix = ""
    #: Outputs drawn on a logarithmic axis.
    plot_log: tuple = ()

    def table(self) -> dict:  # pragma: no cover - abstract
        """The named arrays: name -> (K,) array (SI units of :meth:`column_units`), index first."""
        raise NotImplementedError

    def column_units(self) -> dict:
        """name -> SI unit of each column of :meth:`table` (from :mod:`pinmm.signals`)."""
        return {n: quantity(n).unit for n in self.table()}

    def to_pandas(self):
        """The :meth:`table` as a pandas DataFrame, one column per name (SI units; the units in
        ``df.attrs["units"]``)."""
        import pandas as pd

        df = pd.DataFrame({k: np.asarray(v) if k not in TEXT_QUANTITIES else list(v)
                           for k, v in self.table().items()})
        df.attrs["units"] = self.column_units()
        return df

    def to_csv(self, path) -> Path:
        """Write :meth:`table` as CSV, one column per name; the header gives each column's unit,
        e.g. ``psi [rad]`` (numbers by repr, so they read back exactly).

        path: the file to write (its folder must exist).
        """
        cols, units = self.table(), self.column_units()
        text = [n in TEXT_QUANTITIES for n in cols]
        with output_path(path, "CSV file") as path, path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([f"{n} [{units[n]}]" if units[n] else n for n in cols])
            for row in zip(*cols.values()):
                w.writerow([str(v) if is_text else repr(float(v))
                            for v, is_text in zip(row, text)])
        return path

    def to_dict(self) -> dict:  # pragma: no cover - abstract
        """A JSON-serialisable dict of the inputs and arrays."""
        raise NotImplementedError

    def to_json(self, path) -> Path:
        """Write ``to_dict()`` as JSON; ``from_json`` reads it back.

        path: the file to write (its folder must exist).
        """
        with output_path(path, "JSON file") as path:
            path.write_text(json.dumps(self.to_dict()))
        return path

    @classmethod
    def from_dict(cls, d, where: str = "the dict"):  # pragma: no cover - abstract
        """The result that ``to_dict()`` gave ``d`` (``where`` names it in errors)."""
        raise NotImplementedError

    @classmethod
    def from_json(cls, path):
        """Read a result written by ``to_json``, validating its fields.

        path: the JSON file.

        Raises:
            InputError: the file is missing or not a file, is not JSON, or a field is missing
                or invalid (the message names the path and the field).
        """
        d, where = read_json(path)
        return cls.from_dict(d, where)

    @classmethod
    def from_csv(cls, path, **inputs):
        """Read the table written by ``to_csv``; a CSV holds no inputs: pass them as keywords
        (see the class's ``_from_columns``; the defaults are Table I and Example 1).

        path: the CSV file; inputs: the result's inputs (params, task, ...).
        """
        cols, where = read_csv_columns(path)
        return cls._from_columns(cols, where, **inputs)

    def plot(self, outputs=None, axes=None, **style):
        """Plot the chosen columns of :meth:`table` against its index, one axis each, in the
        registry's display units (angles in degrees); returns the axes. Drawing needs no
        display (Agg); nothing is shown.

        Args:
            outputs: names of :meth:`table`'s columns (default ``plot_outputs``).
            axes: matplotlib Axes, one per output (default a new figure).
            style: matplotlib line options (``label=`` sets the legend).
        """
        outputs, axes = self._plot_series(outputs, axes, 0, style)
        return axes

    @classmethod
    def _check_kind(cls, d, where: str) -> dict:
        """``d`` if it is a dict of this class's ``kind``; else InputError (private)."""
        if not isinstance(d, dict) or d.get("kind") != cls.kind:
            raise InputError(f"{where} is not a pinmm {cls.__name__} (a dict of kind "
                             f"{cls.kind!r} written by {cls.__name__}.to_json)")
        return d

    def _default_label(self) -> str:
        return ""

    def _plot_series(self, outputs, axes, extra: int, style: dict):
        """Draw ``outputs`` on the first axes of ``len(outputs) + extra`` (private)."""
        if "quantities" in style:
            warnings.warn("plot(quantities=...) is now plot(outputs=...)", DeprecationWarning,
                          stacklevel=3)
            outputs = style.pop("quantities")
        cols = self.table()
        outputs = check_outputs(self.plot_outputs if outputs is None else outputs,
                                [k for k in cols if k != self.index])
        axes = make_axes(axes, len(outputs) + extra)
        label = style.pop("label", self._default_label())
        x = np.asarray(cols[self.index], dtype=float)
        for ax, name in zip(axes, outputs):
            sig = quantity(name)
            y = sig.display_scale * np.asarray(cols[name], dtype=float)
            draw = ax.semilogy if name in self.plot_log else ax.plot
            if name in self.plot_log:
                ok = np.isfinite(y)
                x_, y = x[ok], y[ok]
            else:
                x_ = x
            draw(x_, y, label=label or None, **style)
            ax.set_ylabel(f"{self.plot_prefix}{sig.symbol} [{sig.display_unit}]")
            ax.grid(True, which="both" if name in self.plot_log else "major", alpha=0.3)
        axes[len(outputs) - 1].set_xlabel(quantity(self.index).label)
        if label:
            axes[0].legend(loc="best")
        return outputs, axes


@dataclass
class SimulationResult(ResultIO):
    """A simulated run, sampled every ``dt``.

    Arrays (N samples): ``t`` [s]; ``q``, ``qd``, ``qdd`` (N, 5) in the minimal coordinates
    [x, y, psi, theta1, theta2] [m, rad and their rates]; ``tau1``, ``tau2`` actuator torques
    [N m]; ``traction`` rear-axle traction f [N]; ``fx``, ``fy`` the force of the base on link 1
    at {0} in {0} [N] (the interaction torque equals ``tau1``); ``suspension_forces`` (N, 2)
    F1, F2 [N]; ``wheel_loads`` (N, 2) N1, N2 [N] including the preload; ``ee`` (N, 2) end
    effector in {S} [m]; ``desired`` (N, 2) [m]; ``ee_error`` |ee - desired| [m]; ``work``
    (N,) work of the external forces + traction + actuators since t = 0 [J]; ``energy`` (N,)
    kinetic + link gravity energy [J]. Every array is also a signal of
    :data:`pinmm.signals.SIGNALS` (``result.signal("N1")``), and so is every array of the
    sub-records below (``result.signal("contact1")``, ``result.signal("tau1_cmd")``); the
    signal ``load_margin`` 2 min(N1, N2) / (N1 + N2) [-] and :meth:`min_load_margin` too.

    The work-energy balance energy - energy[0] = work holds (to the integration tolerance)
    only with interaction. Without interaction the vehicle moves as it would alone: the arm's
    reaction on it is not applied, so the work and energy are not those of one mechanical
    system and they differ by construction (Examples 1 and 2 over 10 s: by 0.49 and 0.93 of
    the energy change's range, 3.6 and 73 times the work's range, against below 1e-8 of the
    work's range with interaction; the same holds under a controller without interaction).

    The optional parts of a run are sub-records (:mod:`pinmm.results.records`), None when the
    part does not apply and every field filled when it does:

    - ``contact``: a :class:`~pinmm.results.records.ContactRecord` under unilateral contact
      (MODEL.md, "Wheel contact"; the default of the exact method): ``in_contact`` (N, 2)
      bool, ``wheel_heights`` (N, 2) Z [m] in {S} (the road height in contact), ``events``
      [(t [s], "rear" | "front", "lift-off" | "touchdown")], ``airborne_time`` (2,) [s] per
      wheel. None under bilateral contact (the paper's method; :attr:`contact_model`).
    - ``controller``: a :class:`~pinmm.results.records.ControllerRecord` under a controller
      (``simulate(..., controller=...)``): ``description``, ``spec`` (its ``to_dict()``;
      ``pinmm.control.controller_from_dict`` rebuilds a built-in), ``torque_limits``
      [N m] (inf: none), ``tau_commanded`` (N, 2) before the limits [N m], ``saturated``
      (N, 2) bool, ``ee_error_line`` (N, 2) the end-effector error along and across the line
      (across = +90 deg from the direction of travel) [m], ``theta_d`` (N, 2) the desired
      joint angles [rad], ``switches`` [(t [s], joint (1 or 2), "saturated" | "released")] of
      located limit switches; and :meth:`tracking_error` gives the along/across RMS. None under
      the servo constraint.
    - ``servo``: a :class:`~pinmm.results.records.ServoRecord` under the servo constraint
      with interaction: ``margin`` (N,) det S / det S(0) of the servo-constrained system [-]
      (signal ``servo_margin``; the run stops with status "impasse" where it falls to
      ``impasse_tol``). None under a controller and without interaction.
    - ``paper``: a :class:`~pinmm.results.records.PaperRecord` for ``method="paper"``:
      ``epsilon`` [-], ``nonconverged_steps`` (steps whose iteration hit the cap).
    - ``arm``: an :class:`~pinmm.results.records.ArmRecord` for a URDF arm of 3 joints
      (MODEL.md, "Real arms from a URDF"; ``q``, ``qd``, ``qdd`` then have 6 columns,
      theta3 the last): ``joints`` (the URDF's names), ``tool_angle_d`` [rad], ``tau3`` (N,)
      [N m], ``tool_angle`` (N,) and ``tool_angle_error`` (N,) [rad]; the controller
      record's arrays then have 3 columns. None for the paper's arm and a 2-joint arm.

    Scalars: ``lift_off`` (first time [s] a wheel load is <= 0: the first located lift-off
    under unilateral contact; None when no wheel lost its load), ``status`` ("finished",
    "impasse", "left workspace", ...), ``message``, ``stop_time`` (the located time [s] of a
    stopping event; None when none stopped the run), ``nfev`` (RHS evaluations),
    ``wall_time`` [s], and the inputs (``params``, ``task``, ``interaction``, ``elbow``,
    ``method``, ``dt``, ``rtol``, ``atol``, ``work_atol`` [J], ``impasse_tol`` [-], ``y0``,
    ``t_end``, ``road`` (the profile object), ``deflection``, ``integrator`` (exact method;
    "" for the paper's), ``forces`` (the user's force elements; a description string for one
    read from a file that could not be rebuilt)); :attr:`inputs` gathers them. The verbs of
    :class:`ResultIO`: ``table()`` (the signals), ``to_pandas()``, ``to_json`` /
    ``from_json`` (the road, the force elements, a built-in controller and every record come
    back equal; format :data:`FORMAT`, files of format 1 (pinmm before the records) still
    load), ``to_csv`` / ``from_csv``, ``plot``.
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
    work_atol: float | None = None
    stop_time: float | None = None
    impasse_tol: float = IMPASSE_TOL
    forces: tuple = ()
    contact: ContactRecord | None = None
    controller: ControllerRecord | None = None
    servo: ServoRecord | None = None
    paper: PaperRecord | None = None
    arm: ArmRecord | None = None

    def __post_init__(self) -> None:
        if self.work_atol is None:  # not given: the tolerance of the state
            self.work_atol = self.atol
        for name, cls in RECORDS.items():
            value = getattr(self, name)
            if value is not None and not isinstance(value, cls):
                raise InputError(f"{name} = {_short(value)} is invalid: must be a "
                                 f"pinmm.results.{cls.__name__} or None (the run's "
                                 f"{name} part, None when it does not apply)")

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

    @property
    def contact_model(self) -> str:
        """"unilateral" (the run has a :attr:`contact` record) or "bilateral"."""
        return "bilateral" if self.contact is None else "unilateral"

    def tracking_error(self, window: float | None = None) -> dict:
        """RMS and maximum of the end-effector error [m] over the last ``window`` seconds
        (default: the last 4 s, or the whole run if shorter): keys "rms", "max" (of the norm),
        and under a controller "rms_along", "rms_across" (of the components along and across
        the line).

        window: the length [s] of the window, in (0, the record's length].
        """
        t = self.t
        window = min(4.0, float(t[-1] - t[0])) if window is None else float(window)
        if not 0.0 < window <= float(t[-1] - t[0]) + 1e-12:
            raise InputError(f"window = {window} s is invalid: must lie in (0, "
                             f"{float(t[-1] - t[0]):g}] s (the length of the record)")
        sel = t >= t[-1] - window - 1e-12
        e = self.ee_error[sel]
        out = {"window": window, "rms": float(np.sqrt(np.mean(e * e))), "max": float(np.max(e))}
        if self.controller is not None:
            el = self.controller.ee_error_line[sel]
            out["rms_along"] = float(np.sqrt(np.mean(el[:, 0] ** 2)))
            out["rms_across"] = float(np.sqrt(np.mean(el[:, 1] ** 2)))
        return out

    def min_load_margin(self) -> tuple[float, float]:
        """(smallest wheel-load margin 2 min(N1, N2) / (N1 + N2) [-], its time [s])."""
        m = self.signal("load_margin")
        i = int(np.argmin(m))
        return float(m[i]), float(self.t[i])

    def signal(self, name: str) -> np.ndarray:
        """The samples (N,) of the registry signal ``name`` in its SI unit, also of a signal
        held by a sub-record (e.g. "contact1" of ``contact``, "tau1_cmd" of ``controller``;
        InputError naming the record when the result has none).

        name: a key of :data:`pinmm.signals.SIGNALS`.
        """
        sig = signal(name)
        v = sig.values(self)
        if v is None:
            raise sig.absent(self)
        return v

    def __repr__(self) -> str:
        return (f"SimulationResult(method={self.method!r}, interaction={self.interaction}, "
                f"elbow={self.elbow:+d}, samples={self.t.size}, t=[0, {self.t[-1]:.4g}] s, "
                f"status={self.status!r}, max ee_error={np.max(self.ee_error):.3g} m)")

    # export ------------------------------------------------------------------------------
    kind = "simulation"
    index = "t"
    plot_outputs = ("y", "psi", "theta1", "theta2")

    def table(self) -> dict[str, np.ndarray]:
        """The sampled arrays, one per signal of the registry this run has (``t`` first), in
        the registry's SI units; the columns of :meth:`to_csv`."""
        cols = {}
        for name in CSV_SIGNALS:
            v = SIGNALS[name].values(self)
            if v is not None:
                cols[name] = v
        return cols

    @property
    def inputs(self) -> dict:
        """The run's inputs as they went in: ``params``, ``task``, ``road`` (the profile
        object), ``forces`` (the user's force elements), ``controller`` (the built-in
        controller rebuilt from its record's ``spec``, else its description, or None),
        ``torque_limits`` [N m] (or None), ``contact`` ("unilateral" or "bilateral"),
        ``epsilon`` (the paper's method; None otherwise), and the options (``interaction``,
        ``elbow``, ``method``, ``deflection``, ``integrator``, ``dt``, ``t_end`` [s],
        ``rtol``, ``atol``, ``work_atol`` [J], ``impasse_tol``, ``y0``)."""
        c = self.controller
        ctrl = None if c is None else (controller_from_dict(c.spec) if c.spec
                                       else c.description)
        return {"params": self.params, "task": self.task, "road": self.road,
                "forces": tuple(self.forces), "controller": ctrl,
                "torque_limits": (None if c is None or not c.limited
                                  else tuple(c.torque_limits)),
                "interaction": self.interaction, "elbow": self.elbow, "method": self.method,
                "contact": self.contact_model, "deflection": self.deflection,
                "integrator": self.integrator, "dt": self.dt, "t_end": self.t_end,
                "rtol": self.rtol, "atol": self.atol, "work_atol": self.work_atol,
                "epsilon": None if self.paper is None else self.paper.epsilon,
                "impasse_tol": self.impasse_tol, "y0": tuple(float(v) for v in self.y0)}

    def to_dict(self) -> dict:
        """A JSON-serialisable dict (format :data:`FORMAT`): the inputs (the road and the
        user's force elements by their ``to_dict()``), status, each record's ``to_dict()``
        (null for an absent one; the controller's ``spec`` is its ``to_dict()``) and the
        arrays (lists, the records' too)."""
        cols = self.table()
        objs = inputs_to_dict(self.road, self.forces)
        return {
            "kind": self.kind, "format": FORMAT,
            "inputs": {"params": self.params.to_dict(), "task": task_dict(self.task),
                       "interaction": self.interaction, "elbow": self.elbow,
                       "method": self.method, "dt": self.dt, "t_end": self.t_end,
                       "rtol": self.rtol, "atol": self.atol, "work_atol": self.work_atol,
                       "impasse_tol": self.impasse_tol, "y0": list(map(float, self.y0)),
                       "road": objs["road"], "deflection": self.deflection,
                       "integrator": self.integrator, "forces": objs["forces"]},
            "status": self.status, "message": self.message, "lift_off": self.lift_off,
            "stop_time": self.stop_time, "nfev": self.nfev, "wall_time": self.wall_time,
            **{name: None if getattr(self, name) is None else getattr(self, name).to_dict()
               for name in RECORDS},
            "units": {name: SIGNALS[name].unit for name in cols},
            "arrays": {k: np.asarray(v).tolist() for k, v in cols.items()},
        }

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "SimulationResult":
        """The result that :meth:`to_dict` gave ``d``, every field validated (the road, force
        elements, built-in controller and records rebuilt from their dicts). A dict of format
        1 (pinmm before the records: ``contact`` the model's name, ``contact_events``,
        ``controller_dict``, ``torque_limits``, ``nonconverged_steps`` at the top) is read
        too; a newer format is refused naming it.

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (the message names ``where`` and the
                field, e.g. ``arrays.psi``, ``inputs.elbow`` or ``contact.events[0]``, with the
                value and the rule), or the format is newer than :data:`FORMAT`.
        """
        return _from_saved(d, where)

    @classmethod
    def from_csv(cls, path, *, params: Params | None = None, task=None,
                 interaction: bool = True, elbow: int = 1, method: str = "exact",
                 road=None, controller=None, torque_limits=None,
                 impasse_tol: float = IMPASSE_TOL) -> "SimulationResult":
        """Read the arrays written by :meth:`to_csv` (a CSV holds no inputs: pass them; the
        defaults are Table I, Example 1, with interaction, elbow +1, the exact method).

        The records come from the columns: ``contact`` when the CSV has the contact columns
        (``contact1``, ..., ``Z2``; its events are the samples where a wheel's state changes,
        so located to the sampling interval), ``controller`` with the controller's columns
        (its switches likewise from the samples), ``servo`` with ``servo_margin``; no
        ``paper`` record (the scheme's iteration counts are not in the table). ``lift_off``,
        ``stop_time``, ``status`` and ``message`` are not in a CSV either.

        Raises:
            InputError: the file is missing, a column is missing, a value is not a finite
                number, ``t`` is not increasing (the message names the column and row), or a
                controller is given for a CSV without the controller's columns.

        path: the CSV file; params: the Params of the run (Table I by default); task: its task
        (Example 1 by default); interaction, elbow, method: the run's options; road: its road
        object (kept as given); controller: the controller of a run under one (its
        description and ``to_dict()`` go in the record); torque_limits: that run's
        (tau1_max, tau2_max) [N m] or None; impasse_tol: the run's impasse threshold [-].
        """
        from ..tasks import example_task
        arrays, where = read_csv_columns(path)
        params = params if params is not None else Params()
        task = task if task is not None else example_task(1)
        has = {name: any(n in arrays for names in rec.columns().values() for n in names)
               for name, rec in RECORDS.items()}
        if not has["controller"] and (controller is not None or torque_limits is not None):
            raise InputError(f"{where} has no controller columns (tau1_cmd, ...): controller "
                             "and torque_limits are for the CSV of a run under a controller")
        limits = check_torque_limits(torque_limits)
        ctrl = None
        if has["controller"]:
            spec = _object_dict(controller) if controller is not None else {}
            ctrl = {"description": (describe_controller(controller) if controller is not None
                                    else f"unknown (read from {where}: pass controller=)"),
                    "spec": spec if isinstance(spec, dict) else {},
                    "torque_limits": None if limits is None else limits.tolist()}
        d = {"format": FORMAT,
             "inputs": {"params": params.to_dict(),
                        "task": task_dict(task.resolved(params) if isinstance(task, StraightLine)
                                          else task),
                        "interaction": interaction, "elbow": elbow, "method": method,
                        "impasse_tol": impasse_tol},
             "arrays": arrays, "contact": {} if has["contact"] else None,
             "controller": ctrl, "servo": {} if has["servo"] else None, "paper": None}
        r = _from_saved(d, where, sampled=True)
        r.road = road
        return r

    def _default_label(self) -> str:
        return "with interaction" if self.interaction else "without"

    def plot(self, outputs=None, axes=None, **style):
        """Plot the chosen signals against time (one axis each); returns the axes.

        Angles are drawn in degrees, lengths in metres (the registry's display units).

        Args:
            outputs: signal names of :data:`pinmm.signals.SIGNALS` (default y, psi, theta1,
                theta2).
            axes: matplotlib Axes, one per output (default a new figure).
            style: matplotlib line options (``label=`` sets the legend).
        """
        return super().plot(outputs, axes, **style)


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


def _upgrade_v1(d: dict, where: str) -> dict:
    """The format-2 dict of a format-1 one (pinmm before the records: the contact model's name,
    ``contact_events``, ``airborne_time``, the controller's description, ``controller_dict``,
    ``torque_limits``, ``switches`` and ``nonconverged_steps`` at the top level, ``epsilon``
    among the inputs; a bilateral run's contact columns are dropped) (private)."""
    inputs = dict(d["inputs"])
    epsilon = inputs.pop("epsilon", None)
    model = d.get("contact", "bilateral")
    if model not in ("unilateral", "bilateral"):
        raise InputError(f"{where}: contact = {_short(model)} is invalid: must be "
                         "'unilateral' or 'bilateral'")
    new = {k: v for k, v in d.items() if k in ("kind", "status", "message", "lift_off",
                                               "stop_time", "nfev", "wall_time", "arrays")}
    ctrl = d.get("controller")
    new.update({
        "format": FORMAT, "inputs": inputs,
        "contact": ({"events": d.get("contact_events") or [],
                     "airborne_time": d.get("airborne_time")} if model == "unilateral"
                    else None),
        "controller": None if ctrl is None else {
            "description": ctrl, "spec": d.get("controller_dict") or {},
            "torque_limits": d.get("torque_limits"), "switches": d.get("switches") or []},
        "servo": {} if "servo_margin" in d["arrays"] else None,
        "paper": ({"epsilon": epsilon, "nonconverged_steps": d.get("nonconverged_steps") or 0}
                  if inputs.get("method") == "paper" else None)})
    return new


def _from_saved(d, where: str, sampled: bool = False) -> SimulationResult:
    """A SimulationResult from the dict of :meth:`SimulationResult.to_dict` (validated; a
    format-1 dict upgraded first). ``sampled``: the dict of a CSV's columns, whose contact
    events and limit switches come from the samples (private)."""

    def bad(field_name: str, why: str) -> InputError:
        return InputError(f"{where}: {field_name} {why}")

    if not isinstance(d, dict) or not isinstance(d.get("inputs"), dict) or \
            not isinstance(d.get("arrays"), dict):
        raise InputError(f"{where} is not a pinmm result: expected the keys 'inputs' and "
                         "'arrays' (objects) written by SimulationResult.to_json")
    fmt = d.get("format", 1)
    if not isinstance(fmt, int) or isinstance(fmt, bool) or fmt < 1:
        raise bad("format", f"= {_short(fmt)} is invalid: must be an integer >= 1 (this "
                            f"pinmm reads formats 1 to {FORMAT})")
    if fmt > FORMAT:
        raise InputError(f"{where} has the result format {fmt}, newer than this pinmm reads "
                         f"(formats 1 to {FORMAT}): read it with the pinmm that wrote it")
    if fmt == 1:
        where = f"{where} (format 1)"
        d = _upgrade_v1(d, where)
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
    phi = task_d.get("tool_angle")
    if phi is not None and (not _is_number(phi) or not math.isfinite(phi)):
        raise bad("inputs.task.tool_angle", f"= {phi!r} is invalid: must be null or a finite "
                                            "angle [rad]")
    task = StraightLine(task_d["alpha"], task_d["beta"], v_f, name, phi)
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
        v = inputs.get(key)
        if v is None:  # absent, or null: the default
            if rule == "optional":
                return None
            v = default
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
    impasse_tol = scalar("impasse_tol", IMPASSE_TOL, "> 0", "-")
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
    nfev = d.get("nfev", 0) or 0
    if not isinstance(nfev, int) or isinstance(nfev, bool) or nfev < 0:
        raise bad("nfev", f"= {nfev!r} is invalid: must be an integer >= 0")
    wall = d.get("wall_time", 0.0) or 0.0
    if not _is_number(wall) or not math.isfinite(wall) or wall < 0:
        raise bad("wall_time", f"= {wall!r} is invalid: must be a finite time >= 0 s")

    def cols(*names):
        return np.column_stack([loaded[n] for n in names])

    objs = inputs_from_dict({"road": inputs.get("road"), "forces": inputs.get("forces")}, where)
    stop_time = d.get("stop_time")
    end = float(t[-1]) if stop_time is None else max(float(t[-1]), float(stop_time))
    records = {}
    for name, rec in RECORDS.items():
        saved = d.get(name)
        if saved is None:
            records[name] = None  # a format-1 bilateral run's contact columns are ignored
            continue
        fields_ = {f: tuple(n for n in names if n in loaded or n not in JOINT3_SIGNALS)
                   for f, names in rec.columns().items()}  # a third joint's columns if saved
        missing = [n for names in fields_.values() for n in names if n not in loaded]
        if missing:
            raise bad("arrays", f"lack {missing} (the signals of the {name} record)")
        parts = {f: loaded[names[0]] if SIGNALS[names[0]].part[2] is None else cols(*names)
                 for f, names in fields_.items()}
        if name == "contact":
            records[name] = (ContactRecord.from_samples(t, parts["in_contact"] != 0.0,
                                                        parts["wheel_heights"]) if sampled
                             else ContactRecord.from_dict(saved, parts, where, end))
            continue
        if name == "controller" and sampled:
            saved = {**saved, "switches": [list(sw) for sw in ControllerRecord.
                                           switches_from_samples(t, parts["saturated"] != 0.0)]}
        records[name] = rec.from_dict(saved, parts, where)
    if records["controller"] is not None and records["controller"].spec:
        inputs_from_dict({"controller": records["controller"].spec}, where)  # a built-in

    coords = ("x", "y", "psi", "theta1", "theta2") + (("theta3",) if "theta3" in loaded else ())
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
        lift_off=d.get("lift_off"), nfev=nfev, wall_time=float(wall),
        deflection=str(inputs.get("deflection", "small_angle")),
        integrator=str(inputs.get("integrator", "")), work_atol=work_atol,
        stop_time=stop_time, impasse_tol=impasse_tol, forces=objs["forces"],
        road=objs["road"], **records)


def _float_list(d: dict, key: str, where: str, n: int | None = None) -> np.ndarray:
    """d[key] as a float array of finite numbers (length n if given); InputError naming the
    field otherwise (private)."""
    raw = d.get(key)
    try:
        a = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 1 or (n is not None and a.size != n):
        raise InputError(f"{where}: {key} = {_short(raw)} is invalid: must be a list of "
                         f"{'' if n is None else f'{n} '}numbers")
    return a


def read_params_task(d: dict, where: str):
    """(Params, StraightLine or None) of a saved result's ``d["params"]`` (a dict of Params
    fields) and ``d["task"]`` (a straight line's dict, or None); InputError naming ``where``
    and the field otherwise.

    d: the saved result's dict; where: the file or field named in error messages.
    """
    try:
        params = Params(**d["params"])
    except (KeyError, TypeError, ParameterError) as exc:
        raise InputError(f"{where}: params is invalid or missing: {exc}") from None
    task = d.get("task")
    if isinstance(task, dict):
        try:
            task = StraightLine(task["alpha"], task["beta"], task.get("v_f"),
                                task.get("name", ""))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{where}: task = {_short(task)} is invalid: {exc}") from None
    elif task is not None:
        raise InputError(f"{where}: task = {_short(task)} is invalid: expected a straight "
                         "line {'alpha', 'beta', 'v_f', 'name'} (other tasks cannot be loaded)")
    return params, task


def _complex_dict(d: dict) -> dict:
    return {k: {"re": np.real(v).tolist(), "im": np.imag(v).tolist()} for k, v in d.items()}


def _complex_from(d: dict, where: str) -> dict:
    try:
        return {k: np.asarray(v["re"], dtype=float) + 1j * np.asarray(v["im"], dtype=float)
                for k, v in d.items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{where}: phasors are invalid: {exc}") from None


@dataclass
class SweepResult(ResultIO):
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

    The table (:meth:`table`, :meth:`to_csv`, :meth:`to_pandas`): ``v`` [m/s], one column per
    amplitude, ``status``.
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

    kind = "sweep"
    index = "v"
    plot_outputs = ("y", "psi", "theta1", "theta2")
    plot_prefix = "amplitude of "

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

    def table(self) -> dict:
        """``v`` [m/s], the amplitudes (SI units of the registry), ``status``."""
        return {"v": np.asarray(self.speeds, dtype=float),
                **{k: np.asarray(v, dtype=float) for k, v in self.amplitudes.items()},
                "status": list(self.status)}

    def column_units(self) -> dict:
        """name -> SI unit of each column of :meth:`table`."""
        return {"v": "m/s", **{k: self.unit(k) for k in self.amplitudes}, "status": ""}

    def to_dict(self) -> dict:
        """JSON-serialisable dict (amplitudes in SI units, ``units`` naming each; phasors of the
        linear method as real and imaginary parts)."""
        return {"kind": self.kind, "speeds": self.speeds.tolist(),
                "interaction": self.interaction,
                "method": self.method, "window": self.window, "elbow": self.elbow,
                "windows": None if self.windows is None else np.asarray(self.windows).tolist(),
                "t_settle": self.t_settle,
                "status": list(self.status), "wall_time": self.wall_time,
                "params": self.params.to_dict(), "task": task_dict(self.task),
                "units": {k: self.unit(k) for k in self.amplitudes},
                "amplitudes": {k: np.asarray(v).tolist() for k, v in self.amplitudes.items()},
                "phasors": None if self.phasors is None else _complex_dict(self.phasors)}

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "SweepResult":
        """The sweep that :meth:`to_dict` gave ``d``.

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (named in the message).
        """
        if not isinstance(d, dict) or not isinstance(d.get("amplitudes"), dict):
            raise InputError(f"{where} is not a pinmm sweep: expected the keys 'speeds' and "
                             "'amplitudes' written by SweepResult.to_json")
        sp = _float_list(d, "speeds", where)
        amps = {k: _float_list(d["amplitudes"], k, f"{where}: amplitudes", sp.size)
                for k in d["amplitudes"]}
        params, task = read_params_task(d, where)
        status = d.get("status")
        if status is not None and (not isinstance(status, list) or len(status) != sp.size):
            raise InputError(f"{where}: status = {_short(status)} is invalid: must be a list "
                             f"of {sp.size} strings")
        return cls(speeds=sp, amplitudes=amps, interaction=bool(d.get("interaction", True)),
                   method=str(d.get("method", "linear")), params=params, task=task,
                   elbow=int(d.get("elbow", 1)), window=d.get("window"), status=status,
                   wall_time=float(d.get("wall_time", 0.0)),
                   windows=(None if d.get("windows") is None
                            else _float_list(d, "windows", where, sp.size)),
                   t_settle=d.get("t_settle"),
                   phasors=(None if d.get("phasors") is None
                            else _complex_from(d["phasors"], where)))

    @classmethod
    def _from_columns(cls, cols: dict, where: str, *, params: Params | None = None,
                      task=None, interaction: bool = True, method: str = "linear",
                      elbow: int = 1) -> "SweepResult":
        """The sweep of the CSV columns ``cols`` (``v``, amplitudes, ``status``), the inputs
        given (Table I, no task, with interaction, linear method, elbow +1 by default)."""
        if "v" not in cols:
            raise InputError(f"{where}: lacks the column 'v' (the travel speeds [m/s])")
        return cls(speeds=np.asarray(cols["v"], dtype=float),
                   amplitudes={k: np.asarray(v, dtype=float) for k, v in cols.items()
                               if k not in ("v", "status")},
                   interaction=bool(interaction), method=method,
                   params=Params() if params is None else params, task=task, elbow=elbow,
                   status=cols.get("status"))

    def _default_label(self) -> str:
        return f"{self.method}, {'with' if self.interaction else 'without'} interaction"

    def plot(self, outputs=None, axes=None, **style):
        """Amplitude of each output against speed (one axis each); returns the axes. Angles
        are drawn in degrees.

        Args:
            outputs: amplitude names (default y, psi, theta1, theta2).
            axes: matplotlib Axes, one per output (default a new figure).
            style: matplotlib line options (``label=`` sets the legend).
        """
        return super().plot(outputs, axes, **style)


#: Signals a time-domain sweep can give (re-exported for the studies).
SWEEP_QUANTITIES = {n: SIGNALS[n].unit for n in SWEEP_SIGNALS}
