"""Linearisation of the arm under a controller (the closed loop) about its tracking equilibrium.

On a level line (alpha = 0) travelled at the vehicle's speed (v_f = v) on a flat road, the
forward-dynamics formulation (:mod:`pinmm.formulations.forward`) under a time-invariant
controller has a static equilibrium: the vehicle deflected to (y*, psi*) by the links' weight,
the arm at theta* with zero rates. For the built-in controllers (:mod:`pinmm.control`) it is
the servo run's operating point (:func:`pinmm.linear.linearize`), where the joint error is
zero; a controller with a steady-state error (e.g. PD + gravity with a user's element acting on
the joints) moves it, so it is found by Newton's method on the closed loop's own right-hand
side, starting from the servo's.

The linear model: state x = (y, psi, theta1, theta2, dy, dpsi, dtheta1, dtheta2) - x* [m, rad,
rad, rad, m/s, rad/s, rad/s, rad/s], dx/dt = A x, A (8, 8) the Jacobian of the closed loop's
right-hand side (the very function the simulation integrates, controller and torque clipping
included) by central differences with Richardson extrapolation (O(h^4) truncation, steps
h = 1e-4 and 5e-5 in the state's units; about 1e-9 absolute accuracy). Its eigenvalues are the
closed-loop modes [1/s].

Check (tests/test_control.py): under coupled computed torque the joint error obeys
e'' + kd e' + kp e = 0 exactly, so the closed-loop modes are the servo-constrained vehicle's
modes (``pinmm.linearize(...).eigenvalues``, from Pinocchio's analytical derivatives) together
with the roots of s^2 + kd_i s + kp_i of each joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control import describe_controller
from ..errors import InputError, SimulationError
from ..formulations.forward import ForwardProblem
from .._checks import params_or_default
from ..params import Params
from ..road import FlatRoad
from ..signals import units
from ..tasks import example_task
from ..results import ResultIO, inputs_from_dict, inputs_to_dict, make_axes, task_dict
from ._common import _array_dict, _matrix, _saved_inputs, _system_table, params_of
from .model import linearize
from .statespace import to_statespace

__all__ = ["ClosedLoopModel", "linearize_closed_loop", "CLOSED_LOOP_STATES",
           "CLOSED_LOOP_UNITS", "closed_loop_states"]



def closed_loop_states(n: int = 2) -> tuple:
    """The closed loop's state for an arm of n joints: (y, psi, theta_1 .. theta_n, dy, dpsi,
    dtheta_1 .. dtheta_n) [m, rad, rad .., m/s, rad/s, rad/s ..]."""
    th = tuple(f"theta{i}" for i in range(1, n + 1))
    return ("y", "psi", *th, "dy", "dpsi", *(f"d{t}" for t in th))


#: The closed loop's state, in order, and its units (the paper's arm, n = 2).
CLOSED_LOOP_STATES = closed_loop_states(2)
CLOSED_LOOP_UNITS = units(CLOSED_LOOP_STATES)
_STEP = 1e-4
_NEWTON_TOL = 1e-12
_NEWTON_MAXITER = 20


@dataclass
class ClosedLoopModel(ResultIO):
    """The linearised closed loop dx/dt = A x (see the module docstring).

    Attributes:
        A: (4 + 2 n, 4 + 2 n) [1/s and 1/s^2 blocks] (8 x 8 for n = 2 arm joints), state
            ``state_names`` (units ``state_units``), deviations from the equilibrium.
        operating_point: dict with ``state`` (4 + 2 n,) the equilibrium x*, ``q`` (3 + n,)
            [x = 0, y*, psi*, theta_1* ..] [m, rad], ``tau`` (n,) [N m] applied there,
            ``traction`` f* [N], ``residual`` max |dx/dt| at x* [m/s, rad/s, m/s^2,
            rad/s^2], ``newton_iterations``, ``joint_error`` theta* - theta_d(y*, psi*) [rad].
        controller: the controller's description; params, task, interaction, elbow,
            deflection: the inputs; controller_dict: the controller's ``to_dict()`` (None for
            a plain callable); forces: the user's force elements; torque_limits [N m].

    The table (:meth:`table`, :meth:`to_csv`, :meth:`to_pandas`) is A by rows: ``row``
    ``d(y)/dt``, ... and one column per state.
    """

    A: np.ndarray
    operating_point: dict
    controller: str
    params: Params
    task: object
    interaction: bool
    elbow: int
    deflection: str
    state_names: tuple = CLOSED_LOOP_STATES
    state_units: tuple = CLOSED_LOOP_UNITS
    controller_dict: dict | None = None
    forces: tuple = ()
    torque_limits: tuple | None = None

    kind = "closed_loop_model"
    index = "row"

    def table(self) -> dict:
        """A by rows (see the class docstring)."""
        return _system_table([f"d({n})/dt" for n in self.state_names], self.state_names,
                             self.A)

    def column_units(self) -> dict:
        """name -> SI unit of each column of :meth:`table`."""
        return {"row": "", **dict(zip(self.state_names, self.state_units))}

    def to_dict(self) -> dict:
        """A JSON-serialisable dict: A, the operating point, the controller (its
        ``to_dict()``), the inputs."""
        return {"kind": self.kind, "A": self.A.tolist(),
                "operating_point": _array_dict(self.operating_point),
                "controller": self.controller, "controller_dict": self.controller_dict,
                "torque_limits": (None if self.torque_limits is None
                                  else [float(v) for v in self.torque_limits]),
                "params": self.params.to_dict(),
                "task": task_dict(self.task),
                "interaction": self.interaction, "elbow": self.elbow,
                "deflection": self.deflection,
                "forces": inputs_to_dict(forces=self.forces)["forces"],
                "states": list(self.state_names),
                "units": {"state": list(self.state_units)}}

    @classmethod
    def from_dict(cls, d, where: str = "the dict") -> "ClosedLoopModel":
        """The closed-loop model that :meth:`to_dict` gave ``d``.

        d: the dict; where: what to name in error messages (the file).

        Raises:
            InputError: a field is missing or invalid (named in the message).
        """
        cls._check_kind(d, where)
        op = {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v)
              for k, v in (d.get("operating_point") or {}).items()}
        limits = d.get("torque_limits")
        inputs_from_dict({"controller": d.get("controller_dict")}, where)  # validated
        names = tuple(d.get("states") or CLOSED_LOOP_STATES)
        if names not in (closed_loop_states(2), closed_loop_states(3)):
            raise InputError(f"{where}: states = {list(names)} are invalid: must be "
                             f"{list(closed_loop_states(2))} or {list(closed_loop_states(3))}")
        return cls(A=_matrix(d, "A", (len(names), len(names)), where), operating_point=op,
                   state_names=names, state_units=units(names),
                   controller=str(d.get("controller", "")),
                   controller_dict=d.get("controller_dict"),
                   torque_limits=None if limits is None else tuple(limits),
                   **_saved_inputs(d, where))

    @classmethod
    def _from_columns(cls, cols: dict, where: str, *, controller: str = "",
                      params: Params | None = None, task=None, interaction: bool = True,
                      elbow: int = 1) -> "ClosedLoopModel":
        """A of the CSV columns ``cols``; the inputs given (a CSV holds no operating point)."""
        params = params_or_default(params)
        task = (example_task(1) if task is None else task).resolved(params)
        names = closed_loop_states(3 if "theta3" in cols else 2)
        missing = [n for n in names if n not in cols]
        if missing or len(cols[names[0]]) != len(names):
            raise InputError(f"{where}: expected the {len(names)} rows of A and the columns "
                             f"{list(names)}; lacking {missing}")
        A = np.column_stack([np.asarray(cols[n], dtype=float) for n in names])
        return cls(A, {}, str(controller), params, task, bool(interaction), int(elbow),
                   "small_angle", state_names=names, state_units=units(names))

    def plot(self, outputs=None, axes=None, **style):
        """The closed-loop poles in the complex plane (Re, Im [1/s]); returns the axes (one).

        Args:
            outputs: must be None (a closed-loop model has no outputs: its poles are drawn).
            axes: one matplotlib Axes (default a new figure).
            style: matplotlib marker options.
        """
        if outputs is not None:
            raise InputError(f"outputs = {outputs!r} is invalid for a closed-loop model: it "
                             "has no outputs (its poles are drawn); pass None")
        ax = make_axes(axes, 1)
        lam = self.eigenvalues
        ax[0].plot(lam.real, lam.imag, "x", label=style.pop("label", self.controller), **style)
        ax[0].axvline(0.0, color="0.5", linewidth=0.8)
        ax[0].set_xlabel("Re lambda [1/s]")
        ax[0].set_ylabel("Im lambda [1/s]")
        ax[0].grid(True, alpha=0.3)
        ax[0].legend(loc="best")
        return ax

    @property
    def eigenvalues(self) -> np.ndarray:
        """The closed-loop modes (8,) [1/s], sorted by imaginary part, then real part."""
        return np.sort_complex(np.linalg.eigvals(self.A))

    def to_control(self):
        """This closed loop as a python-control ``control.StateSpace`` (continuous time; needs
        the optional extra ``pinmm[control]``): dx/dt = A x with the states ``state_names``
        (units ``state_units``), no inputs, and the states as its outputs (C = I, same
        names). Its poles are :attr:`eigenvalues`.

        Raises:
            MissingDependencyError: python-control is not installed.
        """
        n = self.A.shape[0]
        return to_statespace(self.A, np.zeros((n, 0)), np.eye(n), np.zeros((n, 0)),
                             self.state_names, (), self.state_names, "pinmm_closed_loop")

    @property
    def stable(self) -> bool:
        """True when every mode decays (real part < 0)."""
        return bool(np.all(self.eigenvalues.real < 0.0))

    def modes(self) -> list[dict]:
        """One dict per mode with Im >= 0: ``eigenvalue`` [1/s], ``frequency_hz`` (undamped
        natural frequency |lambda| / 2 pi [Hz]) and ``damping_ratio`` -Re / |lambda| [-]."""
        out = []
        for lam in self.eigenvalues:
            if lam.imag < 0:
                continue
            mag = abs(lam)
            out.append({"eigenvalue": complex(lam), "frequency_hz": mag / (2 * np.pi),
                        "damping_ratio": float(-lam.real / mag) if mag > 0 else 1.0})
        return out


def _rhs8(prob: ForwardProblem, x: np.ndarray) -> np.ndarray:
    """d(y, psi, theta, dy, dpsi, dtheta)/dt (4 + 2 n) of the closed loop at x (private)."""
    return prob.evaluate(0.0, np.concatenate([x, np.zeros(3)]), full=False)[:x.size]


def _jacobian(prob: ForwardProblem, x: np.ndarray, h: float = _STEP,
              richardson: bool = True) -> np.ndarray:
    """d(rhs)/dx (4 + 2 n square) by central differences (Richardson-extrapolated)."""
    size = x.size

    def central(step):
        J = np.zeros((size, size))
        for i in range(size):
            e = np.zeros(size)
            e[i] = step
            J[:, i] = (_rhs8(prob, x + e) - _rhs8(prob, x - e)) / (2 * step)
        return J
    if not richardson:
        return central(h)
    return (4.0 * central(h / 2) - central(h)) / 3.0


def linearize_closed_loop(controller, task=None, params: Params | None = None,
                          interaction: bool = True, elbow: int = 1,
                          deflection: str = "small_angle", forces=None,
                          torque_limits=None, *, model=None) -> ClosedLoopModel:
    """Linearise the arm under ``controller`` about its tracking equilibrium on a flat road.

    Args:
        controller: ``controller(t, state) -> (tau1, tau2)`` [N m], time-invariant on a level
            line (the built-ins of :mod:`pinmm.control` are).
        task: a level :class:`pinmm.StraightLine` (alpha = 0) with v_f = v [m/s]; default
            Example 1 (Y = 1.2 m in {S}).
        params: parameters (Table I by default); the road fields are unused (flat road).
        interaction, elbow, deflection, forces: as for :func:`pinmm.simulate`.
        torque_limits: (tau1_max, tau2_max) [N m] or None; the equilibrium torques must lie
            strictly inside them (a saturated equilibrium has no linearisation).
        model: a prebuilt :class:`pinmm.MobileManipulator` (a URDF arm's of n = 2 or 3
            joints; see :func:`pinmm.linearize`): the state is then (y, psi, theta_1 ..
            theta_n and their rates), :func:`closed_loop_states` (n).

    Returns:
        A :class:`ClosedLoopModel` (A, operating point, eigenvalues).

    Raises:
        InputError: a non-stationary task or invalid option (as :func:`pinmm.linearize`), a
            saturated equilibrium.
        SimulationError: Newton's method did not converge.
    """
    params = params_of(params, model)
    task = example_task(1) if task is None else task
    servo = linearize(task, params, interaction=interaction, elbow=elbow,
                      deflection=deflection, forces=forces, model=model)
    task = servo.task
    mm = servo._problem.mm  # the model linearised, on the flat road
    deflection = mm.deflection
    prob = ForwardProblem(mm, task, controller, interaction, elbow, torque_limits,
                          forces=mm.forces.with_road(FlatRoad()))
    q0 = servo.operating_point["q"]
    x = np.concatenate([q0[1:], np.zeros(q0.size - 1)])
    it = 0
    r = _rhs8(prob, x)
    while np.max(np.abs(r)) > _NEWTON_TOL:
        it += 1
        if it > _NEWTON_MAXITER:
            raise SimulationError(f"Newton's method on the closed loop's equilibrium did not "
                                  f"converge in {_NEWTON_MAXITER} iterations (residual "
                                  f"{np.max(np.abs(r)):.3g})")
        x = x - np.linalg.solve(_jacobian(prob, x, richardson=False), r)
        r = _rhs8(prob, x)
    _, row = prob.evaluate(0.0, np.concatenate([x, np.zeros(3)]), full=True)
    if row["saturated"].any():
        raise InputError(f"torque_limits = {prob.torque_limits.tolist()} [N m]: the "
                         f"equilibrium torques {row['tau_commanded'].tolist()} N m are "
                         "saturated, so the closed loop has no linearisation there")
    A = _jacobian(prob, x)
    op = {"state": x, "q": row["q"], "tau": row["tau"], "traction": float(row["f"]),
          "residual": float(np.max(np.abs(r))), "newton_iterations": it,
          "joint_error": x[2:q0.size - 1] - row["theta_d"]}
    to_dict = getattr(controller, "to_dict", None)
    names = closed_loop_states(q0.size - 3)
    return ClosedLoopModel(A, op, describe_controller(controller), params, task,
                           bool(interaction), int(elbow), deflection, state_names=names,
                           state_units=units(names), controller_dict=to_dict() if callable(to_dict) else None,
                           forces=tuple(mm.forces.user),
                           torque_limits=(None if prob.torque_limits is None
                                          else tuple(prob.torque_limits.tolist())))

