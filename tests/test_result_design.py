"""One design for every result object (issue 18): the same verbs (named arrays with units from
the signal registry, to_pandas, to_json/from_json, to_csv/from_csv, plot(outputs, axes)), and
a JSON round trip that gives equal arrays and equal inputs (road, force elements, controller
included)."""

from __future__ import annotations

import json

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

import pinmm
from pinmm.control import ComputedTorque, PDGravity
from pinmm.errors import InputError
from pinmm.linear import ClosedLoopModel, LinearModel, RandomResponse, linearize_closed_loop
from pinmm.results import ResultIO, SimulationResult, SweepResult
from pinmm.road import ISO8608Road
from pinmm.signals import SIGNALS, quantity
from pinmm.studies.liftoff import LiftOffMap, lift_off_map
from pinmm.system.forces import SpringDamper

P = pinmm.Params()
ISO = ISO8608Road("C", seed=3)


def _extra(road=ISO):
    return SpringDamper(300.0, 40.0, -P.b, road, name="extra rear spring-damper")


@pytest.fixture(scope="module")
def iso_run():
    """An ISO 8608 run with a user's force element (the case the issue names)."""
    return pinmm.simulate(pinmm.example_task(1), t_end=1.0, road=ISO, forces=[_extra()],
                          progress=False)


@pytest.fixture(scope="module")
def ctrl_run():
    return pinmm.simulate(pinmm.example_task(1), t_end=1.0, road=ISO, forces=[_extra()],
                          controller=ComputedTorque(400.0, 40.0, base="kinematic"),
                          torque_limits=(12.0, 9.0), progress=False)


def _same_arrays(a: ResultIO, b: ResultIO):
    ta, tb = a.table(), b.table()
    assert list(ta) == list(tb)
    for k in ta:
        if isinstance(ta[k], list):
            assert ta[k] == tb[k], k
        else:
            assert np.array_equal(np.asarray(ta[k]), np.asarray(tb[k]), equal_nan=True), k


# ------------------------------------------------------------------ defect 1: the road
def test_iso_run_from_json_keeps_its_road_and_force_elements(iso_run, tmp_path):
    back = SimulationResult.from_json(iso_run.to_json(tmp_path / "r.json"))
    # today's code loaded road=None (the viewer then drew the default sine road)
    assert isinstance(back.road, ISO8608Road) and back.road == ISO
    np.testing.assert_array_equal(back.road.height(back.x), ISO.height(iso_run.x))
    assert back.forces == (_extra(),) and back.forces[0].road == ISO
    assert back.inputs == iso_run.inputs
    assert back.contact == iso_run.contact and back.servo == iso_run.servo
    _same_arrays(back, iso_run)


def test_controller_run_round_trip_equal_inputs_and_arrays(ctrl_run, tmp_path):
    back = SimulationResult.from_json(ctrl_run.to_json(tmp_path / "c.json"))
    assert back.inputs == ctrl_run.inputs
    # the optional parts are records, equal after the round trip
    assert back.controller == ctrl_run.controller and back.contact == ctrl_run.contact
    assert back.servo is None is ctrl_run.servo and back.paper is None
    assert back.controller.spec == ComputedTorque(400.0, 40.0, base="kinematic").to_dict()
    assert back.inputs["controller"] == ComputedTorque(400.0, 40.0, base="kinematic")
    assert back.inputs["torque_limits"] == (12.0, 9.0)
    _same_arrays(back, ctrl_run)
    for name in ("tau1_cmd", "saturated2", "ee_error_across", "theta1_d", "Z1"):
        assert np.array_equal(back.signal(name), ctrl_run.signal(name)), name


def test_a_rebuilt_road_gives_the_same_run(iso_run, tmp_path):
    """The loaded inputs are the inputs: simulating them again gives the same samples."""
    back = SimulationResult.from_json(iso_run.to_json(tmp_path / "r.json"))
    again = pinmm.simulate(back.task, back.params, t_end=back.t_end, road=back.road,
                           forces=list(back.forces), progress=False)
    np.testing.assert_array_equal(again.q, iso_run.q)


def test_force_element_dict_round_trip_and_errors():
    e = _extra()
    d = json.loads(json.dumps(e.to_dict()))
    assert SpringDamper.from_dict(d) == e and d["road"] == ISO.to_dict()
    with pytest.raises(InputError, match="'type' among"):
        pinmm.system.forces.force_from_dict({"type": "rocket"})
    with pytest.raises(InputError, match="has no to_dict"):
        SpringDamper(1.0, 1.0, 0.0, type("R", (), {"height": lambda s, X: X * 0,
                                                     "slope": lambda s, X: X * 0})()).to_dict()


# ------------------------------------------------------------------ the four verbs
@pytest.fixture(scope="module")
def results(iso_run):
    sp = np.linspace(0.2, 1.0, 5)
    return {
        "simulation": iso_run,
        "sweep": pinmm.linear.frequency_response(sp, pinmm.example_task(1)),
        "random": pinmm.linear.random_response(sp, road=ISO),
        "linear": pinmm.linearize(pinmm.example_task(1), forces=[_extra(pinmm.FlatRoad())]),
        "closed_loop": linearize_closed_loop(PDGravity(500.0, 50.0), pinmm.example_task(1),
                                             torque_limits=(40.0, 40.0)),
        "lift_off": lift_off_map(sp, pinmm.example_task(1)),
    }


CLASSES = {"simulation": SimulationResult, "sweep": SweepResult, "random": RandomResponse,
           "linear": LinearModel, "closed_loop": ClosedLoopModel, "lift_off": LiftOffMap}


@pytest.mark.parametrize("key", list(CLASSES))
def test_every_result_has_the_verbs_and_units_from_the_registry(results, key):
    r = results[key]
    assert isinstance(r, ResultIO)
    table, units = r.table(), r.column_units()
    assert list(units) == list(table)
    for name, u in units.items():
        if name != "row":
            assert u == quantity(name).unit, (key, name)
    df = r.to_pandas()
    assert list(df.columns) == list(table) and df.attrs["units"] == units
    first = next(iter(table))
    assert len(df) == len(table[first])


@pytest.mark.parametrize("key", list(CLASSES))
def test_json_round_trip_equal_arrays_and_inputs(results, key, tmp_path):
    r = results[key]
    back = CLASSES[key].from_json(r.to_json(tmp_path / f"{key}.json"))
    _same_arrays(back, r)
    for attr in ("params", "task", "interaction", "elbow", "road", "forces", "controller",
                 "controller_dict", "torque_limits", "method", "spectrum", "band", "contact",
                 "servo", "paper"):
        if hasattr(r, attr):
            assert getattr(back, attr) == getattr(r, attr), (key, attr)


def test_json_round_trip_keeps_what_the_methods_need(results, tmp_path):
    lm = results["linear"]
    back = LinearModel.from_json(lm.to_json(tmp_path / "l.json"))
    np.testing.assert_array_equal(back.transfer([1.0, 10.0]), lm.transfer([1.0, 10.0]))
    for k in ("q", "tau", "wheel_loads"):
        np.testing.assert_array_equal(back.operating_point[k], lm.operating_point[k])
    # the nonlinear model (linearised again from the saved inputs) matches the original's
    dx = np.array([1e-3, -2e-3, 0.01, 0.0])
    for a, b in zip(back.nonlinear(dx), lm.nonlinear(dx)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    rr = results["random"]
    rb = RandomResponse.from_json(rr.to_json(tmp_path / "rr.json"))
    np.testing.assert_array_equal(rb.covariance, rr.covariance)
    for a, b in zip(rb.psd("N1", 0.6), rr.psd("N1", 0.6)):
        np.testing.assert_allclose(a, b, rtol=1e-13)
    sw = results["sweep"]
    sb = SweepResult.from_json(sw.to_json(tmp_path / "s.json"))
    for k in sw.phasors:
        np.testing.assert_array_equal(sb.phasors[k], sw.phasors[k])


@pytest.mark.parametrize("key", list(CLASSES))
def test_csv_round_trip_equal_arrays(results, key, tmp_path):
    r = results[key]
    path = r.to_csv(tmp_path / f"{key}.csv")
    header = path.read_text().splitlines()[0].split(",")
    units = r.column_units()
    assert header == [f"{n} [{u}]" if u else n for n, u in units.items()]
    inputs = {"simulation": {"task": r.task}, "random": {"road": ISO},
              "closed_loop": {"controller": getattr(r, "controller", "")}}.get(key, {})
    back = CLASSES[key].from_csv(path, **inputs)
    _same_arrays(back, r)


@pytest.mark.parametrize("key", ["simulation", "sweep", "random", "linear", "lift_off"])
def test_one_plot_signature(results, key):
    r = results[key]
    name = {"simulation": "psi", "sweep": "psi", "random": "psi", "linear": "psi",
            "lift_off": "U0"}[key]
    fig = plt.figure()
    extra = 1 if key == "random" else 0
    mine = fig.subplots(1 + extra, 1, squeeze=False)[:, 0]
    axes = r.plot(outputs=(name,), axes=mine)
    assert axes[0] is mine[0]
    if key != "linear":  # the linear model draws |G| per unit road; the others the column
        sig = SIGNALS.get(name) or quantity(name)
        x, y = axes[0].get_lines()[0].get_data()
        col = np.asarray(r.table()[name], dtype=float)
        keep = np.isfinite(col)
        np.testing.assert_allclose(y, sig.display_scale * col[keep], rtol=1e-15)
        assert sig.display_unit in axes[0].get_ylabel()
    with pytest.raises(InputError, match="unknown outputs"):
        r.plot(outputs=("zeta",))
    plt.close("all")


def test_closed_loop_plot_draws_the_poles(results):
    cl = results["closed_loop"]
    ax = cl.plot()
    x, y = ax[0].get_lines()[0].get_data()
    np.testing.assert_array_equal(x + 1j * y, cl.eigenvalues)
    with pytest.raises(InputError, match="no outputs"):
        cl.plot(outputs=("y",))
    plt.close("all")


def test_traction_has_one_name(results):
    rr = results["random"]
    assert "traction" in rr.rms and "f" not in rr.rms
    assert rr.units["traction"] == SIGNALS["traction"].unit == "N"
    assert pinmm.linear.STATE_UNITS == tuple(quantity(n).unit for n in pinmm.linear.STATE_NAMES)


def test_from_json_names_the_bad_field(tmp_path):
    bad = tmp_path / "b.json"
    bad.write_text(json.dumps({"kind": "linear_model", "A": [[1.0]]}))
    with pytest.raises(InputError, match="operating_point"):
        LinearModel.from_json(bad)
    bad.write_text(json.dumps({"speeds": [1.0], "amplitudes": {"y": [1.0, 2.0]},
                               "params": {}}))
    with pytest.raises(InputError, match="amplitudes: y .* list of 1 numbers"):
        SweepResult.from_json(bad)
