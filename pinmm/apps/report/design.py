"""The suspension design study of the report: Example 1 (v_f = v) on the ISO 8608 class C
road (seed 0, default band) over a grid of suspensions, with and without dynamic interaction,
against the peak arm torques and the smallest wheel-load margin in the steady window.

The grid: a stiffness scale s applied to both springs (k_i = s k_i of the parameters) and a
damping ratio zeta of the vehicle-alone heave mode. With Table I's k1 b = k2 (a - b) the heave
and pitch of the vehicle alone are uncoupled (m_B y'' = -(k1 + k2) y - (c1 + c2) y'), so
c1 + c2 = 2 zeta sqrt((k1 + k2) m_B) gives the heave mode the ratio zeta; the split keeps
Table I's c1 b = c2 (a - b), i.e. c1 = (c1 + c2) (a - b) / a, c2 = (c1 + c2) b / a. The runs with
interaction go through one :func:`pinmm.studies.batch.run_batch` call, those without through
another (:func:`design_runs`; runs the batch refuses go through :func:`pinmm.simulate` there)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...linear import linearize, modes
from ...params import Params
from ...road import ISO8608Road
from ...studies import run_batch
from ...tasks import example_task
from .definitions import (DESIGN_DT, DESIGN_ROAD_CLASS, DESIGN_SCALES, DESIGN_SEED,
                          DESIGN_SPEEDS, DESIGN_ZETAS, EX1_WINDOW, T_END)

__all__ = ["DesignStudy", "design_params", "design_jobs", "design_keys", "design_runs",
           "run_design_study", "check_design_grid", "design_outputs", "heave_damping_ratios",
           "static_margins"]


def check_design_grid(design) -> tuple[tuple, tuple, tuple] | None:
    """(scales, zetas, speeds) of the ``design`` option of :func:`pinmm.apps.report.reproduce`:
    None leaves the study out, True (or "default") is the default grid, else a dict with any of
    "scales" [-], "zetas" [-], "speeds" [m/s] (the others default); each a non-empty list of
    finite values > 0 (sorted, without duplicates). InputError otherwise."""
    if design is None or design is False:
        return None
    if design is True or design == "default":
        design = {}
    if not isinstance(design, dict) or not set(design) <= {"scales", "zetas", "speeds"}:
        raise InputError(f"design must be None, True or a dict with keys scales, zetas, "
                         f"speeds, got {design!r}")
    out = []
    for name, default, unit in (("scales", DESIGN_SCALES, "-"), ("zetas", DESIGN_ZETAS, "-"),
                                ("speeds", DESIGN_SPEEDS, "m/s")):
        try:
            vals = np.asarray(design.get(name, default), dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"design[{name!r}] must be numbers [{unit}], got "
                             f"{design.get(name)!r}") from None
        if vals.size < 1 or not np.all(np.isfinite(vals)) or np.any(vals <= 0):
            raise InputError(f"design[{name!r}] must hold at least 1 finite value > 0 "
                             f"[{unit}], got {vals.tolist()}")
        out.append(tuple(float(v) for v in np.unique(vals)))
    return tuple(out)


def design_params(params: Params, scale: float, zeta: float, speed: float) -> Params:
    """``params`` with k1, k2 [N/m] scaled by ``scale`` [-], c1, c2 [N s/m] giving the
    vehicle-alone heave mode the damping ratio ``zeta`` [-] (c1 + c2 = 2 zeta
    sqrt((k1 + k2) m_B), c1 b = c2 (a - b)), and v = v_f = ``speed`` [m/s]."""
    k1, k2 = scale * params.k1, scale * params.k2
    c = 2.0 * zeta * math.sqrt((k1 + k2) * params.m_B)
    return params.replace(k1=k1, k2=k2, c1=c * (params.a - params.b) / params.a,
                          c2=c * params.b / params.a, v=speed, v_f=speed)


def design_jobs(params: Params, scales, zetas, speeds,
                interactions=(True, False)) -> tuple[list, list]:
    """(keys, jobs): one :func:`pinmm.studies.batch.run_batch` job per (scale, zeta, speed,
    interaction) of ``scales`` [-], ``zetas`` [-], ``speeds`` [m/s] and ``interactions``, with
    :func:`design_params` of ``params``; key = (i_scale, i_zeta, i_speed, interaction);
    Example 1, T_END [s],
    :data:`DESIGN_DT` [s], the ISO 8608 road of :data:`DESIGN_ROAD_CLASS`, seed
    :data:`DESIGN_SEED`."""
    road = ISO8608Road(DESIGN_ROAD_CLASS, seed=DESIGN_SEED)
    task = example_task(1)
    keys = design_keys(scales, zetas, speeds, interactions)
    grid = {(i, j, k): design_params(params, s, z, v)  # one per cell, for each interaction
            for i, s in enumerate(scales) for j, z in enumerate(zetas)
            for k, v in enumerate(speeds)}
    jobs = [{"task": task, "params": grid[key[:3]], "t_end": T_END, "dt": DESIGN_DT,
             "interaction": key[3], "road": road} for key in keys]
    return keys, jobs


def design_keys(scales, zetas, speeds, interactions=(True, False)) -> list:
    """The keys (i_scale, i_zeta, i_speed, interaction) of :func:`design_jobs`, in its order,
    for ``scales``, ``zetas``, ``speeds`` (their lengths count) and ``interactions``."""
    return [(i, j, k, bool(inter)) for i in range(len(scales)) for j in range(len(zetas))
            for k in range(len(speeds)) for inter in interactions]


def design_outputs(result) -> dict:
    """Outputs of the run ``result`` over its steady window (the last EX1_WINDOW [s] of T_END, or
    nothing of a run that stopped before it): "tau1_peak", "tau2_peak" max |tau_i| [N m],
    "min_load_margin" min 2 min(N1, N2) / (N1 + N2) [-] (NaN where the window is empty),
    "status"."""
    sel = result.t >= T_END - EX1_WINDOW - 1e-9
    ok = result.finished and np.any(sel)
    if not ok:
        return {"tau1_peak": math.nan, "tau2_peak": math.nan, "min_load_margin": math.nan,
                "status": result.status}
    return {"tau1_peak": float(np.max(np.abs(result.tau1[sel]))),
            "tau2_peak": float(np.max(np.abs(result.tau2[sel]))),
            "min_load_margin": float(np.min(result.signal("load_margin")[sel])),
            "status": result.status}


@dataclass
class DesignStudy:
    """The design study's runs and outputs.

    Attributes:
        scales, zetas, speeds: the grid ([-], [-], [m/s]).
        results: key (i_scale, i_zeta, i_speed, interaction) -> :class:`SimulationResult`.
        tau1_peak, tau2_peak: arrays (2, n_scales, n_zetas, n_speeds) [N m], index 0 with
            interaction, 1 without; NaN for a run that did not finish.
        min_load_margin: the same shape [-].
        status: the same shape, object array of str.
        batched: number of runs the batch integrated (the others went through simulate).
        stiffness: k1 + k2 [N/m] per scale.
    """

    scales: tuple
    zetas: tuple
    speeds: tuple
    results: dict
    tau1_peak: np.ndarray
    tau2_peak: np.ndarray
    min_load_margin: np.ndarray
    status: np.ndarray
    batched: int
    stiffness: tuple = ()


def design_runs(params: Params, scales, zetas, speeds, interaction: bool) -> dict:
    """key -> :class:`SimulationResult` of the runs of :func:`design_jobs` with or without
    ``interaction`` (for ``params``, ``scales`` [-], ``zetas`` [-], ``speeds`` [m/s]) from one
    :func:`pinmm.studies.batch.run_batch` call: one half of the study. The batch integrates
    runs with and without interaction in separate groups, so the two halves are the runs of
    the whole grid in one call (a pool can run them at once)."""
    keys, jobs = design_jobs(params, scales, zetas, speeds, (bool(interaction),))
    return dict(zip(keys, run_batch(jobs)))


def run_design_study(params: Params, scales=DESIGN_SCALES, zetas=DESIGN_ZETAS,
                     speeds=DESIGN_SPEEDS, runs: dict | None = None) -> DesignStudy:
    """The study of the grid of :func:`design_jobs` for ``params``, ``scales`` [-], ``zetas``
    [-] and ``speeds`` [m/s]: its runs (``runs``, key -> result, e.g. the two halves of
    :func:`design_runs`; by default both halves run here) and their
    :func:`design_outputs`."""
    if runs is None:
        runs = {**design_runs(params, scales, zetas, speeds, True),
                **design_runs(params, scales, zetas, speeds, False)}
    keys = design_keys(scales, zetas, speeds)
    shape = (2, len(scales), len(zetas), len(speeds))
    arrs = {n: np.full(shape, math.nan) for n in ("tau1_peak", "tau2_peak", "min_load_margin")}
    status = np.empty(shape, dtype=object)
    results = {}
    for key in keys:
        i, j, k, inter = key
        results[key] = r = runs[key]
        o = design_outputs(r)
        idx = (0 if inter else 1, i, j, k)
        for n in arrs:
            arrs[n][idx] = o[n]
        status[idx] = o["status"]
    batched = sum(1 for r in results.values() if "batched" in (r.integrator or ""))
    return DesignStudy(scales=tuple(scales), zetas=tuple(zetas), speeds=tuple(speeds),
                       results=results, status=status, batched=batched,
                       stiffness=tuple(s * (params.k1 + params.k2) for s in scales), **arrs)


def static_margins(params: Params, scales) -> np.ndarray:
    """(2, n_scales) static wheel-load margins 2 min(N1*, N2*) / (N1* + N2*) [-] of
    :func:`design_params` of ``params`` at each of ``scales`` [-], index 0 with interaction
    (the arm's weight on the suspension, at its operating point on Example 1's line), 1
    without (the vehicle's weight alone): the wheel loads N_i* [N] of the operating point of
    :func:`pinmm.linear.linearize` (which depends neither on the damping nor on the speed,
    v_f = v). The part of the design study's margin that the arm changes by its weight, not
    by its motion."""
    out = np.full((2, len(scales)), math.nan)
    task = example_task(1)
    for i, s in enumerate(scales):
        p = design_params(params, s, DESIGN_ZETAS[0], params.v)
        for ii, inter in enumerate((True, False)):
            loads = linearize(task.with_speed(p.v), p, interaction=inter
                              ).operating_point["wheel_loads"]
            n1, n2 = (float(x) for x in loads)
            out[ii, i] = 2.0 * min(n1, n2) / (n1 + n2)
    return out


def heave_damping_ratios(params: Params, scales, zetas) -> np.ndarray:
    """(n_scales, n_zetas) damping ratios [-] of the vehicle-alone heave mode by
    :func:`pinmm.linear.modes` for :func:`design_params` of ``params`` at each of ``scales``
    [-] and ``zetas`` [-] (the check that the
    grid's c1, c2 give the intended zeta); NaN where no mode is dominated by heave."""
    out = np.full((len(scales), len(zetas)), math.nan)
    for i, s in enumerate(scales):
        for j, z in enumerate(zetas):
            md = modes(None, design_params(params, s, z, params.v))
            heave = [k for k, d in enumerate(md.dominant) if d == "heave"]
            if heave:
                out[i, j] = float(md.damping_ratios[heave[0]])
    return out
