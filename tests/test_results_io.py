"""SimulationResult.from_json / from_csv: a saved result read back, every field validated; the
records of a run's optional parts (contact, controller, servo, paper) on every path, and files
of the previous format (format 1, tests/data/) read."""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from pinmm.control import PDGravity
from pinmm.errors import InputError
from pinmm.formulations.servo import IMPASSE_TOL
from pinmm.params import Params
from pinmm.results import FORMAT, PaperRecord, SimulationResult
from pinmm.results.records import RECORDS
from pinmm.signals import JOINT3_SIGNALS, SIGNALS
from pinmm.simulate import simulate
from pinmm.studies.batch import run_batch
from pinmm.tasks import example_task


@pytest.fixture(scope="module")
def result():
    return simulate(example_task(1), t_end=2.0)


def test_from_json_round_trip(result, tmp_path):  # noqa: F811
    path = result.to_json(tmp_path / "r.json")
    back = SimulationResult.from_json(path)
    assert np.array_equal(back.t, result.t) and np.array_equal(back.q, result.q)
    assert np.array_equal(back.ee, result.ee)
    assert np.allclose(back.desired, result.desired, atol=1e-12)
    assert back.params == result.params and back.elbow == result.elbow
    assert back.task.alpha == result.task.alpha and back.task.beta == result.task.beta
    assert np.array_equal(back.wheel_loads, result.wheel_loads)
    # every array of the registry comes back exactly, none as NaN
    for name in ("tau1", "traction", "fx", "work", "energy", "servo_margin", "ddtheta2"):
        assert np.array_equal(back.signal(name), result.signal(name)), name
    assert (back.rtol, back.atol, back.work_atol, back.impasse_tol, back.integrator) == \
        (result.rtol, result.atol, result.work_atol, result.impasse_tol, result.integrator)


def test_csv_round_trip(result, tmp_path):
    back = SimulationResult.from_csv(result.to_csv(tmp_path / "r.csv"), task=result.task)
    for name in ("t", "y", "psi", "tau2", "N1", "work", "energy", "servo_margin", "desired_Y"):
        assert np.array_equal(back.signal(name), result.signal(name)), name


def test_csv_errors_name_the_column_and_row(result, tmp_path):
    path = result.to_csv(tmp_path / "r.csv")
    lines = path.read_text().splitlines()
    cells = lines[3].split(",")
    cells[2] = "abc"
    lines[3] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"column 'y', row 4: 'abc' is not a number"):
        SimulationResult.from_csv(path)
    header = lines[0].split(",")
    path.write_text(",".join(h for h in header if not h.startswith("energy")) + "\n")
    with pytest.raises(InputError, match=r"lack \['energy'\]"):
        SimulationResult.from_csv(path)


def test_from_json_errors(tmp_path):
    missing = tmp_path / "none.json"
    with pytest.raises(InputError, match=f"result file not found: {re.escape(repr(str(missing)))}"):
        SimulationResult.from_json(missing)
    with pytest.raises(InputError, match="is not a file"):
        SimulationResult.from_json(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="JSON"):
        SimulationResult.from_json(bad)
    bad.write_text(json.dumps({"inputs": {}}))
    with pytest.raises(InputError, match="'arrays'"):
        SimulationResult.from_json(bad)
    bad.write_text(json.dumps({"inputs": {}, "arrays": {"t": [0.0]}}))
    with pytest.raises(InputError, match="lack"):
        SimulationResult.from_json(bad)
    bad.write_text(json.dumps([1, 2]))
    with pytest.raises(InputError, match="not a pinmm result"):
        SimulationResult.from_json(bad)


def _corrupt(result, tmp_path, edit):  # noqa: F811
    """A saved result with ``edit(dict)`` applied, written as JSON (NaN allowed)."""
    d = json.loads(result.to_json(tmp_path / "good.json").read_text())
    edit(d)
    path = tmp_path / "corrupt.json"
    path.write_text(json.dumps(d))
    return path


def _set(*keys, value=None, delete=False):
    def edit(d):
        for k in keys[:-1]:
            d = d[k]
        if delete:
            del d[keys[-1]]
        else:
            d[keys[-1]] = value
    return edit


def _set_sample(name, i, value):
    def edit(d):
        d["arrays"][name][i] = value
    return edit


@pytest.mark.parametrize("edit,match", [
    (_set_sample("psi", 3, float("nan")), r"arrays\.psi has 1 non-finite value\(s\) \(psi\[3\] = nan\)"),
    (_set_sample("tau1", 0, float("inf")), r"arrays\.tau1 has 1 non-finite .*tau1\[0\] = inf"),
    (_set_sample("y", 2, None), r"arrays\.y = .* is invalid: must be a flat list of numbers"),
    (_set_sample("x", 1, "1.0"), r"arrays\.x = .* must be a flat list of numbers"),
    (_set("arrays", "theta1", value=[0.1, 0.2]), r"arrays\.theta1 has shape \(2,\), expected \(201,\)"),
    (_set("arrays", "N1", value=[[1.0]] * 201), r"arrays\.N1 = .* must be a flat list"),
    (_set("arrays", "ee_Y", delete=True), r"arrays lack \['ee_Y'\]"),
    (_set("arrays", "t", value=[0.0] * 201), r"arrays\.t must be strictly increasing \[s\]: t\[0\]"),
    (_set("inputs", "elbow", value=7), r"inputs\.elbow = 7 is invalid: must be \+1 or -1"),
    (_set("inputs", "elbow", value=True), r"inputs\.elbow = True is invalid"),
    (_set("inputs", "task", value="garbage"), r"inputs\.task = 'garbage' is invalid: expected a straight line"),
    (_set("inputs", "task", "alpha", value=float("nan")), r"inputs\.task\.alpha = nan is invalid: must be a finite number"),
    (_set("inputs", "task", "beta", value="1.2"), r"inputs\.task\.beta = '1\.2' is invalid"),
    (_set("inputs", "task", "v_f", value=-1.0), r"inputs\.task\.v_f = -1\.0 is invalid.*>= 0 m/s"),
    (_set("inputs", "task", delete=True), r"inputs lack 'task'"),
    (_set("inputs", "params", delete=True), r"inputs lack 'params'"),
    (_set("inputs", "params", "k1", value=-5.0), r"inputs\.params is invalid: k1 = -5\.0 \[N/m\] is invalid: must be > 0"),
    (_set("inputs", "params", "zeta", value=1.0), r"inputs\.params is invalid: .*zeta"),
    (_set("inputs", "params", value=[1, 2]), r"inputs\.params = \[1, 2\] is invalid"),
    (_set("inputs", "interaction", value="yes"), r"inputs\.interaction = 'yes' is invalid: must be true or false"),
    (_set("inputs", "method", value="rk4"), r"inputs\.method = 'rk4' is invalid"),
    (_set("inputs", "dt", value=0.0), r"inputs\.dt = 0\.0 is invalid: must be a finite number > 0 \[s\]"),
    (_set("inputs", "rtol", value=float("nan")), r"inputs\.rtol = nan is invalid"),
    (_set("inputs", "y0", value=[0.0, 0.0]), r"inputs\.y0 = \[0\.0, 0\.0\] is invalid: must be 4 finite numbers"),
    (_set("lift_off", value="soon"), r"lift_off = 'soon' is invalid"),
])
def test_from_json_validates_the_fields(result, tmp_path, edit, match):  # noqa: F811
    path = _corrupt(result, tmp_path, edit)
    with pytest.raises(InputError, match=match) as info:
        SimulationResult.from_json(path)
    assert repr(str(path)) in str(info.value)  # names the file too


def test_from_json_keeps_valid_optional_fields(result, tmp_path):  # noqa: F811
    path = _corrupt(result, tmp_path, lambda d: [d["inputs"].pop(k) for k in
                                                 ("elbow", "interaction", "dt", "y0")])
    back = SimulationResult.from_json(path)
    assert back.elbow == 1 and back.interaction is True and back.dt == pytest.approx(0.01)
    assert np.array_equal(back.y0, np.zeros(4))
    path = _corrupt(result, tmp_path, _set("inputs", "elbow", value=-1))
    assert SimulationResult.from_json(path).elbow == -1


def test_from_json_rejects_non_paths_and_huge_integers(tmp_path):
    with pytest.raises(InputError, match="must be a file path"):
        SimulationResult.from_json(5)
    r = simulate(example_task(1), t_end=0.05)
    path = r.to_json(tmp_path / "r.json")
    text = path.read_text().replace('"psi": [0.0', '"psi": [' + "1" * 400, 1)
    path.write_text(text)
    with pytest.raises(InputError, match="arrays.psi"):
        SimulationResult.from_json(path)


# ------------------------------------------------------------------ the sub-records
ROUGH = Params(v=0.7, v_f=0.7, U0=0.07)  # the rear wheel starts airborne and flies again
DATA = Path(__file__).parent / "data"


def _pd_function(t, state, _pd=PDGravity(400.0, 40.0)):
    """A controller that is a plain function (no to_dict: it cannot be rebuilt)."""
    return _pd(t, state)


@pytest.fixture(scope="module")
def runs():
    """A run of each path, with the records that apply to it (the issue: a part is None when
    it does not apply)."""
    t1 = example_task(1)
    batched = run_batch([dict(task=t1, t_end=1.0)])[0]
    assert batched.integrator.startswith("ABM")  # the batch's own path
    return {
        "servo": (simulate(t1, t_end=1.0), {"contact", "servo"}),
        "without_interaction": (simulate(t1, t_end=1.0, interaction=False), {"contact"}),
        "bilateral": (simulate(t1, t_end=1.0, contact="bilateral"), {"servo"}),
        "paper": (simulate(t1, t_end=1.0, method="paper", epsilon=1e-3), {"servo", "paper"}),
        "paper_without": (simulate(t1, t_end=0.5, method="paper", interaction=False),
                          {"paper"}),
        "controller": (simulate(t1, ROUGH, t_end=1.0, controller=PDGravity(400.0, 40.0),
                                torque_limits=(12.0, 9.0), locate_switches=True),
                       {"contact", "controller"}),
        "function_controller": (simulate(t1, t_end=0.5, controller=_pd_function,
                                         contact="bilateral"), {"controller"}),
        "batch": (batched, {"contact", "servo"}),
    }


KEYS = ["servo", "without_interaction", "bilateral", "paper", "paper_without", "controller",
        "function_controller", "batch"]


@pytest.mark.parametrize("key", KEYS)
def test_each_path_has_the_records_that_apply_and_fills_them(runs, key):
    r, expected = runs[key]
    assert {name for name in RECORDS if getattr(r, name) is not None} == expected
    assert r.contact_model == ("unilateral" if "contact" in expected else "bilateral")
    n = r.t.size
    for name in expected:
        rec = getattr(r, name)
        assert isinstance(rec, RECORDS[name])
        for f in dataclasses.fields(rec):
            value = getattr(rec, f.name)
            assert value is not None, (name, f.name)
            if isinstance(value, np.ndarray) and f.name != "airborne_time":
                assert value.shape[0] == n and np.all(np.isfinite(value)), (name, f.name)
    # the records' signals: each column of a present record, and none of an absent one
    for sig in SIGNALS.values():
        if not sig.part:
            continue
        rec = getattr(r, sig.part[0])
        if rec is None:
            with pytest.raises(InputError, match=f"no {sig.name!r}.*result.{sig.part[0]} "
                                                 "is None"):
                r.signal(sig.name)
            assert sig.name not in r.table()
            continue
        field = np.asarray(getattr(rec, sig.part[1]), dtype=float)
        if sig.part[2] is not None and field.shape[1] <= sig.part[2]:  # a third joint's
            assert sig.name in JOINT3_SIGNALS and sig.name not in r.table()
            with pytest.raises(InputError, match=f"no {sig.name!r}.*arm has 2 joints"):
                r.signal(sig.name)
            continue
        want = field if sig.part[2] is None else field[:, sig.part[2]]
        np.testing.assert_array_equal(r.signal(sig.name), want)
        np.testing.assert_array_equal(r.table()[sig.name], want)


def test_the_records_say_what_happened(runs):
    """The events, switches and airborne times of the records against the samples: a wheel
    is airborne between its lift-off and its touchdown, a limit clips between its switches."""
    r, _ = runs["controller"]
    c, k = r.contact, r.controller
    assert c.events[0] == (0.0, "rear", "lift-off") and len(c.events) >= 3
    assert {kind for _, _, kind in k.switches} == {"saturated", "released"} and k.limited
    flights = [(a[0], b[0]) for a, b in zip(c.events, c.events[1:])
               if a[1:] == ("rear", "lift-off") and b[1:] == ("rear", "touchdown")]
    assert c.airborne_time[1] == 0.0
    assert c.airborne_time[0] == pytest.approx(sum(b - a for a, b in flights)
                                               + sum(r.t[-1] - e[0] for e in c.events[-1:]
                                                     if e[2] == "lift-off"), abs=1e-15)
    for t0, t1 in flights:
        inside = (r.t > t0) & (r.t < t1)
        assert not c.in_contact[inside, 0].any()
    np.testing.assert_array_equal(k.saturated, np.abs(k.tau_commanded)
                                  > np.array(k.torque_limits))
    f, _ = runs["function_controller"]
    assert f.controller.spec == {} and f.controller.description == repr(_pd_function)
    assert not f.controller.limited and f.controller.torque_limits == (math.inf, math.inf)
    assert not f.controller.saturated.any()


@pytest.mark.parametrize("key", KEYS)
def test_json_round_trip_gives_equal_records_inputs_and_arrays(runs, key, tmp_path):
    r, _ = runs[key]
    path = r.to_json(tmp_path / f"{key}.json")
    d = json.loads(path.read_text())
    assert d["format"] == FORMAT == 2
    back = SimulationResult.from_json(path)
    for name in RECORDS:
        assert getattr(back, name) == getattr(r, name), name
    assert back.inputs == r.inputs
    assert back.table().keys() == r.table().keys()
    for name, v in r.table().items():
        np.testing.assert_array_equal(back.table()[name], v, err_msg=name)
    for name in ("lift_off", "stop_time", "status", "message", "nfev", "impasse_tol",
                 "work_atol", "integrator"):
        assert getattr(back, name) == getattr(r, name), name


def test_csv_round_trip_rebuilds_the_records_from_the_samples(runs, tmp_path):
    """A CSV holds the arrays only: the records come back from the columns, the events and
    switches located to the sample where the state changed (within dt of the located ones)."""
    r, _ = runs["controller"]
    back = SimulationResult.from_csv(r.to_csv(tmp_path / "c.csv"), params=ROUGH, task=r.task,
                                     controller=PDGravity(400.0, 40.0),
                                     torque_limits=(12.0, 9.0))
    c, k = back.controller, r.controller
    assert (c.description, c.spec, c.torque_limits) == (k.description, k.spec, k.torque_limits)
    for name in ("tau_commanded", "saturated", "theta_d", "ee_error_line"):
        np.testing.assert_array_equal(getattr(c, name), getattr(k, name))
    np.testing.assert_array_equal(back.contact.in_contact, r.contact.in_contact)
    np.testing.assert_array_equal(back.contact.wheel_heights, r.contact.wheel_heights)
    assert back.servo is None and back.paper is None
    for sampled, located in ((back.contact.events, r.contact.events),
                             (c.switches, k.switches)):
        assert [e[1:] for e in sampled] == [e[1:] for e in located]
        for (ts, *_), (tl, *_) in zip(sampled, located):
            assert ts - r.dt - 1e-12 <= tl <= ts  # seen at the first sample after it
    np.testing.assert_allclose(back.contact.airborne_time, r.contact.airborne_time, rtol=0,
                               atol=r.dt * len(r.contact.events))
    s, _ = runs["servo"]
    back = SimulationResult.from_csv(s.to_csv(tmp_path / "s.csv"), task=s.task)
    assert back.servo == s.servo and back.contact == s.contact and back.controller is None
    with pytest.raises(InputError, match="no controller columns"):
        SimulationResult.from_csv(tmp_path / "s.csv", controller=PDGravity(1.0, 1.0))


def test_files_of_format_1_still_load():
    """Two files written by pinmm before the records (commit 51cb96c): their fields come
    back in the records, compared with the file's own JSON."""
    raw = json.loads((DATA / "format1_controller.json").read_text())
    assert "format" not in raw and raw["contact"] == "unilateral"
    r = SimulationResult.from_json(DATA / "format1_controller.json")
    assert r.contact.events == tuple(tuple(e) for e in raw["contact_events"])
    assert r.contact.airborne_time.tolist() == raw["airborne_time"]
    c = r.controller
    assert (c.description, c.spec) == (raw["controller"], raw["controller_dict"])
    assert c.torque_limits == tuple(raw["torque_limits"])
    assert c.switches == tuple(tuple(sw) for sw in raw["switches"])
    assert r.servo is None and r.paper is None and r.impasse_tol == IMPASSE_TOL
    assert r.inputs["controller"] == PDGravity(400.0, 40.0)
    for name, values in raw["arrays"].items():
        assert r.table()[name].tolist() == values, name
    raw = json.loads((DATA / "format1_paper.json").read_text())
    assert raw["contact"] == "bilateral" and "contact1" in raw["arrays"]
    p = SimulationResult.from_json(DATA / "format1_paper.json")
    assert p.contact is None and "contact1" not in p.table()  # bilateral: no contact part
    assert p.paper == PaperRecord(raw["inputs"]["epsilon"], raw["nonconverged_steps"])
    assert p.servo.margin.tolist() == raw["arrays"]["servo_margin"]
    assert p.inputs["epsilon"] == 1e-3 and p.impasse_tol == raw["inputs"]["impasse_tol"]


def test_a_format_1_file_saved_again_round_trips(tmp_path):
    r = SimulationResult.from_json(DATA / "format1_controller.json")
    back = SimulationResult.from_json(r.to_json(tmp_path / "again.json"))
    assert back.controller == r.controller and back.contact == r.contact
    assert back.inputs == r.inputs


@pytest.mark.parametrize("edit,match", [
    (_set("format", value=3), r"has the result format 3, newer than this pinmm reads "
                              r"\(formats 1 to 2\)"),
    (_set("format", value="2"), r"format = '2' is invalid: must be an integer >= 1"),
    (_set("contact", "events", value=[[0.1, "middle", "lift-off"]]),
     r"contact\.events\[0\] = \[0\.1, 'middle', 'lift-off'\] is invalid"),
    (_set("contact", "airborne_time", value=[-1.0, 0.0]),
     r"contact\.airborne_time = \[-1\.0, 0\.0\] is invalid: must be 2 finite times >= 0"),
    (_set("contact", value="unilateral"), r"contact = 'unilateral' is invalid: must be an "
                                          r"object \(or null"),
    (_set("arrays", "contact1", delete=True),
     r"arrays lack \['contact1'\] \(the signals of the contact record\)"),
])
def test_from_json_validates_the_records(result, tmp_path, edit, match):  # noqa: F811
    path = _corrupt(result, tmp_path, edit)
    with pytest.raises(InputError, match=match) as info:
        SimulationResult.from_json(path)
    assert repr(str(path)) in str(info.value)


def test_from_json_validates_the_controller_and_paper_records(runs, tmp_path):
    r, _ = runs["controller"]
    for edit, match in [
            (_set("controller", "torque_limits", value=[12.0, -1.0]),
             r"controller\.torque_limits = \[12\.0, -1\.0\] is invalid: must be null or 2 "
             r"finite torques > 0 \[N m\]"),
            (_set("controller", "switches", value=[[0.1, 3, "saturated"]]),
             r"controller\.switches\[0\] = \[0\.1, 3, 'saturated'\] is invalid"),
            (_set("controller", "description", value=5),
             r"controller\.description = 5 is invalid: must be a string"),
            (_set("controller", "spec", value={"kind": "rocket"}),
             r"controller is invalid: unknown controller kind 'rocket'")]:
        with pytest.raises(InputError, match=match):
            SimulationResult.from_json(_corrupt(r, tmp_path, edit))
    p, _ = runs["paper"]
    for edit, match in [
            (_set("paper", "epsilon", value=0.0), r"paper\.epsilon = 0\.0 is invalid"),
            (_set("paper", "nonconverged_steps", value=-2),
             r"paper\.nonconverged_steps = -2 is invalid: must be an integer >= 0")]:
        with pytest.raises(InputError, match=match):
            SimulationResult.from_json(_corrupt(p, tmp_path, edit))


def test_a_record_must_be_a_record(result):  # noqa: F811
    """The old fields are gone: ``contact`` is a ContactRecord or None, not a model name."""
    with pytest.raises(InputError, match=r"contact = 'unilateral' is invalid: must be a "
                                         r"pinmm\.results\.ContactRecord or None"):
        dataclasses.replace(result, contact="unilateral")
    with pytest.raises(InputError, match="ServoRecord or None"):
        dataclasses.replace(result, servo=np.ones(result.t.size))
