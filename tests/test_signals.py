"""The signal registry: every output quantity once, with its unit, label and getter."""

from __future__ import annotations

import numpy as np
import pytest

import pinmm
from pinmm.errors import InputError
from pinmm.signals import CSV_SIGNALS, SIGNALS, SWEEP_SIGNALS, signal


@pytest.fixture(scope="module")
def run():
    return pinmm.simulate(pinmm.example_task(1), t_end=1.0)


def test_every_label_names_its_display_unit():
    for name, s in SIGNALS.items():
        assert s.label.endswith(f"[{s.display_unit}]"), name
        assert s.header == f"{name} [{s.unit}]"
    for name in ("psi", "theta1", "theta2"):
        assert SIGNALS[name].unit == "rad" and SIGNALS[name].display_unit == "deg"
        assert SIGNALS[name].display_scale == pytest.approx(180 / np.pi, rel=1e-15)
    for name in ("tau1", "tau2"):
        assert SIGNALS[name].unit == "N m"
    for name in ("traction", "N1", "N2", "F1", "F2", "fx", "fy"):
        assert SIGNALS[name].unit == "N"


def test_getters_read_the_result_arrays(run):
    assert np.array_equal(signal("y").values(run), run.q[:, 1])
    assert np.array_equal(signal("dtheta2").values(run), run.qd[:, 4])
    assert np.array_equal(signal("N2").values(run), run.wheel_loads[:, 1])
    assert np.array_equal(signal("desired_Y").values(run), run.desired[:, 1])
    assert np.array_equal(run.signal("servo_margin"), run.servo.margin)
    np.testing.assert_allclose(signal("psi").display(run), np.degrees(run.psi), rtol=1e-15)


def test_csv_header_is_the_registry(run, tmp_path):
    path = run.to_csv(tmp_path / "r.csv")
    header = path.read_text().splitlines()[0].split(",")
    present = [n for n in CSV_SIGNALS if SIGNALS[n].values(run) is not None]
    assert header == [SIGNALS[n].header for n in present]
    assert "tau1_cmd" not in present and "servo_margin" in present  # no controller here


def test_sweep_signals_are_the_sweepable_ones():
    assert set(SWEEP_SIGNALS) == {"y", "psi", "theta1", "theta2", "tau1", "tau2", "N1", "N2",
                                  "ee_error", "load_margin"}


def test_unknown_signal_names_the_valid_ones():
    with pytest.raises(InputError, match="unknown signal 'zz'.*'tau1'"):
        signal("zz")


def test_missing_optional_signal_is_an_error_not_nan():
    r = pinmm.simulate(pinmm.example_task(1), t_end=0.2, interaction=False)
    assert r.servo is None
    with pytest.raises(InputError, match="no 'servo_margin'"):
        r.signal("servo_margin")
