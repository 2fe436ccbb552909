"""pinmm.studies.Study: the table, its outputs, resume, executors, bad input, plots, batch hook."""

from __future__ import annotations

import json
import math
import sys
import types
from concurrent.futures import ThreadPoolExecutor
from importlib.util import find_spec

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import pinmm
from pinmm.errors import InputError, ParameterError
from pinmm.road import ISO8608Road
from pinmm.studies import Study, amplitude
from pinmm.studies import study as study_module
from pinmm.studies.plots import plot_study
from pinmm.studies.runner import run_one
from pinmm.studies.spec import default_window
from pinmm.studies.storage import HAVE_PYARROW, read_study

OUTPUTS = ["amplitude:y", "rms:psi", "max_abs:tau1", "min:load_margin", "airborne_time",
           "max:ee_error", "mean:y", "max:y", "min:y", "lift_offs"]


#: Duration [s] of the small study's runs (short: the table's mechanics do not depend on it;
#: the window of 1 s still starts after the first half second).
T_END = 1.5


def small_study(**kw):
    args = dict(grid={"v": [0.2, 0.5], "seed": [0, 3]}, road=ISO8608Road("C"), t_end=T_END,
                window=1.0, outputs=OUTPUTS)
    args.update(kw)
    return Study(pinmm.example_task(1), **args)


@pytest.fixture(scope="module")
def serial_table():
    return small_study().run("serial", progress=False)


# ------------------------------------------------------------------------ the table
def test_table_has_a_row_per_run_and_a_column_per_key_and_output(serial_table):
    df = serial_table
    assert list(df.index) == [0, 1, 2, 3] and df.index.name == "run"
    assert list(df.columns) == ["v", "seed", *OUTPUTS, "status", "message"]
    # the first grid key varies slowest
    assert df["v"].tolist() == [0.2, 0.2, 0.5, 0.5] and df["seed"].tolist() == [0, 3, 0, 3]
    assert (df["status"] == "finished").all()
    assert str(df["amplitude:y"].dtype) == "Float64" and str(df["lift_offs"].dtype) == "Int64"
    assert df[OUTPUTS].notna().all().all()


def test_outputs_equal_the_statistics_of_a_direct_simulation(serial_table):
    """Run 3 is v = 0.5 (v_f too) on the class C road of seed 3: recompute its outputs from
    one simulate call and the window's samples."""
    p = pinmm.Params().replace(v=0.5, v_f=0.5)
    r = pinmm.simulate(pinmm.example_task(1), p, t_end=T_END, road=ISO8608Road("C", seed=3),
                       progress=False)
    row = serial_table.loc[3]
    i0 = int(np.searchsorted(r.t, r.t[-1] - 1.0 - 1e-12))
    t, y, psi = r.t[i0:], r.y[i0:], r.psi[i0:]
    T = t[-1] - t[0]
    assert row["amplitude:y"] == amplitude(r.y, r.t, 1.0)
    trap = getattr(np, "trapezoid", None) or np.trapz
    mean_psi = trap(psi, t) / T
    assert row["rms:psi"] == pytest.approx(math.sqrt(trap((psi - mean_psi) ** 2, t) / T),
                                           rel=1e-12)
    assert row["mean:y"] == pytest.approx(trap(y, t) / T, rel=1e-12)
    assert row["max:y"] == np.max(y) and row["min:y"] == np.min(y)
    assert row["max_abs:tau1"] == np.max(np.abs(r.tau1[i0:]))
    assert row["min:load_margin"] == np.min(r.signal("load_margin")[i0:])
    assert row["max:ee_error"] == np.max(r.ee_error[i0:])
    assert row["airborne_time"] == float(np.sum(r.contact.airborne_time))
    assert row["lift_offs"] == sum(1 for e in r.contact.events if e[2] == "lift-off")


def test_seed_and_v_reach_the_run():
    s = small_study()
    run = s.runs[3]
    assert run.point == {"v": 0.5, "seed": 3}
    assert run.params.v == 0.5 and run.params.v_f == 0.5
    assert run.road == ISO8608Road("C", seed=3)
    # the study's other road settings are kept
    s2 = small_study(road=ISO8608Road("D", n_harmonics=500))
    assert s2.runs[1].road == ISO8608Road("D", seed=3, n_harmonics=500)


def test_units_name_each_column():
    s = small_study()
    u = s.units
    assert u["v"] == "m/s" and u["amplitude:y"] == "m" and u["rms:psi"] == "rad"
    assert u["max_abs:tau1"] == "N m" and u["airborne_time"] == "s"


def test_default_window():
    p = pinmm.Params().replace(v=0.3)
    assert default_window(None, p, 15.0) == max(3.0, 2 * 0.3 / 0.3)
    assert default_window(None, p.replace(v=0.05), 15.0) == 2 * 0.3 / 0.05
    assert default_window(ISO8608Road("C"), p, 15.0) == 5.0
    assert default_window(ISO8608Road("C"), p, 6.0) == 3.0


def test_run_that_stops_early_has_empty_outputs_and_says_why():
    """v_f = 3 m/s runs the target away from the vehicle (the run stops); l1 = 0.2 m cannot
    reach the line at all (a pinmm error: status "error")."""
    s = Study(pinmm.example_task(1), grid={"v_f": [0.3, 3.0], "l1": [0.7, 0.2]}, t_end=3.0,
              window=1.0, outputs=["amplitude:y", "airborne_time", "min:servo_margin"])
    df = s.run("serial", progress=False)
    ok, stopped, unreachable = df.loc[0], df.loc[2], df.loc[1]
    assert ok["status"] == "finished" and df.loc[0, ["amplitude:y", "airborne_time",
                                                      "min:servo_margin"]].notna().all()
    assert stopped["status"] not in ("finished", "error")
    assert df.loc[2, ["amplitude:y", "airborne_time"]].isna().all()
    assert "before t_end" in stopped["message"]
    assert unreachable["status"] == "error" and "ReachError" in unreachable["message"]
    assert df.loc[1, ["amplitude:y"]].isna().all()
    # NA, never NaN
    values = df["amplitude:y"].to_numpy(dtype=object)
    assert not any(isinstance(v, float) and math.isnan(v) for v in values)


def test_missing_signal_leaves_the_cell_empty_with_a_reason():
    s = Study(pinmm.example_task(1), grid={"interaction": [True, False]}, t_end=2.0,
              window=1.0, outputs=["min:servo_margin", "amplitude:y"])
    df = s.run("serial", progress=False)
    assert pd.notna(df.loc[0, "min:servo_margin"])
    assert pd.isna(df.loc[1, "min:servo_margin"]) and pd.notna(df.loc[1, "amplitude:y"])
    assert "servo_margin" in df.loc[1, "message"]


# ------------------------------------------------------------------------ files and resume
def test_file_round_trip_and_parquet(tmp_path, serial_table):
    path = tmp_path / "study.csv"
    df = small_study().run("serial", path=path, progress=False)
    pd.testing.assert_frame_equal(df, serial_table)
    back, spec = read_study(path)
    pd.testing.assert_frame_equal(back, df)
    assert spec["t_end"] == T_END and spec["outputs"] == OUTPUTS
    if HAVE_PYARROW:
        pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "study.parquet"), df)
    # a plain pandas.read_csv reads the table; the spec is beside it
    plain = pd.read_csv(path)
    assert plain.columns.tolist() == ["run", *df.columns]
    assert plain["run"].tolist() == df.index.tolist()
    assert plain["amplitude:y"].tolist() == df["amplitude:y"].tolist()
    meta = json.loads((tmp_path / "study.csv.json").read_text())
    assert meta["spec"]["t_end"] == T_END and meta["hash"] == small_study().spec_hash


@pytest.mark.parametrize("cut", ["mid_line", "line_end"])
def test_resume_after_truncation_recomputes_only_the_missing_runs(tmp_path, serial_table, cut):
    path = tmp_path / "study.csv"
    small_study().run("serial", path=path, progress=False)
    data = path.read_bytes()
    lines = data.split(b"\n")
    # keep the header line and two rows; cut the third row in its middle (a crash during a
    # write) or at its end
    keep = b"\n".join(lines[:3]) + b"\n"
    if cut == "mid_line":
        keep += lines[3][: len(lines[3]) // 2]
    path.write_bytes(keep)
    s = small_study()
    df = s.run("serial", path=path, progress=False)
    assert s.last_run.resumed == 2 and s.last_run.computed == 2
    assert s.last_run.dropped_partial == (cut == "mid_line")
    pd.testing.assert_frame_equal(df, serial_table)
    pd.testing.assert_frame_equal(read_study(path)[0], serial_table)
    # a third call computes nothing
    s.run("serial", path=path, progress=False)
    assert s.last_run.computed == 0 and s.last_run.resumed == 4


def test_resume_refuses_a_different_spec_naming_the_keys(tmp_path):
    path = tmp_path / "study.csv"
    small_study(grid={"v": [0.2], "seed": [0]}).run("serial", path=path, progress=False)
    before = path.read_bytes()
    with pytest.raises(InputError, match=r"refusing to resume .*t_end"):
        small_study(grid={"v": [0.2], "seed": [0]}, t_end=4.0).run("serial", path=path,
                                                                    progress=False)
    with pytest.raises(InputError, match=r"grid\.seed"):
        small_study(grid={"v": [0.2], "seed": [1]}).run("serial", path=path, progress=False)
    with pytest.raises(InputError, match=r"params\.k1"):
        small_study(grid={"v": [0.2], "seed": [0]},
                    params=pinmm.Params(k1=900.0)).run("serial", path=path, progress=False)
    assert path.read_bytes() == before


def test_refuses_a_file_that_is_not_a_study_table(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="not a pinmm study table"):
        small_study().run("serial", path=path, progress=False)
    assert path.read_text() == "a,b\n1,2\n"


def test_damaged_line_is_named(tmp_path):
    path = tmp_path / "study.csv"
    small_study(grid={"v": [0.2, 0.3], "seed": [0]}).run("serial", path=path, progress=False)
    lines = path.read_text().split("\n")
    lines[2] = lines[2].replace(",", ";", 3)
    path.write_text("\n".join(lines))
    with pytest.raises(InputError, match="line 3"):
        small_study(grid={"v": [0.2, 0.3], "seed": [0]}).run("serial", path=path,
                                                            progress=False)


def test_parquet_path_is_refused(tmp_path):
    with pytest.raises(InputError, match="CSV"):
        small_study().run("serial", path=tmp_path / "s.parquet", progress=False)


# ------------------------------------------------------------------------ executors
def test_any_concurrent_futures_executor_and_the_process_pool_give_the_serial_table(
        serial_table):
    s = small_study()
    with ThreadPoolExecutor(2) as ex:
        pd.testing.assert_frame_equal(s.run(ex, progress=False), serial_table)
    pd.testing.assert_frame_equal(s.run(None, max_workers=2, progress=False), serial_table)


def test_progress_bar_shows_the_time_left(capsys):
    Study(pinmm.example_task(1), grid={"v": [0.3]}, t_end=2.0, window=1.0,
          outputs=["amplitude:y"]).run("serial", progress=True)
    err = capsys.readouterr().err
    assert "study" in err and "1/1" in err and "<" in err  # elapsed<remaining


def test_bad_executor_fails_before_any_file(tmp_path):
    for bad in ("threads", 42):
        with pytest.raises(InputError, match="executor"):
            small_study().run(executor=bad, path=tmp_path / "s.csv", progress=False)
    with pytest.raises(InputError, match="max_workers"):
        small_study().run(max_workers=0, path=tmp_path / "s.csv", progress=False)
    assert not (tmp_path / "s.csv").exists()


@pytest.mark.skipif(find_spec("pinmm.studies.batch") is None,
                    reason="no batched simulation module (pinmm.studies.batch)")
def test_real_batch_module_fills_the_table(serial_table):
    """The batched path's numbers come from its own integrator (its accuracy is
    tests/test_batch.py's): here, the table it gives has every run, the same statuses, and
    every output filled."""
    df = small_study().run(batch=True, progress=False)
    assert list(df.columns) == list(serial_table.columns)
    pd.testing.assert_frame_equal(df[["v", "seed"]], serial_table[["v", "seed"]])
    assert (df["status"] == serial_table["status"]).all()
    assert df[OUTPUTS].notna().all().all()


# ------------------------------------------------------------------------ batch hook
def test_batch_without_the_module_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setattr(study_module, "BATCH_MODULE", "pinmm.studies._no_such_batch")
    with pytest.raises(InputError, match="batched simulation is not available"):
        small_study().run(path=tmp_path / "s.csv", batch=True, progress=False)
    assert not (tmp_path / "s.csv").exists()


def test_batch_hook_rows_go_into_the_table(monkeypatch, serial_table):
    """run_batch(jobs) gets one dict of simulate keywords per missing run and returns one
    SimulationResult per job; here a stand-in that calls simulate gives the serial table."""
    fake = types.ModuleType("pinmm_test_fake_batch")
    calls = []

    def run_batch(jobs):
        calls.append([sorted(j) for j in jobs])
        return [pinmm.simulate(progress=False, **job) for job in jobs]

    fake.run_batch = run_batch
    fake.__spec__ = types.SimpleNamespace(name="pinmm_test_fake_batch")
    monkeypatch.setitem(sys.modules, "pinmm_test_fake_batch", fake)
    monkeypatch.setattr(study_module, "BATCH_MODULE", "pinmm_test_fake_batch")
    df = small_study().run(batch=True, progress=False)
    assert len(calls) == 1 and calls[0] == [["params", "road", "t_end", "task"]] * 4
    pd.testing.assert_frame_equal(df, serial_table)


def test_batch_hook_accepts_rows(monkeypatch, serial_table):
    fake = types.ModuleType("pinmm_test_fake_batch_rows")
    runs = small_study().runs
    fake.run_batch = lambda jobs: [{k: v for k, v in run_one(r).items() if k != "run"}
                                   for r in runs]
    fake.__spec__ = types.SimpleNamespace(name="pinmm_test_fake_batch_rows")
    monkeypatch.setitem(sys.modules, "pinmm_test_fake_batch_rows", fake)
    monkeypatch.setattr(study_module, "BATCH_MODULE", "pinmm_test_fake_batch_rows")
    pd.testing.assert_frame_equal(small_study().run(batch=True, progress=False), serial_table)


# ------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("grid, match", [
    ({"zz": [1.0]}, r"grid\.zz: unknown grid key"),
    ({}, "grid is empty"),
    ({"k1": []}, r"grid\.k1 is empty"),
    ({"k1": {"start": 900, "stop": math.inf, "num": 3}}, r"grid\.k1\.stop .* finite"),
    ({"k1": {"start": -math.inf, "stop": 1, "num": 3}}, r"grid\.k1\.start .* finite"),
    ({"k1": [900.0, math.nan]}, r"grid\.k1\[1\] .* finite"),
    ({"k1": {"start": 900, "stop": 1500}}, r"grid\.k1 .* start, stop, num"),
    ({"k1": {"start": 900, "stop": 1500, "num": 0}}, r"grid\.k1\.num"),
    ({"k1": 900.0}, r"grid\.k1 .* list"),
    ({"k1": [900.0, 900.0]}, r"grid\.k1 lists the value"),
    ({"elbow": [1, 0]}, r"grid\.elbow\[1\]"),
    ({"seed": [0, -1]}, r"grid\.seed\[1\]"),
    ({"v": [0.3], "v_f": [0.3]}, r"grid\.v and grid\.v_f"),
])
def test_bad_grids_name_the_key(grid, match):
    with pytest.raises(InputError, match=match):
        small_study(grid=grid)


def test_bad_parameter_values_name_the_grid_point():
    with pytest.raises(ParameterError, match=r"grid point \{k1 = -5.0\}.*k1"):
        small_study(grid={"k1": [900.0, -5.0]})


def test_seed_needs_a_seeded_road():
    with pytest.raises(InputError, match=r"grid\.seed needs a road with a seed"):
        Study(pinmm.example_task(1), grid={"seed": [0, 1]}, t_end=3.0, window=1.0,
              outputs=["amplitude:y"])


@pytest.mark.parametrize("kw, match", [
    ({"outputs": ["amplitude:zz"]}, r"outputs\[0\]: unknown signal 'zz'"),
    ({"outputs": ["median:y"]}, r"outputs\[0\]: unknown statistic 'median'"),
    ({"outputs": ["y"]}, r"outputs\[0\]: unknown output 'y'"),
    ({"outputs": []}, "outputs is empty"),
    ({"outputs": ["amplitude:y", "amplitude:y"]}, "listed twice"),
    ({"window": 5.0}, r"window = 5.0 s is invalid"),
    ({"t_end": -1.0}, "t_end"),
    ({"t_end": math.inf}, "t_end"),
    ({"contactt": "unilateral"}, r"simulate\.contactt"),
    ({"model": pinmm.MobileManipulator}, r"simulate\.model"),
    ({"progress": True}, r"simulate\.progress"),
    ({"max_runs": 3}, r"4 runs .* more than the limit max_runs = 3.*--yes"),
])
def test_bad_study_arguments_name_the_key(kw, match):
    with pytest.raises(InputError, match=match):
        small_study(**kw)


def test_default_window_longer_than_the_run_is_refused():
    """At v = 0.05 m/s two periods of the 0.3 m road last 12 s, longer than t_end."""
    with pytest.raises(InputError, match=r"window: the default .* 12 s at grid point "
                                         r"\{v = 0.05\}"):
        Study(pinmm.example_task(1), grid={"v": [0.05, 0.3]}, t_end=3.0, outputs=["amplitude:y"])


def test_bad_simulate_keyword_values_fail_before_anything_runs(tmp_path):
    for kw, match in (({"contact": "sticky"}, "simulate: .*contact"),
                      ({"integrator": "RK99"}, "simulate: .*integrator"),
                      ({"rtol": 5.0}, "simulate: .*rtol")):
        s = small_study(**kw)
        with pytest.raises(InputError, match=match):
            s.run("serial", path=tmp_path / "s.csv", progress=False)
        assert not (tmp_path / "s.csv").exists()


def test_max_runs_none_lifts_the_limit():
    s = small_study(max_runs=None, grid={"v": np.linspace(0.1, 1, 30), "seed": list(range(400))})
    assert s.n_runs == 12000 and len(s.runs) == 12000


# ------------------------------------------------------------------------ TOML
SPEC = """
t_end = 3.0
window = 1.0
outputs = ["amplitude:y", "rms:psi"]
road = "iso8608:C"
[task]
example = 1
[params]
c1 = 100.0
[grid]
v = {start = 0.2, stop = 0.5, num = 2}
seed = [0, 3]
[simulate]
contact = "unilateral"
"""


def test_toml_spec_is_the_python_spec(tmp_path):
    f = tmp_path / "spec.toml"
    f.write_text(SPEC)
    s = Study.from_toml(f)
    py = Study(pinmm.example_task(1), grid={"v": [0.2, 0.5], "seed": [0, 3]},
               params=pinmm.Params(c1=100.0), road=ISO8608Road("C"), t_end=3.0, window=1.0,
               outputs=["amplitude:y", "rms:psi"], contact="unilateral")
    assert s.spec_hash == py.spec_hash and s.to_dict() == py.to_dict()


@pytest.mark.parametrize("change, match", [
    (("k1 = [900, 1200]", "zz = [1, 2]"), r"spec\.toml: grid\.zz"),
    (("seed = [0, 3]", "seed = [0, 3]\nk1 = {start = 900, stop = inf, num = 3}"),
     r"grid\.k1\.stop"),
    (("c1 = 100.0", "c1 = 100.0\nqq = 1.0"), r"params: .*qq"),
    (("t_end = 3.0", "t_end = 3.0\nbogus = 1"), r"unknown key\(s\) \['bogus'\]"),
    (('road = "iso8608:C"', 'road = "iso8608:Q"'), r"road: "),
    (('contact = "unilateral"', 'contakt = "unilateral"'), r"simulate\.contakt"),
    (("example = 1", "example = 3"), r"task\.example"),
    (("t_end = 3.0", "t_end = 3.0\nwindow = ["), "not valid TOML"),
    (('contact = "unilateral"', 'contact = "unilateral"\n[[plot]]\noutput = "rms:psi"\n'
                                'x = "k2"'), r"plot\[0\]: plot x = 'k2' is not a grid key"),
    (('contact = "unilateral"', 'contact = "unilateral"\n[[plot]]\noutput = "rms:psi"\n'
                                'x = "v"\ncolour = "red"'), r"plot\[0\]: .*unknown \['colour'\]"),
])
def test_toml_errors_name_the_key(tmp_path, change, match):
    text = SPEC.replace("seed = [0, 3]", "seed = [0, 3]\nk1 = [900, 1200]") \
        if change[0].startswith("k1") else SPEC
    old, new = change
    assert old in text
    f = tmp_path / "spec.toml"
    f.write_text(text.replace(old, new, 1))
    with pytest.raises((InputError, ParameterError), match=match):
        Study.from_toml(f)


def test_missing_toml_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        Study.from_toml(tmp_path / "none.toml")


# ------------------------------------------------------------------------ plots
def test_heat_map_and_lines(serial_table, tmp_path):
    fig = plot_study(serial_table, "amplitude:y", "v", "seed")
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "v [m/s]" and ax.get_ylabel() == "seed"
    mesh = ax.collections[0]
    assert mesh.get_array().size == 4
    np.testing.assert_array_equal(np.sort(mesh.get_array().compressed()),
                                  np.sort(serial_table["amplitude:y"].to_numpy(dtype=float)))
    fig = plot_study(serial_table, "rms:psi", "v", "seed", kind="lines")
    assert len(fig.axes[0].lines) == 2 and fig.axes[0].get_ylabel() == "rms:psi [rad]"
    fig = plot_study(serial_table, "rms:psi", "v")  # the mean over the seeds
    line = fig.axes[0].lines[0]
    np.testing.assert_allclose(line.get_ydata(),
                               serial_table.groupby("v")["rms:psi"].mean().to_numpy(float),
                               rtol=1e-15)
    assert "mean over seed" in fig.axes[0].get_title()
    fig = plot_study(serial_table, "rms:psi", "v", where={"seed": 3})
    np.testing.assert_array_equal(fig.axes[0].lines[0].get_ydata(),
                                  serial_table[serial_table.seed == 3]["rms:psi"].to_numpy(float))


def test_heat_map_leaves_empty_cells_blank():
    df = Study(pinmm.example_task(1), grid={"v_f": [0.3, 3.0], "k1": [1200.0, 1500.0]},
               t_end=2.0, window=1.0, outputs=["amplitude:y"]).run("serial", progress=False)
    fig = plot_study(df, "amplitude:y", "v_f", "k1")
    arr = fig.axes[0].collections[0].get_array()
    assert arr.mask.sum() == int(df["amplitude:y"].isna().sum()) == 2
    assert "2 empty cell(s)" in fig.axes[0].get_title()


@pytest.mark.parametrize("args, kw, match", [
    (("amplitude:zz", "v"), {}, "plot output"),
    (("amplitude:y", "k1"), {}, "plot x = 'k1'"),
    (("amplitude:y", "v", "v"), {}, "both 'v'"),
    (("amplitude:y", "v"), {"kind": "heatmap"}, "needs two grid keys"),
    (("amplitude:y", "v"), {"kind": "pie"}, "plot kind"),
    (("amplitude:y", "v"), {"aggregate": "sum"}, "aggregate"),
    (("amplitude:y", "v"), {"where": {"seed": 7}}, "no run has seed = 7"),
])
def test_bad_plot_requests(serial_table, args, kw, match):
    with pytest.raises(InputError, match=match):
        plot_study(serial_table, *args, **kw)


def test_resume_after_a_cut_anywhere_gives_the_same_table(tmp_path):
    """Cut the file at byte offsets spread over it (inside the spec line, the header, any
    row): resuming always gives the uncut table, bit for bit. (The runs last T_END, as the
    small study's: the file's mechanics do not depend on it.)"""
    def cheap():
        return Study(pinmm.example_task(1), grid={"v": [0.2, 0.3, 0.4]}, t_end=T_END,
                     window=1.0, outputs=["amplitude:y", "rms:psi"])

    path = tmp_path / "study.csv"
    full = cheap().run("serial", path=path, progress=False, parquet=False)
    data = path.read_bytes()
    first = data.index(b"\n")
    cuts = sorted({0, 5, first // 2, first, first + 1, first + 6, *range(first + 10, len(data),
                                                                         max(1, (len(data) - first) // 9)),
                   len(data) - 1})
    for cut in cuts:
        path.write_bytes(data[:cut])
        s = cheap()
        pd.testing.assert_frame_equal(s.run("serial", path=path, progress=False,
                                            parquet=False), full)
        pd.testing.assert_frame_equal(read_study(path)[0], full)
        assert s.last_run.resumed + s.last_run.computed == 3


def test_range_values_are_written_as_given():
    """A range's values are the shortest decimals within 4 ulp of the evenly spaced ones:
    np.linspace(0.1, 1.0, 10)[6] is 0.7000000000000001, the grid holds 0.7."""
    s = pinmm.Study(pinmm.example_task(1), grid={"v": {"start": 0.1, "stop": 1.0, "num": 10},
                                                 "k1": {"start": 1.0, "stop": 1e3, "num": 4,
                                                        "log": True}}, t_end=4.0, window=1.0)
    assert np.linspace(0.1, 1.0, 10)[6] == 0.7000000000000001
    assert s.grid["v"] == tuple(round(0.1 * i, 1) for i in range(1, 11))
    assert [repr(v) for v in s.grid["v"]][6] == "0.7"
    assert s.grid["k1"] == (1.0, 10.0, 100.0, 1000.0)
    # within 4 ulp of the spaced values; a value without a short form is kept
    for a, b in zip(s.grid["v"], np.linspace(0.1, 1.0, 10)):
        assert abs(a - b) <= 4 * math.ulp(b)
    third = pinmm.Study(pinmm.example_task(1), grid={"c1": {"start": 0.0, "stop": 1.0,
                                                            "num": 4}}, t_end=4.0, window=1.0)
    assert third.grid["c1"][1] == 1 / 3


def test_rows_are_sorted_by_run_whatever_the_order_they_finish(tmp_path, serial_table):
    """Rows used to come in completion order with pools and Dask: identical studies wrote
    CSV files that differ."""
    from concurrent.futures import Future

    class Reversed:  # an Executor whose futures complete last-submitted first
        def __init__(self):
            self.jobs = []

        def submit(self, fn, *args):
            fut = Future()
            self.jobs.append((fut, fn, args))
            if len(self.jobs) == small_study().n_runs:
                for f, g, a in reversed(self.jobs):
                    f.set_result(g(*a))
            return fut

    serial_path, reversed_path = tmp_path / "a.csv", tmp_path / "b.csv"
    small_study().run("serial", path=serial_path, progress=False, parquet=False)
    df = small_study().run(Reversed(), path=reversed_path, progress=False, parquet=False)
    pd.testing.assert_frame_equal(df, serial_table)
    assert reversed_path.read_bytes() == serial_path.read_bytes()
    runs = [int(line.split(",")[0]) for line in reversed_path.read_text().splitlines()[1:]]
    assert runs == list(range(small_study().n_runs))
    # and a resumed file stays readable and sorted
    small_study().run("serial", path=reversed_path, progress=False, parquet=False)
    assert reversed_path.read_bytes() == serial_path.read_bytes()


def test_a_table_without_its_spec_file_is_refused(tmp_path):
    path = tmp_path / "study.csv"
    small_study(grid={"v": [0.2], "seed": [0]}).run("serial", path=path, progress=False,
                                                    parquet=False)
    (tmp_path / "study.csv.json").unlink()
    before = path.read_bytes()
    with pytest.raises(InputError, match=r"has no spec beside it \(.*study.csv.json' is "
                                         r"missing\)"):
        small_study(grid={"v": [0.2], "seed": [0]}).run("serial", path=path, progress=False)
    with pytest.raises(InputError, match="has no spec beside it"):
        read_study(path)
    assert path.read_bytes() == before
