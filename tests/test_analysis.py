"""Amplitudes and sweeps."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import pinmm
from pinmm import InputError, Params, amplitude, example_task, sweep


@pytest.mark.parametrize("f", [0.2, 1.0, 2.466, 3.3])
@pytest.mark.parametrize("phase", [0.0, 0.7, 2.0])
def test_amplitude_of_a_sampled_sinusoid(f, phase):
    """The parabolic refinement removes the sampling bias: error ~ (omega dt)^4."""
    t = np.arange(0, 12.0 + 1e-9, 0.01)
    A = 0.37
    a = amplitude(1.5 + A * np.sin(2 * np.pi * f * t + phase), t, 6.0)
    raw = 0.5 * np.ptp((1.5 + A * np.sin(2 * np.pi * f * t + phase))[t >= 6.0])
    w = 2 * np.pi * f * 0.01
    assert abs(a - A) / A < max(w ** 4, 1e-12)
    assert abs(a - A) <= abs(raw - A) + 1e-15


def test_amplitude_window_selects_the_tail():
    t = np.linspace(0, 10, 1001)
    s = np.where(t < 5, 10 * np.sin(2 * np.pi * t), np.sin(2 * np.pi * t))
    assert abs(amplitude(s, t, 4.0) - 1.0) < 1e-6
    assert amplitude(s, t, 10.0) > 9.9


@pytest.mark.parametrize("args, match", [
    (([1, 2, 3], [0, 1], 1.0), "equal length"),
    (([1, 2], [0, 1], 1.0), "at least 3"),
    (([1, np.nan, 3], [0, 1, 2], 1.0), "finite"),
    (([1, 2, 3], [0, 1, 2], 0.0), "window = 0.0"),
    (([1, 2, 3], [0, 1, 2], 5.0), r"window = 5.0 s is invalid: must lie in \(0, 2\]"),
])
def test_amplitude_errors(args, match):
    with pytest.raises(InputError, match=match):
        amplitude(*args)


def test_sweep_serial_equals_simulation():
    speeds = [0.3, 0.5]
    r = sweep(speeds, example_task(1), max_workers=1, progress=False)
    assert r.method == "time" and r.interaction and list(r.speeds) == speeds
    assert set(r.amplitudes) == {"y", "psi", "theta1", "theta2", "tau1", "tau2"}
    # the first speed by hand
    p = Params(v=0.3, v_f=0.3)
    window = max(3.0, 2 * p.wavelength / 0.3)
    sim = pinmm.simulate(example_task(1).with_speed(0.3), p, t_end=window + 5.0 + 0.01, rtol=1e-8,
                         atol=1e-10)
    assert r.amplitudes["y"][0] == amplitude(sim.y, sim.t, window)
    assert r.status == ["finished", "finished"]


def test_sweep_accepts_any_executor():
    speeds = [0.25, 0.4]
    with ThreadPoolExecutor(max_workers=2) as ex:
        a = sweep(speeds, example_task(1), executor=ex, progress=False, interaction=False)
    b = sweep(speeds, example_task(1), max_workers=1, progress=False, interaction=False)
    for k in a.amplitudes:
        assert np.array_equal(a.amplitudes[k], b.amplitudes[k])


def test_sweep_process_pool_and_plot(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    r = sweep([0.2, 0.6], example_task(1), progress=False)
    assert np.all(np.isfinite(r.amplitudes["theta2"]))
    axes = r.plot()
    assert len(axes) == 4 and "deg" in axes[1].get_ylabel()
    import json
    json.dumps(r.to_dict())


@pytest.mark.parametrize("kw, match", [
    ({"speeds": []}, "speeds"), ({"speeds": [0.0]}, "speeds"), ({"speeds": [np.nan]}, "speeds"),
    ({"speeds": [0.3], "method": "fft"}, "method"), ({"speeds": [0.3], "elbow": 3}, "elbow"),
    ({"speeds": [0.3], "outputs": ("zeta",)}, "unknown outputs"),
])
def test_sweep_errors(kw, match):
    speeds = kw.pop("speeds")
    with pytest.raises(InputError, match=match):
        sweep(speeds, example_task(1), progress=False, **kw)


def test_amplitude_needs_increasing_times():
    with pytest.raises(InputError, match=r"strictly increasing, but t\[2\] = 1.0 <= t\[1\] = 2.0"):
        amplitude([1, 2, 3], [0, 2, 1], 1.0)
    with pytest.raises(InputError, match="arrays of numbers"):
        amplitude("abc", [0, 1, 2], 1.0)


@pytest.mark.parametrize("kw, match", [
    ({"task": None}, "task must be a pinmm.StraightLine"),
    ({"executor": 5}, "executor must be a concurrent.futures.Executor"),
    ({"t_settle": -1.0}, "t_settle = -1.0 s"),
    ({"method": "linear", "outputs": ("foo",)}, r"unknown outputs \['foo'\]"),
])
def test_sweep_argument_errors(kw, match):
    task = kw.pop("task", example_task(1))
    with pytest.raises(InputError, match=match):
        sweep([0.3], task, progress=False, **kw)


def test_sweep_speed_and_params_errors():
    with pytest.raises(InputError, match=r"speeds = \[.a.\] is invalid: must be numbers \[m/s\]"):
        sweep(["a"], example_task(1), progress=False)
    with pytest.raises(InputError, match="params must be a pinmm.Params"):
        sweep([0.3], example_task(1), params="x", progress=False)


def test_sweep_without_settling_time_covers_its_window():
    r = sweep([0.3], example_task(1), t_settle=0.0, dt=0.07, max_workers=1, progress=False)
    assert r.status == ["finished"] and np.all(np.isfinite(r.amplitudes["y"]))


def test_linear_sweep_honours_outputs():
    r = sweep([0.3, 0.5], example_task(1), method="linear", outputs=("y", "N1"))
    assert set(r.amplitudes) == {"y", "N1"}
