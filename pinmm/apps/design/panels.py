"""Everything the design page shows, as plain arrays and numbers: :func:`panels`.

The design page (:mod:`pinmm.apps.design.session`) is a thin view over this function: on every change
of a control it calls :func:`panels` and draws what it returns. Nothing here imports viser.

What is computed (all from :mod:`pinmm.linear`, SI units, frames as in MODEL.md: heave y and
pitch psi of the vehicle in the world frame {S}, X forward, Y up):

- the modes of the coupled, servo-constrained system (:func:`pinmm.modes` with interaction)
  beside those of the vehicle alone: natural frequencies [Hz], damping ratios [-], critical
  speeds v = f lambda [m/s];
- the steady-state amplitudes against travel speed (:func:`pinmm.frequency_response`, v_f = v)
  of y [m], psi [rad], theta1, theta2 [rad], tau1, tau2 [N m] and the wheel loads N1, N2 [N]
  (:func:`curve_outputs`: for a URDF arm of 3 joints also theta3 [rad] and tau3 [N m]),
  with and without interaction, and their values at the current speed ``params.v``;
- the minimum wheel-load margin against speed, a LINEAR ESTIMATE: with N_i* the static wheel
  loads at the operating point and |N_i| the linear amplitude of the load about it,
  margin = 2 min_i (N_i* - |N_i|) / (N1* + N2*), clipped at 0 (1 for equal loads that do not
  vary, 0 where the linear model predicts a wheel to leave the ground), and the speed ranges
  where it is 0 (lift-off predicted for the road amplitude ``params.U0``);
- for an ISO 8608 road (:class:`pinmm.road.ISO8608Road`): the RMS responses and the
  probability that a wheel is unloaded (:func:`pinmm.linear.random_response`);
- banners where the linear picture does not hold: a wheel predicted to leave the ground at
  the current speed, the operating point at or near an impasse (``SingularityError`` from
  :func:`pinmm.linear.linearize`), the line out of reach (``ReachError``), a line that is not
  level (no stationary operating point), and v_f != v (the linear panels assume v_f = v).

With a real arm from a URDF (``arm``, a :class:`pinmm.Arm` of 2 or 3 joints) the coupled
system is ``MobileManipulator(params, arm=arm)``, linearised with ``model=`` (an arm of 3 joints
holds the task's tool angle, ``StraightLine(..., tool_angle=)``; None: as
:func:`pinmm.linearize`); the vehicle alone's modes do not depend on the arm.

The linear model is built once per call and per interaction setting: it does not depend on
the speed when v_f = v (see :mod:`pinmm.linear`), so the values equal those of
:func:`pinmm.modes` and :func:`pinmm.frequency_response` called with the same inputs, exactly
(tests/test_design.py).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ... import Arm, MobileManipulator
from ...errors import InputError, ParameterError, ReachError, SimulationError, SingularityError
from ...linear import Modes, frequency_response, linearize, modes, random_response
from ...params import Params
from ...road import ISO8608Road
from ...signals import units
from ...studies import speed_runs
from ...tasks import StraightLine, example_task

__all__ = ["panels", "DesignPanels", "FIELD_GROUPS", "FIELD_RANGES", "CURVE_OUTPUTS",
           "CURVE_UNITS", "curve_outputs", "check_field", "replace_field", "speed_grid", "margin", "lift_off_ranges"]

#: The Params fields by group, in the order the page shows them.
FIELD_GROUPS = (
    ("vehicle", ("m_B", "I_G", "a", "b", "g")),
    ("suspension", ("k1", "k2", "c1", "c2")),
    ("arm", ("c", "e", "l1", "l2", "m1", "m2")),
    ("road", ("U0", "wavelength")),
    ("task", ("v", "v_f")),
)

#: Physical range (low, high, step) of each Params field on the page, in its unit
#: (``Params.units()``). Table I lies inside every range. A value outside is refused by
#: :func:`check_field` (the page shows the message and keeps the last valid parameters).
FIELD_RANGES = {
    "m_B": (2.0, 200.0, 0.5), "I_G": (0.1, 50.0, 0.05), "a": (0.3, 3.0, 0.01),
    "b": (0.0, 3.0, 0.01), "g": (0.0, 20.0, 0.01),
    "k1": (50.0, 20000.0, 10.0), "k2": (50.0, 20000.0, 10.0),
    "c1": (0.0, 2000.0, 1.0), "c2": (0.0, 2000.0, 1.0),
    "c": (-1.0, 1.0, 0.01), "e": (-0.5, 1.0, 0.01), "l1": (0.1, 2.0, 0.01),
    "l2": (0.1, 2.0, 0.01), "m1": (0.1, 30.0, 0.1), "m2": (0.1, 30.0, 0.1),
    "U0": (0.0, 0.2, 0.001), "wavelength": (0.05, 5.0, 0.01),
    "v": (0.01, 3.0, 0.01), "v_f": (0.0, 3.0, 0.01),
}

#: Outputs drawn against speed (keys of ``DesignPanels.amplitudes[...]``).
CURVE_OUTPUTS = ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2")
#: The third joint's curves of a URDF arm of 3 joints.
JOINT3_CURVES = ("theta3", "tau3")
#: Their SI units, from the signal registry.
CURVE_UNITS = dict(zip(CURVE_OUTPUTS + JOINT3_CURVES, units(CURVE_OUTPUTS + JOINT3_CURVES)))


def curve_outputs(n: int = 2) -> tuple:
    """The outputs drawn against speed for an arm of ``n`` joints: :data:`CURVE_OUTPUTS`,
    and for n = 3 also theta3 [rad] and tau3 [N m]."""
    return CURVE_OUTPUTS + (JOINT3_CURVES if n == 3 else ())

#: Number of speeds of the default grid (:func:`speed_grid`), and of the coarser grid of the
#: random response (its quadrature costs ~0.25 ms per speed).
N_SPEEDS = 300
N_RANDOM_SPEEDS = 60


@functools.lru_cache(maxsize=4)
def _modes_alone(params: Params) -> Modes:
    """:func:`pinmm.modes` of the vehicle alone for ``params``, kept for the latest few
    (:func:`speed_grid` and :func:`panels` of one change ask for the same)."""
    return modes(None, params)


def check_field(name: str, value) -> float:
    """``value`` as a float if it lies in the page's physical range of Params field ``name``
    (:data:`FIELD_RANGES`, in the field's unit), else ParameterError naming the value, the
    unit and the range."""
    if name not in FIELD_RANGES:
        raise ParameterError(f"unknown parameter {name!r}; valid names are "
                             f"{list(FIELD_RANGES)}")
    unit = Params.units()[name]
    lo, hi, _ = FIELD_RANGES[name]
    try:
        val = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {value!r} is invalid: must be a number [{unit}]") \
            from None
    if not (math.isfinite(val) and lo <= val <= hi):
        raise ParameterError(f"{name} = {val:g} {unit} is outside the design range "
                             f"[{lo:g}, {hi:g}] {unit}")
    return val


def speed_grid(params: Params, n: int = N_SPEEDS) -> np.ndarray:
    """The default speeds [m/s] of the curves: ``n`` points from 0.02 m/s up to the largest of
    1 m/s, twice the current speed ``params.v`` and 1.5 times the vehicle alone's highest
    critical speed (so that its resonances are on the plot)."""
    crit = _modes_alone(params).critical_speeds
    top = max(1.0, 2.0 * params.v, 1.5 * float(np.nanmax(crit)) if crit.size else 0.0)
    return np.linspace(0.02, top, int(n))


def margin(amplitudes: dict, static_loads) -> np.ndarray:
    """Linear estimate of the minimum wheel-load margin [-] against speed:
    2 min_i (N_i* - |N_i|) / (N1* + N2*), clipped at 0, with ``static_loads`` = (N1*, N2*)
    [N] and ``amplitudes["N1"]``, ``["N2"]`` the load amplitudes |N_i| [N] per speed."""
    N1s, N2s = (float(x) for x in static_loads)
    low = np.minimum(N1s - np.asarray(amplitudes["N1"]), N2s - np.asarray(amplitudes["N2"]))
    return np.maximum(0.0, 2.0 * low / (N1s + N2s))


def lift_off_ranges(speeds, amplitudes: dict, static_loads) -> list[tuple[float, float]]:
    """Speed intervals (v_low, v_high) [m/s] where the linear model predicts a wheel to leave
    the ground (|N_i| >= N_i* for a wheel i), over the sorted ``speeds`` [m/s], with
    ``amplitudes["N1"]``, ``["N2"]`` the load amplitudes |N_i| [N] per speed and
    ``static_loads`` = (N1*, N2*) [N]; the ends are linear interpolations of the zero
    crossings of min_i (N_i* - |N_i|) between grid speeds, or the grid's ends."""
    v = np.asarray(speeds, dtype=float)
    s = np.minimum(static_loads[0] - np.asarray(amplitudes["N1"]),
                   static_loads[1] - np.asarray(amplitudes["N2"]))
    out = []
    for i, j in speed_runs(s <= 0.0):
        lo = v[i] if i == 0 else float(v[i - 1] + (v[i] - v[i - 1]) * s[i - 1]
                                       / (s[i - 1] - s[i]))
        hi = v[j] if j == v.size - 1 else float(v[j] + (v[j + 1] - v[j]) * s[j]
                                                / (s[j] - s[j + 1]))
        out.append((float(lo), float(hi)))
    return out


@dataclass
class DesignPanels:
    """What the design page shows for one set of inputs (plain arrays and numbers, SI units).

    Attributes:
        params: the parameters (as given).
        task: the line Y = alpha X + beta in {S}, with v_f resolved.
        elbow: +1 / -1 inverse-kinematics branch.
        interaction: the setting the banners and the current-speed values refer to (the
            curves are computed both ways).
        arm: the URDF arm (:class:`pinmm.Arm`) on the vehicle, or None (the paper's arm).
        speeds: (K,) travel speeds of the curves [m/s] (v_f = v at each).
        speed: the current speed ``params.v`` [m/s].
        modes: :class:`pinmm.linear.Modes` of the coupled system with interaction (None when
            it has no operating point: see ``banners``).
        modes_alone: modes of the vehicle alone.
        amplitudes: {"with": {name: (K,)}, "without": {name: (K,)}} steady-state amplitudes
            for the road U0 sin(2 pi X / lambda) of :attr:`outputs` in ``CURVE_UNITS``
            (a setting without an operating point is missing).
        at_speed: the same at ``speed`` ({"with": {name: float}, ...}).
        static_loads: {"with": (N1*, N2*), "without": (N1*, N2*)} [N] at the operating point.
        margins: {"with": (K,), "without": (K,)} linear wheel-load margin [-] (:func:`margin`).
        margin_at_speed: {"with": float, "without": float}.
        lift_off: {"with": [(v_lo, v_hi), ...], "without": [...]} [m/s] (:func:`lift_off_ranges`).
        random: for an ISO 8608 road, {"speeds": (J,) [m/s], "rms": {name: (J,)} (SI units),
            "lift_off_probability": (J,) [-], "band": (n_min, n_max) [cycles/m],
            "road": the road's description, "at_speed": {"rms": {...}, "lift_off_probability":
            float}} with interaction (or without, when ``interaction`` is False); else None.
        banners: list of (kind, message): where the linear picture does not hold, and why;
            kind one of "lift-off", "impasse", "reach", "not-level", "speed", "random".
        wall_time: computing time [s].
    """

    params: Params
    task: StraightLine
    elbow: int
    interaction: bool
    speeds: np.ndarray
    speed: float
    modes: Modes | None
    modes_alone: Modes
    amplitudes: dict = field(default_factory=dict)
    at_speed: dict = field(default_factory=dict)
    static_loads: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    margin_at_speed: dict = field(default_factory=dict)
    lift_off: dict = field(default_factory=dict)
    random: dict | None = None
    banners: list = field(default_factory=list)
    wall_time: float = 0.0
    arm: object = None

    @property
    def outputs(self) -> tuple:
        """The outputs drawn against speed (:func:`curve_outputs` of the arm's joints)."""
        return curve_outputs(2 if self.arm is None else self.arm.n)

    def csv(self) -> str:
        """The curves as CSV text: one row per speed, columns ``v [m/s]``, then for "with"
        and "without" interaction each output's amplitude in its unit and the wheel-load
        margin [-]."""
        cols = [("v [m/s]", self.speeds)]
        for key in ("with", "without"):
            if key not in self.amplitudes:
                continue
            for name in self.outputs:
                cols.append((f"{name} {key} interaction [{CURVE_UNITS[name]}]",
                             self.amplitudes[key][name]))
            cols.append((f"margin {key} interaction [-]", self.margins[key]))
        head = ",".join(c[0] for c in cols)
        rows = np.column_stack([c[1] for c in cols])
        body = "\n".join(",".join(f"{x:.10g}" for x in r) for r in rows)
        return f"{head}\n{body}\n"


def _key(interaction: bool) -> str:
    return "with" if interaction else "without"


def panels(params: Params | None = None, task: StraightLine | None = None, *,
           elbow: int = 1, interaction: bool = True, road=None,
           speeds=None, impasse_tol: float = 1e-2, arm=None) -> DesignPanels:
    """Everything the design page's panels show, for these inputs (see the module docstring).

    Args:
        params: parameters (Table I by default, SI units); ``U0`` [m] and ``wavelength`` [m]
            define the harmonic road of the curves, ``v`` [m/s] the current speed.
        task: a :class:`StraightLine` in {S} (default Example 1). The linear panels need a
            level line (alpha = 0); they use v_f = v (a banner says so when
            ``params.v_f`` differs).
        elbow: +1 or -1 inverse-kinematics branch.
        interaction: which setting the banners and current-speed values refer to.
        road: None (the harmonic road of ``params``) or an :class:`pinmm.road.ISO8608Road`
            (adds the RMS responses and the lift-off probability).
        speeds: speeds of the curves [m/s] (default :func:`speed_grid`).
        impasse_tol: passed to :func:`pinmm.linear.linearize`: an operating point whose servo
            system has det S below this fraction of det M_vv is refused (banner "impasse").
        arm: a real arm from a URDF (:class:`pinmm.Arm`, 2 or 3 joints) on the vehicle, or
            None (the paper's arm, from ``params``' l1, l2, m1, m2).

    Returns:
        A :class:`DesignPanels`. An operating point that cannot be linearised (impasse, line
        out of reach, line not level) is not an error: its curves are missing and a banner
        says why; the vehicle alone's modes are always there.

    Raises:
        InputError: invalid ``task``, ``elbow``, ``road``, ``speeds`` or ``arm``.
        ParameterError: ``params`` is not a Params.
    """
    start = time.perf_counter()
    params = params if params is not None else Params()
    if not isinstance(params, Params):
        raise ParameterError(f"params must be a pinmm.Params, got {type(params).__name__}")
    task = example_task(1) if task is None else task
    if not isinstance(task, StraightLine):
        raise InputError(f"task must be a pinmm.StraightLine, got {task!r}")
    if isinstance(elbow, bool) or elbow not in (1, -1):
        raise InputError(f"elbow = {elbow!r} is invalid: must be +1 (theta2 > 0) or -1")
    if not isinstance(interaction, (bool, np.bool_)):
        raise InputError(f"interaction = {interaction!r} is invalid: must be True or False")
    if road is not None and not isinstance(road, ISO8608Road):
        raise InputError(f"road = {road!r} is invalid: must be None (the harmonic road U0 "
                         "sin(2 pi X / wavelength) of params) or a pinmm.road.ISO8608Road")
    Arm.check(arm)
    interaction = bool(interaction)
    v = params.v
    if not v > 0:
        raise InputError(f"v = {v!r} m/s is invalid for the design panels: the linear "
                         "response needs a travel speed > 0 m/s")
    sp = speed_grid(params) if speeds is None else np.asarray(speeds, dtype=float).ravel()
    lin_params = params.replace(v_f=v)
    lin_task = task.with_speed(v)
    mm = None if arm is None else MobileManipulator(lin_params, arm=arm)
    names = curve_outputs(2 if mm is None else mm.nv - 3)
    out = DesignPanels(params=params, task=task.resolved(params), elbow=int(elbow),
                       interaction=interaction, speeds=sp, speed=float(v), modes=None,
                       modes_alone=_modes_alone(params), arm=arm)
    if abs(task.resolved(params).v_f - v) > 1e-12 * max(1.0, v):
        out.banners.append(("speed", f"v_f = {task.resolved(params).v_f:g} m/s differs from "
                                     f"v = {v:g} m/s: the linear panels assume v_f = v (a level "
                                     "line then keeps the arm's pose stationary); the 3D run "
                                     "uses v_f as set"))
    for inter in (True, False):
        key = _key(inter)
        try:
            lm = linearize(lin_task, lin_params, interaction=inter, elbow=elbow,
                           min_inertia_ratio=impasse_tol, model=mm)
        except SingularityError as exc:
            if inter == interaction:
                out.banners.append(("impasse", f"{'with' if inter else 'without'} interaction: "
                                               f"{exc}"))
            continue
        except ReachError as exc:
            if inter == interaction:
                out.banners.append(("reach", f"the line {out.task.describe()} is out of "
                                             f"reach at the operating point: {exc}"))
            continue
        except InputError as exc:
            if inter == interaction:
                out.banners.append(("not-level", f"no linear operating point: {exc}"))
            continue
        if inter:
            out.modes = Modes.from_matrix(
                lm.A, lin_params.wavelength,
                f"with interaction, elbow {lm.elbow:+d}, {lm.task.describe()}",
                (lin_params.m_B, lin_params.I_G))
        fr = frequency_response(sp, lin_task, lin_params, interaction=inter, elbow=elbow,
                                outputs=names, linear_model=lm)
        here = frequency_response([v], lin_task, lin_params, interaction=inter, elbow=elbow,
                                  outputs=names, linear_model=lm)
        loads = tuple(float(x) for x in lm.operating_point["wheel_loads"])
        out.amplitudes[key] = {n: fr.amplitudes[n] for n in names}
        out.at_speed[key] = {n: float(here.amplitudes[n][0]) for n in names}
        out.static_loads[key] = loads
        out.margins[key] = margin(out.amplitudes[key], loads)
        out.margin_at_speed[key] = float(margin(here.amplitudes, loads)[0])
        out.lift_off[key] = lift_off_ranges(sp, out.amplitudes[key], loads)
        if inter == interaction:
            _lift_off_banner(out, key, loads)
            if road is not None:
                _random(out, lin_task, lin_params, road, inter, mm)
    out.wall_time = time.perf_counter() - start
    return out


def _lift_off_banner(out: DesignPanels, key: str, loads) -> None:
    here = out.at_speed[key]
    for i, wheel in ((1, "rear"), (2, "front")):
        amp, static = here[f"N{i}"], loads[i - 1]
        if amp >= static:
            out.banners.append(("lift-off", (
                f"the {wheel} wheel is predicted to leave the ground at v = {out.speed:g} m/s "
                f"({key} interaction): the linear load amplitude |N{i}| = {amp:.4g} N exceeds "
                f"the static load N{i}* = {static:.4g} N, so the real (unilateral) contact "
                "is not linear there")))
    ranges = out.lift_off[key]
    if ranges and not any(k == "lift-off" for k, _ in out.banners):
        text = ", ".join(f"{lo:.3g}-{hi:.3g} m/s" for lo, hi in ranges)
        out.banners.append(("lift-off", f"lift-off predicted ({key} interaction, U0 = "
                                        f"{out.params.U0:g} m) at speeds {text}: the linear "
                                        "curves do not hold there"))


def _random(out: DesignPanels, task, params, road, inter: bool, mm=None) -> None:
    grid = np.linspace(out.speeds[0], out.speeds[-1], N_RANDOM_SPEEDS)
    grid = np.union1d(grid, [out.speed])
    try:
        rr = random_response(grid, task, road, params, interaction=inter, elbow=out.elbow,
                             model=mm)
    except (ParameterError, InputError, SimulationError) as exc:  # no two-wheel contact,
        out.banners.append(("random", f"no random response: {exc}"))  # or unstable
        return
    j = int(np.argmin(np.abs(grid - out.speed)))
    names = out.outputs
    out.random = {"speeds": grid, "rms": {n: rr.rms[n] for n in names},
                  "lift_off_probability": rr.lift_off_probability, "band": rr.band,
                  "road": road.describe(),
                  "at_speed": {"rms": {n: float(rr.rms[n][j]) for n in names},
                               "lift_off_probability": float(rr.lift_off_probability[j])}}
    p = out.random["at_speed"]["lift_off_probability"]
    if p > 1e-3:
        out.banners.append(("lift-off", f"on this ISO 8608 road a wheel is unloaded "
                                        f"{100 * p:.2g} % of the time at v = {out.speed:g} m/s "
                                        "(Gaussian linear estimate): the real contact is not "
                                        "linear there"))


def replace_field(params: Params, name: str, value) -> Params:
    """``params`` with field ``name`` set to ``value`` after :func:`check_field` (ParameterError
    for a value outside the design range or refused by Params)."""
    return dataclasses.replace(params, **{name: check_field(name, value)})
