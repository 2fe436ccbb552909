"""Speed sweeps: steady-state amplitudes against travel speed (the paper's Figs. 13-16)."""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor

import numpy as np
from tqdm import tqdm

from .._checks import as_scalar, params_or_default, positive_values
from ..errors import InputError
from ..params import Params
from ..results import SweepResult
from ..signals import SIGNALS, SWEEP_SIGNALS
from ..simulate import MAX_SAMPLES, simulate
from ..system.arm import Arm
from ..system.model import MobileManipulator
from ..tasks import StraightLine
from .amplitude import amplitude

__all__ = ["steady_window", "sweep", "speed_runs", "default_outputs", "SWEEP_OUTPUTS",
           "ARM3_OUTPUTS"]

#: Outputs of a time-domain sweep: the registry's sweep signals (pinmm.signals).
SWEEP_OUTPUTS = SWEEP_SIGNALS


def steady_window(v: float, wavelength: float, periods: float = 2.0, minimum: float = 3.0):
    """Steady-state window [s] for travel speed v [m/s]: ``periods`` road periods
    (wavelength / v each), at least ``minimum`` seconds."""
    return max(minimum, periods * wavelength / v)


#: The outputs a sweep of a 3-joint URDF arm adds (the third joint, the tool angle's error).
ARM3_OUTPUTS = ("theta3", "tau3", "tool_angle_error")


def default_outputs(n: int) -> tuple:
    """The amplitudes a time-method sweep computes by default for an arm of n joints: y, psi,
    then theta_1 .. theta_n and tau_1 .. tau_n."""
    return ("y", "psi", *(f"theta{i}" for i in range(1, n + 1)),
            *(f"tau{i}" for i in range(1, n + 1)))


def _arm_model(params: Params, arm):
    """None (the paper's arm), or ``MobileManipulator(params, arm=arm)`` on the harmonic road
    of ``params`` (private)."""
    if arm is None:
        return None
    return MobileManipulator(params, arm=arm)


def _one_speed(args):
    task, params, interaction, elbow, t_settle, dt, rtol, atol, outputs, max_samples, arm = args
    window = steady_window(params.v, params.wavelength)
    # one sample interval more than settle + window, so that the record covers the window
    r = simulate(task, params, t_end=window + t_settle + dt, interaction=interaction,
                 elbow=elbow, dt=dt, rtol=rtol, atol=atol, max_samples=max_samples,
                 progress=False, model=_arm_model(params, arm))
    if not r.finished:
        return {k: math.nan for k in outputs}, r.status + ": " + r.message, window
    return ({k: amplitude(SIGNALS[k].values(r), r.t, window) for k in outputs}, r.status,
            window)


def sweep(speeds, task: StraightLine, params: Params | None = None, interaction: bool = True,
          elbow: int = 1, method: str = "time", *, t_settle: float = 5.0, dt: float = 0.01,
          rtol: float = 1e-8, atol: float = 1e-10, outputs=None,
          executor: Executor | None = None, max_workers: int | None = None,
          progress: bool = True, max_samples: int = MAX_SAMPLES, arm=None) -> SweepResult:
    """Steady-state amplitudes against travel speed, with v_f = v (the paper's Figs. 13-16).

    Args:
        speeds: travel speeds v [m/s] (> 0).
        task: the line to track (its v_f is replaced by each v).
        params: parameters (Table I by default); v and v_f are set per speed.
        interaction: with or without the arm's reaction on the vehicle.
        elbow: +1 or -1.
        method: "time" (one simulation per speed: t_settle seconds of settling plus a window of
            two road periods, at least 3 s) or "linear" (the frequency response of
            :func:`pinmm.linearize`, instantaneous).
        t_settle: settling time before the window [s] (time method).
        dt, rtol, atol: sampling and tolerances of each simulation.
        outputs: which amplitudes to compute (keys of ``SWEEP_OUTPUTS``, and
            ``ARM3_OUTPUTS`` for a 3-joint arm; for "linear" the keys of
            :func:`pinmm.linear.response_outputs` (n)). Default: for "time" those of
            :func:`default_outputs` (y, psi and the angle and torque of each of the arm's n
            joints), for "linear" every output of the frequency response.
        executor: any ``concurrent.futures.Executor`` (e.g. Dask's or Ray's) to run the
            simulations on; default a process pool over this machine's cores.
        max_workers: size of the default process pool.
        progress: draw a progress bar on stderr (tqdm, with the estimated time left).
        max_samples: the sample budget of each simulation (see :func:`pinmm.simulate`).
        arm: a URDF arm (:class:`pinmm.Arm`, n = 2 or 3 joints) instead of the paper's: each
            speed runs ``MobileManipulator(params at v, arm=arm)`` on the harmonic road of
            ``params`` (time) or linearises it (linear).

    Returns:
        A :class:`SweepResult` (amplitudes in m, rad, N m; ``window`` the longest window used).
        A speed whose simulation stopped early (e.g. the target left the workspace) has NaN
        amplitudes, and its entry of ``status`` says why; all other entries are "finished".
    """
    params = params_or_default(params)
    sp = positive_values(speeds, "speeds", "m/s")
    Arm.check(arm)
    n = 2 if arm is None else arm.n
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    t_settle = as_scalar(t_settle, "t_settle")
    if t_settle < 0:
        raise InputError(f"t_settle = {t_settle} s is invalid: must be >= 0")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise InputError(f"executor must be a concurrent.futures.Executor (with submit()), got "
                         f"{executor!r}")
    if method == "linear":
        from ..linear import frequency_response, response_outputs
        wanted = None if outputs is None else tuple(outputs)
        valid = response_outputs(n)
        unknown = [k for k in (wanted or ()) if k not in valid]
        if unknown:
            raise InputError(f"unknown outputs {unknown}; valid: {list(valid)}")
        return frequency_response(sp, task, params, interaction=interaction, elbow=elbow,
                                  outputs=wanted, model=_arm_model(params, arm))
    if method != "time":
        raise InputError(f"method = {method!r} is invalid: must be 'time' or 'linear'")
    outputs = default_outputs(n) if outputs is None else outputs
    valid = SWEEP_OUTPUTS + (ARM3_OUTPUTS if n == 3 else ())
    unknown = [k for k in outputs if k not in valid]
    if unknown:
        raise InputError(f"unknown outputs {unknown}; valid: {list(valid)}")
    if elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 or -1")
    start = time.perf_counter()
    jobs = [(task.with_speed(float(v)), params.replace(v=float(v), v_f=float(v)), bool(interaction),
             int(elbow), float(t_settle), dt, rtol, atol, tuple(outputs), max_samples, arm)
            for v in sp]
    bar = tqdm(total=len(jobs), disable=not progress, unit="speed",
               desc=f"sweep ({'with' if interaction else 'without'} interaction)")
    results = [None] * len(jobs)
    own = executor is None
    if own:
        workers = max_workers or min(len(jobs), os.cpu_count() or 1)
        executor = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    try:
        if executor is None:
            for i, job in enumerate(jobs):
                results[i] = _one_speed(job)
                bar.update(1)
        else:
            futures = {executor.submit(_one_speed, job): i for i, job in enumerate(jobs)}
            from concurrent.futures import as_completed
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                bar.update(1)
    finally:
        bar.close()
        if own and executor is not None:
            executor.shutdown()
    amps = {k: np.array([r[0][k] for r in results]) for k in outputs}
    return SweepResult(speeds=sp, amplitudes=amps, interaction=bool(interaction), method="time",
                       params=params, task=task, elbow=int(elbow),
                       window=float(max(r[2] for r in results)),
                       status=[r[1] for r in results], wall_time=time.perf_counter() - start,
                       windows=np.array([r[2] for r in results]), t_settle=t_settle)


def speed_runs(mask) -> list[tuple[int, int]]:
    """(first, last) indices of each run of consecutive True entries of ``mask`` (one bool
    per speed of a sorted speed grid), in order: the speed intervals where a condition holds
    (a wheel unloaded, a run stopped), before each caller places the interval's ends."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]
