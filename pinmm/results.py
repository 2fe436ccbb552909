"""Result objects: named arrays with their inputs, export and plotting."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._checks import output_path
from .params import Params

__all__ = ["SimulationResult", "SweepResult", "SWEEP_QUANTITIES"]

#: Columns written by :meth:`SimulationResult.to_csv`, with units.
CSV_COLUMNS = (
    ("t", "s"), ("x", "m"), ("y", "m"), ("psi", "rad"), ("theta1", "rad"), ("theta2", "rad"),
    ("dx", "m/s"), ("dy", "m/s"), ("dpsi", "rad/s"), ("dtheta1", "rad/s"), ("dtheta2", "rad/s"),
    ("ddx", "m/s^2"), ("ddy", "m/s^2"), ("ddpsi", "rad/s^2"), ("ddtheta1", "rad/s^2"),
    ("ddtheta2", "rad/s^2"), ("tau1", "N m"), ("tau2", "N m"), ("traction", "N"), ("fx", "N"),
    ("fy", "N"), ("F1", "N"), ("F2", "N"), ("N1", "N"), ("N2", "N"), ("ee_X", "m"),
    ("ee_Y", "m"), ("ee_error", "m"),
)


@dataclass
class SimulationResult:
    """A simulated run, sampled every ``dt``.

    Arrays (N samples): ``t`` [s]; ``q``, ``qd``, ``qdd`` (N, 5) in the minimal coordinates
    [x, y, psi, theta1, theta2] [m, rad and their rates]; ``tau1``, ``tau2`` actuator torques
    [N m]; ``traction`` rear-axle traction f [N]; ``fx``, ``fy`` the force of the base on link 1
    at {0} in {0} [N] (the interaction torque equals ``tau1``); ``suspension_forces`` (N, 2)
    F1, F2 [N]; ``wheel_loads`` (N, 2) N1, N2 [N] including the preload; ``ee`` (N, 2) end
    effector in {S} [m]; ``desired`` (N, 2) [m]; ``ee_error`` |ee - desired| [m]; ``work``
    (N,) work of suspension + traction + actuators since t = 0 [J]; ``energy`` (N,) kinetic +
    link gravity energy [J].

    Scalars: ``lift_off`` (first time [s] a wheel load is <= 0, or None), ``status``
    ("finished" or why the run stopped early), ``message``, ``nfev`` (RHS evaluations),
    ``wall_time`` [s], and the inputs (``params``, ``task``, ``interaction``, ``elbow``,
    ``method``, ``dt``, ``rtol``, ``atol``, ``y0``, ``t_end``, ``road`` (the profile object),
    ``deflection``, ``integrator`` (exact method) and ``epsilon`` (paper method)).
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
    extra: dict = field(default_factory=dict)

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

    def __repr__(self) -> str:
        return (f"SimulationResult(method={self.method!r}, interaction={self.interaction}, "
                f"elbow={self.elbow:+d}, samples={self.t.size}, t=[0, {self.t[-1]:.4g}] s, "
                f"status={self.status!r}, max ee_error={np.max(self.ee_error):.3g} m)")

    # export ------------------------------------------------------------------------------
    def _columns(self) -> dict[str, np.ndarray]:
        cols = {"t": self.t}
        for i, n in enumerate(("x", "y", "psi", "theta1", "theta2")):
            cols[n] = self.q[:, i]
            cols["d" + n] = self.qd[:, i]
            cols["dd" + n] = self.qdd[:, i]
        cols.update(tau1=self.tau1, tau2=self.tau2, traction=self.traction, fx=self.fx,
                    fy=self.fy, F1=self.suspension_forces[:, 0], F2=self.suspension_forces[:, 1],
                    N1=self.wheel_loads[:, 0], N2=self.wheel_loads[:, 1], ee_X=self.ee[:, 0],
                    ee_Y=self.ee[:, 1], ee_error=self.ee_error)
        return cols

    def to_csv(self, path) -> Path:
        """Write the sampled arrays as CSV; the header gives each column's unit."""
        cols = self._columns()
        with output_path(path, "CSV file") as path, path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([f"{name} [{unit}]" for name, unit in CSV_COLUMNS])
            data = np.column_stack([cols[name] for name, _ in CSV_COLUMNS])
            for row in data:
                w.writerow([repr(float(v)) for v in row])
        return path

    def to_dict(self) -> dict:
        """A JSON-serialisable dict of the inputs, status and arrays (lists)."""
        task = self.task
        task_d = ({"alpha": task.alpha, "beta": task.beta, "v_f": task.v_f,
                   "name": getattr(task, "name", "")} if hasattr(task, "alpha") else repr(task))
        return {
            "inputs": {"params": self.params.to_dict(), "task": task_d,
                       "interaction": self.interaction, "elbow": self.elbow,
                       "method": self.method, "dt": self.dt, "t_end": self.t_end,
                       "rtol": self.rtol, "atol": self.atol, "y0": list(map(float, self.y0)),
                       "road": repr(self.road), "deflection": self.deflection,
                       "integrator": self.integrator, "epsilon": self.epsilon},
            "status": self.status, "message": self.message, "lift_off": self.lift_off,
            "nfev": self.nfev, "wall_time": self.wall_time,
            "units": dict(CSV_COLUMNS),
            "arrays": {k: np.asarray(v).tolist() for k, v in self._columns().items()},
        }

    def to_json(self, path) -> Path:
        """Write :meth:`to_dict` as JSON."""
        with output_path(path, "JSON file") as path:
            path.write_text(json.dumps(self.to_dict()))
        return path

    def plot(self, axes=None, quantities=("y", "psi", "theta1", "theta2"), **style):
        """Plot the chosen quantities against time (one axis each); returns the axes.

        Angles are drawn in degrees, lengths in metres."""
        import matplotlib.pyplot as plt

        from .plots import QUANTITY_LABELS, quantity

        if axes is None:
            _, axes = plt.subplots(len(quantities), 1, sharex=True,
                                   figsize=(7, 2.2 * len(quantities)), squeeze=False)
            axes = axes[:, 0]
        label = style.pop("label", "with interaction" if self.interaction else "without")
        for ax, name in zip(axes, quantities):
            ax.plot(self.t, quantity(self, name), label=label, **style)
            ax.set_ylabel(QUANTITY_LABELS.get(name, name))
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("t [s]")
        axes[0].legend(loc="best")
        return axes


#: Quantities of a sweep, with units (angles in rad, torques in N m).
SWEEP_QUANTITIES = {"y": "m", "psi": "rad", "theta1": "rad", "theta2": "rad", "tau1": "N m",
                    "tau2": "N m", "N1": "N", "N2": "N", "ee_error": "m"}


@dataclass
class SweepResult:
    """Steady-state amplitudes against travel speed (the paper's Figs. 13-16; v_f = v).

    Attributes:
        speeds: travel speeds v [m/s], shape (K,).
        amplitudes: dict of arrays (K,), keyed "y" [m], "psi" [rad], "theta1" [rad],
            "theta2" [rad], "tau1" [N m], "tau2" [N m] (and possibly more outputs, e.g.
            wheel loads "N1", "N2" [N] or "ee_error" [m]), half peak-to-peak in steady state.
        interaction: the setting the sweep was run with.
        method: "time" (simulations) or "linear" (frequency response).
        window: the steady-state window [s] of the time method (None for "linear").
        status: per speed, "finished" or why that simulation stopped (time method).
        params, task, elbow: the inputs.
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
    status: list = field(default_factory=list)
    wall_time: float = 0.0
    extra: dict = field(default_factory=dict)

    def __repr__(self) -> str:
        return (f"SweepResult(method={self.method!r}, interaction={self.interaction}, "
                f"speeds={self.speeds.size} in [{self.speeds.min():g}, {self.speeds.max():g}] m/s"
                f", outputs={sorted(self.amplitudes)})")

    def to_dict(self) -> dict:
        """JSON-serialisable dict."""
        return {"speeds": self.speeds.tolist(), "interaction": self.interaction,
                "method": self.method, "window": self.window, "elbow": self.elbow,
                "status": list(self.status), "wall_time": self.wall_time,
                "params": self.params.to_dict(),
                "units": {k: SWEEP_QUANTITIES.get(k, "") for k in self.amplitudes},
                "amplitudes": {k: np.asarray(v).tolist() for k, v in self.amplitudes.items()}}

    def plot(self, axes=None, quantities=("y", "psi", "theta1", "theta2"), **style):
        """Amplitude of each quantity against speed (one axis each); returns the axes.
        Angles are drawn in degrees."""
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(len(quantities), 1, sharex=True,
                                   figsize=(7, 2.2 * len(quantities)), squeeze=False)
            axes = axes[:, 0]
        label = style.pop("label", f"{self.method}, "
                          f"{'with' if self.interaction else 'without'} interaction")
        for ax, name in zip(axes, quantities):
            a = np.asarray(self.amplitudes[name])
            unit = SWEEP_QUANTITIES.get(name, "")
            if unit == "rad":
                a, unit = np.degrees(a), "deg"
            ax.plot(self.speeds, a, label=label, **style)
            ax.set_ylabel(f"{name} amplitude [{unit}]")
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("v [m/s]")
        axes[0].legend(loc="best")
        return axes
