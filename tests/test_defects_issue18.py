"""Defects of issue 18 (items 3, 4, 5, 7, 8, 12, 13), each against something independent."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

import pinmm
from pinmm.control import ComputedTorque, PDGravity
from pinmm.errors import InputError
from pinmm.linear import linearize_closed_loop, vehicle_alone_matrices
from pinmm.results import SimulationResult
from pinmm.studies.spec import StudySpec, spec_hash
from pinmm.system.forces import SpringDamper

P = pinmm.Params()
ROOT = Path(__file__).resolve().parent.parent


# ------------------------------------------------------------- 3: the study's hash
def _hash(**simulate_kwargs) -> str:
    spec = StudySpec(pinmm.example_task(1), {"k1": [900.0, 1500.0]}, t_end=5.0,
                     outputs=["max:y"], simulate_kwargs=simulate_kwargs)
    return spec_hash(spec.canonical())


def test_identical_specs_with_force_elements_and_controllers_hash_equal():
    a = _hash(forces=[SpringDamper(300.0, 40.0, -P.b, pinmm.HarmonicRoad(0.03, 0.3))],
              controller=PDGravity(500.0, 50.0))
    b = _hash(forces=[SpringDamper(300.0, 40.0, -P.b, pinmm.HarmonicRoad(0.03, 0.3))],
              controller=PDGravity(500.0, 50.0))
    assert a == b  # today: two different memory addresses in the reprs
    assert a != _hash(forces=[SpringDamper(301.0, 40.0, -P.b, pinmm.HarmonicRoad(0.03, 0.3))],
                      controller=PDGravity(500.0, 50.0))
    # the element's road defines it too (its repr does not show it: a false resume before)
    assert a != _hash(forces=[SpringDamper(300.0, 40.0, -P.b, pinmm.HarmonicRoad(0.04, 0.3))],
                      controller=PDGravity(500.0, 50.0))


def test_a_function_controller_is_refused_with_what_to_give():
    def my_controller(t, state):
        return np.zeros(2)

    with pytest.raises(InputError, match=r"my_controller.*no to_dict\(\).*ComputedTorque"):
        _hash(controller=my_controller)


# ------------------------------------------------------------- 4: the switches' kinds
def test_the_docstring_names_the_switch_kinds_the_run_records():
    run = pinmm.simulate(pinmm.example_task(1), t_end=4.0, torque_limits=(6.0, 6.0),
                         controller=PDGravity(500.0, 50.0), locate_switches=True,
                         contact="bilateral", progress=False)
    switches = run.controller.switches
    kinds = {k for _, _, k in switches}
    assert kinds == {"saturated", "released"} and {j for _, j, _ in switches} <= {1, 2}
    doc = " ".join(SimulationResult.__doc__.split())
    named = re.search(r"``switches`` \[\(t \[s\], joint \(1 or 2\), (.*?)\)\]", doc).group(1)
    assert set(re.findall(r'"(\w+)"', named)) == kinds


# ------------------------------------------------------------- 5: two thresholds, two names
def test_linearize_threshold_is_det_s_over_det_mvv_and_has_its_own_name():
    lm = pinmm.linearize(pinmm.example_task(1))
    mm = pinmm.MobileManipulator()
    M = mm.mass_matrix(lm.operating_point["q"])
    ratio = lm._problem.evaluate(0.0, np.array([*lm.operating_point["q"][1:3], 0, 0, 0, 0,
                                                0.0]), full=True)[1].det / (
        M[1, 1] * M[2, 2] - M[1, 2] ** 2)
    assert 0 < ratio < 1
    pinmm.linearize(pinmm.example_task(1), min_inertia_ratio=0.999 * ratio)  # accepted
    with pytest.raises(pinmm.SingularityError, match="min_inertia_ratio"):
        pinmm.linearize(pinmm.example_task(1), min_inertia_ratio=1.001 * ratio)
    with pytest.raises(InputError, match=r"impasse_tol = 0\.01 is no longer.*det S / det S\(0\)"
                                         r".*min_inertia_ratio"):
        pinmm.linearize(pinmm.example_task(1), impasse_tol=0.01)
    with pytest.raises(InputError, match=r"min_inertia_ratio = 2\.0 \[-\] is invalid"):
        pinmm.linearize(pinmm.example_task(1), min_inertia_ratio=2.0)


# ------------------------------------------------------------- 6: stale references
def test_no_stale_references_to_the_old_simulate_internals():
    hits = [f"{p.relative_to(ROOT)}" for p in ROOT.rglob("*")
            if p.suffix in (".py", ".md") and ".venv" not in p.parts and ".git" not in p.parts
            and p.name != Path(__file__).name
            and re.search(r"pinmm\.simulate\.(TrackingProblem|_run_paper)", p.read_text())]
    assert hits == []


# ------------------------------------------------------------- 7: forward_dynamics' recipe
def test_forward_dynamics_docstring_recipe_includes_the_users_elements():
    extra = SpringDamper(300.0, 40.0, -P.b, pinmm.HarmonicRoad(0.03, 0.3))
    mm = pinmm.MobileManipulator(forces=[extra])
    assert "external_generalized_forces" in mm.forward_dynamics.__doc__
    q, qd = np.array([0.1, 0.01, 0.02, 1.0, 1.3]), np.array([0.3, 0.1, 0.2, -0.1, 0.05])
    tau = np.array([0.0, 0.0, 0.0, 4.0, 1.0])
    qdd = mm.forward_dynamics(q, qd, tau + mm.external_generalized_forces(q, qd))
    # independent: M qdd = tau + Q_suspension + Q_extra - h, every term by its own route
    h = mm.inverse_dynamics(q, qd, np.zeros(5))
    Q = mm.suspension_generalized_forces(q, qd) + extra.generalized_force(0.0, q, qd)
    np.testing.assert_allclose(mm.mass_matrix(q) @ qdd, tau + Q - h, rtol=1e-12, atol=1e-10)


# ------------------------------------------------------------- 8: SpringDamper.jacobians
class _CountingRoad:
    """A road without height_slope that counts its evaluations."""

    def __init__(self):
        self.calls = {"height": 0, "slope": 0, "curvature": 0}
        self.k = 2 * math.pi / 0.3

    def height(self, X):
        self.calls["height"] += 1
        return 0.03 * np.sin(self.k * np.asarray(X))

    def slope(self, X):
        self.calls["slope"] += 1
        return 0.03 * self.k * np.cos(self.k * np.asarray(X))

    def curvature(self, X):
        self.calls["curvature"] += 1
        return -0.03 * self.k ** 2 * np.sin(self.k * np.asarray(X))


def test_spring_damper_jacobians_do_not_evaluate_the_road_height():
    road = _CountingRoad()
    e = SpringDamper(300.0, 40.0, -P.b, road)
    road.calls = dict.fromkeys(road.calls, 0)  # the constructor's check evaluated it
    q, qd = np.array([0.17, 0.01, 0.02, 1.0, 1.3]), np.array([0.3, 0.1, 0.2, 0.0, 0.0])
    Jq, Jv = e.jacobians(0.0, q, qd)
    assert road.calls == {"height": 1, "slope": 2, "curvature": 1}  # F, and the x-derivatives
    Nq, Nv = pinmm.system.forces.numerical_jacobians(e, 0.0, q, qd)
    np.testing.assert_allclose(Jq, Nq, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(Jv, Nv, rtol=1e-7, atol=1e-6)


# ------------------------------------------------------------- 12: the energy balance
@pytest.mark.parametrize("example", [1, 2])
def test_work_energy_balance_holds_with_interaction_only(example):
    gaps = {}
    for inter in (True, False):
        r = pinmm.simulate(pinmm.example_task(example), t_end=4.0, interaction=inter,
                           progress=False)
        gap = r.energy - r.energy[0] - r.work
        gaps[inter] = np.max(np.abs(gap)) / np.ptp(r.work)
    assert gaps[True] < 1e-8 and gaps[False] > 0.1
    for name in ("work", "energy"):
        assert "only with interaction" in pinmm.signals.SIGNALS[name].description
    assert "only with interaction" in " ".join(SimulationResult.__doc__.split())


# ------------------------------------------------------------- 13: modal energy shares
def test_vehicle_alone_modes_are_pure_heave_and_pitch():
    """Table I has k1 b = k2 (a - b): heave and pitch are uncoupled, with the closed-form
    frequencies sqrt(k / m) / 2 pi, and each mode's kinetic energy is all in its own
    coordinate."""
    assert P.k1 * P.b == pytest.approx(P.k2 * (P.a - P.b), rel=1e-12)
    m = pinmm.modes()
    f_heave = math.sqrt((P.k1 + P.k2) / P.m_B) / (2 * math.pi)
    f_pitch = math.sqrt((P.k1 * P.b ** 2 + P.k2 * (P.a - P.b) ** 2) / P.I_G) / (2 * math.pi)
    np.testing.assert_allclose(m.natural_frequencies, [f_heave, f_pitch], rtol=1e-3)
    np.testing.assert_allclose(m.energy_shares, np.eye(2), atol=1e-12)
    assert m.dominant == ("heave", "pitch") and m.coordinates == ("heave", "pitch")


def test_closed_loop_shares_against_an_independent_construction():
    """PDGravity(500, 50) without interaction: the vehicle moves as it would alone, so its
    pitch mode is an eigenvalue of the closed loop. Built independently -- the vehicle-alone
    pitch eigenvalue, the arm's forced response to it from the closed loop's arm rows, the
    kinetic energy 0.5 v^H M v with the full mass matrix -- its shares must be those Modes
    reports, and they must differ from the old diagonal-only weighting."""
    ctrl = PDGravity(500.0, 50.0)
    cl = linearize_closed_loop(ctrl, pinmm.example_task(1), interaction=False)
    Av, _ = vehicle_alone_matrices()
    lam_v, V = np.linalg.eig(Av)
    i = int(np.argmax(np.abs(V[1]) * (lam_v.imag > 0)))   # the pitch mode
    lam = lam_v[i]
    xv = V[:, i]                                           # (y, psi, dy, dpsi)
    A = cl.A
    veh = [0, 1, 4, 5]
    arm = [2, 3, 6, 7]
    xa = np.linalg.solve(lam * np.eye(4) - A[np.ix_(arm, arm)], A[np.ix_(arm, veh)] @ xv)
    np.testing.assert_allclose(A[np.ix_(veh, arm)], 0.0, atol=1e-9)   # no interaction
    v = np.array([xv[2], xv[3], xa[2], xa[3]])            # rates of y, psi, theta1, theta2
    M = pinmm.MobileManipulator().mass_matrix(cl.operating_point["q"])[1:, 1:]
    expected = np.real(np.conj(v) * (M @ v)) / np.real(np.vdot(v, M @ v))
    m = pinmm.modes(pinmm.example_task(1), interaction=False, controller=ctrl)
    k = int(np.argmin(np.abs(m.natural_frequencies - abs(lam) / (2 * math.pi))))
    assert abs(m.natural_frequencies[k] - 2.466) < 1e-3
    np.testing.assert_allclose(m.energy_shares[k], expected, atol=1e-6)
    np.testing.assert_allclose(m.energy_shares.sum(axis=1), 1.0, rtol=1e-12)
    diag = np.diag(M) * np.abs(v) ** 2 / np.sum(np.diag(M) * np.abs(v) ** 2)
    assert np.max(np.abs(diag - expected)) > 0.01  # the full M is not its diagonal here
    assert m.coordinates[int(np.argmax(expected))] == m.dominant[k]


def test_computed_torque_error_modes_are_the_joints():
    """Coupled computed torque without interaction: e'' + kd e' + kp e = 0 per joint with
    kp = 400, kd = 20 (roots -10 +- 17.3j 1/s, natural frequency 20 rad/s): the vehicle does
    not move in these modes, so all their kinetic energy is the joints'."""
    m = pinmm.modes(pinmm.example_task(1), interaction=False,
                    controller=ComputedTorque(400.0, 20.0))
    joints = [k for k, f in enumerate(m.natural_frequencies)
              if abs(f - 20.0 / (2 * math.pi)) < 1e-6]
    assert len(joints) == 2
    for k in joints:
        assert m.energy_shares[k][:2] == pytest.approx([0.0, 0.0], abs=1e-9)
        assert m.dominant[k] in ("theta1", "theta2")


# ------------------------------------------------------------- 2, 9, 10, 11: the fast paths
class _Three(pinmm.system.forces.ForceElement):
    """A user element that returns three numbers instead of five."""

    def generalized_force(self, t, q, qd):
        return np.zeros(3)


class _Raises(pinmm.system.forces.ForceElement):
    """A user element that fails after 0.5 s."""

    def generalized_force(self, t, q, qd):
        return np.zeros(5) if t < 0.5 else np.zeros(5) / 0.0 * (1 // 0)


@pytest.mark.parametrize("controller", [None, PDGravity(400.0, 40.0)])
@pytest.mark.parametrize("element, what", [(_Three(), r"5 numbers"),
                                           (_Raises(), r"failed at t = .*ZeroDivisionError|"
                                                       r"failed at t = .*division")])
def test_a_user_element_that_fails_is_named_in_an_input_error(element, what, controller):
    with pytest.raises(InputError, match="force element|generalized_force of") as info:
        pinmm.simulate(pinmm.example_task(1), t_end=1.0, forces=[element],
                       controller=controller, progress=False)
    assert type(element).__name__ in str(info.value)
    assert re.search(what, str(info.value))


def test_the_assembly_reads_the_state_layout_of_the_formulation():
    """A wheel airborne with damping adds its height to the servo state after the n_base = 7
    entries: the sampled heights are the state's (the road's while in contact)."""
    r = pinmm.simulate(pinmm.example_task(1), pinmm.Params(v=0.5, v_f=0.5, U0=0.12),
                       t_end=0.1, progress=False)
    air = ~r.contact.in_contact[:, 0]
    assert air.any() and (~air).any()
    road = pinmm.HarmonicRoad(0.12, 0.3)
    U = road.height(r.q[:, 0] - P.b)
    np.testing.assert_array_equal(r.contact.wheel_heights[~air, 0], U[~air])
    assert np.all(r.contact.wheel_heights[air, 0] >= U[air])  # above the road while airborne


def test_one_default_contact_model():
    import inspect
    from pinmm.formulations.forward import ForwardProblem, start_run
    from pinmm.formulations.servo import ServoProblem
    from pinmm.simulate import run_forward
    from pinmm.studies.batch import run_batch  # noqa: F401 (its jobs default to unilateral)
    for f in (ServoProblem.__init__, ForwardProblem.__init__, start_run, run_forward):
        assert inspect.signature(f).parameters["contact"].default == "unilateral", f
    assert pinmm.simulate(pinmm.example_task(1), t_end=0.1,
                          progress=False).contact_model == "unilateral"


class _Count:
    def __init__(self):
        self.n = 0

    def update(self, n):
        self.n += n


@pytest.mark.parametrize("contact", ["unilateral", "bilateral"])
def test_the_forward_path_reports_progress_with_either_contact(contact):
    from pinmm.simulate import run_forward
    bar = _Count()
    run = run_forward(pinmm.MobileManipulator(), pinmm.example_task(1), PDGravity(400.0, 40.0),
                      t_grid=np.linspace(0.0, 1.0, 101), contact=contact, progress=bar)
    assert run.status == "finished" and bar.n == 100  # every sample after t = 0
