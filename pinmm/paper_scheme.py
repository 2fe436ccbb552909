"""The paper's numerical procedure (Section V, steps 1-8) on pinmm's equations.

Fixed steps h; the vehicle equations (16), (18) integrated over each step by the trapezoidal
rule with the arm motion estimated at the step's end; the arm pose from the inverse
kinematics (24), (25); its rates and accelerations by backward differences; the step repeated
until theta, dtheta, ddtheta change by less than epsilon (the paper's 0.01).

With dynamic interaction the servo margin (:mod:`pinmm.formulations.servo`) is evaluated at
every step; when it falls to ``impasse_tol`` the crossing is located by Brent's method on the
step's linear interpolant of the state and the run stops there (status ``impasse``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .errors import ReachError
from .formulations.servo import ServoProblem
from .formulations.vehicle import vehicle_alone_accelerations, vehicle_alone_state_matrices
from .formulations.base import arm_stop_reason

__all__ = ["section_v_steps", "run_paper", "PaperRun", "step_ratio"]


def section_v_steps(t_grid, s0, vehicle_acc, arm_pose, eps: float = 0.01, max_iter: int = 100,
                    after_step=None):
    """The paper's Section V procedure (steps 1-8) on any vehicle equations.

    Args:
        t_grid: step times [s], equally spaced (the step h is t_grid[1] - t_grid[0]).
        s0: initial vehicle state (y [m], psi [rad], dy [m/s], dpsi [rad/s]).
        vehicle_acc: ``(t, s, (theta, dtheta, ddtheta)) -> (ydd, psidd)``: Eqs. (16), (18)
            solved for the vehicle accelerations with the arm motion given.
        arm_pose: ``(t, y, psi) -> (theta1, theta2)``: Eqs. (24), (25) (inverse kinematics).
        eps: step 7's threshold on the changes of theta, dtheta, ddtheta.
        max_iter: iteration cap per step.
        after_step: optional ``(t0, s0, t1, s1) -> (status, message) | None`` called after
            each converged step; a non-None answer stops the run before that step is kept.

    Returns:
        (states (list of s), arms (list of (theta, dtheta, ddtheta)), number of steps that hit
        the cap, status, message); the run stops at the first ReachError / LinAlgError.
    """
    h = t_grid[1] - t_grid[0]
    s = np.array(s0, dtype=float)
    th0 = np.array(arm_pose(t_grid[0], s[0], s[1]))
    arm = (th0, np.zeros(2), np.zeros(2))  # step 1: rates and accelerations zero
    states, arms = [s.copy()], [arm]
    status, message, nonconv = "finished", "", 0
    for k in range(1, t_grid.size):
        t0, t1 = t_grid[k - 1], t_grid[k]
        try:
            a0 = np.asarray(vehicle_acc(t0, s, arm))
            new = arm
            s1 = s + h * np.concatenate([s[2:], a0])  # explicit Euler predictor
            for _ in range(max_iter):
                # steps 4-5: integrate Eqs. (16), (18) over the step (trapezoidal rule) with
                # the current estimate of the arm motion at t1, then solve (24), (25)
                a1 = np.asarray(vehicle_acc(t1, s1, new))
                v1 = s[2:] + 0.5 * h * (a0 + a1)
                s1 = np.concatenate([s[:2] + 0.5 * h * (s[2:] + v1), v1])
                th = np.array(arm_pose(t1, s1[0], s1[1]))
                # step 6: arm rates and accelerations by backward differences
                thd = (th - arm[0]) / h
                thdd = (thd - arm[1]) / h
                # step 7: repeat until theta, dtheta, ddtheta change by less than epsilon
                change = max(np.max(np.abs(th - new[0])), np.max(np.abs(thd - new[1])),
                             np.max(np.abs(thdd - new[2])))
                new = (th, thd, thdd)
                if change < eps:
                    break
            else:
                nonconv += 1
            if after_step is not None:
                stop = after_step(t0, s, t1, s1)
                if stop is not None:
                    status, message = stop
                    break
        except ReachError as exc:
            status, message = arm_stop_reason(exc, t1)
            break
        except np.linalg.LinAlgError:
            status, message = "singular", f"the vehicle equations became singular at t = {t1:.6g} s"
            break
        s, arm = s1, new
        states.append(s.copy())
        arms.append(arm)
    return states, arms, nonconv, status, message


@dataclass
class PaperRun:
    """A Section V run: step times ``t`` (N,) [s], vehicle states ``S`` (N, 4), the arm
    estimates ``arms`` (theta, dtheta, ddtheta per step), ``nonconverged`` steps, ``status``,
    ``message``, ``stop_time`` [s] of an impasse (or None)."""

    t: np.ndarray
    S: np.ndarray
    arms: list
    nonconverged: int
    status: str
    message: str
    stop_time: float | None = None


def step_ratio(prob: ServoProblem, h: float) -> float:
    """h |lambda|_max [-]: the fixed step h [s] times the largest eigenvalue modulus [1/s] of
    the vehicle alone at rest (the explicit parts of Section V need it well below 1).

    prob: the ServoProblem (its force elements give the vehicle-alone eigenvalues).
    """
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    qd = np.array([prob.p.v, 0.0, 0.0, 0.0, 0.0])
    A = vehicle_alone_state_matrices(prob.forces, 0.0, q, qd)[0]
    return h * float(np.max(np.abs(np.linalg.eigvals(A))))


def run_paper(prob: ServoProblem, y0, t_grid: np.ndarray, eps: float, max_iter: int,
              impasse_tol: float) -> PaperRun:
    """Section V on the servo problem's model and task (see the module docstring).

    Args: prob: the ServoProblem (model, task, interaction, elbow); y0: initial vehicle state (y
    [m], psi [rad], dy [m/s], dpsi [rad/s]); t_grid: the step times [s]; eps: step 7's
    threshold; max_iter: the iteration cap per step; impasse_tol: the servo-margin threshold [-]
    of the impasse stop.
    """
    p, mm, forces = prob.p, prob.mm, prob.forces

    def vehicle_acc(t, s, arm):
        th, thd, thdd = arm
        q = np.array([p.v * t, s[0], s[1], th[0], th[1]])
        qd = np.array([p.v, s[2], s[3], thd[0], thd[1]])
        Q = forces.generalized_force(t, q, qd, include_weight=False)
        if not prob.interaction:
            return np.array(vehicle_alone_accelerations(p, Q))
        # rows x, y, psi with the arm motion known: unknowns ydd, psidd, f
        qdd0 = np.array([0.0, 0.0, 0.0, thdd[0], thdd[1]])
        bvec = mm.inverse_dynamics(q, qd, qdd0) - Q
        M = mm.mass_matrix(q)
        e_f = forces.traction.direction(s[1])
        A = np.array([[M[0, 1], M[0, 2], -e_f[0]],
                      [M[1, 1], M[1, 2], -e_f[1]],
                      [M[2, 1], M[2, 2], -e_f[2]]])
        z = np.linalg.solve(A, -bvec[:3])
        return z[:2]

    stop = {}
    impasse_check = None
    if prob.interaction:
        s_full0 = np.concatenate([np.asarray(y0, dtype=float), np.zeros(3)])
        prob.set_reference(0.0, s_full0)

        def margin(t, s):
            return prob.margin(t, np.concatenate([s, np.zeros(3)]))

        def impasse_check(t0, s0, t1, s1):
            g1 = margin(t1, s1) - impasse_tol
            if g1 > 0.0:
                return None

            def g(tau):
                w = (tau - t0) / (t1 - t0)
                return margin(tau, (1.0 - w) * s0 + w * s1) - impasse_tol
            g0 = g(t0)
            t_stop = t1 if not g0 > 0.0 else brentq(g, t0, t1, xtol=1e-12)
            w = (t_stop - t0) / (t1 - t0)
            s_stop = (1.0 - w) * s0 + w * s1
            stop["t"] = t_stop
            return "impasse", prob.impasse_message(t_stop, np.concatenate([s_stop, np.zeros(3)]),
                                                   g(t_stop) + impasse_tol)

    states, arms, nonconv, status, message = section_v_steps(
        t_grid, y0, vehicle_acc, prob.arm_pose, eps, max_iter, impasse_check)
    n = len(states)
    if status not in ("finished", "impasse"):
        ratio = step_ratio(prob, float(t_grid[1] - t_grid[0]))
        if ratio > 1.0:
            h = float(t_grid[1] - t_grid[0])
            status = "step too large"
            message = (f"the paper's method diverged: its fixed step dt = {h:g} s is too large "
                       f"for the method (dt |lambda|max = {ratio:.3g} > 1, with |lambda|max = "
                       f"{ratio / h:.3g} 1/s of the vehicle alone); use dt <= "
                       f"{h / ratio:.3g} s ({message})")
    return PaperRun(t_grid[:n].copy(), np.array(states), arms, nonconv, status, message,
                    stop.get("t"))
