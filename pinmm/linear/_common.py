"""Definitions shared by the modules of :mod:`pinmm.linear`: the names and units of the
linear model's states, inputs and outputs, option checks, and the harmonic road's phasors."""

from __future__ import annotations

import math

import numpy as np

from .._checks import params_or_default
from .._checks import positive_values as _check_positive  # noqa: F401 (used by the linear modules)
from ..errors import InputError
from ..params import Params
from ..results import check_outputs, inputs_from_dict, read_params_task
from ..signals import units
from ..system.model import MobileManipulator
from ..tasks import StraightLine

#: State of the linear model (deviations from the operating point): heave y of the CoM and
#: pitch psi of the vehicle in {S} and their rates.
STATE_NAMES = ("y", "psi", "dy", "dpsi")
#: Units of ``STATE_NAMES`` (from the signal registry, :mod:`pinmm.signals`).
STATE_UNITS = units(STATE_NAMES)
#: Inputs: road height under the rear (1) and front (2) wheel [m] and its time rate [m/s].
INPUT_NAMES = ("U1", "U2", "dU1", "dU2")
#: Units of ``INPUT_NAMES``.
INPUT_UNITS = units(INPUT_NAMES)
#: Outputs (deviations from the operating point); the end-effector error is in {S}.
OUTPUT_NAMES = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2", "ee_error_X",
                "ee_error_Y")
#: Units of ``OUTPUT_NAMES``.
OUTPUT_UNITS = units(OUTPUT_NAMES)


def output_names(n: int = 2) -> tuple:
    """The linear model's outputs for an arm of n joints (2 or 3): ``OUTPUT_NAMES`` for n = 2;
    for n = 3 also theta3 [rad], tau3 [N m] and ``tool_angle_error`` (phi - phi_d [rad], zero
    in the exact servo formulation like the end-effector error)."""
    if n == 2:
        return OUTPUT_NAMES
    th = tuple(f"theta{i}" for i in range(1, n + 1))
    tau = tuple(f"tau{i}" for i in range(1, n + 1))
    return ("y", "psi", *th, *tau, "N1", "N2", "ee_error_X", "ee_error_Y", "tool_angle_error")


#: Keys of ``frequency_response(...).amplitudes`` (units: m, rad, rad, rad, N m, N m, N, N, m).
FREQUENCY_RESPONSE_OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2",
                              "ee_error")

#: Newton's method on the static equations: stop when the acceleration residual is below this
#: [m/s^2, rad/s^2] (a few ulps of the terms that cancel).
_NEWTON_TOL = 1e-13
_NEWTON_MAXITER = 30


def params_of(params, model) -> Params:
    """The parameters an entry point of :mod:`pinmm.linear` works with: ``params`` (a
    :class:`pinmm.Params`, checked), else those of ``model`` (a
    :class:`pinmm.MobileManipulator`), else Table I.

    Args:
        params: the caller's parameters [SI], or None.
        model: the caller's model, or None.
    """
    if params is None and isinstance(model, MobileManipulator):
        return model.params
    return params_or_default(params)


def _check_elbow(elbow) -> int:
    if isinstance(elbow, bool) or elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    return int(elbow)


def _check_stationary(task, params: Params) -> StraightLine:
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    task = task.resolved(params)
    if abs(task.alpha) > 1e-12:
        raise InputError(
            f"alpha = {task.alpha:g} is invalid for linearisation: the line must be level "
            "(alpha = 0) for the arm pose relative to the vehicle to be stationary")
    tol = 1e-12 * max(1.0, abs(params.v))
    vx = task.v_f * math.cos(math.atan(task.alpha))
    if abs(vx - params.v) > tol:
        raise InputError(
            f"v_f = {task.v_f:g} m/s is invalid for linearisation: the end effector's forward "
            f"speed v_f cos(atan alpha) = {vx:g} m/s must equal the vehicle speed v = "
            f"{params.v:g} m/s (set v_f = v) for the arm pose to be stationary")
    return task


def _ellipse_major(ex: np.ndarray, ey: np.ndarray) -> np.ndarray:
    """Largest |e(t)| over a period of e(t) = Re([ex, ey] exp(j omega t)) (the major semi-axis
    of the ellipse the vector traces)."""
    s = np.abs(ex) ** 2 + np.abs(ey) ** 2
    r = np.abs(ex * ex + ey * ey)
    return np.sqrt(0.5 * (s + r))


def _short(values, limit: int = 80) -> str:
    text = repr(values)
    return text if len(text) <= limit else text[:limit] + "..."


def response_outputs(n: int = 2) -> tuple:
    """The frequency response's outputs for an arm of n joints: ``FREQUENCY_RESPONSE_OUTPUTS``
    for n = 2; for n = 3 also theta3 [rad], tau3 [N m] and tool_angle_error [rad]."""
    if n == 2:
        return FREQUENCY_RESPONSE_OUTPUTS
    return ("y", "psi", "theta1", "theta2", "theta3", "tau1", "tau2", "tau3", "N1", "N2",
            "ee_error", "tool_angle_error")


def _check_outputs(outputs, n: int = 2) -> tuple:
    return check_outputs(outputs, response_outputs(n))


def _road_phases(p: Params) -> np.ndarray:
    """Phases (phi1, phi2) [rad] of the road U0 sin(2 pi X / lambda) under the rear wheel
    (X1 = v t - b) and the front wheel (X2 = v t + a - b) relative to U0 sin(omega t)."""
    return np.array([-2.0 * math.pi * p.b / p.wavelength,
                     2.0 * math.pi * (p.a - p.b) / p.wavelength])


def _road_input(omega: np.ndarray, U0: float, p: Params) -> np.ndarray:
    """Complex input phasors u (K, 4) = U0 [e^{j phi1}, e^{j phi2}, j omega e^{j phi1},
    j omega e^{j phi2}] [m, m, m/s, m/s] at the angular frequencies ``omega`` (K,) [rad/s]
    (private; see :func:`frequency_response`)."""
    e = np.exp(1j * _road_phases(p))
    return U0 * np.concatenate([np.broadcast_to(e, (omega.size, 2)),
                                1j * omega[:, None] * e[None, :]], axis=1)


def _road_phasors(lm, omega: np.ndarray, U0: float, p: Params) -> np.ndarray:
    """Output phasors Y (K, 10) of ``lm`` for the harmonic road of amplitude U0 [m] at the
    angular frequencies ``omega`` [rad/s], wheelbase phasing from ``p`` (private)."""
    u = _road_input(omega, U0, p)
    Z = 1j * omega[:, None, None] * np.eye(4) - lm.A
    X = np.linalg.solve(Z, (lm.B @ u[:, :, None]))[:, :, 0]  # (K, 4) state phasors
    return X @ lm.C.T + u @ lm.D.T                            # (K, 10) output phasors


def _output_amplitudes(lm, Y: np.ndarray, outputs) -> dict:
    amps = {}
    for k in outputs:
        if k == "ee_error":
            i, j = lm.output_index("ee_error_X"), lm.output_index("ee_error_Y")
            amps[k] = _ellipse_major(Y[:, i], Y[:, j])
        else:
            amps[k] = np.abs(Y[:, lm.output_index(k)])
    return amps


def _system_table(names_rows, names_cols, blocks) -> dict:
    """The rows ``names_rows`` of the matrix ``blocks`` as a table: ``row`` (text) and one
    column per name of ``names_cols`` (private; the verbs of :class:`ResultIO`)."""
    M = np.asarray(blocks, dtype=float)
    return {"row": list(names_rows), **{c: M[:, j] for j, c in enumerate(names_cols)}}


def _array_dict(d: dict) -> dict:
    return {k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
            for k, v in d.items()}


def _matrix(d: dict, key: str, shape, where: str) -> np.ndarray:
    try:
        M = np.asarray(d[key], dtype=float)
    except (KeyError, TypeError, ValueError):
        M = None
    if M is None or M.shape != tuple(shape) or not np.all(np.isfinite(M)):
        raise InputError(f"{where}: {key} = {str(d.get(key))[:60]} is invalid: must be a "
                         f"finite {shape[0]}x{shape[1]} matrix")
    return M


def _saved_inputs(d: dict, where: str) -> dict:
    """params, task, interaction, elbow, deflection, forces of a saved linear model
    (private)."""
    params, task = read_params_task(d, where)
    objs = inputs_from_dict({"forces": d.get("forces")}, where)
    return {"params": params, "task": task, "interaction": bool(d.get("interaction", True)),
            "elbow": _check_elbow(d.get("elbow", 1)),
            "deflection": str(d.get("deflection", "small_angle")), "forces": objs["forces"]}
