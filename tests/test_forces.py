"""Force elements: the protocol, the built-ins against independent computations, a user's
element, and the numerical Jacobians."""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.errors import InputError
from pinmm.system.forces import (ForceElement, ForceSet, SpringDamper, Traction,
                                 WeightCompensation, numerical_jacobians)

P = pinmm.Params()
ROAD = pinmm.HarmonicRoad(P.U0, P.wavelength)


def _states(rng, n=20):
    for _ in range(n):
        q = rng.normal(size=5) * [1.0, 0.05, 0.1, 1.0, 1.0]
        qd = rng.normal(size=5) * [0.3, 0.2, 0.5, 1.0, 1.0]
        yield q, qd


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_suspension_elements_equal_the_closed_form_of_model_md(deflection, rng):
    fs = ForceSet(P, ROAD, deflection)
    rear, front = fs.suspension
    for q, qd in _states(rng):
        x, y, psi = q[:3]
        dx, dy, dpsi = qd[:3]
        U1, U2 = P.U0 * np.sin(2 * np.pi * np.array([x - P.b, x + P.a - P.b]) / P.wavelength)
        dU1, dU2 = (P.U0 * 2 * np.pi / P.wavelength * dx
                    * np.cos(2 * np.pi * np.array([x - P.b, x + P.a - P.b]) / P.wavelength))
        s = (lambda v: v) if deflection == "small_angle" else np.sin
        ds = 1.0 if deflection == "small_angle" else np.cos(psi)
        F1 = P.k1 * (U1 - y + P.b * s(psi)) + P.c1 * (dU1 - dy + P.b * ds * dpsi)
        F2 = (P.k2 * (U2 - y - (P.a - P.b) * s(psi))
              + P.c2 * (dU2 - dy - (P.a - P.b) * ds * dpsi))
        assert rear.vertical_force(0.0, x, y, psi, dx, dy, dpsi) == pytest.approx(F1, rel=1e-13)
        assert front.vertical_force(0.0, x, y, psi, dx, dy, dpsi) == pytest.approx(F2, rel=1e-13)
        Q = fs.generalized_force(0.0, q, qd, include_weight=False)
        expect = [0.0, F1 + F2, np.cos(psi) * (-P.b * F1 + (P.a - P.b) * F2), 0.0, 0.0]
        np.testing.assert_allclose(Q, expect, rtol=1e-13, atol=1e-12)


def test_generalized_forces_equal_pinocchio_external_wrenches(rng):
    """The elements' analytical generalized force equals Pinocchio's RNEA with the forces as
    external wrenches at the axle points (MobileManipulator.suspension_generalized_forces)."""
    mm = pinmm.MobileManipulator()
    for q, qd in _states(rng):
        Q = mm.forces.generalized_force(0.0, q, qd, include_weight=False)
        np.testing.assert_allclose(Q, mm.suspension_generalized_forces(q, qd), rtol=1e-12,
                                   atol=1e-11)


def test_weight_and_traction():
    w = WeightCompensation(P.m_B * P.g)
    q = np.array([0.3, 0.01, 0.2, 1.0, 1.2])
    np.testing.assert_array_equal(w.generalized_force(0.0, q, np.zeros(5)),
                                  [0.0, P.m_B * P.g, 0.0, 0.0, 0.0])
    tr = Traction(P.b)
    np.testing.assert_allclose(tr.generalized_force(q, 2.0),
                               [2.0, 0.0, 2.0 * P.b * np.sin(0.2), 0.0, 0.0], rtol=1e-15)
    with pytest.raises(pinmm.ParameterError, match="weight"):
        WeightCompensation(-1.0)


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_analytical_jacobians_equal_central_differences(deflection, rng):
    fs = ForceSet(P, ROAD, deflection)
    for e in fs.suspension:
        for q, qd in _states(rng, 8):
            Jq, Jv = e.jacobians(0.0, q, qd)
            Nq, Nv = numerical_jacobians(e, 0.0, q, qd)
            scale = max(1.0, np.max(np.abs(Jq)), np.max(np.abs(Jv)))
            assert np.max(np.abs(Jq - Nq)) < 1e-8 * scale
            assert np.max(np.abs(Jv - Nv)) < 1e-8 * scale


class _Cubic(ForceElement):
    """A smooth nonlinear element with known derivatives: Q = A tanh(B q) + C qd^3."""

    name = "cubic"

    def __init__(self, rng):
        self.A = rng.normal(size=(5, 5))
        self.B = rng.normal(size=(5, 5))
        self.C = rng.normal(size=5)

    def generalized_force(self, t, q, qd):
        return self.A @ np.tanh(self.B @ q) + self.C * qd ** 3

    def exact(self, q, qd):
        return (self.A @ np.diag(1 - np.tanh(self.B @ q) ** 2) @ self.B,
                np.diag(3 * self.C * qd ** 2))


def test_numerical_jacobians_reach_1e8_relative(rng):
    e = _Cubic(rng)
    for q, qd in _states(rng, 10):
        Jq, Jv = e.exact(q, qd)
        Nq, Nv = numerical_jacobians(e, 0.0, q, qd)
        assert np.max(np.abs(Nq - Jq)) <= 1e-8 * np.max(np.abs(Jq))
        assert np.max(np.abs(Nv - Jv)) <= 1e-8 * max(np.max(np.abs(Jv)), 1e-300)


def test_force_set_uses_numerical_jacobians_when_none_given(rng):
    e = _Cubic(rng)
    fs = ForceSet(P, ROAD, user=[e])
    fs0 = ForceSet(P, ROAD)
    q, qd = next(_states(rng, 1))
    Jq, Jv = fs.jacobians(0.0, q, qd)
    Jq0, Jv0 = fs0.jacobians(0.0, q, qd)
    Eq, Ev = e.exact(q, qd)
    np.testing.assert_allclose(Jq - Jq0, Eq, rtol=0, atol=1e-8 * np.max(np.abs(Eq)))
    np.testing.assert_allclose(Jv - Jv0, Ev, rtol=0, atol=1e-8 * np.max(np.abs(Ev)))


# ----------------------------------------------------------------- a user's element
DK, DC = 300.0, 40.0


def _extra_rear_spring(road=ROAD):
    return SpringDamper(DK, DC, -P.b, road, name="extra rear spring-damper")


@pytest.mark.parametrize("example, interaction", [(1, True), (1, False), (2, True)])
def test_extra_rear_spring_equals_raising_k1_c1_trajectories(example, interaction):
    task = pinmm.example_task(example)
    # tolerances well below the 1e-9 compared: the comparison is of the models, not of two
    # integrations' errors
    tol = dict(rtol=1e-11, atol=1e-13)
    with_el = pinmm.simulate(task, t_end=5.0, interaction=interaction,
                             forces=[_extra_rear_spring()], **tol)
    raised = pinmm.simulate(task, pinmm.Params(k1=P.k1 + DK, c1=P.c1 + DC), t_end=5.0,
                            interaction=interaction, **tol)
    assert with_el.finished and raised.finished
    np.testing.assert_allclose(with_el.q, raised.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(with_el.qd, raised.qd, rtol=0, atol=1e-9)
    for name in ("tau1", "tau2", "traction"):
        a, b = getattr(with_el, name), getattr(raised, name)
        assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b)))
    if interaction:  # the extra element's work is in the external work: the balance holds
        gap = with_el.energy - with_el.energy[0] - with_el.work
        assert np.max(np.abs(gap)) < 1e-6 * np.max(np.abs(with_el.work))
    assert with_el.forces == (_extra_rear_spring(),)  # the elements, as they went in


def test_extra_rear_spring_equals_raising_k1_c1_modes():
    raised = pinmm.Params(k1=P.k1 + DK, c1=P.c1 + DC)
    for task in (None, pinmm.example_task(1)):
        a = pinmm.modes(task, forces=[_extra_rear_spring()])
        b = pinmm.modes(task, raised)
        np.testing.assert_allclose(a.natural_frequencies, b.natural_frequencies, rtol=1e-8)
        np.testing.assert_allclose(a.damping_ratios, b.damping_ratios, rtol=1e-8)
    # the road input of the element enters B at the rear wheel
    la = pinmm.linearize(pinmm.example_task(1), forces=[_extra_rear_spring()])
    lb = pinmm.linearize(pinmm.example_task(1), raised)
    np.testing.assert_allclose(la.A, lb.A, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(la.B, lb.B, rtol=1e-8, atol=1e-8)


def test_a_user_element_without_jacobians_is_differentiated_numerically():
    class Generic(ForceElement):  # the same spring, through the plain protocol only
        def __init__(self):
            self.inner = _extra_rear_spring(pinmm.FlatRoad())

        def generalized_force(self, t, q, qd):
            return self.inner.generalized_force(t, q, qd)

    a = pinmm.modes(pinmm.example_task(1), forces=[Generic()])
    b = pinmm.modes(pinmm.example_task(1), pinmm.Params(k1=P.k1 + DK, c1=P.c1 + DC))
    np.testing.assert_allclose(a.natural_frequencies, b.natural_frequencies, rtol=1e-8)


def test_model_forces_argument_and_bad_elements():
    mm = pinmm.MobileManipulator(forces=[_extra_rear_spring()])
    q, qd = np.array([0.1, 0.01, 0.02, 1.0, 1.3]), np.array([0.3, 0.1, 0.2, 0.0, 0.0])
    base = pinmm.MobileManipulator()
    np.testing.assert_allclose(mm.external_generalized_forces(q, qd)
                               - base.external_generalized_forces(q, qd),
                               _extra_rear_spring().generalized_force(0.0, q, qd), rtol=1e-13)
    with pytest.raises(InputError, match="generalized_force"):
        pinmm.MobileManipulator(forces=[object()])
    with pytest.raises(InputError, match="list of force elements"):
        pinmm.MobileManipulator(forces=_extra_rear_spring())

    class Bad(ForceElement):
        def generalized_force(self, t, q, qd):
            return np.array([0.0, np.nan, 0.0, 0.0, 0.0])

    with pytest.raises(InputError, match="finite"):
        pinmm.MobileManipulator(forces=[Bad()]).external_generalized_forces(q, qd)
