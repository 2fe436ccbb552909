"""Steady-state amplitudes and speed sweeps (the paper's Figs. 13-16)."""

from __future__ import annotations

import math
import os
import sys
import time
from concurrent.futures import Executor, ProcessPoolExecutor

import numpy as np

from ._checks import as_scalar
from .errors import InputError
from .params import Params
from .results import SweepResult
from .signals import SIGNALS, SWEEP_SIGNALS
from .simulate import simulate
from .tasks import StraightLine

__all__ = ["amplitude", "steady_window", "sweep", "SWEEP_OUTPUTS"]

#: Outputs of a time-domain sweep: the registry's sweep signals (pinmm.signals).
SWEEP_OUTPUTS = SWEEP_SIGNALS


def _refine(t: np.ndarray, s: np.ndarray, i: int) -> float:
    """Extreme value of the parabola through samples i-1, i, i+1 (the sample itself at an end)."""
    if i <= 0 or i >= s.size - 1:
        return float(s[i])
    y0, y1, y2 = s[i - 1], s[i], s[i + 1]
    h0, h1 = t[i] - t[i - 1], t[i + 1] - t[i]
    # parabola through (-h0, y0), (0, y1), (h1, y2): y = y1 + B u + A u^2
    A = (h0 * (y2 - y1) + h1 * (y0 - y1)) / (h0 * h1 * (h0 + h1))
    B = ((y2 - y1) / h1 - A * h1)
    if A == 0.0:
        return float(y1)
    u = -B / (2 * A)
    if not -h0 <= u <= h1:  # not a true interior extreme: keep the sample
        return float(y1)
    return float(y1 + B * u + A * u * u)


def amplitude(signal, t, window: float) -> float:
    """Half the peak-to-peak value of ``signal`` over the last ``window`` seconds of ``t``.

    Each extreme (maximum and minimum sample in the window) is refined by the parabola through
    it and its two neighbours, so that the sampling grid does not bias the amplitude (the error
    is of order (omega dt)^4 instead of (omega dt)^2).

    Args:
        signal: samples (N,) [any unit; the amplitude has the same unit].
        t: sample times (N,) [s], increasing.
        window: length of the steady-state window [s], 0 < window <= t[-1] - t[0].

    >>> import numpy as np
    >>> t = np.arange(0, 10.001, 0.01)
    >>> round(amplitude(0.5 + 2.0 * np.sin(2 * np.pi * 1.3 * t + 0.3), t, 5.0), 6)
    2.0
    """
    try:
        s = np.asarray(signal, dtype=float)
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InputError("signal and t must be arrays of numbers") from None
    if s.ndim != 1 or t.shape != s.shape:
        raise InputError(f"signal and t must be 1-D arrays of equal length, got shapes "
                         f"{s.shape} and {t.shape}")
    if s.size < 3:
        raise InputError(f"signal needs at least 3 samples, got {s.size}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(t))):
        raise InputError("signal and t must be finite")
    if not np.all(np.diff(t) > 0):
        i = int(np.argmax(~(np.diff(t) > 0)))
        raise InputError(f"t must be strictly increasing, but t[{i + 1}] = {t[i + 1]} <= "
                         f"t[{i}] = {t[i]}")
    window = as_scalar(window, "window")
    span = t[-1] - t[0]
    if not 0 < window <= span + 1e-12:
        raise InputError(f"window = {window} s is invalid: must lie in (0, {span:g}] s "
                         "(the length of the record)")
    start = int(np.searchsorted(t, t[-1] - window - 1e-12))
    w = s[start:]
    imax, imin = start + int(np.argmax(w)), start + int(np.argmin(w))
    return 0.5 * (_refine(t, s, imax) - _refine(t, s, imin))


def steady_window(v: float, wavelength: float, periods: float = 2.0, minimum: float = 3.0):
    """Steady-state window [s] for travel speed v [m/s]: ``periods`` road periods
    (wavelength / v each), at least ``minimum`` seconds."""
    return max(minimum, periods * wavelength / v)


def _one_speed(args):
    task, params, interaction, elbow, t_settle, dt, rtol, atol, outputs = args
    window = steady_window(params.v, params.wavelength)
    # one sample interval more than settle + window, so that the record covers the window
    r = simulate(task, params, t_end=window + t_settle + dt, interaction=interaction,
                 elbow=elbow, dt=dt, rtol=rtol, atol=atol)
    if not r.finished:
        return {k: math.nan for k in outputs}, r.status + ": " + r.message, window
    return ({k: amplitude(SIGNALS[k].values(r), r.t, window) for k in outputs}, r.status,
            window)


class _Progress:
    def __init__(self, total: int, enabled: bool, label: str):
        self.total, self.done, self.enabled, self.label = total, 0, enabled, label
        self.start = time.perf_counter()

    def step(self) -> None:
        self.done += 1
        if self.enabled:
            frac = self.done / self.total
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r{self.label} [{bar:<30}] {self.done}/{self.total} "
                             f"{time.perf_counter() - self.start:5.1f} s")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()


def sweep(speeds, task: StraightLine, params: Params | None = None, interaction: bool = True,
          elbow: int = 1, method: str = "time", *, t_settle: float = 5.0, dt: float = 0.01,
          rtol: float = 1e-8, atol: float = 1e-10, outputs=("y", "psi", "theta1", "theta2",
                                                            "tau1", "tau2"),
          executor: Executor | None = None, max_workers: int | None = None,
          progress: bool = True) -> SweepResult:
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
        outputs: which amplitudes to compute (keys of ``SWEEP_OUTPUTS``; for "linear" the keys
            of ``pinmm.linear.FREQUENCY_RESPONSE_OUTPUTS``).
        executor: any ``concurrent.futures.Executor`` (e.g. Dask's or Ray's) to run the
            simulations on; default a process pool over this machine's cores.
        max_workers: size of the default process pool.
        progress: draw a progress bar on stderr.

    Returns:
        A :class:`SweepResult` (amplitudes in m, rad, N m; ``window`` the longest window used).
        A speed whose simulation stopped early (e.g. the target left the workspace) has NaN
        amplitudes, and its entry of ``status`` says why; all other entries are "finished".
    """
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {params!r}")
    try:
        sp = np.asarray(speeds, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"speeds must be numbers [m/s], got {speeds!r}") from None
    if sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise InputError(f"speeds must be a non-empty array of finite speeds > 0 m/s, got "
                         f"{np.asarray(speeds).tolist()}")
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    t_settle = as_scalar(t_settle, "t_settle")
    if t_settle < 0:
        raise InputError(f"t_settle = {t_settle} s is invalid: must be >= 0")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise InputError(f"executor must be a concurrent.futures.Executor (with submit()), got "
                         f"{executor!r}")
    if method == "linear":
        from .linear import FREQUENCY_RESPONSE_OUTPUTS, frequency_response
        default = ("y", "psi", "theta1", "theta2", "tau1", "tau2")
        wanted = None if tuple(outputs) == default else tuple(outputs)
        unknown = [k for k in (wanted or ()) if k not in FREQUENCY_RESPONSE_OUTPUTS]
        if unknown:
            raise InputError(f"unknown outputs {unknown}; valid: {list(FREQUENCY_RESPONSE_OUTPUTS)}")
        return frequency_response(sp, task, params, interaction=interaction, elbow=elbow,
                                  outputs=wanted)
    if method != "time":
        raise InputError(f"method = {method!r} is invalid: must be 'time' or 'linear'")
    unknown = [k for k in outputs if k not in SWEEP_OUTPUTS]
    if unknown:
        raise InputError(f"unknown outputs {unknown}; valid: {list(SWEEP_OUTPUTS)}")
    if elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 or -1")
    start = time.perf_counter()
    jobs = [(task.with_speed(float(v)), params.replace(v=float(v), v_f=float(v)), bool(interaction),
             int(elbow), float(t_settle), dt, rtol, atol, tuple(outputs)) for v in sp]
    bar = _Progress(len(jobs), progress, f"sweep ({'with' if interaction else 'without'} "
                    "interaction)")
    results = [None] * len(jobs)
    own = executor is None
    if own:
        workers = max_workers or min(len(jobs), os.cpu_count() or 1)
        executor = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    try:
        if executor is None:
            for i, job in enumerate(jobs):
                results[i] = _one_speed(job)
                bar.step()
        else:
            futures = {executor.submit(_one_speed, job): i for i, job in enumerate(jobs)}
            from concurrent.futures import as_completed
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                bar.step()
    finally:
        if own and executor is not None:
            executor.shutdown()
    amps = {k: np.array([r[0][k] for r in results]) for k in outputs}
    return SweepResult(speeds=sp, amplitudes=amps, interaction=bool(interaction), method="time",
                       params=params, task=task, elbow=int(elbow),
                       window=float(max(r[2] for r in results)),
                       status=[r[1] for r in results], wall_time=time.perf_counter() - start,
                       windows=np.array([r[2] for r in results]), t_settle=t_settle)
