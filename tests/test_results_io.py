"""SimulationResult.from_json / from_csv: a saved result read back, every field validated."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pinmm.results import SimulationResult
from pinmm.errors import InputError
from pinmm.simulate import simulate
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
