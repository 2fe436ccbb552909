"""Force elements: the protocol, the built-ins against independent computations, a user's
element, and the numerical Jacobians."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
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
        # on Python floats (the right-hand sides' and the events' call: one bound function)
        xf, yf, pf, dxf, dyf, dpf = (float(v) for v in (x, y, psi, dx, dy, dpsi))
        for e, F in ((rear, F1), (front, F2)):
            Ff = e.vertical_force(0.0, xf, yf, pf, dxf, dyf, dpf)
            assert type(Ff) is float and Ff == pytest.approx(F, rel=1e-13)
            assert Ff == e.force_on_road(*e.road_input(xf, dxf), yf, pf, dyf, dpf)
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


def _trajectory(t):
    """A smooth pitch psi(t) [rad] and heave y(t) [m] with their first and second time
    derivatives (closed forms)."""
    w1, w2 = 2.3, 0.7
    psi = 0.4 * np.sin(w1 * t + 0.3) + 0.2 * np.cos(w2 * t)
    dpsi = 0.4 * w1 * np.cos(w1 * t + 0.3) - 0.2 * w2 * np.sin(w2 * t)
    ddpsi = -0.4 * w1 ** 2 * np.sin(w1 * t + 0.3) - 0.2 * w2 ** 2 * np.cos(w2 * t)
    y, dy = 0.03 * np.sin(1.9 * t), 0.03 * 1.9 * np.cos(1.9 * t)
    return y, psi, dy, dpsi, ddpsi


def _richardson(f, t, h):
    """d f/dt at t by central differences with one Richardson step (error O(h^4))."""
    d = lambda k: (f(t + k) - f(t - k)) / (2 * k)  # noqa: E731
    return (4 * d(h / 2) - d(h)) / 3


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_point_kinematics_on_arrays_equal_the_float_path_bit_for_bit(deflection, rng):
    """point_velocity, deflection_of and deflection_acceleration on numpy arrays give, entry
    by entry, exactly the floats of the scalar path (math.cos / math.sin)."""
    psi, dy, dpsi, ddpsi = (rng.normal(0, s, 50) for s in (0.8, 0.3, 1.0, 5.0))
    for e in ForceSet(P, ROAD, deflection).suspension:
        arrays = (e.point_velocity(psi, dy, dpsi), *e.deflection_of(psi, dpsi),
                  e.deflection_acceleration(psi, dpsi, ddpsi))
        floats = [[e.point_velocity(float(a), float(b), float(c)),
                   *e.deflection_of(float(a), float(c)),
                   e.deflection_acceleration(float(a), float(c), float(d))]
                  for a, b, c, d in zip(psi, dy, dpsi, ddpsi)]
        for out in floats:
            assert all(type(v) is float for v in out)
        for k, got in enumerate(arrays):
            assert type(got) is np.ndarray and got.shape == psi.shape
            np.testing.assert_array_equal(got, [out[k] for out in floats])


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_wheel_load_and_point_velocity_cos_on_arrays_equal_the_float_path_bit_for_bit(
        deflection, rng):
    """The wheel load N = preload + F (wheel_load, which load, the contact's loads and its
    lift-off events call) and point_velocity_cos (the velocity from cos psi at hand) give on
    numpy arrays, entry by entry, exactly the floats of the scalar path; point_velocity_cos
    with cos psi is point_velocity's bits; and the contact's loads are exactly 0 for an
    airborne wheel, N_i for one on the road."""
    from pinmm.system.contact import BilateralContact
    n = 40
    x, y, psi, dx, dy, dpsi = (rng.normal(0, s, n) for s in (3.0, 0.05, 0.3, 0.5, 0.3, 1.0))
    suspension = ForceSet(P, ROAD, deflection).suspension
    F = [e.vertical_force(0.0, x, y, psi, 0.7, dy, dpsi) for e in suspension]
    for e, Fi in zip(suspension, F):
        N, v = e.wheel_load(Fi), e.point_velocity_cos(np.cos(psi), dy, dpsi)
        assert type(N) is np.ndarray and type(v) is np.ndarray
        floats = [(e.wheel_load(float(f)), e.point_velocity_cos(math.cos(a), float(b),
                                                                  float(c)))
                  for f, a, b, c in zip(Fi, psi, dy, dpsi)]
        np.testing.assert_array_equal(N, [f[0] for f in floats])
        np.testing.assert_array_equal(v, [f[1] for f in floats])
        np.testing.assert_array_equal(v, e.point_velocity(psi, dy, dpsi))
        for k in range(n):
            q = np.array([x[k], y[k], psi[k], 0.0, 0.0])
            qd = np.array([0.7, dy[k], dpsi[k], 0.0, 0.0])
            assert e.load(0.0, q, qd) == floats[k][0]
    airborne = (rng.random(n) < 0.5, rng.random(n) < 0.5)
    N1, N2 = BilateralContact(suspension).loads(airborne, F)
    for Ni, air, e, Fi in zip((N1, N2), airborne, suspension, F):
        np.testing.assert_array_equal(Ni[air], 0.0)
        np.testing.assert_array_equal(Ni[~air], e.wheel_load(Fi)[~air])


def test_wheel_loads_at_rest_on_a_flat_road_are_the_lever_rule():
    """At the static equilibrium (q = 0, at rest) on a flat road the springs carry nothing
    (F = 0) and the wheel loads are the lever rule's shares of m_B g, summing to m_B g."""
    flat = pinmm.FlatRoad()
    for deflection in ("small_angle", "exact"):
        rear, front = ForceSet(P, flat, deflection).suspension
        q = qd = np.zeros(5)
        w = P.m_B * P.g
        N1, N2 = rear.load(0.0, q, qd), front.load(0.0, q, qd)
        assert N1 == pytest.approx(w * (P.a - P.b) / P.a, rel=1e-15)
        assert N2 == pytest.approx(w * P.b / P.a, rel=1e-15)
        assert N1 + N2 == pytest.approx(w, rel=1e-15)
        # the moments about the CoM balance: N1 b = N2 (a - b)
        assert N1 * P.b == pytest.approx(N2 * (P.a - P.b), rel=1e-14)


def test_weight_out_of_an_energy_is_m_B_g_y_on_floats_and_arrays(rng):
    """WeightCompensation.without_weight takes m_B g y [J] out of an energy (the element's
    potential -m_B g y), on arrays entry for entry the floats' bits; the model's gravity
    potential energy is then the links' m1 g Y_c1 + m2 g Y_c2 from their CoM heights."""
    w = WeightCompensation(P.m_B * P.g)
    E, y = rng.normal(0, 50.0, 30), rng.normal(0, 0.05, 30)
    out = w.without_weight(E, y)
    np.testing.assert_array_equal(out, [w.without_weight(float(a), float(b))
                                        for a, b in zip(E, y)])
    np.testing.assert_allclose(out, E - P.m_B * P.g * y, rtol=0, atol=1e-13)
    mm = pinmm.MobileManipulator(P)
    m, d = mm.model, mm.model.createData()
    links = range(mm.joint_id("root") + 1, m.njoints)  # the arm's links after the vehicle
    for q, _ in _states(rng, 5):
        pin.forwardKinematics(m, d, q)
        links_pe = sum(m.inertias[j].mass * P.g * d.oMi[j].act(m.inertias[j].lever)[1]
                       for j in links)
        assert sum(m.inertias[j].mass for j in links) == P.m1 + P.m2
        assert mm.gravity_potential_energy(q) == pytest.approx(links_pe, rel=1e-13, abs=1e-12)


@pytest.mark.parametrize("deflection", ["small_angle", "exact"])
def test_point_velocity_and_deflection_rates_equal_differences_along_a_trajectory(deflection):
    """Along a smooth (y(t), psi(t)): point_velocity is d/dt of the point's height
    y + x_body sin(psi) in {S}, and deflection_acceleration is d/dt of deflection_of's rate
    (central differences with a Richardson step); the small-angle law is x_body ddpsi."""
    t = np.linspace(0.0, 6.0, 121)
    y, psi, dy, dpsi, ddpsi = _trajectory(t)
    for e in ForceSet(P, ROAD, deflection).suspension:
        height = lambda tt: _trajectory(tt)[0] + e.x_body * np.sin(_trajectory(tt)[1])  # noqa: E731
        v = e.point_velocity(psi, dy, dpsi)
        np.testing.assert_allclose(v, _richardson(height, t, 1e-3), rtol=0, atol=1e-11)
        rate = lambda tt: e.deflection_of(_trajectory(tt)[1], _trajectory(tt)[3])[1]  # noqa: E731
        acc = e.deflection_acceleration(psi, dpsi, ddpsi)
        scale = np.max(np.abs(acc))
        np.testing.assert_allclose(acc, _richardson(rate, t, 1e-3), rtol=0, atol=1e-10 * scale)
        if deflection == "small_angle":
            np.testing.assert_array_equal(acc, e.x_body * ddpsi)


def test_a_spring_dampers_fields_are_fixed_at_construction():
    """Its constants are compiled into the right-hand sides' sums and its hash is of its
    fields: setting one afterwards is refused with the field named (before, a float x kept
    the old k while an array x read the new one)."""
    from pinmm.errors import NotSupportedError
    from pinmm.road import HarmonicRoad
    sd = SpringDamper(1e4, 500.0, -0.5, HarmonicRoad(U0=0.05, wavelength=2.0))
    F = sd.vertical_force(0.0, 0.3, 0.01, 0.02, 1.0, 0.1, 0.2)
    for name in SpringDamper.FIELDS:
        with pytest.raises(NotSupportedError, match=f"SpringDamper.{name} = "):
            setattr(sd, name, getattr(sd, name))
    assert sd.vertical_force(0.0, 0.3, 0.01, 0.02, 1.0, 0.1, 0.2) == F
    stiffer = SpringDamper(2e4, 500.0, -0.5, sd.road)
    U, dU = sd.road_input(0.3, 1.0)
    s, ds = -0.5 * 0.02, -0.5 * 0.2  # the small-angle deflection x_body psi and its rate
    assert stiffer.vertical_force(0.0, 0.3, 0.01, 0.02, 1.0, 0.1, 0.2) == pytest.approx(
        2e4 * (U - 0.01 - s) + 500.0 * (dU - 0.1 - ds), rel=1e-14)
