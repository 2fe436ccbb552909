"""Steady-state response of the linear model to the harmonic road against travel speed."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import InputError
from ..params import Params
from ..results import SweepResult
from ..tasks import StraightLine, example_task
from ._common import (_check_elbow, _check_outputs, _check_positive, _output_amplitudes,
                      _road_phasors, params_of, response_outputs)
from .model import LinearModel, linearize, model_with_params

__all__ = ["frequency_response"]


def _check_same_model(lm: LinearModel, task: StraightLine, params: Params,
                      interaction, elbow) -> None:
    """InputError unless ``lm`` was linearised for these inputs (v, v_f excepted)."""
    if not isinstance(lm, LinearModel):
        raise InputError(f"linear_model must be a pinmm.LinearModel (from linearize), got "
                         f"{type(lm).__name__}")
    like = dataclasses.replace(params, v=lm.params.v, v_f=lm.params.v_f)
    if like != lm.params:
        diff = [f"{n}: linear_model.params.{n} = {getattr(lm.params, n)!r}, params.{n} = "
                f"{getattr(params, n)!r}" for n in Params.field_names()
                if getattr(lm.params, n) != getattr(like, n)]
        raise InputError("linear_model does not match params (they must be equal apart from "
                         "v and v_f): " + "; ".join(diff) + "; build it with "
                         "linearize(task, params) or drop linear_model")
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    if bool(interaction) != lm.interaction:
        raise InputError(f"interaction = {interaction!r} does not match linear_model."
                         f"interaction = {lm.interaction!r}")
    elbow = _check_elbow(elbow)
    if elbow != lm.elbow:
        raise InputError(f"elbow = {elbow:+d} does not match linear_model.elbow = "
                         f"{lm.elbow:+d}")
    if (task.alpha, task.beta) != (lm.task.alpha, lm.task.beta):
        raise InputError(f"task {task.describe()} does not match linear_model.task "
                         f"{lm.task.describe()} (alpha and beta must be equal)")
    if lm.deflection != "small_angle":
        raise InputError(f"linear_model.deflection = {lm.deflection!r}: frequency_response uses "
                         "the default small-angle spring deflection; pass a model from "
                         "linearize(..., deflection='small_angle') or drop linear_model")


def frequency_response(speeds, task=None, params: Params | None = None,
                       interaction: bool = True, elbow: int = 1, outputs=None,
                       linear_model: LinearModel | None = None, *,
                       model=None) -> SweepResult:
    """Steady-state amplitudes against travel speed from the linear model (v_f = v).

    The road U(X) = U0 sin(2 pi X / lambda) is met by the rear wheel at X1 = v t - b and by the
    front wheel at X2 = v t + a - b, so U_i = U0 sin(omega t + phi_i) with
    omega = 2 pi v / lambda [rad/s], phi1 = -2 pi b / lambda, phi2 = 2 pi (a - b) / lambda
    (the front input leads by 2 pi a / lambda, a wheelbase delay a / v), and
    dU_i = U0 omega cos(omega t + phi_i). The complex input vector is
    u = U0 [e^{j phi1}, e^{j phi2}, j omega e^{j phi1}, j omega e^{j phi2}] and each output's
    amplitude is |G(j omega) u| (for "ee_error" the largest norm of the error vector over a
    period). The linear model does not depend on v when v_f = v, so it is built once.

    Frames and units: heave y and pitch psi of the vehicle and the end-effector error are in
    the world frame {S} (X forward, Y up); phases are relative to the road under the CoM,
    U0 sin(omega t) at X = v t.

    Args:
        speeds: travel speeds v [m/s] (finite, > 0), any shape (flattened).
        task: a level line Y = beta in {S} (alpha = 0, beta [m]); its v_f is replaced by each
            v. Default Example 1.
        params: parameters (Table I by default); U0 [m] and wavelength [m] define the road, a,
            b [m] the wheelbase phasing; v and v_f [m/s] are set per speed.
        interaction, elbow: as for :func:`linearize`.
        outputs: names among ``FREQUENCY_RESPONSE_OUTPUTS`` (default all).
        linear_model: a prebuilt :class:`LinearModel` to reuse. It must have been linearised
            for the same inputs: ``linear_model.params`` equal to ``params`` apart from v and
            v_f (on which the model does not depend), the same line (alpha, beta),
            ``interaction`` and ``elbow`` -- else InputError.
        model: a prebuilt :class:`pinmm.MobileManipulator`, e.g. a URDF arm's (see
            :func:`linearize`); ``params`` default to its own (v and v_f are set to v).
            For a 3-joint arm the outputs also include theta3, tau3 and tool_angle_error.

    Returns:
        :class:`pinmm.results.SweepResult` with ``method="linear"``, amplitudes in m, rad, N m,
        N (half peak-to-peak of the steady sinusoid), ``status`` "finished" for every speed,
        and ``phasors`` the complex output phasors per output name (relative to the road under
        the CoM, U0 sin(omega t) at X = v t; units of ``OUTPUT_UNITS``).

    Raises:
        InputError: a speed is not a finite number > 0 m/s, an output is unknown, or
            ``linear_model`` does not match the other inputs.
    """
    start = time.perf_counter()
    params = params_of(params, model)
    sp = _check_positive(speeds, "speeds", "m/s")
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    if linear_model is None:
        v0 = params.v
        p0 = params.replace(v=v0, v_f=v0)
        linear_model = linearize(task.with_speed(v0), p0, interaction=interaction,
                                 elbow=elbow, model=None if model is None else
                                 model_with_params(model, p0))
    else:
        _check_same_model(linear_model, task, params, interaction, elbow)
    n = linear_model.joint_count
    outputs = response_outputs(n) if outputs is None else _check_outputs(outputs, n)
    lm = linear_model
    p = params
    with np.errstate(over="ignore", invalid="ignore"):
        omega = 2.0 * math.pi * sp / p.wavelength
        Y = _road_phasors(lm, omega, p.U0, p)
    bad = np.flatnonzero(~np.all(np.isfinite(Y), axis=1))
    if bad.size:
        shown = ", ".join(f"speeds[{i}] = {sp[i]:g} m/s" for i in bad[:5])
        raise InputError(f"{shown}: the excitation frequency 2 pi v / wavelength = "
                         f"{omega[bad[0]]:.3g} rad/s is too large for floating point (the "
                         "response overflows to inf/NaN); give speeds of a physical size")
    amps = _output_amplitudes(lm, Y, outputs)
    wall = time.perf_counter() - start
    return SweepResult(speeds=sp, amplitudes=amps, interaction=lm.interaction, method="linear",
                       params=params, task=lm.task, elbow=lm.elbow, window=None,
                       status=["finished"] * sp.size, wall_time=wall,
                       phasors={n: Y[:, i] for i, n in enumerate(lm.output_names)})
