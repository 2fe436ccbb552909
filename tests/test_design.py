"""pinmm.apps.design.panels: what the design page shows equals pinmm.modes and
pinmm.frequency_response exactly, the linear wheel-load margin and lift-off ranges follow their
definition, and every case where the linear picture does not hold has a banner saying why."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

import pinmm
from pinmm.apps.design import panels
from pinmm.apps.design.panels import (CURVE_OUTPUTS, FIELD_GROUPS, FIELD_RANGES, check_field,
                                 lift_off_ranges, margin, speed_grid)
from pinmm.linear import frequency_response, linearize, modes
from pinmm.road import ISO8608Road

from conftest import random_params


def _check_equal(d, params, task, elbow=1):
    """``d`` (from panels) against the public functions called with the same inputs."""
    v = params.v
    lp, lt = params.replace(v_f=v), task.with_speed(v)
    m = modes(lt, lp, interaction=True, elbow=elbow)
    for name in ("natural_frequencies", "damped_frequencies", "damping_ratios",
                 "critical_speeds", "eigenvalues", "shapes"):
        np.testing.assert_array_equal(getattr(d.modes, name), getattr(m, name))
    assert d.modes.dominant == m.dominant and d.modes.label == m.label
    alone = modes(None, params)
    np.testing.assert_array_equal(d.modes_alone.natural_frequencies, alone.natural_frequencies)
    np.testing.assert_array_equal(d.modes_alone.damping_ratios, alone.damping_ratios)
    for inter, key in ((True, "with"), (False, "without")):
        fr = frequency_response(d.speeds, task, params, interaction=inter, elbow=elbow)
        here = frequency_response([v], task, params, interaction=inter, elbow=elbow)
        for name in CURVE_OUTPUTS:
            np.testing.assert_array_equal(d.amplitudes[key][name], fr.amplitudes[name])
            assert d.at_speed[key][name] == here.amplitudes[name][0]


def test_panels_equal_modes_and_frequency_response_table_one():
    d = panels()
    _check_equal(d, pinmm.Params(), pinmm.example_task(1))
    assert d.banners == []


@pytest.mark.parametrize("seed", range(3))
def test_panels_equal_modes_and_frequency_response_random_params(seed):
    rng = np.random.default_rng(seed)
    p = random_params(rng)
    # a level line in reach of the arm base at the operating point
    p = p.replace(l1=0.8, l2=0.8, c=0.1, e=0.2)
    task = pinmm.StraightLine(0.0, 1.1)
    for elbow in (1, -1):
        d = panels(p, task, elbow=elbow)
        _check_equal(d, p, task, elbow)


def test_margin_and_lift_off_ranges_follow_their_definition():
    p = pinmm.Params(U0=0.08)
    d = panels(p)
    for inter, key in ((True, "with"), (False, "without")):
        lm = linearize(pinmm.example_task(1).with_speed(p.v), p, interaction=inter)
        Ns = lm.operating_point["wheel_loads"]
        assert d.static_loads[key] == tuple(Ns)
        A = d.amplitudes[key]
        want = np.maximum(0.0, 2 * np.minimum(Ns[0] - A["N1"], Ns[1] - A["N2"]) / Ns.sum())
        np.testing.assert_array_equal(d.margins[key], want)
        zero = d.speeds[d.margins[key] == 0.0]
        ranges = d.lift_off[key]
        assert ranges, "U0 = 8 cm lifts a wheel somewhere in the grid"
        for v in zero:  # every speed with zero margin lies in a reported range, and back
            assert any(lo - 1e-12 <= v <= hi + 1e-12 for lo, hi in ranges)
        inside = [v for v in d.speeds if any(lo < v < hi for lo, hi in ranges)]
        assert set(inside) <= set(zero)
        # the range ends are the zero crossings of min_i (N_i* - |N_i|) (linear interpolation)
        s = np.minimum(Ns[0] - A["N1"], Ns[1] - A["N2"])
        for lo, hi in ranges:
            for end in (lo, hi):
                if d.speeds[0] < end < d.speeds[-1]:
                    assert abs(np.interp(end, d.speeds, s)) < 1e-9 * Ns.sum()
    assert any(k == "lift-off" for k, _ in d.banners)


def test_margin_helpers_on_made_up_loads():
    amps = {"N1": np.array([0.0, 50.0, 100.0, 50.0]), "N2": np.array([0.0, 10.0, 20.0, 90.0])}
    # min_i (N_i* - |N_i|) = [80, 50, 0, -10] N for N* = (100, 80) N
    np.testing.assert_allclose(margin(amps, (100.0, 80.0)), [160 / 180, 100 / 180, 0.0, 0.0])
    assert lift_off_ranges([1.0, 2.0, 3.0, 4.0], amps, (100.0, 80.0)) == [(3.0, 4.0)]
    amps = {"N1": np.array([120.0, 50.0, 50.0]), "N2": np.zeros(3)}
    # [-20, 50, 50]: lifted at the first speed, back on the ground at 1 + 20 / 70
    assert lift_off_ranges([1.0, 2.0, 3.0], amps, (100.0, 80.0)) == \
        [(1.0, pytest.approx(1.0 + 20.0 / 70.0))]


def test_lift_off_banner_names_the_wheel_and_the_loads():
    d = panels(pinmm.Params(U0=0.08, v=0.7))
    text = " ".join(t for k, t in d.banners if k == "lift-off")
    assert "leave the ground at v = 0.7 m/s" in text and "static load" in text


def test_banner_for_a_line_out_of_reach():
    d = panels(pinmm.Params(l1=0.4, l2=0.4))
    kinds = [k for k, _ in d.banners]
    assert "reach" in kinds and d.modes is None and "with" not in d.amplitudes
    assert d.modes_alone.natural_frequencies.size == 2
    assert "outside the reach" in dict(d.banners)["reach"]


def test_banner_for_an_operating_point_near_the_impasse():
    d = panels(pinmm.Params(), pinmm.StraightLine(0.0, 1.53), impasse_tol=0.2)
    assert "impasse" in dict(d.banners)
    assert "det S / det M_vv" in dict(d.banners)["impasse"]
    assert d.modes is None and "without" in d.amplitudes  # the vehicle alone has no impasse


def test_banner_for_a_line_that_is_not_level_and_for_v_f_not_v():
    d = panels(task=pinmm.example_task(2))
    assert "not-level" in dict(d.banners) and d.modes is None and d.amplitudes == {}
    d = panels(pinmm.Params(v_f=0.5))
    assert "speed" in dict(d.banners)
    _check_equal(d, pinmm.Params(v_f=0.5), pinmm.example_task(1))


def test_iso_road_adds_rms_and_lift_off_probability():
    road = ISO8608Road("D")
    d = panels(road=road)
    r = d.random
    assert r is not None and r["band"] == road.band and r["road"] == road.describe()
    rr = pinmm.linear.random_response(r["speeds"], pinmm.example_task(1), road,
                                      pinmm.Params())
    for name in CURVE_OUTPUTS:
        np.testing.assert_array_equal(r["rms"][name], rr.rms[name])
    np.testing.assert_array_equal(r["lift_off_probability"], rr.lift_off_probability)
    j = int(np.argmin(np.abs(r["speeds"] - 0.3)))
    assert r["at_speed"]["rms"]["y"] == rr.rms["y"][j]


def test_field_ranges_cover_every_params_field_and_hold_table_one():
    grouped = [n for _, names in FIELD_GROUPS for n in names]
    assert sorted(grouped) == sorted(pinmm.Params.field_names()) == sorted(FIELD_RANGES)
    assert [g for g, _ in FIELD_GROUPS] == ["vehicle", "suspension", "arm", "road", "task"]
    for f in dataclasses.fields(pinmm.Params):
        assert check_field(f.name, f.default) == f.default


def test_check_field_refuses_values_outside_the_range():
    with pytest.raises(pinmm.ParameterError, match=r"k1 = 50000 N/m is outside the design "
                                                   r"range \[50, 20000\] N/m"):
        check_field("k1", 50000)
    with pytest.raises(pinmm.ParameterError, match="must be a number"):
        check_field("k1", "stiff")
    with pytest.raises(pinmm.ParameterError, match="outside"):
        check_field("c1", math.nan)
    with pytest.raises(pinmm.ParameterError, match="unknown parameter"):
        check_field("zz", 1.0)


def test_speed_grid_holds_the_resonances_and_the_current_speed():
    p = pinmm.Params(v=1.4)
    v = speed_grid(p)
    assert v[0] > 0 and v[-1] >= 2 * p.v
    assert v[-1] >= 1.5 * modes(None, p).critical_speeds.max()


def test_csv_holds_every_curve():
    d = panels()
    text = d.csv()
    head = text.splitlines()[0].split(",")
    assert head[0] == "v [m/s]" and len(head) == 1 + 2 * (len(CURVE_OUTPUTS) + 1)
    data = np.loadtxt(text.splitlines()[1:], delimiter=",")
    np.testing.assert_allclose(data[:, 0], d.speeds, rtol=1e-9)
    col = head.index("y with interaction [m]")
    np.testing.assert_allclose(data[:, col], d.amplitudes["with"]["y"], rtol=1e-9)


def test_bad_inputs_are_errors():
    with pytest.raises(pinmm.InputError, match="elbow"):
        panels(elbow=0)
    with pytest.raises(pinmm.InputError, match="StraightLine"):
        panels(task="line")
    with pytest.raises(pinmm.InputError, match="ISO8608Road"):
        panels(road=pinmm.HarmonicRoad(0.01, 1.0))
    with pytest.raises(pinmm.InputError, match="v = 0.0 m/s"):
        panels(pinmm.Params(v=0.0, v_f=0.0))


def test_toml_export_reads_back():
    pytest.importorskip("viser")
    from pinmm.apps.design.export import params_toml
    p = pinmm.Params(k1=1500.0, U0=0.02)
    text = params_toml(p, pinmm.example_task(1), elbow=-1, interaction=False,
                       contact="bilateral", road="harmonic")
    data = tomllib.loads(text)
    assert pinmm.Params(**data["params"]) == p
    assert data["task"] == {"alpha": 0.0, "beta": 1.2}
    assert data["options"] == {"elbow": -1, "interaction": False, "contact": "bilateral",
                               "road": "harmonic"}


# ------------------------------------------------------------------ the runs a process keeps
def _inputs(k1: float):
    from pinmm.apps.design.inputs import PageInputs
    return PageInputs(pinmm.Params(k1=k1), pinmm.example_task(1))


def test_looking_up_new_inputs_keeps_the_stored_runs():
    """A lookup of inputs with no run stores nothing: however many new inputs are looked up,
    the stored runs stay; storing MAX_RUNS more runs drops the least recently used."""
    from pinmm.apps.design.inputs import MAX_RUNS, forget, store_run, stored_run
    forget()
    try:
        kept = object()
        store_run(_inputs(1000.0), kept)
        for i in range(3 * MAX_RUNS):  # new inputs, looked up (a page's first question)
            assert stored_run(_inputs(2000.0 + i)) is None
        assert stored_run(_inputs(1000.0)) is kept
        others = [object() for _ in range(MAX_RUNS)]
        for i, other in enumerate(others[:-1]):
            store_run(_inputs(3000.0 + i), other)
        assert stored_run(_inputs(1000.0)) is kept  # MAX_RUNS stored: all kept
        store_run(_inputs(4000.0), others[-1])  # one more: the least recently used goes
        assert stored_run(_inputs(3000.0)) is None
        assert stored_run(_inputs(1000.0)) is kept and stored_run(_inputs(4000.0)) is others[-1]
    finally:
        forget()


def test_a_run_asked_for_while_it_is_computed_is_computed_once():
    """Two threads asking for the run of the same inputs at once (the server's warm-up and a
    page that connected meanwhile): one computes it, the other waits and gets that run; a
    failed computation is not stored, and the next caller computes the run itself."""
    import threading
    import time
    from pinmm.apps.design.inputs import computed_run, forget, stored_run
    forget()
    calls, started = [], threading.Event()
    track = object()

    def compute():
        calls.append(threading.current_thread().name)
        started.set()
        time.sleep(0.3)
        return track

    inputs = _inputs(1100.0)
    out = {}
    try:
        first = threading.Thread(target=lambda: out.setdefault("first",
                                                               computed_run(inputs, compute)))
        first.start()
        assert started.wait(10.0)
        second = computed_run(inputs, compute)  # asked while the first thread computes
        first.join(10.0)
        assert len(calls) == 1
        assert out["first"] == (track, True) and second == (track, False)
        assert stored_run(inputs) is track

        def failing():
            calls.append("failing")
            raise pinmm.ReachError("no run")

        other = _inputs(1200.0)
        with pytest.raises(pinmm.ReachError):
            computed_run(other, failing)
        assert stored_run(other) is None
        assert computed_run(other, compute) == (track, True)
    finally:
        forget()
