"""Example 3 of :func:`pinmm.apps.report.reproduce`'s report: a UR5 on a field vehicle carrying
a level tray (issue 19, MODEL.md "Real arms from a URDF").

* Vehicle: ``Params(m_B=60, I_G=8, a=1.0, b=0.5, c=0.1, e=0.25, k1=6000, k2=6000, c1=300,
  c2=300)`` (:data:`FIELD_VEHICLE`); ``v = v_f`` set per run; g = 9.81 m/s^2 is Table I's;
  ``l1, l2, m1, m2`` are Table I's and ignored (the arm is the URDF's); ``U0, wavelength``
  only describe the harmonic road (:data:`HARMONIC`).
* Arm: the UR5 of example-robot-data (:data:`UR5_URDF`), shoulder_lift_joint, elbow_joint,
  wrist_1_joint active, the other three locked at 0, mounted with roll -pi/2 at (c, e) of {B},
  end effector tool0 (:data:`UR5_ARM`).
* Task: the line Y = :data:`LINE_Y` m at v = v_f = :data:`SPEED` m/s, the tool angle held at
  :func:`level_tool_angle` (tool0's y-axis up, so that a tray in tool0's x-z plane is level).
* Roads: ISO 8608 class C, seed 0, the band of the report's real-roads section
  (:data:`pinmm.apps.report.definitions.ISO_BAND`), and the harmonic road U0 = 0.02 m,
  wavelength 0.5 m.
* Runs (:data:`T_END` s, exact method, unilateral contact): the servo (the tool angle held
  exactly) on both roads, the kinematic-base computed-torque controller (per-joint gains
  :data:`GAINS`, the URDF's effort limits as torque limits) on both roads, and a servo speed
  sweep (:data:`SWEEP_SPEEDS`, v = v_f) on both roads; where the grid brackets a limit the
  speed is bisected (:data:`BISECT_STEPS` runs).

:func:`start` queues the runs on the report's pool, :func:`finish` collects them into the
numbers (``numbers["example3"]``) and draws the figures, :func:`section` writes the report's
section from the numbers. Without example-robot-data the numbers say so
(``{"available": False, "reason": ...}``) and the section is one line naming
``pip install 'pinmm[robots]'``.
"""

from __future__ import annotations

import functools
import math
from concurrent.futures import Executor, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ...control import ComputedTorque
from ...errors import ModelFileNotFoundError
from ...params import Params
from ...road import HarmonicRoad, ISO8608Road
from ... import Arm, MobileManipulator, example_robot_urdf
from ...tasks import StraightLine
from .definitions import ISO_BAND
from .runs import log
from .text import fmt, markdown_table

__all__ = ["EXAMPLE3_SECTION", "FIELD_VEHICLE", "UR5_URDF", "UR5_ARM", "LINE_Y", "SPEED",
           "HARMONIC", "ISO_CLASS", "ISO_SEED", "T_END", "TRANSIENT", "SWEEP_SPEEDS",
           "BISECT_STEPS", "GAINS", "ROADS", "TORQUE_FIGURE", "SPEED_FIGURE", "ur5_arm",
           "field_params", "road", "model", "level_tool_angle", "task", "run_job", "start",
           "finish", "wrist_distal", "example3_numbers", "first_reached", "section"]

#: The report's section title.
EXAMPLE3_SECTION = "Example 3: a UR5 on a field vehicle"
#: The field vehicle (the other fields Table I's: see the module docstring).
FIELD_VEHICLE = dict(m_B=60.0, I_G=8.0, a=1.0, b=0.5, c=0.1, e=0.25, k1=6000.0, k2=6000.0,
                     c1=300.0, c2=300.0)
#: The UR5's URDF in example-robot-data.
UR5_URDF = "ur_description/urdf/ur5_robot.urdf"
#: :meth:`pinmm.Arm.from_urdf`'s arguments for the UR5.
UR5_ARM = dict(joints=("shoulder_lift_joint", "elbow_joint", "wrist_1_joint"),
               end_effector="tool0",
               locked={"shoulder_pan_joint": 0.0, "wrist_2_joint": 0.0, "wrist_3_joint": 0.0},
               mount_rpy=(-math.pi / 2, 0.0, 0.0))
#: The tray's line Y = LINE_Y [m] in {S} (alpha = 0).
LINE_Y = 0.75
#: v = v_f [m/s] of the runs at one speed.
SPEED = 0.5
#: The harmonic road: U0 [m], wavelength [m].
HARMONIC = {"U0": 0.02, "wavelength": 0.5}
#: The ISO 8608 road: class and phase seed (band ISO_BAND [cycles/m], 2000 harmonics).
ISO_CLASS, ISO_SEED = "C", 0
#: Duration of every run [s], and the start-up transient [s] left out of the peaks (the arm's
#: weight settles the vehicle from y = psi = 0: damping ratio ~0.3 at ~1.9 Hz).
T_END, TRANSIENT = 3.0, 1.5
#: The servo speed sweep [m/s] (v = v_f) per road: the ISO road's runs cost about five times
#: the harmonic road's (its 2000 harmonics at every evaluation), so its grid stops at 2 m/s.
SWEEP_SPEEDS = {"iso8608": (0.5, 1.0, 2.0), "harmonic": (0.5, 1.0, 2.0, 4.0)}
#: Bisection runs per bracketed limit.
BISECT_STEPS = 4
#: Computed-torque gains per joint: kp = w^2 [1/s^2], kd = 2 w [1/s] (critically damped) with
#: w = 20, 20, 40 rad/s (the wrist, light, faster).
GAINS = {"kp": (400.0, 400.0, 1600.0), "kd": (40.0, 40.0, 80.0)}
#: The roads, in the report's order.
ROADS = ("iso8608", "harmonic")
ROAD_LABELS = {"iso8608": f"ISO 8608 class {ISO_CLASS}", "harmonic": "harmonic"}
#: The figures.
TORQUE_FIGURE = "fig_example3_torques.png"
SPEED_FIGURE = "fig_example3_speed.png"
#: The runs the figures draw (keys of :func:`start`'s futures): servo and controller at SPEED.
_FIGURE_RUNS = tuple((kind, rn, SPEED) for rn in ROADS for kind in ("servo", "controller"))


# ------------------------------------------------------------------------------ the system
@functools.lru_cache(maxsize=1)
def ur5_arm() -> Arm:
    """The UR5 of :data:`UR5_URDF` as :data:`UR5_ARM` (read once per process).

    Raises:
        ModelFileNotFoundError: example-robot-data is not installed (``pip install
            'pinmm[robots]'``).
    """
    return Arm.from_urdf(example_robot_urdf(UR5_URDF), **UR5_ARM)


def field_params(v: float = SPEED) -> Params:
    """:data:`FIELD_VEHICLE` at v = v_f = ``v`` [m/s], with the harmonic road's U0 and
    wavelength."""
    return Params(**FIELD_VEHICLE, **HARMONIC, v=float(v), v_f=float(v))


def road(name: str):
    """The road ``name`` of :data:`ROADS`: the ISO 8608 class C road (seed 0, band
    ISO_BAND) or the harmonic road of :data:`HARMONIC`."""
    if name == "iso8608":
        return ISO8608Road(ISO_CLASS, seed=ISO_SEED, n_min=ISO_BAND[0], n_max=ISO_BAND[1])
    return HarmonicRoad(**HARMONIC)


def model(road_name: str, v: float = SPEED) -> MobileManipulator:
    """The UR5 on the field vehicle at v = v_f = ``v`` [m/s] on road ``road_name``."""
    return MobileManipulator(field_params(v), arm=ur5_arm(), road=road(road_name))


def level_tool_angle(mm: MobileManipulator) -> float:
    """phi_d [rad] in {S} at which tool0's y-axis points up (+Y of {S}) on the model ``mm``
    (the UR5 of :func:`model`): with wrist_2 locked
    at 0, tool0's z-axis (the flange normal) is along -Z, so its x- and z-axes span a level
    plane, the tray's. Computed at the arm's zero joint angles on the level vehicle: the active
    axes are parallel to Z, so tool0's in-plane axes turn together and phi_d is that
    configuration's tool angle plus the angle from tool0's y-axis to +Y."""
    import pinocchio as pin

    q = np.zeros(mm.nv)
    data = mm.model.createData()
    pin.framesForwardKinematics(mm.model, data, q)
    R = data.oMf[mm.model.getFrameId(mm.arm.end_effector)].rotation
    ay = math.atan2(R[1, 1], R[0, 1])  # tool0's y-axis in the X-Y plane of {S}
    phi = mm.tool_angle(q) + math.pi / 2 - ay
    return float(math.remainder(phi, 2 * math.pi))


def task(tool_angle: float, v: float = SPEED) -> StraightLine:
    """The tray's line Y = LINE_Y at v_f = ``v`` [m/s], the tool angle held at ``tool_angle``
    [rad]."""
    return StraightLine(0.0, LINE_Y, float(v), tool_angle=float(tool_angle))


#: The integrator of Example 3's controlled runs: VODE's Adams method, simulate's default under
#: a controller when the section was added, so that its numbers stay those of that report
#: (the default is AdamsNewton since: the two differ by up to 6e-8 relative in the peak torques,
#: about 1.5e-10 N m, within both runs' integration error).
CONTROL_INTEGRATOR = "Adams"


def run_job(job):
    """One run of Example 3: ``job`` = (road name, v [m/s], tool angle [rad], controlled):
    the servo, or (controlled) the kinematic-base computed torque with :data:`GAINS` and the
    URDF's effort limits. Returns the :class:`pinmm.SimulationResult`."""
    from ...simulate import simulate

    road_name, v, phi, controlled = job
    mm = model(road_name, v)
    kw = {}
    if controlled:
        kw = dict(controller=ComputedTorque(GAINS["kp"], GAINS["kd"], base="kinematic"),
                  torque_limits=ur5_arm().effort_limits, integrator=CONTROL_INTEGRATOR)
    return simulate(task(phi, v), mm.params, t_end=T_END, model=mm, progress=False, **kw)


def _submit(pool, job):
    if pool is None:
        return _Done(run_job(job))
    return pool.submit(run_job, job)


class _Done:
    """A finished 'future' of a run made in this process."""

    def __init__(self, value):
        self._value = value

    def result(self):
        return self._value


# ------------------------------------------------------------------------------ the pipeline
def start(pool: Executor | None, progress: bool = False) -> dict:
    """Queue Example 3's runs on ``pool`` (None: run them here, now); ``progress``: a message
    on stderr. Returns the pending state for :func:`finish`: {"phi", "limits", "futures": {key: future}}, or {"reason": why}
    when the UR5 is not to be had (example-robot-data missing)."""
    try:
        mm = model("harmonic")
    except ModelFileNotFoundError as exc:
        return {"reason": str(exc)}
    phi = level_tool_angle(mm)
    jobs = {}
    for rn in ROADS:
        jobs[("servo", rn, SPEED)] = (rn, SPEED, phi, False)
        jobs[("controller", rn, SPEED)] = (rn, SPEED, phi, True)
        for v in SWEEP_SPEEDS[rn]:
            jobs.setdefault(("servo", rn, v), (rn, v, phi, False))
    log(progress, f"example 3 (UR5): {len(jobs)} runs of {T_END:g} s")
    return {"phi": phi, "limits": tuple(mm.arm.effort_limits),
            "futures": {k: _submit(pool, j) for k, j in jobs.items()}}


def finish(pending: dict, out: Path, pool: Executor | None = None) -> tuple[dict, dict]:
    """(numbers, files) of Example 3: the runs of ``pending`` (:func:`start`) collected (and
    the limits bisected), ``numbers["example3"]``'s dict, and the figures written into ``out``
    (name -> path; none when unavailable). With a ``pool`` the bisection's runs and the two
    figures are made on it (the two roads' bisections at once), without one here."""
    if "reason" in pending:
        return {"available": False, "reason": pending["reason"]}, {}
    runs = {k: f.result() for k, f in pending["futures"].items()}
    phi, limits = pending["phi"], pending["limits"]

    def peak_at(rn, v):
        return _peak_ratio(_submit(pool, (rn, v, phi, False)).result(), limits)

    def bisect(rn):
        ratios = [_peak_ratio(runs[("servo", rn, v)], limits) for v in SWEEP_SPEEDS[rn]]
        return first_reached(SWEEP_SPEEDS[rn], ratios, lambda v: peak_at(rn, v))

    if pool is None:
        sweeps = {rn: bisect(rn) for rn in ROADS}
    else:  # each road's bisection waits on its own runs: the roads in turn would be serial
        with ThreadPoolExecutor(max_workers=len(ROADS)) as threads:
            sweeps = dict(zip(ROADS, threads.map(bisect, ROADS)))
    nums = example3_numbers(runs, sweeps, phi, limits)
    shown = {k: runs[k] for k in _FIGURE_RUNS}  # only these go to the pool's worker
    jobs = [(draw, out / name, shown, nums) for name, draw in ((TORQUE_FIGURE, _torque_figure),
                                                               (SPEED_FIGURE, _speed_figure))]
    paths = ([_draw(j) for j in jobs] if pool is None else
             [f.result() for f in [pool.submit(_draw, j) for j in jobs]])
    return nums, {p.name: p for p in paths}


def _draw(job) -> Path:
    """One figure of Example 3: ``job`` = (figure function, path, runs, numbers)."""
    draw, path, runs, nums = job
    return draw(path, runs, nums)


# ------------------------------------------------------------------------------ the numbers
def _torques(r) -> np.ndarray:
    """(N, 3) the actuator torques [N m]."""
    return np.column_stack([r.tau1, r.tau2, r.arm.tau3])


def _window(r) -> np.ndarray:
    return r.t >= TRANSIENT - 1e-12


def _peak_ratio(r, limits) -> list:
    """max |tau_i| / limit_i [-] over t >= TRANSIENT, per joint."""
    peak = np.max(np.abs(_torques(r)[_window(r)]), axis=0)
    return [float(p / lim) for p, lim in zip(peak, limits)]


def first_reached(speeds, ratios, peak_at, steps: int = BISECT_STEPS) -> dict:
    """The lowest speed of the grid ``speeds`` [m/s] at which each joint's ratio
    max |tau_i| / limit_i (``ratios``: one list of 3 per speed) reaches 1, bracketed: between
    the speed before and it, bisected ``steps`` times with ``peak_at(v)`` (the 3 ratios at v).
    Returns {"speeds_m_s", "peak_ratio", "first_reached_m_s" (per joint: the bisected
    bracket's upper end, or None when the grid never reaches the limit), "bracket_m_s"
    (per joint: [low, high] or None), "below_grid" (per joint: reached at the grid's lowest
    speed already)}."""
    ratios = [list(map(float, r)) for r in ratios]
    n = len(ratios[0])
    reached, brackets, below = [None] * n, [None] * n, [False] * n
    cache: dict = {}
    for j in range(n):
        k = next((i for i, r in enumerate(ratios) if r[j] >= 1.0), None)
        if k is None:
            continue
        if k == 0:
            reached[j], brackets[j], below[j] = float(speeds[0]), [None, float(speeds[0])], True
            continue
        lo, hi = float(speeds[k - 1]), float(speeds[k])
        for _ in range(steps):
            mid = 0.5 * (lo + hi)
            if mid not in cache:
                cache[mid] = peak_at(mid)
            lo, hi = (lo, mid) if cache[mid][j] >= 1.0 else (mid, hi)
        reached[j], brackets[j] = hi, [lo, hi]
    return {"speeds_m_s": [float(v) for v in speeds], "peak_ratio": ratios,
            "first_reached_m_s": reached, "bracket_m_s": brackets, "below_grid": below,
            "bisection_speeds_m_s": sorted(cache)}


def _lift_off(r) -> dict:
    ev = [e for e in r.contact.events if e[2] == "lift-off"]
    return {"count": len(ev), "first_time_s": None if not ev else float(ev[0][0]),
            "airborne_time_s": [float(a) for a in r.contact.airborne_time],
            "min_wheel_load_n": [float(x) for x in np.min(r.wheel_loads, axis=0)]}


def _run_numbers(r, limits) -> dict:
    tau, w = _torques(r), _window(r)
    err = r.arm.tool_angle_error
    d = {"status": r.status,
         "peak_torque_n_m": [float(x) for x in np.max(np.abs(tau[w]), axis=0)],
         "peak_torque_whole_run_n_m": [float(x) for x in np.max(np.abs(tau), axis=0)],
         "peak_ratio": _peak_ratio(r, limits),
         "torque_t0_n_m": [float(x) for x in tau[0]],
         "tool_angle_error_max_rad": float(np.max(np.abs(err))),
         "tool_angle_error_rms_rad": float(np.sqrt(np.mean(err[w] ** 2))),
         "ee_error_max_m": float(np.max(r.ee_error)),
         "lift_off": _lift_off(r)}
    if r.controller is not None:
        d["saturated_fraction"] = float(np.mean(np.any(r.controller.saturated, axis=1)))
    return d


def wrist_distal(q) -> dict:
    """The bodies beyond wrist_1 (wrist_2 and wrist_3 locked: one rigid body) at the state q
    (nq,): {"mass_kg", "com_offset_m": (X, Y) [m] in {S} of their centre of mass from the
    wrist_1 joint, "shoulder_to_tool_m": (X, Y) [m] in {S} of tool0 from the
    shoulder_lift joint}."""
    import pinocchio as pin

    mm = model("harmonic")
    m, data = mm.model, mm.model.createData()
    pin.forwardKinematics(m, data, np.asarray(q, dtype=float))
    j = m.getJointId(UR5_ARM["joints"][-1])
    bodies = [k for k in range(j, m.njoints)]
    mass = sum(m.inertias[k].mass for k in bodies)
    com = sum(m.inertias[k].mass * data.oMi[k].act(m.inertias[k].lever) for k in bodies) / mass
    off = com - data.oMi[j].translation
    reach = (mm.end_effector(np.asarray(q, dtype=float))
             - data.oMi[m.getJointId(UR5_ARM["joints"][0])].translation[:2])
    return {"mass_kg": float(mass), "com_offset_m": [float(off[0]), float(off[1])],
            "shoulder_to_tool_m": [float(reach[0]), float(reach[1])]}


def example3_numbers(runs: dict, sweeps: dict, phi: float, limits) -> dict:
    """``numbers["example3"]`` from the ``runs`` (key (kind, road, v)), the ``sweeps``
    (:func:`first_reached` per road), the tool angle ``phi`` = phi_d [rad] and the effort
    ``limits`` [N m]."""
    arm = ur5_arm()
    d = {"available": True,
         "vehicle": dict(FIELD_VEHICLE),
         "arm": {"urdf": UR5_URDF, "joints": list(arm.joints),
                 "locked_rad": dict(arm.locked), "mount_rpy_rad": list(arm.mount_rpy),
                 "end_effector": arm.end_effector, "mass_kg": float(arm.mass),
                 "effort_limits_n_m": [float(x) for x in limits]},
         "task": {"alpha": 0.0, "beta_m": LINE_Y, "v_m_s": SPEED, "tool_angle_rad": phi},
         "roads": {"iso8608": {"class": ISO_CLASS, "seed": ISO_SEED,
                               "band_cycles_per_m": list(ISO_BAND)},
                   "harmonic": {"U0_m": HARMONIC["U0"],
                                "wavelength_m": HARMONIC["wavelength"]}},
         "t_end_s": T_END, "window_s": [TRANSIENT, T_END],
         "gains": {"kp_1_s2": list(GAINS["kp"]), "kd_1_s": list(GAINS["kd"])},
         "servo": {rn: _run_numbers(runs[("servo", rn, SPEED)], limits) for rn in ROADS},
         "controller": {rn: _run_numbers(runs[("controller", rn, SPEED)], limits)
                        for rn in ROADS},
         "speed_sweep": {}}
    d["wrist_distal"] = wrist_distal(runs[("servo", ROADS[0], SPEED)].q[0])
    for rn in ROADS:
        s = dict(sweeps[rn])
        s["lift_off"] = [_lift_off(runs[("servo", rn, v)]) for v in SWEEP_SPEEDS[rn]]
        d["speed_sweep"][rn] = s
    return d


# ------------------------------------------------------------------------------ the report
def _noise(values, scale: float) -> bool:
    """:func:`pinmm.plots.rounding_noise`, imported when called: pinmm.plots imports
    matplotlib, which ``import pinmm.cli`` (its parser imports the report) must not."""
    from ...plots import rounding_noise as noise

    return noise(values, scale)


def _ms(x: float) -> str:
    """x [rad or m] in milli-units, or "0 (rounding)" at most 1e-12 (NOISE_REL) of 1."""
    return "0 (rounding)" if _noise([x], 1.0) else fmt(x * 1e3)


def _torque(t: float, limit: float) -> str:
    return "0 (rounding)" if _noise([t], limit) else fmt(t)


def _pct(ratio: float) -> str:
    return "0 %" if _noise([ratio], 1.0) else f"{fmt(100 * ratio)} %"


def _lift_text(lo: dict) -> str:
    if not lo["count"]:
        return "none"
    when = " (in the start-up transient)" if lo["first_time_s"] < TRANSIENT else ""
    return (f"{lo['count']} (first at t = {fmt(lo['first_time_s'])} s{when}; airborne rear "
            f"{fmt(lo['airborne_time_s'][0])} s, front {fmt(lo['airborne_time_s'][1])} s)")


def section(numbers: dict) -> list[str]:
    """The report's lines of Example 3 from ``numbers["example3"]`` (empty without it)."""
    ex = numbers.get("example3")
    if not ex:
        return []
    if not ex.get("available"):
        return [f"Not run: the UR5's URDF is not installed (`pip install 'pinmm[robots]'` "
                f"installs example-robot-data): {ex.get('reason', '')}"]
    arm, lim = ex["arm"], ex["arm"]["effort_limits_n_m"]
    names = arm["joints"]
    v = ex["vehicle"]
    lines = [
        f"A UR5 ({arm['urdf']} of example-robot-data, {fmt(arm['mass_kg'])} kg) on a field "
        "vehicle: " + ", ".join(f"{k} = {fmt(x)}" for k, x in v.items())
        + " (SI; g Table I's; l1, l2, m1, m2 ignored: the arm is the URDF's). Active joints "
        + ", ".join(names) + "; " + ", ".join(f"{k} = {fmt(x)}" for k, x in
                                               arm["locked_rad"].items())
        + " rad locked; mounted at (c, e) of {B} with roll -pi/2; end effector "
        f"{arm['end_effector']}. Task: a level tray on Y = {fmt(ex['task']['beta_m'])} m at "
        f"v = v_f = {fmt(ex['task']['v_m_s'])} m/s, the tool angle held at phi_d = "
        f"{fmt(ex['task']['tool_angle_rad'])} rad (tool0's x-axis backward): tool0's y-axis "
        "up, so that its x-z plane "
        "(the flange normal z is horizontal, along -Z, with wrist_2 at 0) is level. Roads: "
        f"ISO 8608 class {ex['roads']['iso8608']['class']} (seed "
        f"{ex['roads']['iso8608']['seed']}, band "
        f"{fmt(ex['roads']['iso8608']['band_cycles_per_m'][0])}-"
        f"{fmt(ex['roads']['iso8608']['band_cycles_per_m'][1])} cycles/m) and the harmonic "
        f"road U0 = {fmt(ex['roads']['harmonic']['U0_m'])} m, wavelength "
        f"{fmt(ex['roads']['harmonic']['wavelength_m'])} m. Runs of {fmt(ex['t_end_s'])} s "
        "(exact method, unilateral contact) from y = psi = 0; the peaks are over t = "
        f"{fmt(ex['window_s'][0])} to {fmt(ex['window_s'][1])} s, past the start-up "
        "transient (the arm's weight settling the vehicle). Effort limits from the URDF: "
        + ", ".join(f"{n} {fmt(x)} N m" for n, x in zip(names, lim)) + ".",
        ""]
    rows = []
    for rn in ROADS:
        for kind, label in (("servo", "servo"), ("controller", "computed torque (kinematic)")):
            r = ex[kind][rn]
            lo = r["lift_off"]
            rows.append((ROAD_LABELS[rn], label)
                        + tuple(_torque(t, lim[j]) if _noise([q], 1.0) else
                                f"{fmt(t)} ({_pct(q)})" for j, (t, q) in
                                enumerate(zip(r["peak_torque_n_m"], r["peak_ratio"])))
                        + (_ms(r["tool_angle_error_max_rad"]), _ms(r["ee_error_max_m"]),
                           _lift_text(lo)))
    lines += [markdown_table(rows, ("road", "arm driven by",
                                    *(f"max abs {n} [N m] (of limit)" for n in names),
                                    "max abs tool-angle error [mrad]",
                                    "max end-effector error [mm]",
                                    "lift-offs (rear / front airborne)")), ""]
    sw = ex["speed_sweep"]
    parts, lifts = [], []
    for rn in ROADS:
        s = sw[rn]
        grid = s["speeds_m_s"]
        for j, n in enumerate(names):
            if s["first_reached_m_s"][j] is None and all(
                    _noise([r[j]], 1.0) for r in s["peak_ratio"]):
                parts.append(f"{ROAD_LABELS[rn]}, {n}: never (zero to rounding at every "
                             "speed)")
            elif s["first_reached_m_s"][j] is None:
                best = max(range(len(grid)), key=lambda i: s["peak_ratio"][i][j])
                parts.append(f"{ROAD_LABELS[rn]}, {n}: not reached up to {fmt(grid[-1])} m/s "
                             f"(at most {_pct(s['peak_ratio'][best][j])} of the limit, at "
                             f"{fmt(grid[best])} m/s)")
            elif s["below_grid"][j]:
                parts.append(f"{ROAD_LABELS[rn]}, {n}: reached at the grid's lowest speed "
                             f"{fmt(grid[0])} m/s already")
            else:
                lo, hi = s["bracket_m_s"][j]
                parts.append(f"{ROAD_LABELS[rn]}, {n}: first reached between {fmt(lo)} and "
                             f"{fmt(hi)} m/s (bisected)")
        lifts.append(f"{ROAD_LABELS[rn]} (grid {', '.join(fmt(x) for x in grid)} m/s): "
                     + ", ".join(f"{fmt(v)} m/s {_lift_text(lo)}"
                                 for v, lo in zip(grid, s["lift_off"])))
    cc = ex["controller"]
    g = ex["gains"]
    wc = ex["wrist_distal"]
    lines += [
        f"- **Torques against the limits.** Servo (the tool angle held exactly): the largest "
        "torque is "
        + "; ".join(f"{ROAD_LABELS[rn]} " + ", ".join(
            f"{n} {_pct(q)}" for n, q in zip(names, ex["servo"][rn]["peak_ratio"]))
            for rn in ROADS)
        + " of the URDF's effort limit."
        + ("" if not all(_noise([ex["servo"][rn]["peak_ratio"][2]], 1.0) for rn in ROADS) else
           " The wrist's torque is zero to rounding in the servo runs: the bodies beyond "
           f"wrist_1 ({fmt(wc['mass_kg'])} kg, wrist_2 and wrist_3 locked) are one rigid "
           "body that neither turns nor accelerates (its point and angle are held, the speed "
           "is constant), so only its weight acts, and at this phi_d its centre of mass is "
           f"{fmt(abs(wc['com_offset_m'][1]) * 1e3)} mm "
           f"{'below' if wc['com_offset_m'][1] < 0 else 'above'} the wrist_1 axis, "
           + ("on its vertical (the horizontal offset zero to rounding)." if
              _noise([wc["com_offset_m"][0]], 1.0) else
              f"{fmt(abs(wc['com_offset_m'][0]) * 1e3)} mm off its vertical.")),
        "- **Why the limits are far.** tool0 carries no payload (the tray and its load are not "
        "modelled) and the arm is folded: tool0 is "
        f"{fmt(abs(wc['shoulder_to_tool_m'][0]))} m "
        f"{'behind' if wc['shoulder_to_tool_m'][0] < 0 else 'ahead of'} and "
        f"{fmt(wc['shoulder_to_tool_m'][1])} m above the shoulder_lift axis at t = 0, so the "
        "shoulder and elbow carry little more than the arm's own weight (at t = 0: "
        + ", ".join(f"{n} {fmt(t)} N m" for n, t in
                    zip(names[:2], ex["servo"][ROADS[0]]["torque_t0_n_m"][:2]))
        + ") and the road's motion adds at most "
        + fmt(max(abs(ex["servo"][rn]["peak_torque_n_m"][j])
                  - abs(ex["servo"][rn]["torque_t0_n_m"][j])
                  for rn in ROADS for j in range(2)))
        + f" N m to a peak at {fmt(ex['task']['v_m_s'])} m/s.",
        f"- **Speed at which each limit is first reached** (servo runs, v = v_f; a bracketed "
        f"limit is bisected {BISECT_STEPS} times): " + "; ".join(parts) + ". Lift-offs: "
        + "; ".join(lifts) + ".",
        "- **Tool-angle error under control.** Computed torque with a kinematic base (the "
        "vehicle's acceleration unknown to the controller), kp = "
        + "/".join(fmt(x) for x in g["kp_1_s2"]) + " 1/s^2, kd = "
        + "/".join(fmt(x) for x in g["kd_1_s"]) + " 1/s per joint, the effort limits as "
        "torque limits: max |phi - phi_d| "
        + ", ".join(f"{_ms(cc[rn]['tool_angle_error_max_rad'])} mrad ({ROAD_LABELS[rn]}; RMS "
                    f"{_ms(cc[rn]['tool_angle_error_rms_rad'])} mrad past the transient)"
                    for rn in ROADS)
        + "; the servo holds it to rounding ("
        + ", ".join(f"{fmt(ex['servo'][rn]['tool_angle_error_max_rad'], 2)} rad"
                    for rn in ROADS) + ")"
        + ("" if not any(cc[rn]["saturated_fraction"] for rn in ROADS) else
           "; the limits clip the torque in " + ", ".join(
               f"{_pct(cc[rn]['saturated_fraction'])} of the samples ({ROAD_LABELS[rn]})"
               for rn in ROADS)) + ".",
        "- **What the planar model leaves out.** Roll and yaw of the vehicle (its out-of-plane "
        "moments are carried by the plane constraint), joint flexibility and gearbox "
        "friction of the UR5, the locked joints' own control, the vehicle's flexibility (it is "
        "one rigid body) and the tyre's size and mass (a point follower on the road): the "
        "torques are those of rigid joints on a pitch-and-heave base.",
        "",
        f"Figures: `{TORQUE_FIGURE}` (torque / limit against time, servo; the controller's "
        f"tool-angle error), `{SPEED_FIGURE}` (max |tau_i| / limit against speed). The "
        "numbers: `example3` in `numbers.json`."]
    return lines


# ------------------------------------------------------------------------------ the figures
def _torque_figure(path: Path, runs: dict, nums: dict) -> Path:
    from matplotlib.figure import Figure

    from ...plots import save_figure

    names, lim = nums["arm"]["joints"], nums["arm"]["effort_limits_n_m"]
    fig = Figure(figsize=(8, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for ax, rn in zip(axes, ROADS):
        r = runs[("servo", rn, SPEED)]
        tau = _torques(r)
        for j, n in enumerate(names):
            ax.plot(r.t, tau[:, j] / lim[j], label=f"{n} (limit {fmt(lim[j])} N m)")
        for s in (-1, 1):
            ax.axhline(s, color="k", ls="--", lw=0.8)
        ax.axvspan(0, TRANSIENT, color="0.9")
        ax.set_ylabel("tau / limit [-]")
        ax.set_title(f"servo, {ROAD_LABELS[rn]}, v = v_f = {fmt(SPEED)} m/s", fontsize=10)
        ax.legend(fontsize=8, loc="lower right")
    ax = axes[2]
    for rn in ROADS:
        r = runs[("controller", rn, SPEED)]
        ax.plot(r.t, r.arm.tool_angle_error * 1e3, label=ROAD_LABELS[rn])
    ax.set_ylabel("phi - phi_d [mrad]")
    ax.set_xlabel("t [s]")
    ax.set_title("tool-angle error, computed torque (kinematic base)", fontsize=10)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def _speed_figure(path: Path, runs: dict, nums: dict) -> Path:
    from matplotlib.figure import Figure

    from ...plots import save_figure

    names = nums["arm"]["joints"]
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    for rn, ls in zip(ROADS, ("-", "--")):
        s = nums["speed_sweep"][rn]
        r = np.array(s["peak_ratio"])
        for j, n in enumerate(names):
            ax.plot(s["speeds_m_s"], r[:, j], ls=ls, marker="o", color=f"C{j}",
                    label=f"{n}, {ROAD_LABELS[rn]}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("v = v_f [m/s]")
    ax.set_ylabel("max |tau| / limit [-]")
    ax.set_title(f"UR5 servo, peaks over t >= {fmt(TRANSIENT)} s", fontsize=10)
    ax.legend(fontsize=7)
    return save_figure(fig, path)
