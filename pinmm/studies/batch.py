"""Batched simulation: many servo runs integrated in lockstep.

:func:`run_batch` takes a list of jobs, each a dict of :func:`pinmm.simulate` keyword arguments,
and returns one :class:`pinmm.SimulationResult` per job, in the job order. Jobs the batch can
take are grouped by what they share (the URDF's rigid-body parameters, so one Pinocchio model per
group; interaction; deflection; t_end and dt; the road kind) and integrated together, each
run with its own step (runs of several steps in one lockstep, :func:`pinmm.studies._batch_abm.integrate_abm`):

* the state and kinematics vectorised in numpy over the runs, the dynamics from Pinocchio's
  batched RNEA (``pin.rneaInParallel`` on a ``pin.ModelPool``), the 2x2 Schur solve vectorised
  (:mod:`pinmm.studies._batch_servo`);
* a vectorised fixed-step Adams-Bashforth-Moulton PECE integrator of order 10
  (:mod:`pinmm.studies._batch_abm`; its start-up steps by a vectorised DOP853,
  :mod:`pinmm.studies._batch_dop853`) with the step h = dt / m, m chosen so that omega h <=
  :data:`STEP_OMEGA_H` for the fastest road excitation and h lambda lies inside the method's
  stability region (margin :data:`STABILITY_MARGIN`) for the vehicle's heave and pitch
  eigenvalues lambda; every m-th step lands on a sample, so there is no interpolation, and the
  evaluation after each corrector is that sample's output (two evaluations per step). Error
  guard: a run whose predictor-corrector difference (its local error estimate) exceeds
  :data:`GUARD` times its state's amplitude leaves the batch. The batched runs agree with the
  single path (LSODA at rtol 1e-9, atol 1e-12) to better than 1e-6 of each signal's range
  (tests/test_batch.py; 3.2e-7 at most over the 1000 runs of benchmarks/bench_batch.py);
* the outputs (torques, traction, interaction wrench, wheel loads, energy, servo margin) come
  from the same evaluations (M qdd + h from the three RNEA products, the kinetic energy from
  the model's inertias). A batched result's arrays are views of the batch's arrays.

A run that meets an event the batch does not handle (a wheel load falling to 0: lift-off under
unilateral contact, a negative load under bilateral contact; the servo margin reaching the
impasse threshold; the target leaving the reach; a collapsed step) leaves the batch and is run
again through :func:`pinmm.simulate`, which locates the event and gives the run its own status.
So do the jobs with options the batch does not take (the paper's method, another task than a
:class:`pinmm.StraightLine`, the user's force elements, a prebuilt model -- among them a URDF
arm's (``model=``), which the batch, written for the paper's two joints, does not take (issue
19) --, roads other than harmonic and ISO 8608, ...): their results are exactly the single
path's.
"""

from __future__ import annotations

import math
import time
from functools import lru_cache

import numpy as np

from .._checks import as_vector
from ..errors import InputError
from ..integrate import IMPASSE_TOL
from ..linear import vehicle_alone_matrices
from ..params import Params
from ..results import SimulationResult
from ..results.records import ContactRecord, ServoRecord
from ..road import HarmonicRoad
from ..simulate import MAX_SAMPLES, sampling_grid, simulate
from ..system.model import MobileManipulator
from ..tasks import StraightLine
from ._batch_abm import ORDER, integrate_abm, stable_step
from ._batch_servo import BatchServo, Unsupported, road_kind

__all__ = ["run_batch", "GUARD", "AMPLITUDE_FLOOR", "STEP_OMEGA_H", "STABILITY_MARGIN",
           "BATCH_SIZE", "integrator_name"]

#: The step rule: omega h <= STEP_OMEGA_H [-] (h [s], omega [rad/s]).
STEP_OMEGA_H = 0.25
#: The step keeps h lambda of the vehicle's modes within this fraction of the stability
#: region's boundary (along each eigenvalue's ray) [-].
STABILITY_MARGIN = 0.95
#: Error guard: a run leaves the batch when a step's predictor-corrector difference exceeds
#: GUARD times (the running amplitude of y, psi, dy, dpsi + AMPLITUDE_FLOOR [m, rad, m/s,
#: rad/s]).
GUARD = 1e-5
AMPLITUDE_FLOOR = 1e-4
#: Largest number of runs integrated together (memory: about 8 * 7 * samples bytes per run).
BATCH_SIZE = 1000


def integrator_name(m: int) -> str:
    """The ``integrator`` recorded in a batched result with m steps per sample."""
    return f"ABM{ORDER} PECE (batched, h = dt / {m})"


#: The keyword arguments of a job the batch takes (others send the job to pinmm.simulate).
_KEYS = {"task", "params", "t_end", "dt", "interaction", "elbow", "road", "contact", "rtol",
         "atol", "y0", "deflection", "impasse_tol", "method", "progress", "work_atol",
         "max_samples", "epsilon", "max_iterations", "forces"}
#: The rigid-body parameters: one Pinocchio model per distinct set.
_RIGID = ("m_B", "I_G", "a", "b", "c", "e", "l1", "l2", "m1", "m2", "g")
_WHEEL = ("rear", "front")


def _number(value) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _spec(job: dict):
    """The batch's description of a job, or None when the job goes through pinmm.simulate."""
    if not isinstance(job, dict) or not set(job) <= _KEYS or "task" not in job:
        return None
    if job.get("method", "exact") != "exact":
        return None
    params = job.get("params")
    params = Params() if params is None else params
    task = job["task"]
    if not isinstance(params, Params) or type(task) is not StraightLine:
        return None
    task = task.resolved(params)
    t_end, dt = _number(job.get("t_end", 10.0)), _number(job.get("dt", 0.01))
    if t_end is None or dt is None or not 0 < dt <= t_end:
        return None
    max_samples = job.get("max_samples", MAX_SAMPLES)
    if isinstance(max_samples, bool) or not isinstance(max_samples, (int, np.integer)) \
            or not t_end / dt + 1 <= max_samples:
        return None
    if job.get("forces") not in (None, [], ()):  # the user's force elements
        return None
    eps, iters = _number(job.get("epsilon", 0.01)), job.get("max_iterations", 100)
    if eps is None or not eps > 0 or isinstance(iters, bool) \
            or not isinstance(iters, (int, np.integer)) or iters < 1:
        return None  # options of the paper's method, checked by pinmm.simulate
    interaction = job.get("interaction", True)
    elbow = job.get("elbow", 1)
    if not isinstance(interaction, (bool, np.bool_)) or isinstance(elbow, bool) \
            or elbow not in (1, -1):
        return None
    contact = job.get("contact", "unilateral")
    contact = "unilateral" if contact is None else contact
    deflection = job.get("deflection", "small_angle")
    if contact not in ("unilateral", "bilateral") or deflection not in ("small_angle", "exact"):
        return None
    impasse_tol = _number(job.get("impasse_tol", IMPASSE_TOL))
    if impasse_tol is None or not 0 < impasse_tol < 1:
        return None
    road = job.get("road")
    road = HarmonicRoad(params.U0, params.wavelength) if road is None else road
    kind = road_kind(road)
    if kind is None:
        return None
    if kind == "harmonic" and road.U0 != 0.0 and params.v > 0.0 \
            and params.v / road.wavelength > 0.5 / dt:
        return None  # pinmm.simulate refuses it with its message
    try:
        y0 = np.zeros(4) if job.get("y0") is None else as_vector(job["y0"], "y0", 4)
    except InputError:
        return None
    band = (road.n_min, road.n_max, road.n_harmonics) if kind == "iso8608" else None
    key = (tuple(getattr(params, n) for n in _RIGID), bool(interaction), deflection,
           t_end, dt, kind, band, impasse_tol)
    return key, {"params": params, "task": task, "elbow": int(elbow), "road": road,
                 "contact": contact, "y0": y0, "t_end": t_end, "dt": dt,
                 "interaction": bool(interaction), "deflection": deflection,
                 "impasse_tol": impasse_tol}


def run_batch(jobs, guard: float = GUARD,
              batch_size: int = BATCH_SIZE) -> list[SimulationResult]:
    """Simulate every job, batching those that can be integrated together.

    Args:
        jobs: a list of dicts of :func:`pinmm.simulate` keyword arguments (``task``,
            ``params``, ``t_end``, ``dt``, ``interaction``, ``elbow``, ``road``, ``contact``,
            ``y0``, ``deflection``, ``impasse_tol``, ``rtol``, ``atol``, ...).
        guard: the error guard of the batched integrator (:data:`GUARD`); the jobs' own
            ``rtol``, ``atol`` are those of the single path, used for the jobs that go through
            it.
        batch_size: the largest number of runs integrated together.

    Returns:
        One :class:`pinmm.SimulationResult` per job, in the job order. A batched result has
        ``integrator`` = "ABM10 PECE (batched, h = dt / m)", ``rtol`` = ``guard`` and
        ``atol`` = ``guard`` * :data:`AMPLITUDE_FLOOR` (the error guard's bounds), ``nfev`` of
        its own run and ``wall_time`` its share of its batch's time [s].
    """
    if not isinstance(jobs, (list, tuple)):
        raise InputError(f"jobs must be a list of dicts of pinmm.simulate keyword arguments, "
                         f"got {type(jobs).__name__}")
    if not 0 < guard < 1:
        raise InputError(f"guard = {guard!r} is invalid: must lie in (0, 1)")
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise InputError(f"batch_size = {batch_size!r} is invalid: must be an integer >= 1")
    results: list = [None] * len(jobs)
    groups: dict = {}
    for i, job in enumerate(jobs):
        spec = _spec(job)
        if spec is not None:
            key, spec = spec
            spec["substeps"] = _substeps(spec, spec["dt"])
            groups.setdefault(key, []).append((i, spec))
    for members in groups.values():
        for j in range(0, len(members), batch_size):
            chunk = members[j:j + batch_size]
            try:
                out = _run_group([s for _, s in chunk], guard)
            except Unsupported:
                continue
            for (i, _), res in zip(chunk, out):
                results[i] = res
    for i, job in enumerate(jobs):
        if results[i] is None:
            results[i] = simulate(**{"progress": False, **job})
    return results


@lru_cache(maxsize=4096)
def _vehicle_modes(p: Params) -> np.ndarray:
    """Eigenvalues [1/s] of the vehicle alone on its suspension (heave and pitch, small
    motions about psi = 0): those of :func:`pinmm.linear.vehicle_alone_matrices`' A."""
    return np.linalg.eigvals(vehicle_alone_matrices(p)[0])


@lru_cache(maxsize=4096)
def _stable_h(modes: tuple, h_max: float) -> float:
    """STABILITY_MARGIN times the stable step [s] for the vehicle eigenvalues ``modes``."""
    return STABILITY_MARGIN * stable_step(modes, ORDER, h_max / STABILITY_MARGIN)


def _substeps(spec: dict, dt: float) -> int:
    """Steps per sampling interval m (h = dt / m) of one run: omega h <= STEP_OMEGA_H for the
    fastest road excitation omega = 2 pi v / (shortest wavelength), and h lambda inside the
    integrator's stability region, with the margin STABILITY_MARGIN, for the vehicle's heave
    and pitch eigenvalues lambda."""
    p, road = spec["params"], spec["road"]
    shortest = road.wavelength if road_kind(road) == "harmonic" else 1.0 / road.n_max
    omega = 2.0 * math.pi * p.v / shortest
    h_stab = _stable_h(tuple(complex(x) for x in _vehicle_modes(p)), dt)
    return max(1, math.ceil(dt * omega / STEP_OMEGA_H - 1e-12), math.ceil(dt / h_stab - 1e-12))


def _run_group(specs: list, guard: float) -> list:
    """Integrate runs that share the model, options and grid; None for those that left."""
    start = time.perf_counter()
    first = specs[0]
    grid = sampling_grid(first["t_end"], first["dt"])
    if grid.size < 2 or not np.allclose(np.diff(grid), first["dt"], rtol=1e-9, atol=0):
        raise Unsupported("the batch needs t_end to be a whole number of sampling intervals")
    mm = MobileManipulator(first["params"], deflection=first["deflection"])
    out: list = [None] * len(specs)
    s0 = np.array([np.concatenate([s["y0"], np.zeros(3)]) for s in specs])
    rhs = BatchServo(mm, specs, first["interaction"], first["deflection"],
                     first["impasse_tol"])
    bad0 = rhs.set_reference(s0)
    keep = np.nonzero(~bad0)[0]
    if not keep.size:
        return out
    if bad0.any():
        rhs = BatchServo(mm, [specs[i] for i in keep], first["interaction"],
                         first["deflection"], first["impasse_tol"])
        rhs.set_reference(s0[keep])
    m = np.array([specs[i]["substeps"] for i in keep])  # each run's own step dt / m
    Y, extras, left, nfev, _ = integrate_abm(rhs, rhs.full, s0[keep], grid, m, ORDER, guard,
                                          AMPLITUDE_FLOOR)
    wall = (time.perf_counter() - start) / len(specs)
    for r in np.nonzero(~left)[0]:
        F = {k: v[r] for k, v in extras.items()}  # views of the batch's arrays
        if not (np.isfinite(Y[r]).all() and all(np.isfinite(v).all() for k, v in F.items()
                                                 if k != "det" or first["interaction"])):
            continue
        i = keep[r]
        out[i] = _result(specs[i], rhs, r, grid, Y[r], F, int(nfev[r]), wall, guard,
                         specs[i]["substeps"])
    return out


def _result(spec: dict, rhs: BatchServo, r: int, grid: np.ndarray, S: np.ndarray, F: dict,
            nfev: int, wall: float, guard: float, m: int) -> SimulationResult:
    """The SimulationResult of one finished batched run (the fields pinmm.simulate fills)."""
    p, task = spec["params"], spec["task"]
    t = grid.copy()
    Fs = F["F"]
    loads = F["loads"]
    Xd = task.v_f * t * task.direction[0]
    des = np.column_stack([Xd, task.alpha * Xd + task.beta])
    ee = F["ee"]
    work = S[:, 4] + S[:, 5] + S[:, 6]
    return SimulationResult(
        t=t, q=F["q"], qd=F["qd"], qdd=F["qdd"], tau1=F["tau"][:, 0], tau2=F["tau"][:, 1],
        traction=F["f"], fx=F["wrench"][:, 0], fy=F["wrench"][:, 1], suspension_forces=Fs,
        wheel_loads=loads, ee=ee, desired=des, ee_error=np.linalg.norm(ee - des, axis=1),
        work=work, energy=F["energy"], params=p, task=task, interaction=spec["interaction"],
        elbow=spec["elbow"], method="exact", dt=spec["dt"], t_end=spec["t_end"], rtol=guard,
        atol=guard * AMPLITUDE_FLOOR, y0=np.asarray(spec["y0"], dtype=float), status="finished",
        message=f"reached t_end = {spec['t_end']:g} s", lift_off=None, nfev=nfev,
        wall_time=wall, road=spec["road"], deflection=spec["deflection"],
        integrator=integrator_name(m), work_atol=guard * AMPLITUDE_FLOOR,
        stop_time=None, impasse_tol=spec["impasse_tol"], forces=(),
        contact=(ContactRecord.from_events(np.ones((t.size, 2), dtype=bool), F["heights"], (),
                                           float(t[-1]))
                 if spec["contact"] == "unilateral" else None),
        servo=ServoRecord(F["det"] / rhs.det0[r]) if spec["interaction"] else None)
