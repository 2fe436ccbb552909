"""LinearModel.to_control() and ClosedLoopModel.to_control(): python-control state-space
systems with pinmm's signal names, whose poles are pinmm's modes (pinmm.modes, which for the
vehicle alone is built by another code path: the vehicle-alone matrices) and whose frequency
response, evaluated by python-control, is pinmm's (LinearModel.transfer, and the phasors of
pinmm.frequency_response for the harmonic road) to 1e-10."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import pinmm
from pinmm.linear import INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES

control = pytest.importorskip("control", reason="python-control (pinmm[control], part of the "
                                                "test extra) is not installed")

#: Angular frequencies of the comparisons [rad/s]: 400 points over six decades, the modes
#: (about 9 and 14 rad/s) included.
OMEGA = np.logspace(-2, 4, 400)
TOL = 1e-10


@pytest.fixture(scope="module")
def coupled():
    lm = pinmm.linearize(pinmm.example_task(1))
    return lm, lm.to_control()


def _rel(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def test_signals_carry_pinmms_names(coupled):
    lm, sys_ = coupled
    assert isinstance(sys_, control.StateSpace)
    assert sys_.state_labels == list(STATE_NAMES) == ["y", "psi", "dy", "dpsi"]
    assert sys_.input_labels == list(INPUT_NAMES) == ["U1", "U2", "dU1", "dU2"]
    assert sys_.output_labels == list(OUTPUT_NAMES)
    assert sys_.isctime() and not sys_.isdtime(strict=True)
    for M, N in ((sys_.A, lm.A), (sys_.B, lm.B), (sys_.C, lm.C), (sys_.D, lm.D)):
        assert np.array_equal(np.asarray(M), N)


@pytest.mark.parametrize("interaction", [True, False])
def test_poles_are_the_modes(interaction):
    """The poles, and python-control's natural frequencies and damping ratios (control.damp),
    are pinmm.modes' (coupled: the servo-constrained system; without interaction: the vehicle
    alone, whose modes pinmm.modes computes from vehicle_alone_matrices), to 1e-10."""
    task = pinmm.example_task(1)
    sys_ = pinmm.linearize(task, interaction=interaction).to_control()
    md = pinmm.modes(task, interaction=interaction)
    poles = np.sort_complex(sys_.poles())
    assert _rel(poles, np.sort_complex(md.eigenvalues.ravel())) < TOL
    wn, zeta, p = control.damp(sys_, doprint=False)
    order = np.argsort(wn + 1e-9 * np.imag(p))[::2]        # one pole of each conjugate pair
    assert _rel(wn[order] / (2 * math.pi), md.natural_frequencies) < TOL
    assert _rel(zeta[order], md.damping_ratios) < TOL


def test_frequency_response_is_pinmms(coupled):
    """python-control's G(j omega) at 400 frequencies equals LinearModel.transfer, entry by
    entry (output by output, input by input, looked up by name), to 1e-10 relative."""
    lm, sys_ = coupled
    G = sys_.frequency_response(OMEGA, squeeze=False).complex      # (outputs, inputs, K)
    T = lm.transfer(OMEGA)                                          # (K, outputs, inputs)
    for out in ("y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2"):
        for inp in INPUT_NAMES:
            i, j = sys_.find_output(out), sys_.find_input(inp)
            g, t = G[i, j], T[:, lm.output_index(out), lm.input_names.index(inp)]
            assert _rel(g, t) < TOL, (out, inp)


def test_harmonic_road_response_is_frequency_response():
    """The response to the harmonic road U0 sin(2 pi X / lambda) under both wheels, built here
    from its definition (U_i = U0 e^{j phi_i}, dU_i = j omega U_i with the wheelbase phases
    phi1 = -2 pi b / lambda, phi2 = 2 pi (a - b) / lambda), through python-control's G(j omega),
    equals pinmm.frequency_response's phasors at 200 speeds to 1e-10."""
    p = pinmm.Params()
    lm = pinmm.linearize(pinmm.example_task(1), p)
    speeds = np.linspace(0.02, 2.0, 200)
    fr = pinmm.frequency_response(speeds, params=p, linear_model=lm)
    omega = 2 * math.pi * speeds / p.wavelength
    G = lm.to_control().frequency_response(omega, squeeze=False).complex
    phase = np.exp(1j * np.array([-2 * math.pi * p.b / p.wavelength,
                                  2 * math.pi * (p.a - p.b) / p.wavelength]))
    u = p.U0 * np.concatenate([np.tile(phase, (omega.size, 1)).T,
                               1j * omega[None, :] * phase[:, None]])     # (4, K)
    Y = np.einsum("ijk,jk->ik", G, u)
    for i, name in enumerate(OUTPUT_NAMES[:8]):
        assert _rel(Y[i], fr.phasors[name]) < TOL, name


def test_a_uniform_road_lift_raises_the_vehicle_alone_rigidly():
    """A physical check of the exported system: the vehicle alone on a road raised by 1 m
    under both wheels settles 1 m higher with no pitch (python-control's DC gain)."""
    sys_ = pinmm.linearize(pinmm.example_task(1), interaction=False).to_control()
    dc = np.asarray(control.dcgain(sys_))
    lift = dc[:, sys_.find_input("U1")] + dc[:, sys_.find_input("U2")]
    assert abs(lift[sys_.find_output("y")] - 1.0) < 1e-12
    assert abs(lift[sys_.find_output("psi")]) < 1e-12


def test_closed_loop_model_exports_its_poles():
    """The closed loop under PD + gravity compensation: 8 named states, outputs the states, no
    inputs; its poles are ClosedLoopModel.eigenvalues and pinmm.modes(controller=...)'s."""
    ctl = pinmm.control.PDGravity(500.0, 50.0)
    cl = pinmm.linear.linearize_closed_loop(ctl)
    sys_ = cl.to_control()
    assert sys_.state_labels == sys_.output_labels == list(cl.state_names)
    assert sys_.ninputs == 0 and np.array_equal(np.asarray(sys_.C), np.eye(8))
    poles = np.sort_complex(sys_.poles())
    assert _rel(poles, cl.eigenvalues) < TOL
    md = pinmm.modes(pinmm.example_task(1), controller=ctl)
    wn = np.sort(np.abs(poles[poles.imag >= 0]))
    complex_modes = np.sort(md.natural_frequencies[md.damped_frequencies > 0]) * 2 * math.pi
    assert all(np.min(np.abs(wn - w)) < 1e-8 * w for w in complex_modes)


def test_without_python_control_the_error_names_the_extra(monkeypatch, coupled):
    lm, _ = coupled
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(pinmm.MissingDependencyError, match=r'pip install "pinmm\[control\]"'):
        lm.to_control()
