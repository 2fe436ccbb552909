"""The controllers of the report's comparison (MODEL.md, "The arm under a controller") at
gains of the same closed-loop bandwidth, and the end-effector error of a run under one.

Gains: natural frequency w_n = 2 pi :data:`CONTROL_BANDWIDTH_HZ` [rad/s], damping ratio
zeta = :data:`CONTROL_DAMPING`. Computed torque (both bases) makes each joint's error obey
e'' + kd e' + kp e = 0, so kp = w_n^2 [1/s^2], kd = 2 zeta w_n [1/s]. PD + gravity acts on
the arm's inertia: kp_i = w_n^2 M_ii [N m/rad], kd_i = 2 zeta w_n M_ii [N m s/rad] with M_ii
the joint-space inertia [kg m^2] of joint i at the operating point (the diagonal of
:meth:`pinmm.MobileManipulator.mass_matrix` at the servo run's initial q), so that each joint
loop alone (the other joint and the vehicle held) has the same w_n and zeta. The coupling of
the joints and the vehicle moves the closed-loop modes from there; :func:`pinmm.linear.modes`
gives them (:func:`pinmm.apps.report.runs.control_modes`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ...control import ComputedTorque, Controller, PDGravity, describe_controller
from ... import MobileManipulator
from .definitions import CONTROL_BANDWIDTH_HZ, CONTROL_DAMPING

__all__ = ["bandwidth_gains", "comparison_controllers", "ControlRun", "end_effector_error",
           "control_key", "PeakRecorder", "limited_twin"]


def bandwidth_gains(model: MobileManipulator, q0, f_n: float = CONTROL_BANDWIDTH_HZ,
                    zeta: float = CONTROL_DAMPING) -> dict:
    """The gains of the comparison for the configuration ``q0`` (5,) [m, m, rad, rad, rad] of
    ``model`` at the natural frequency ``f_n`` [Hz] and damping ratio ``zeta`` [-]:
    ``f_n_hz`` [Hz], ``omega_n_rad_s`` [rad/s], ``damping_ratio`` [-], ``q0``,
    ``M_ii_kg_m2`` (the joint-space inertias of theta1, theta2 at q0 [kg m^2]),
    ``computed_torque`` {"kp" [1/s^2], "kd" [1/s]} and ``pd_gravity`` {"kp" [N m/rad] and
    "kd" [N m s/rad], one per joint}."""
    w = 2.0 * math.pi * float(f_n)
    m_ii = np.diag(model.mass_matrix(np.asarray(q0, dtype=float)))[3:5]
    return {"f_n_hz": float(f_n), "omega_n_rad_s": w, "damping_ratio": float(zeta),
            "q0": [float(x) for x in q0], "M_ii_kg_m2": [float(m) for m in m_ii],
            "computed_torque": {"kp": w * w, "kd": 2.0 * zeta * w},
            "pd_gravity": {"kp": [w * w * float(m) for m in m_ii],
                           "kd": [2.0 * zeta * w * float(m) for m in m_ii]}}


def comparison_controllers(gains: dict) -> dict:
    """The controllers of :data:`pinmm.apps.report.definitions.CONTROLLER_NAMES` (key ->
    controller of :mod:`pinmm.control`) at ``gains`` (:func:`bandwidth_gains`)."""
    ct, pd = gains["computed_torque"], gains["pd_gravity"]
    return {"ct_coupled": ComputedTorque(ct["kp"], ct["kd"], base="coupled"),
            "ct_kinematic": ComputedTorque(ct["kp"], ct["kd"], base="kinematic"),
            "pd_gravity": PDGravity(pd["kp"], pd["kd"])}


def control_key(example: int, interaction: bool, controller: str, limited: bool,
                fraction: float | None = None) -> str:
    """The key of one comparison run of ``example`` (1 or 2), with or without
    ``interaction``, under ``controller`` (a key of
    :data:`pinmm.apps.report.definitions.CONTROLLER_NAMES`), ``limited`` by torque limits or not,
    e.g. "ex1_with_ct_coupled_limited"; a run of the limit sweep at ``fraction`` [-] of the
    demand is "ex1_with_ct_coupled_limit0.9"."""
    return (f"ex{example}_{'with' if interaction else 'without'}_{controller}"
            + (f"_limit{fraction:g}" if fraction is not None else
               "_limited" if limited else ""))


def end_effector_error(model: MobileManipulator, task, result) -> tuple:
    """(ee (N, 2), error (N,), error_line (N, 2)) [m] of ``result`` recomputed from its
    coordinates: the end effector of each sample's q in {S} (that of
    :meth:`MobileManipulator.frame_positions` of ``model``: Pinocchio's forward kinematics,
    then the placement of the end-effector frame alone), its distance from
    ``result.desired``, and ee - desired along and across the line ``task`` (a
    :class:`pinmm.StraightLine`; across = +90 deg from its direction)."""
    import pinocchio as pin  # the report's modules import it on use

    m, fid = model.model, model.frame_id("end_effector")
    data = m.createData()
    ee = np.empty((len(result.q), 2))
    for i, q in enumerate(result.q):
        pin.forwardKinematics(m, data, np.asarray(q, dtype=float))
        ee[i] = pin.updateFramePlacement(m, data, fid).translation[:2]
    diff = ee - np.asarray(result.desired, dtype=float)
    c, s = task.direction
    line = np.column_stack([diff[:, 0] * c + diff[:, 1] * s, -diff[:, 0] * s + diff[:, 1] * c])
    return ee, np.linalg.norm(diff, axis=1), line


@dataclass
class ControlRun:
    """One run of the comparison.

    Attributes:
        key: :func:`control_key`; example: 1 or 2; interaction: with (True) or without the
            arm's reaction on the vehicle; controller: a key of
            :data:`pinmm.apps.report.definitions.CONTROLLER_NAMES`; limited: with torque limits.
        torque_limits: (tau1_max, tau2_max) [N m] or None.
        fraction: the limits as a fraction [-] of the servo run's torque demand, or None.
        result: the :class:`pinmm.SimulationResult`.
        ee, error, error_line: the end effector in {S} (N, 2), its error norm (N,) and the
            error along / across the line (N, 2) [m], recomputed from ``result.q``
            (:func:`end_effector_error`).
        peak_commanded: (|tau1|, |tau2|) [N m], the largest torques the controller commanded
            in any evaluation of the run (integrator steps, Jacobians, samples; inf when a
            value was not two finite numbers), or None when not recorded
            (:class:`PeakRecorder`).
    """

    key: str
    example: int
    interaction: bool
    controller: str
    limited: bool
    torque_limits: tuple | None
    result: object
    ee: np.ndarray
    error: np.ndarray
    error_line: np.ndarray
    fraction: float | None = None
    peak_commanded: tuple | None = None


class PeakRecorder:
    """A controller that passes every call on to ``controller`` unchanged and records the
    largest |tau1|, |tau2| [N m] it returned (``peak``; inf once a value is not two finite
    numbers): what decides whether torque limits would ever have clipped the run
    (:func:`limited_twin`). Its ``describe()`` and ``to_dict`` are those of ``controller``,
    so a run under it records the same controller.

    Around a built-in controller of :mod:`pinmm.control` (whose call is
    :class:`pinmm.control.Controller`'s) the recorder is a built-in too
    (:class:`_BuiltinPeakRecorder`): the forward formulation asks it for the torques as
    floats (``torque_list``, the controller's own, no array made), and it reads the desired
    joint accelerations only where the controller does (``reads_desired_accelerations``);
    its call returns what the controller's returns (the array of those floats)."""

    def __new__(cls, controller=None):  # no argument: pickle's and copy's reconstruction
        if cls is PeakRecorder and isinstance(controller, Controller) \
                and type(controller).__call__ is Controller.__call__:
            cls = _BuiltinPeakRecorder
        return super().__new__(cls)

    def __init__(self, controller):
        self.controller = controller
        self.peak = [0.0, 0.0]
        self.to_dict = getattr(controller, "to_dict", None)

    def describe(self) -> str:
        return describe_controller(self.controller)

    def __call__(self, t, state):
        return self._record(self.controller(t, state))

    def _record(self, out):
        """Take the torques ``out`` into the peaks; returns ``out``."""
        try:  # called at every right-hand side: no generator on the way
            x, y = out
            a, b = abs(float(x)), abs(float(y))
        except (TypeError, ValueError):
            a = b = math.inf
        peak = self.peak
        # not (a <= peak) also catches NaN: it takes the place of the peak, and inf follows
        if not a <= peak[0]:
            peak[0] = a if a == a else math.inf
        if not b <= peak[1]:
            peak[1] = b if b == b else math.inf
        return out


class _BuiltinPeakRecorder(PeakRecorder, Controller):
    """:class:`PeakRecorder` around a built-in controller (see there): a
    :class:`pinmm.control.Controller` whose call is the base class's, so that the forward
    formulation takes its float path (:meth:`torque_list`)."""

    __call__ = Controller.__call__

    def __init__(self, controller):
        super().__init__(controller)
        self.reads_desired_accelerations = getattr(controller, "reads_desired_accelerations",
                                                   True)

    def torque_list(self, t, state):
        """The controller's torques as floats [N m], taken into the peaks."""
        return self._record(self.controller.torque_list(t, state))

    def check_joints(self, n: int) -> None:
        self.controller.check_joints(n)

    def __repr__(self) -> str:
        return f"PeakRecorder({self.controller!r})"


def limited_twin(twin: ControlRun, key: str, limits: tuple, fraction: float):
    """The run under the torque ``limits`` (tau1_max, tau2_max) [N m] (``fraction`` [-] of the
    demand, key ``key``) taken from its unlimited twin ``twin`` (the same example,
    interaction and controller) when no evaluation of the twin commanded more than the
    limits (``twin.peak_commanded`` <= ``limits`` per joint); None otherwise.

    Then the limits clip nothing: every right-hand side the limited run's integrator asks for
    is the twin's, so it takes the twin's steps and samples, and only the result's
    ``controller.torque_limits`` differ (the wall time aside)."""
    peak = twin.peak_commanded
    if peak is None or not all(p <= lim for p, lim in zip(peak, limits)):
        return None
    lim = tuple(float(x) for x in limits)
    record = dataclasses.replace(twin.result.controller, torque_limits=lim)
    return dataclasses.replace(twin, key=key, limited=True, torque_limits=lim,
                               result=dataclasses.replace(twin.result, controller=record),
                               fraction=fraction)
