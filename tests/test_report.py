"""pinmm.plots (figures, units) and pinmm.apps.report (the Section VI reproduction).

The reproduction runs once per module with a 4-speed sweep and no HTML, into a folder that
holds the HTML animations of an "earlier run" and unrelated files; its report.md is
parsed back and every number of the claims table is compared with the same number recomputed
here from the returned runs and sweeps (amplitudes by pinmm.studies.amplitude, crossovers by
an independent interpolation, natural frequencies from the closed forms of the decoupled
Table I vehicle).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import re
import sys

import matplotlib.image
import numpy as np
import pytest
from matplotlib.figure import Figure

import pinmm
import pinmm.signals
from pinmm import plots, simulate
from pinmm.apps import report
from pinmm.cli import reproduce as cli_reproduce
from pinmm.errors import InputError
from pinmm.params import Params
from pinmm.apps.report import definitions as report_definitions
from pinmm.apps.report import design as report_design
from pinmm.apps.report import figures as report_figures
from pinmm.apps.report import files as report_files
from pinmm.apps.report import markdown as report_markdown
from pinmm.apps.report import numbers as report_numbers
from pinmm.apps.report import runs as report_runs
from pinmm.apps.report import text as report_text
from pinmm.results import SweepResult
from pinmm.studies import amplitude
from pinmm.studies.batch import run_batch
from pinmm.tasks import example_task

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SPEEDS = np.array([0.2, 0.45, 0.7, 0.95])
#: Time-domain lift-off speeds and real-road table speeds of the fixture (few, to stay fast):
#: 0.05 m/s, where the arm leaves its workspace before a wheel lifts, and two table speeds.
ROAD_SPEEDS = [0.05]
TABLE_SPEEDS = [0.7, 1.5]
#: Duration [s] of the fixture's controller-comparison runs (short, to stay fast).
CONTROL_T_END = 2.0
#: The fixture's design-study grid (small, to stay fast: 2 x 2 x 2 x 2 = 16 batched runs).
DESIGN_GRID = {"scales": (0.5, 2.0), "zetas": (0.1, 1.0), "speeds": (0.3, 0.65)}
CLAIM_IDS = ["N-freq", "N-speed", "E1-y", "E1-psi", "E1-theta1", "E1-theta2", "E1-shift",
             "E2-y", "E2-psi", "E2-theta1", "E2-theta2", "S-y", "S-psi", "S-theta1",
             "S-theta2"]


# --------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def runs():
    """Short (1 s) Example 1 runs with and without interaction."""
    task = example_task(1)
    return (simulate(task, t_end=1.0, interaction=True),
            simulate(task, t_end=1.0, interaction=False))


@pytest.fixture(scope="module")
def sweeps():
    """Synthetic sweeps (SweepResult objects built by hand) for the amplitude figure."""
    v = np.linspace(0.1, 1.0, 7)
    amps = {k: 0.01 + 0.02 * np.sin(3 * v) for k in ("y", "psi", "theta1", "theta2")}
    make = lambda inter, method, f: SweepResult(  # noqa: E731
        speeds=v, amplitudes={k: f * a for k, a in amps.items()}, interaction=inter,
        method=method, params=Params())
    return make(True, "time", 1.2), make(False, "time", 1.0), make(True, "linear", 1.1), \
        make(False, "linear", 0.9)


#: Files of an "earlier run" (stale: reproduce with html=False must remove them) and of the
#: user (reproduce must keep them), put into the reproduction folder before it runs.
STALE = ("example1.html", "example2.html")
KEEP = {"example3.html": "<html>mine</html>", "notes.txt": "my notes",
        "example1.html.bak": "backup"}


def _quick_reproduce(out, executor):
    """The quick reproduction (the settings above) into ``out``, which first holds the files
    of an earlier run (STALE) and of the user (KEEP)."""
    for name in STALE:
        (out / name).write_text("<html>an earlier run</html>")
    for name, text in KEEP.items():
        (out / name).write_text(text)
    return report.reproduce(out, speeds=SPEEDS, progress=False, html=False, executor=executor,
                            lift_off_speeds=ROAD_SPEEDS, table_speeds=TABLE_SPEEDS,
                            control_t_end=CONTROL_T_END, design=DESIGN_GRID)


@pytest.fixture(scope="module")
def repro(tmp_path_factory):
    """The quick reproduction, in this process (executor="serial"): its own process pool
    costs 20-40 % more CPU (the workers build their models and figures again) on a test run
    whose other worker leaves it no idle core; the pool writes the same files, byte for byte
    but the timings (test_the_process_pool_writes_what_serial_writes, marked slow)."""
    return _quick_reproduce(tmp_path_factory.mktemp("reproduce"), "serial")


#: The files of a reproduction that carry its timings (wall seconds, never the same twice)
#: and the JSON keys that hold them (compare_numbers ignores the same).
TIMED_FILES = ("numbers.json", "report.md", "sweep.json")
TIMING_KEYS = ("timings_s", "wall_time")


def _untimed(x):
    """A JSON document without its timings (TIMING_KEYS, at any depth)."""
    if isinstance(x, dict):
        return {k: _untimed(v) for k, v in x.items() if k not in TIMING_KEYS}
    return [_untimed(v) for v in x] if isinstance(x, list) else x


def _without_timings(name: str, data: bytes):
    """A file's content without its timings: a JSON file's document, report.md without the
    line of its Timings section."""
    if name.endswith(".json"):
        return _untimed(json.loads(data))
    head, rest = data.decode().split("## Timings", 1)
    return head, rest.strip().split("\n", 1)[1:]


@pytest.mark.slow
def test_the_process_pool_writes_what_serial_writes(repro, tmp_path):
    """The quick reproduction on its own process pool (executor=None, what ``pinmm reproduce``
    does) writes the same files as the serial one of the fixture: every figure, table and
    CSV byte for byte, numbers.json, sweep.json and report.md but for their timings; and it
    returns the same numbers, claims and notes."""
    pooled = _quick_reproduce(tmp_path, None)
    names = sorted(p.name for p in repro.out_dir.iterdir())
    assert names == sorted(p.name for p in tmp_path.iterdir())
    for name in names:
        a, b = (repro.out_dir / name).read_bytes(), (tmp_path / name).read_bytes()
        if name in TIMED_FILES:
            assert _without_timings(name, a) == _without_timings(name, b), name
        else:
            assert a == b, name
    assert {k: p.name for k, p in pooled.files.items()} == {
        k: p.name for k, p in repro.files.items()}
    assert _untimed(json.loads(json.dumps(pooled.numbers, default=repr))) == _untimed(
        json.loads(json.dumps(repro.numbers, default=repr)))
    assert pooled.claims == repro.claims and pooled.notes == repro.notes


def _rows(text: str) -> dict:
    """The claims table of report.md: id -> list of cells."""
    section = text.split("## Claims of the paper")[1].split("\n## ")[0]
    rows = {}
    for line in section.splitlines():
        if line.startswith("| ") and not line.startswith("| id "):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[cells[0]] = cells
    return rows


def _floats(cell: str) -> list[float]:
    return [float(x) for x in report.NUMBER_RE.findall(cell)]


def _assert_numbers(parsed, expected, what):
    assert len(parsed) >= len(expected), f"{what}: {parsed} vs {expected}"
    for p, e in zip(parsed, expected):
        assert p == pytest.approx(e, rel=1e-3, abs=1e-9), f"{what}: {parsed} vs {expected}"


# --------------------------------------------------------------------------- plots: units
def test_quantity_converts_angles_to_degrees_and_keeps_si(runs):
    r, _ = runs
    for i, name in ((2, "psi"), (3, "theta1"), (4, "theta2")):
        np.testing.assert_allclose(plots.quantity(r, name), r.q[:, i] * 180.0 / math.pi,
                                   rtol=1e-15)
    np.testing.assert_array_equal(plots.quantity(r, "y"), r.q[:, 1])
    np.testing.assert_array_equal(plots.quantity(r, "tau1"), r.tau1)
    np.testing.assert_array_equal(plots.quantity(r, "tau2"), r.tau2)
    np.testing.assert_array_equal(plots.quantity(r, "traction"), r.traction)
    np.testing.assert_array_equal(plots.quantity(r, "N1"), r.wheel_loads[:, 0])
    np.testing.assert_array_equal(plots.quantity(r, "N2"), r.wheel_loads[:, 1])
    np.testing.assert_array_equal(plots.quantity(r, "fx"), r.fx)
    np.testing.assert_array_equal(plots.quantity(r, "fy"), r.fy)
    np.testing.assert_array_equal(plots.quantity(r, "ee_error"), r.ee_error)


def test_quantity_returns_a_copy_and_rejects_unknown_names(runs):
    r, _ = runs
    before = r.q[:, 1].copy()
    plots.quantity(r, "y")[:] = 99.0
    np.testing.assert_array_equal(r.q[:, 1], before)
    with pytest.raises(InputError, match="unknown signal 'speed'"):
        plots.quantity(r, "speed")


# --------------------------------------------------------------------------- plots: figures
def test_time_history_figure_solid_with_dashed_without(runs):
    rw, ro = runs
    fig = plots.time_history_figure(rw, ro, "theta2")
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert [ln.get_linestyle() for ln in lines] == ["-", "--"]
    assert "with" in lines[0].get_label() and "without" in lines[1].get_label()
    np.testing.assert_allclose(lines[0].get_ydata(), np.degrees(rw.theta2))
    np.testing.assert_allclose(lines[1].get_ydata(), np.degrees(ro.theta2))
    np.testing.assert_allclose(lines[0].get_xdata(), rw.t)
    assert ax.get_xlabel() == "t [s]"
    assert ax.get_ylabel() == pinmm.signals.SIGNALS["theta2"].label and "[deg]" in ax.get_ylabel()
    with pytest.raises(InputError):
        plots.time_history_figure(rw, ro, "nope")


def test_trajectory_figure_draws_desired_and_both_paths(runs):
    rw, ro = runs
    fig = plots.trajectory_figure(rw, ro)
    ax, ax_err = fig.axes
    desired, with_line, without_line = ax.get_lines()
    np.testing.assert_allclose(desired.get_xdata(), rw.desired[:, 0])
    np.testing.assert_allclose(desired.get_ydata(), rw.desired[:, 1])
    np.testing.assert_allclose(with_line.get_xdata(), rw.ee[:, 0])
    np.testing.assert_allclose(without_line.get_ydata(), ro.ee[:, 1])
    assert (with_line.get_linestyle(), without_line.get_linestyle()) == ("-", "--")
    assert ax.get_xlabel().endswith("[m]") and ax.get_ylabel().endswith("[m]")
    assert ax_err.get_ylabel() == pinmm.signals.SIGNALS["ee_error"].label
    # the servo runs track to rounding: no curve of noise (test below)
    assert not ax_err.get_lines()


def test_trajectory_error_of_rounding_noise_is_said_not_drawn(runs):
    """Figs. 3 and 8: the servo runs' error is ~1e-16 m, rounding of a path of metres
    (double precision 2.2e-16): the panel says so in words and draws no curve of it; a real
    error (PD + gravity, millimetres) is drawn as it is."""
    rw, ro = runs
    eps_scale = np.finfo(float).eps * np.max(np.abs(rw.desired))
    assert np.max(rw.ee_error) < 10 * eps_scale  # the premise: rounding, not dynamics
    fig = plots.trajectory_figure(rw, ro)
    ax_err = fig.axes[1]
    assert not ax_err.get_lines()
    texts = " ".join(t.get_text() for t in ax_err.texts)
    assert "identically zero to rounding" in texts
    assert f"{max(np.max(rw.ee_error), np.max(ro.ee_error)):.2g} m" in texts
    pd = simulate(example_task(1), t_end=1.0, controller=pinmm.control.PDGravity(
        [859.0, 130.6], [91.1, 13.9]), progress=False)
    assert np.max(pd.ee_error) > 1e-4
    fig = plots.trajectory_figure(pd, ro)
    (line,) = fig.axes[1].get_lines()
    np.testing.assert_array_equal(line.get_ydata(), pd.ee_error)
    assert "rounding" in " ".join(t.get_text() for t in fig.axes[1].texts)  # ro still is


@pytest.mark.parametrize("alpha, beta, text", [
    (0.0, 1.2, "Y = 1.2 m"), (0.35, 0.4, "Y = 0.35 X + 0.4 m"), (0.35, -0.4, "Y = 0.35 X - 0.4 m"),
    (-0.2, 0.0, "Y = -0.2 X"), (1.0, 0.5, "Y = X + 0.5 m"), (-1.0, -0.5, "Y = -X - 0.5 m"),
    (-0.0, -0.0, "Y = 0 m")])
def test_line_text_reads_as_written(alpha, beta, text):
    assert plots.line_text(alpha, beta) == text


def test_figure_titles_give_the_examples_lines_as_written(runs):
    """Example 1 is the level line Y = 1.2 m, Example 2 Y = 0.35 X + 0.4 m (MODEL.md):
    no "0 X" in a title."""
    rw, ro = runs
    for fig in (plots.time_history_figure(rw, ro, "y"), plots.trajectory_figure(rw, ro),
                plots.forces_figure(rw)):
        title = fig.axes[0].get_title()
        assert "Example 1: Y = 1.2 m at v_f = 0.3 m/s" in title and " 0 X" not in title
    r2 = dataclasses.replace(rw, task=example_task(2).with_speed(0.3))
    assert plots.time_history_figure(r2, ro, "y").axes[0].get_title() == \
        "Example 2: Y = 0.35 X + 0.4 m at v_f = 0.3 m/s"


def _drawn(fig):
    fig.draw_without_rendering()
    return fig


def _data_under_legends(fig) -> list:
    """(axes title, legend, label) of every line vertex drawn under a legend box."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    boxes = [lg.get_window_extent() for lg in legends]
    hits = []
    for ax in fig.axes:
        for line in ax.get_lines():
            xy = ax.transData.transform(np.column_stack([line.get_xdata(),
                                                         line.get_ydata()]))
            for box in boxes:
                inside = ((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0)
                          & (xy[:, 1] < box.y1))
                if inside.any():
                    hits.append((ax.get_title(), line.get_label(), int(inside.sum())))
    return hits


def test_time_history_legends_hide_no_data(repro):
    """Figs. 4-7 and 9-12: no sample of a curve lies under the legend (Figs. 4 and 5 had
    the with-interaction curve under it)."""
    for ex in (1, 2):
        rw, ro = repro.results[f"ex{ex}_with"], repro.results[f"ex{ex}_without"]
        for name in ("y", "psi", "theta1", "theta2"):
            fig = _drawn(plots.time_history_figure(rw, ro, name))
            assert fig.legends or any(ax.get_legend() for ax in fig.axes)
            assert _data_under_legends(fig) == [], (ex, name)


def test_amplitude_figure_time_and_linear_curves(sweeps):
    tw, to, lw, lo = sweeps
    fig = plots.amplitude_figure(tw, to, "psi")
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert [ln.get_linestyle() for ln in lines] == ["-", "--"]
    np.testing.assert_allclose(lines[0].get_ydata(), np.degrees(tw.amplitudes["psi"]))
    np.testing.assert_allclose(lines[1].get_xdata(), to.speeds)
    assert ax.get_ylabel().endswith("[deg]") and "[m/s]" in ax.get_xlabel()

    fig = plots.amplitude_figure(tw, to, "y", lw, lo, marks=(0.477, 0.74))
    (ax,) = fig.axes
    data = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
    assert len(data) == 4
    (a, b, c, d) = data
    assert a.get_color() == c.get_color() and b.get_color() == d.get_color()
    assert a.get_color() != b.get_color()
    assert c.get_linewidth() < a.get_linewidth() and d.get_linewidth() < b.get_linewidth()
    assert (c.get_linestyle(), d.get_linestyle()) == ("-", "--")
    np.testing.assert_allclose(c.get_ydata(), lw.amplitudes["y"])  # metres, not converted
    verticals = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2]
    assert sorted(ln.get_xdata()[0] for ln in verticals) == [0.477, 0.74]
    assert ax.get_ylabel().endswith("[m]")


def test_forces_figure_has_torques_traction_and_loads_with_zero_line(runs):
    rw, _ = runs
    fig = plots.forces_figure(rw)
    ax_tau, ax_f, ax_n, ax_m = fig.axes
    np.testing.assert_allclose(ax_m.get_lines()[0].get_ydata(), rw.signal("load_margin"))
    assert ax_m.get_ylabel() == "load margin [-]"
    np.testing.assert_allclose(ax_tau.get_lines()[0].get_ydata(), rw.tau1)
    np.testing.assert_allclose(ax_tau.get_lines()[1].get_ydata(), rw.tau2)
    assert "[N m]" in ax_tau.get_ylabel()
    np.testing.assert_allclose(ax_f.get_lines()[0].get_ydata(), rw.traction)
    assert ax_f.get_ylabel().endswith("[N]") and ax_n.get_ylabel().endswith("[N]")
    n1, n2 = ax_n.get_lines()[:2]
    np.testing.assert_allclose(n1.get_ydata(), rw.wheel_loads[:, 0])
    np.testing.assert_allclose(n2.get_ydata(), rw.wheel_loads[:, 1])
    assert any(np.all(np.asarray(ln.get_ydata(), dtype=float) == 0.0)
               for ln in ax_n.get_lines()[2:])
    assert ax_n.get_xlabel() == "t [s]"


def test_result_plot_uses_the_labels(runs):
    rw, _ = runs
    axes = rw.plot(quantities=("y", "psi"))
    assert [ax.get_ylabel() for ax in axes] == [pinmm.signals.SIGNALS["y"].label,
                                                pinmm.signals.SIGNALS["psi"].label]
    np.testing.assert_allclose(axes[1].get_lines()[0].get_ydata(), np.degrees(rw.psi))
    import matplotlib.pyplot as plt
    plt.close(axes[0].figure)


def test_save_figure_writes_a_png_and_creates_no_folder(runs, tmp_path):
    path = plots.save_figure(plots.forces_figure(runs[0]), tmp_path / "f.png")
    assert path.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(pinmm.errors.OutputError, match="does not exist"):
        plots.save_figure(plots.forces_figure(runs[0]), tmp_path / "sub" / "f.png")
    assert not (tmp_path / "sub").exists()


def test_save_figure_draws_the_pixels_of_matplotlibs_savefig(runs, tmp_path):
    """save_figure lays a constrained figure out once and draws it once: the pixels are those
    of matplotlib's own savefig (which lays it out in a first, silent draw), for a figure with
    a twin axes (forces) and one with a legend outside the axes (a time history); the
    figure keeps its layout engine and dpi."""
    from PIL import Image

    for name, make in (("forces", lambda: plots.forces_figure(runs[0])),
                       ("psi", lambda: plots.time_history_figure(runs[0], runs[1], "psi"))):
        ref = make()
        ref.savefig(tmp_path / f"{name}_ref.png", dpi=110)
        fig = make()
        engine, dpi = fig.get_layout_engine(), fig.dpi
        plots.save_figure(fig, tmp_path / f"{name}.png")
        assert fig.get_layout_engine() is engine and fig.dpi == dpi
        assert np.array_equal(np.asarray(Image.open(tmp_path / f"{name}.png")),
                              np.asarray(Image.open(tmp_path / f"{name}_ref.png")))


# --------------------------------------------------------------------------- report helpers
def test_crossovers_interpolate_linearly_with_direction():
    v = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    without = np.ones(5)
    # difference 0.2, 0.1, -0.1, -0.3, 0.1: crossings at 0.4 (+ to -) and 0.85 (- to +)
    with_ = without + np.array([0.2, 0.1, -0.1, -0.3, 0.1])
    cs = report.crossovers(v, with_, without)
    assert [d for _, d in cs] == ["higher below", "lower below"]
    np.testing.assert_allclose([c for c, _ in cs], [0.4, 0.85])
    assert report.crossovers(v, without + 1.0, without) == []
    with_nan = with_.copy()
    with_nan[1] = np.nan
    np.testing.assert_allclose([c for c, _ in report.crossovers(v, with_nan, without)],
                               [0.1 + 0.4 * 0.2 / 0.3, 0.85])


def test_local_peaks_refine_a_parabola_exactly():
    v = np.linspace(0.0, 1.0, 11)
    a = 2.0 - 5.0 * (v - 0.33) ** 2
    (peak,) = report.local_peaks(v, a)
    assert peak == pytest.approx((0.33, 2.0), rel=1e-12)
    two = np.sin(2 * np.pi * 2 * v[:10])  # maxima near 0.125 and 0.625
    assert len(report.local_peaks(v[:10], two)) == 2


def test_an_end_of_the_speed_range_is_never_a_peak():
    v = np.linspace(0.0, 1.0, 11)
    assert report.local_peaks(v, v) == []  # rising: the largest sample is the upper end
    assert report.local_peaks(v, 1.0 - v) == []  # falling: the lower end
    assert report.local_peaks(v[:2], np.array([1.0, 2.0])) == []  # two speeds
    dip = np.array([1.0, 0.5, 0.7])  # a minimum inside, maxima only at the ends
    assert report.local_peaks(v[:3], dip) == []
    assert report.largest_sample(v, v) == (1.0, 1.0)
    assert report.largest_sample(v[:3], dip) == (0.0, 1.0)
    assert report.largest_sample(v[:2], np.array([np.nan, np.nan])) is None
    # an interior maximum beside a larger end sample is still a peak (and only it)
    (p,) = report.local_peaks(v[:5], np.array([3.0, 1.0, 2.0, 1.0, 0.5]))
    assert 0.1 < p[0] < 0.3


def test_extreme_of_a_window_and_its_time():
    t = np.arange(0.0, 1.0001, 0.1)
    s = np.array([-5.0, 1, 2, 3, -4, 0, 1, 2, 6, 1, 0])
    assert report.extreme(s, t, "min") == (-5.0, 0.0)
    assert report.extreme(s, t, "max_abs", start=0.2) == (6.0, pytest.approx(0.8))
    assert report.extreme(s, t, "min", start=0.2) == (-4.0, pytest.approx(0.4))
    assert report.extreme(s, t, "max", 0.1, 0.5) == (3.0, pytest.approx(0.3))
    assert all(math.isnan(x) for x in report.extreme(s, t, "max", 2.0, 3.0))
    with pytest.raises(InputError, match="'median'"):
        report.extreme(s, t, "median")


def test_oscillation_removes_a_drift_and_keeps_the_sine():
    t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    s = 0.5 * np.sin(2 * np.pi * t) + 3.0 * t + 0.2 * t ** 2
    o = report.oscillation(s, t, 1.0)
    inner = np.isfinite(o)
    assert inner.sum() == t.size - 100  # half a period (50 samples) lost at each end
    # the trapezoidal one-period mean removes the sine exactly, and of the quadratic leaves
    # minus 0.2 times the trapezoidal mean of u^2 over [-1/2, 1/2]: 1/12 + dt^2/6
    np.testing.assert_allclose(o[inner], 0.5 * np.sin(2 * np.pi * t[inner])
                               - 0.2 * (1 / 12 + 0.01 ** 2 / 6), rtol=0, atol=1e-12)
    assert report.window_amplitude(o, t, 2.0, 5.0) == pytest.approx(0.5, rel=1e-6)
    assert math.isnan(report.window_amplitude(o, t, 9.6, 10.0))  # needs the missing mean
    assert math.isnan(report.window_amplitude(s, t, 8.0, 11.0))  # beyond the record


def test_vehicle_natural_frequencies_closed_form_when_decoupled():
    p = Params()
    assert p.k1 * p.b == pytest.approx(p.k2 * (p.a - p.b))  # Table I decouples the modes
    f = report.vehicle_natural_frequencies(p)
    heave = math.sqrt((p.k1 + p.k2) / p.m_B) / (2 * math.pi)
    pitch = math.sqrt((p.k1 * p.b ** 2 + p.k2 * (p.a - p.b) ** 2) / p.I_G) / (2 * math.pi)
    np.testing.assert_allclose(f, sorted([heave, pitch]), rtol=1e-12)


def test_linear_failures_and_missing_meshcat_give_notes_not_errors(monkeypatch, tmp_path, runs):
    """A linearisation that cannot be had at these parameters (a SimulationError, a
    ReachError) is a note; so is the HTML export without meshcat (an optional part)."""
    def broken(*args, **kwargs):
        raise pinmm.errors.SimulationError("broken on purpose")

    monkeypatch.setattr(report_runs, "sweep", broken)
    monkeypatch.setattr(report_runs, "modes", broken)
    lin, note = report_runs.linear_sweeps(SPEEDS, Params())
    assert lin == {} and "SimulationError: broken on purpose" in note and "unavailable" in note
    md, note = report_runs.linear_modes(Params())
    assert md is None and "SimulationError: broken on purpose" in note

    def out_of_reach(*args, **kwargs):
        raise pinmm.errors.ReachError("target out of reach on purpose")

    monkeypatch.setattr(report_runs, "modes", out_of_reach)
    cm, note = report_runs.coupled_modes(Params())
    assert cm is None and "ReachError: target out of reach on purpose" in note
    monkeypatch.setitem(sys.modules, "meshcat", None)  # import meshcat now raises ImportError
    err = report_files.render(("export_html", (runs[0],), {}, tmp_path / "a.html"))
    assert err.startswith(("ImportError", "ModuleNotFoundError")) and "meshcat" in err
    assert not (tmp_path / "a.html").exists()


@pytest.mark.parametrize("error", [RuntimeError("a bug on purpose"),
                                   pinmm.errors.InputError("a bad call on purpose"),
                                   ZeroDivisionError("a bug on purpose")])
def test_other_errors_of_pinmm_propagate_out_of_the_report(monkeypatch, tmp_path, runs, error):
    """Anything but the errors the report turns into a note (UNAVAILABLE) is a bug: it
    propagates, so that a regression cannot read as a sentence of the report."""
    def broken(*args, **kwargs):
        raise error

    for name in ("sweep", "modes", "lift_off_map", "random_response"):
        monkeypatch.setattr(report_runs, name, broken)
    with pytest.raises(type(error), match="on purpose"):
        report_runs.linear_sweeps(SPEEDS, Params())
    with pytest.raises(type(error), match="on purpose"):
        report_runs.linear_modes(Params())
    with pytest.raises(type(error), match="on purpose"):
        report_runs.coupled_modes(Params())
    with pytest.raises(type(error), match="on purpose"):
        report_runs.real_road_runs(Params(), None, [0.5], [1.0])
    import pinmm.viz
    monkeypatch.setattr(pinmm.viz, "export_html", broken)
    with pytest.raises(type(error), match="on purpose"):
        report_files.render(("export_html", (runs[0],), {}, tmp_path / "a.html"))


@pytest.mark.parametrize("error, noted", [(pinmm.errors.SimulationError("on purpose"), True),
                                          (RuntimeError("on purpose"), False)])
def test_a_failed_controller_run_is_a_note_only_when_unavailable(monkeypatch, error, noted):
    def broken(*args, **kwargs):
        raise error

    monkeypatch.setattr(report_runs, "run_control", broken)
    monkeypatch.setattr(report_runs, "modes", broken)
    job = ("ex1_with_ct", 1, True, "ct", None, Params(), 1.0, None, None)  # control_jobs'
    pending = {"jobs": {"ex1_with_ct": job}, "futures": {}}
    if noted:
        runs, notes = report_runs.finish_control_runs(pending)
        assert runs == {} and notes == ["the controller run ex1_with_ct failed "
                                        "(SimulationError: on purpose)"]
        gains = {"computed_torque": {"kp": 100.0, "kd": 20.0},
                 "pd_gravity": {"kp": [100.0, 100.0], "kd": [10.0, 10.0]}}
        md, note = report_runs.control_modes(Params(), gains)
        assert md is None and "SimulationError: on purpose" in note
    else:
        with pytest.raises(RuntimeError, match="on purpose"):
            report_runs.finish_control_runs(pending)


def test_the_report_turns_only_named_errors_into_notes():
    """The report's modules catch no broad Exception: only UNAVAILABLE, and ImportError of
    the HTML export's named dependencies."""
    from pathlib import Path
    root = Path(report.__file__).parent
    for path in root.glob("*.py"):
        text = path.read_text()
        assert not re.search(r"except\s+(Exception|BaseException)\b|except\s*:", text), path
    assert report_definitions.UNAVAILABLE == (pinmm.errors.ReachError,
                                              pinmm.errors.SimulationError)
    assert report_files.HTML_DEPENDENCIES == ("meshcat", "umsgpack")


def test_remove_stale_html_removes_only_its_own_files(tmp_path):
    (tmp_path / "example1.html").write_text("old")
    (tmp_path / "example2.html").mkdir()  # not a file: left alone
    (tmp_path / "other.html").write_text("mine")
    removed, kept = report_files.remove_stale_html(tmp_path)
    assert removed == ["example1.html"] and kept == ["example2.html"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["example2.html", "other.html"]
    assert report_files.remove_stale_html(tmp_path) == ([], ["example2.html"])


def test_reproduce_rejects_bad_inputs(tmp_path):
    with pytest.raises(InputError, match="at least 2"):
        report.reproduce(tmp_path, speeds=1, progress=False)
    with pytest.raises(InputError, match="speeds"):
        report.reproduce(tmp_path, speeds=[0.5, -1.0], progress=False)
    with pytest.raises(InputError, match="Params"):
        report.reproduce(tmp_path, params={"k1": 1.0}, speeds=SPEEDS, progress=False)
    with pytest.raises(InputError, match="executor = 'threads'"):
        report.reproduce(tmp_path, speeds=SPEEDS, progress=False, executor="threads")


# --------------------------------------------------------------------------- reproduce
def test_reproduce_writes_every_figure_as_a_valid_png(repro):
    assert len(report.FIGURE_FILES) == 22
    assert {report_files.LIFT_OFF_FIGURE, report_files.ISO8608_FIGURE,
            report_files.CONTROL_FIGURE, report_files.CONTROL_LIMITS_FIGURE,
            report_files.DESIGN_FIGURE} <= set(report.FIGURE_FILES)
    assert report_files.SERVO_MARGIN_FIGURE in report.FIGURE_FILES
    for name in report.FIGURE_FILES:
        path = repro.out_dir / name
        data = path.read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 5000, name
        img = matplotlib.image.imread(path)
        assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 400, name
        assert img.std() > 0.01, name  # not a blank image
        assert repro.files[name] == path
    expected = {f"fig{n:02d}" for n in range(3, 17)}
    assert {n[:5] for n in report.FIGURE_FILES if re.match(r"fig\d\d_", n)} == expected


def test_reproduce_writes_csv_and_json(repro):
    for k in ("ex1_with", "ex1_without", "ex2_with", "ex2_without"):
        lines = (repro.out_dir / f"{k}.csv").read_text().splitlines()
        assert lines[0].startswith("t [s],x [m],y [m],psi [rad]")
        assert len(lines) == 1 + repro.results[k].t.size
    doc = json.loads((repro.out_dir / "sweep.json").read_text())
    assert doc["time_with"]["speeds"] == SPEEDS.tolist()
    assert doc["time_without"]["interaction"] is False
    np.testing.assert_allclose(doc["time_with"]["amplitudes"]["y"],
                               repro.sweeps["time_with"].amplitudes["y"])
    assert doc["crossovers"] == repro.numbers["sweep"]["crossovers"]
    assert doc["peaks"] == repro.numbers["sweep"]["peaks"]
    nums = json.loads((repro.out_dir / "numbers.json").read_text())
    assert nums["example1"]["exact"]["change_percent"]["y"] == pytest.approx(
        repro.numbers["example1"]["exact"]["change_percent"]["y"])


def test_reproduce_without_html_removes_the_stale_animations_only(repro):
    names = {p.name for p in repro.out_dir.iterdir()}
    assert not names & set(STALE)
    assert not set(STALE) & set(repro.files)
    for name, text in KEEP.items():
        assert (repro.out_dir / name).read_text() == text
    assert repro.removed == list(STALE)
    note = next(n for n in repro.notes if n.startswith("removed "))
    assert all(name in note for name in STALE) and "earlier run" in note
    notes = repro.report.read_text().split("## Notes")[1]
    assert note in notes
    files = repro.report.read_text().split("## Files")[1].split("## Notes")[0]
    assert not any(name in files for name in STALE)


def _section(text: str, title: str) -> str:
    return text.split(f"\n## {title}\n")[1].split("\n## ")[0]


def test_report_gives_the_parameters_values_wheelbase_and_road(repro):
    """"Parameters" lists every Table I value with its unit (MODEL.md, Table I: m_B = 20 kg,
    k1 = 1200 N/m, ...), the wheelbase and the examples' road U0 and wavelength."""
    text = repro.report.read_text()
    section = _section(text, "Parameters")
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 5 and cells[0] != "parameter":
            rows[cells[0]] = cells
    table_i = {"m_B": (20.0, "kg"), "I_G": (2.0, "kg m^2"), "a": (1.0, "m"), "b": (0.4, "m"),
               "c": (0.2, "m"), "e": (0.2, "m"), "k1": (1200.0, "N/m"), "k2": (800.0, "N/m"),
               "c1": (120.0, "N s/m"), "c2": (80.0, "N s/m"), "l1": (0.7, "m"),
               "l2": (0.7, "m"), "m1": (4.0, "kg"), "m2": (3.0, "kg"), "U0": (0.03, "m"),
               "wavelength": (0.3, "m"), "v": (0.3, "m/s"), "v_f": (0.3, "m/s"),
               "g": (9.81, "m/s^2")}
    assert set(rows) == set(Params.field_names())
    for name, (value, unit) in table_i.items():
        assert float(rows[name][1]) == value and rows[name][2] == unit, rows[name]
        assert rows[name][4] == ""  # Table I itself: nothing differs
    assert "Wheelbase a = 1 m" in section
    assert "U0 = 0.03 m" in section and "wavelength lambda = 0.3 m" in section
    assert "road period lambda / v = 1 s" in section
    assert "Parameters: Table I (below)." in text


def test_parameters_section_marks_what_differs_from_table_i():
    lines = "\n".join(report_markdown.parameters_section(Params(k1=1500.0, U0=0.05))
                      ).splitlines()
    rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.strip().strip("|").split("|")]
            for ln in lines if ln.startswith("| ")}
    assert rows["k1"][1:3] == ["1500", "N/m"] and rows["k1"][4] == "1200"
    assert rows["U0"][4] == "0.03" and rows["k2"][4] == ""
    assert "U0 = 0.05 m" in lines[-1]


def test_report_has_no_empty_sections(repro, tmp_path):
    """A section with nothing to say is left out: no "Notes" holding "- none"."""
    text = repro.report.read_text()
    titles = re.findall(r"^## (.+)$", text, flags=re.M)
    for title in titles:
        body = _section(text, title).strip()
        assert body and body != "- none", title
    path = tmp_path / "report.md"
    report_markdown.write_report(path, Params(), repro.numbers, repro.claims, [], {"total": 1.0},
                                 SPEEDS, repro.files, None)
    assert "## Notes" not in path.read_text() and "- none" not in path.read_text()


def test_report_has_a_row_with_numbers_for_every_claim(repro):
    text = repro.report.read_text()
    rows = _rows(text)
    assert list(rows) == CLAIM_IDS == list(report.CLAIM_IDS)
    assert [c.id for c in repro.claims] == CLAIM_IDS
    for cid, cells in rows.items():
        _, claim, paper, ours, verdict, figure = cells
        assert claim and paper and verdict, cid
        assert "n/a" not in ours and _floats(ours), (cid, ours)
        if cid.startswith(("E", "S")):
            assert figure.endswith(".png") and (repro.out_dir / figure.split(",")[0]).exists()
    assert "last 4 s of the 10 s run" in text
    assert "t = 2 to 5 s" in text and "t = 6.5 to 9.5 s" in text
    assert "## Why they differ" in text and "lift-off" in text


def test_report_numbers_equal_those_recomputed_from_the_runs(repro):
    rows = _rows(repro.report.read_text())
    ours = {cid: cells[3] for cid, cells in rows.items()}
    p = Params()
    heave = math.sqrt((p.k1 + p.k2) / p.m_B) / (2 * math.pi)
    pitch = math.sqrt((p.k1 * p.b ** 2 + p.k2 * (p.a - p.b) ** 2) / p.I_G) / (2 * math.pi)
    _assert_numbers(_floats(ours["N-freq"]), [heave, pitch], "N-freq")
    _assert_numbers(_floats(ours["N-speed"]), [heave * p.wavelength, pitch * p.wavelength],
                    "N-speed")
    R = repro.results
    scale = {"y": 1e3, "psi": 180 / math.pi, "theta1": 180 / math.pi, "theta2": 180 / math.pi}
    for k in ("y", "psi", "theta1", "theta2"):
        aw = amplitude(getattr(R["ex1_with"], k), R["ex1_with"].t, 4.0)
        ao = amplitude(getattr(R["ex1_without"], k), R["ex1_without"].t, 4.0)
        _assert_numbers(_floats(ours[f"E1-{k}"]),
                        [100 * (aw - ao) / ao, ao * scale[k], aw * scale[k]], f"E1-{k}")
    late = R["ex1_with"].t >= 6.0 - 1e-9
    shift = [(R["ex1_with"].y[late].mean() - R["ex1_without"].y[late].mean()) * 1e3,
             np.degrees(R["ex1_with"].psi[late].mean() - R["ex1_without"].psi[late].mean())]
    _assert_numbers(_floats(ours["E1-shift"]), shift, "E1-shift")

    def win(r, s, a, b):
        m = (r.t >= a - 1e-9) & (r.t <= b + 1e-9)
        return amplitude(s[m], r.t[m], r.t[m][-1] - r.t[m][0])

    period = p.wavelength / p.v
    for k in ("y", "psi", "theta1", "theta2"):
        vals = []
        for mode in ("with", "without"):
            r = R[f"ex2_{mode}"]
            o = report.oscillation(getattr(r, k), r.t, period)
            e, l_ = win(r, o, 2.0, 5.0) * scale[k], win(r, o, 6.5, 9.5) * scale[k]
            vals += [e, l_] + ([100 * (l_ - e) / e] if mode == "with" else [])
        r = R["ex2_with"]
        vals += [win(r, getattr(r, k), 2.0, 5.0) * scale[k],
                 win(r, getattr(r, k), 6.5, 9.5) * scale[k]]
        _assert_numbers(_floats(ours[f"E2-{k}"]), vals, f"E2-{k}")

    sw, so = repro.sweeps["time_with"], repro.sweeps["time_without"]
    np.testing.assert_array_equal(sw.speeds, SPEEDS)
    for k in ("y", "psi"):
        d = sw.amplitudes[k] - so.amplitudes[k]
        cross = [v0 - d0 * (v1 - v0) / (d1 - d0)
                 for v0, v1, d0, d1 in zip(SPEEDS, SPEEDS[1:], d, d[1:]) if d0 * d1 < 0]
        time_part = ours[f"S-{k}"].split("; linear")[0]
        if cross:  # to the grid's resolution (step 0.25 m/s: one decimal), with its bracket
            brackets = [x for v0, v1, d0, d1 in zip(SPEEDS, SPEEDS[1:], d, d[1:])
                        if d0 * d1 < 0 for x in (v0, v1)]
            assert _floats(time_part) == [round(cross[0], 1)] + brackets[:2], time_part
            assert f"{round(cross[0], 1):.1f} m/s" in time_part
        else:
            assert "none" in time_part
    for k in ("theta1", "theta2"):
        expect = []
        for s in (sw, so):
            a = s.amplitudes[k]
            interior = [i for i in range(1, a.size - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]
            if interior:
                for v, amp in report.local_peaks(s.speeds, a):
                    expect += [amp * scale[k], v]
            else:
                i = int(np.argmax(a))
                expect += [a[i] * scale[k], s.speeds[i]]
        _assert_numbers(_floats(ours[f"S-{k}"].split("; linear")[0]), expect, f"S-{k}")


def test_linear_crossovers_are_root_found_on_the_linear_model(repro):
    """The claims table gives the linear crossovers of S-y and S-psi root-found: the linear
    amplitudes with and without interaction (pinmm.frequency_response, built afresh here)
    change order within 1e-6 m/s of the printed speed, which lies between the linear grid's
    speeds around it."""
    rows = _rows(repro.report.read_text())
    lin = repro.sweeps["linear_with"].speeds
    task = example_task(1)

    def diff(v, k):
        w, o = (pinmm.frequency_response([v], task, interaction=i, outputs=(k,)).amplitudes[k][0]
                for i in (True, False))
        return w - o
    for k in ("y", "psi"):
        cell = rows[f"S-{k}"][3]
        assert "; linear, root-found: " in cell
        refined = repro.numbers["sweep"]["crossovers_refined"][k]["linear"]
        shown = _floats(cell.split("root-found: ")[1])
        assert len(shown) == len(refined) >= 1
        for x, (v, direction) in zip(shown, refined):
            assert x == pytest.approx(v, rel=1e-3)
            assert diff(v - 1e-6, k) * diff(v + 1e-6, k) < 0, (k, v)
            assert (diff(v - 1e-3, k) > 0) == (direction == "higher below")
            i = np.searchsorted(lin, v)
            assert lin[i - 1] < v < lin[i]


@pytest.mark.parametrize("crossings, paper, verdict", [
    ([(0.70, "higher below")], 0.69, "yes"),
    ([(0.568, "higher below")], 0.69, "pattern yes"),     # 18 % below the paper's
    ([(0.6852, "higher below")], 0.33, "no"),             # S-psi: a factor 2 is no pattern
    ([(0.3, "lower below")], 0.33, "no"),
    ([], 0.33, "no"),
    ([(0.2, "higher below"), (0.4, "lower below")], 0.33, "no")])
def test_crossover_verdict_follows_its_stated_criterion(crossings, paper, verdict):
    got = report.claims.crossover_verdict(crossings, paper)
    assert got.split(",")[0].split(":")[0] == verdict, got
    if verdict == "no" and crossings and len(crossings) == 1 and crossings[0][1] == \
            "higher below":
        assert f"{crossings[0][0] / paper:.3g} times the paper's speed" in got


def test_report_states_the_crossover_criterion(repro):
    text = repro.report.read_text()
    verdicts = next(ln for ln in text.splitlines() if ln.startswith("- **Verdicts**"))
    assert "within 0.05 m/s of the paper's is \"yes\"" in verdicts
    assert "within 25 % of the paper's speed is \"pattern yes\"" in verdicts
    rows = _rows(text)
    for k in ("y", "psi"):
        c = repro.numbers["sweep"]["crossovers"][k]["time"]
        paper = report.PAPER["crossover"][k]
        if len(c) == 1 and c[0][1] == "higher below" and abs(c[0][0] - paper) > 0.25 * paper:
            assert rows[f"S-{k}"][4].startswith("no"), rows[f"S-{k}"]


def _synthetic_two_speed_sweeps():
    """Sweeps of two speeds (as with ``--speeds 2``): every curve rises from 0.05 to 1 m/s."""
    v = np.array([0.05, 1.0])
    make = lambda inter, f: SweepResult(  # noqa: E731
        speeds=v, amplitudes={k: f * np.array([0.01, 0.03]) for k in
                              ("y", "psi", "theta1", "theta2")},
        interaction=inter, method="time", params=Params())
    return {"time_with": make(True, 1.2), "time_without": make(False, 1.0)}


def test_two_speeds_give_no_peak_at_an_end_of_the_range(repro, tmp_path):
    sweeps = _synthetic_two_speed_sweeps()
    numbers = report.compute_numbers(Params(), repro.results, sweeps)
    claims = {c.id: c for c in report.build_claims(Params(), numbers, (None, None))}
    for k in ("theta1", "theta2"):
        assert numbers["sweep"]["peaks"][k] == {"time_with": [], "time_without": []}
        c = claims[f"S-{k}"]
        assert c.ours.count("no interior peak in the range") == 2, c.ours
        assert not c.verdict.startswith(("yes", "rises", "moves", "no:")), c.verdict
        assert "no interior peak" in c.verdict
        # the largest sample is named as such, at the end of the range, not as a peak
        big = numbers["sweep"]["largest"][k]["time_with"]
        assert big == [1.0, pytest.approx(1.2 * 0.03)]
        assert "peaks with: no interior peak in the range (largest sample" in c.ours
    path = tmp_path / "report.md"
    report.write_report(path, Params(), numbers, list(claims.values()), [], {}, sweeps[
        "time_with"].speeds, {}, "unavailable")
    rows = _rows(path.read_text())
    for k in ("theta1", "theta2"):
        assert rows[f"S-{k}"][3] == claims[f"S-{k}"].ours
        assert rows[f"S-{k}"][4] == claims[f"S-{k}"].verdict


def test_report_lists_run_status_recomputed(repro):
    text = repro.report.read_text()
    section = text.split("## Other results")[1]
    for k, r in repro.results.items():
        line = next(ln for ln in section.splitlines() if ln.startswith(f"| {k} | {r.method} |"))
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert cells[2] == r.status
        assert cells[3] == ("none" if r.lift_off is None else f"{r.lift_off:.4g} s")
        assert float(cells[4]) == pytest.approx(np.max(r.ee_error), rel=5e-3)


def _extreme_rows(text: str) -> dict:
    """(run, samples) -> cells of the extremes table of "Other results"."""
    section = text.split("## Other results")[1].split("\n## ")[0]
    table = section.split("| run | samples |")[1].split("\n\n")[0]
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0], cells[1].split(",")[0].split(" ")[0]] = cells[2:]
    return rows


def test_extremes_whole_run_after_start_up_and_steady_state_recomputed(repro):
    """The whole-run extremes, those without the first 2 samples and those over t = 6-10 s,
    in numbers.json and in the report, against values recomputed from the runs; a whole-run
    extreme inside the first 2 samples is marked "start-up"."""
    rows = _extreme_rows(repro.report.read_text())
    nums = json.loads((repro.out_dir / "numbers.json").read_text())
    signals = {"max_abs_tau1": lambda r: np.abs(r.tau1),
               "max_abs_tau2": lambda r: np.abs(r.tau2),
               "max_abs_traction": lambda r: np.abs(r.traction),
               "min_N1": lambda r: -r.wheel_loads[:, 0], "max_N1": lambda r: r.wheel_loads[:, 0],
               "min_N2": lambda r: -r.wheel_loads[:, 1], "max_N2": lambda r: r.wheel_loads[:, 1]}
    marked = 0
    for k, r in repro.results.items():
        ex = nums["runs"][k]["extremes"]
        steady = (r.t >= 6.0 - 1e-9) & (r.t <= 10.0 + 1e-9)
        after = np.arange(r.t.size) >= 2
        assert ex["startup_s"] == pytest.approx(2 * r.dt)
        for col, (key, get) in enumerate(signals.items()):
            s = get(r)
            sign = -1.0 if key.startswith("min") else 1.0
            i = int(np.argmax(s))
            whole, t_whole = sign * s[i], r.t[i]
            e = ex[key]
            assert e["whole"] == whole and e["t"] == pytest.approx(t_whole), (k, key)
            assert e["after_startup"] == sign * s[after].max(), (k, key)
            assert e["steady"] == sign * s[steady].max(), (k, key)
            if key in nums["runs"][k]:  # the whole-run keys numbers.json always had
                assert nums["runs"][k][key] == whole
            assert e["at_startup"] == (i < 2), (k, key)
            cell = rows[k, "whole"][col]
            assert float(_floats(cell)[0]) == pytest.approx(whole, rel=1e-3), (k, key, cell)
            assert ("start-up" in cell) == (i < 2), (k, key, cell)
            marked += i < 2
            assert float(rows[k, "t"][col]) == pytest.approx(sign * s[after].max(), rel=1e-3)
            assert float(rows[k, "steady"][col]) == pytest.approx(sign * s[steady].max(),
                                                                  rel=1e-3)
    assert marked > 0  # the runs start with a transient: some whole-run extreme lies there


def test_report_names_the_start_up_values(repro):
    """Every whole-run extreme inside the start-up samples is explained in the report: the
    paper scheme's torque at its first step (t = dt) as a finite-difference artefact with its
    value without the first steps beside it; values at t = 0 as the start-up transient."""
    section = repro.report.read_text().split("## Other results")[1].split("\n## ")[0]
    paper = next((ln for ln in section.splitlines()
                  if ln.startswith("- **First-step artefacts")), "")
    transient = next((ln for ln in section.splitlines()
                      if ln.startswith("- **Start-up transient")), "")
    artefacts = 0
    for k, r in repro.results.items():
        a = np.abs(r.tau1)
        i = int(np.argmax(a))
        if r.method == "paper" and i == 1:
            assert (f"max |tau1| {a.max():.4g} N m of {k} at t = {r.t[1]:g} s (without the "
                    f"first 2 steps {a[2:].max():.4g} N m") in paper, (k, paper)
            assert f"{k} ({a.max():.4g} N m)" not in transient
            artefacts += 1
        elif i < 2:
            assert f"{k} ({a.max():.4g} N m)" in transient.split("max |tau1| in ")[1] \
                .split(";")[0], (k, transient)
        else:
            assert f"of {k} at" not in paper.split("max |traction|")[0]
        n1 = r.wheel_loads[:, 0]
        assert (f"{k} ({n1.min():.4g} N)" in transient.split("min N1 in ")[-1].split(";")[0]) \
            == (int(np.argmin(n1)) < 2), k
    assert artefacts > 0, "the paper scheme's first-step torque is the premise of this test"
    assert "finite-difference artefacts" in paper and "rates and accelerations as zero" in paper
    assert "start-up values" in transient


def test_linear_curves_present(repro):
    lw = repro.sweeps["linear_with"]
    assert lw.method == "linear" and lw.speeds.size == report.LINEAR_SPEEDS
    assert repro.sweeps["linear_without"].interaction is False
    assert "; linear, root-found:" in _rows(repro.report.read_text())["S-y"][3]
    assert repro.numbers["linear_modes"]["natural_frequencies_hz"] == pytest.approx(
        repro.numbers["natural_frequencies_hz"], rel=1e-9)


def test_report_without_linear_sweeps_says_unavailable(repro, tmp_path):
    time_only = {k: v for k, v in repro.sweeps.items() if k.startswith("time")}
    numbers = report.compute_numbers(Params(), repro.results, time_only)
    claims = report.build_claims(Params(), numbers, (None, None))
    path = tmp_path / "report.md"
    report.write_report(path, Params(), numbers, claims, ["linear unavailable (test)"], {},
                        SPEEDS, {}, "unavailable")
    text = path.read_text()
    assert "Linear curves: unavailable" in text and "; linear" not in text
    assert list(_rows(text)) == CLAIM_IDS
    # without the runs of Example 2 to its end: neither their numbers nor their section
    assert "example2_to_end" not in numbers and report_markdown.END_SECTION not in text


def test_cli_arguments_reach_reproduce(monkeypatch, repro, capsys):
    ap = argparse.ArgumentParser()
    cli_reproduce.add_reproduce_arguments(ap)
    defaults = ap.parse_args([])
    assert (defaults.out, defaults.speeds, defaults.html, defaults.quiet) == (
        "reproduce", 20, True, False)
    args = ap.parse_args(["--out", "X", "--speeds", "5", "--no-html", "--set", "k1=1500",
                          "--set", "c1=100", "--quiet"])
    seen = {}

    def fake(out_dir, params=None, speeds=None, executor=None, progress=True, html=True):
        seen.update(out_dir=out_dir, params=params, speeds=speeds, progress=progress,
                    html=html)
        return repro

    monkeypatch.setattr(cli_reproduce, "reproduce", fake)
    assert cli_reproduce.cli_reproduce(args) == 0
    assert seen["out_dir"] == "X" and seen["speeds"] == 5
    assert seen["html"] is False and seen["progress"] is False
    assert seen["params"] == Params(k1=1500.0, c1=100.0)
    printed = capsys.readouterr().out
    assert all(f"| {cid} |" in printed for cid in CLAIM_IDS)


def test_reproduce_records_its_stages_consistently(repro):
    """Stages and totals agree between the result, numbers.json and report.md (the stages
    run one after another inside the total)."""
    stages = ("example3", "simulations", "control_queue", "linear", "real_roads", "control",
              "design", "files")
    assert list(repro.timings) == [*stages, "total"]
    assert sum(repro.timings[s] for s in stages) <= repro.timings["total"] <= repro.wall_time
    assert list(repro.cpu_times) == [*stages, "total"]  # this process's CPU, stage by stage
    assert min(repro.cpu_times.values()) >= 0.0
    assert sum(repro.cpu_times[s] for s in stages) <= repro.cpu_times["total"]
    nums = json.loads((repro.out_dir / "numbers.json").read_text())
    assert nums["timings_s"] == repro.timings
    line = repro.report.read_text().split("## Timings")[1].strip().splitlines()[0]
    assert line == ", ".join(f"{k} {v:.2f} s" for k, v in repro.timings.items())


# --------------------------------------------------------------------------- Example 2 to its end
def _end_rows(text: str) -> dict:
    """The table of "Example 2 run to its end": run label -> cells."""
    section = text.split(f"## {report_markdown.END_SECTION}")[1].split("\n## ")[0]
    rows = {}
    for line in section.splitlines():
        if line.startswith("| ") and not line.startswith("| run "):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            rows[cells[0]] = cells
    return rows


def _label(r) -> str:
    return f"elbow {r.elbow:+d}, {'with' if r.interaction else 'without'} interaction"


def _reach_margin(r, i=-1):
    """(d, margin) [m] of the target of sample i from the arm base, from MODEL.md: {0} at
    the body point (c, e) of {B}; the reach is [|l1 - l2|, l1 + l2]."""
    p = r.params
    x, y, psi = r.q[i, :3]
    bx = x + p.c * math.cos(psi) - p.e * math.sin(psi)
    by = y + p.c * math.sin(psi) + p.e * math.cos(psi)
    d = math.hypot(r.desired[i, 0] - bx, r.desired[i, 1] - by)
    return d, min(p.l1 + p.l2 - d, d - abs(p.l1 - p.l2))


def test_end_runs_are_example2_to_its_end_as_simulate_gives_them(repro):
    """The four runs are Example 2 up to EX2_END_T with each elbow, with and without
    interaction, equal to what pinmm.simulate gives for the same inputs."""
    assert set(repro.end_runs) == set(report_runs.END_RUNS)
    task = example_task(2)
    for k, (elbow, inter) in report_runs.END_RUNS.items():
        r = repro.end_runs[k]
        assert (r.elbow, r.interaction, r.t_end, r.method) == (elbow, inter,
                                                               report.EX2_END_T, "exact")
        again = simulate(task, t_end=report.EX2_END_T, interaction=inter, elbow=elbow,
                         progress=False)
        assert (r.status, r.message, r.stop_time) == (again.status, again.message,
                                                      again.stop_time), k
        np.testing.assert_array_equal(r.t, again.t)
        np.testing.assert_array_equal(r.q, again.q)
        assert (r.servo is None) == (not inter)
    # the premise of the section and of its figure: a run stops at an impasse before t_end
    assert any(r.status == "impasse" for r in repro.end_runs.values())


def test_end_section_of_the_report_recomputed_from_the_runs(repro):
    """Every cell of the table "Example 2 run to its end" (and its numbers.json entry)
    against values recomputed here from the runs: the stop time (the located impasse, else
    the last sample), status, one-sentence reason from the message, theta2 in the registry's
    display unit and the reach margin of the target at the last sample (from the vehicle pose
    by MODEL.md's geometry), and the smallest servo margin."""
    rows = _end_rows(repro.report.read_text())
    nums = json.loads((repro.out_dir / "numbers.json").read_text())["example2_to_end"]
    assert nums["t_end_s"] == report.EX2_END_T
    assert len(rows) == len(repro.end_runs) == len(nums["runs"])
    theta2 = pinmm.signals.SIGNALS["theta2"]
    for k, r in repro.end_runs.items():
        cells = rows[_label(r)]
        _, status, stop, reason, last, th2, reach, smin = cells
        n = nums["runs"][k]
        assert status == r.status == n["status"] and n["message"] == r.message
        located = r.stop_time is not None
        t_stop = r.stop_time if located else r.t[-1]
        assert n["stop_s"] == t_stop and n["stop_located"] == located
        assert n["stop_time_s"] == r.stop_time and n["t_last_s"] == r.t[-1]
        assert _floats(stop)[0] == pytest.approx(t_stop, rel=1e-5)
        assert ("last sample" in stop) == (not located)
        if located:
            assert r.t[-1] < r.stop_time  # no sample at (or after) a located stop
        assert float(last) == pytest.approx(r.t[-1], rel=1e-5)
        d, margin = _reach_margin(r)
        assert n["reach_distance_last_m"] == pytest.approx(d, rel=1e-12)
        assert n["reach_margin_last_m"] == pytest.approx(margin, rel=1e-9, abs=1e-15)
        assert float(reach) == pytest.approx(margin, rel=1e-3)
        # on the line the arm's own stretch, from theta2 by the law of cosines, is that distance
        p = r.params
        d_arm = math.sqrt(p.l1 ** 2 + p.l2 ** 2 + 2 * p.l1 * p.l2 * math.cos(r.theta2[-1]))
        assert d_arm == pytest.approx(d, abs=1e-9)
        assert n["theta2_last_rad"] == r.theta2[-1]
        assert float(th2) == pytest.approx(theta2.display_scale * r.theta2[-1], rel=1e-3)
        assert f"[{theta2.display_unit}]" in repro.report.read_text().split(
            f"## {report_markdown.END_SECTION}")[1].split("| run |")[1].splitlines()[0]
        if r.servo is None:
            assert smin == "-" and n["min_servo_margin"] is None
        else:
            assert n["min_servo_margin"] == r.servo.margin.min()
            assert n["servo_margin_last"] == r.servo.margin[-1]
            assert float(smin) == pytest.approx(r.servo.margin.min(), rel=1e-3)
        # the reason: one sentence of the message, without the stop time it starts with
        assert reason == n["reason"] == report_text.short_reason(r.message)
        assert reason.endswith(".") and not re.search(r"\. [A-Z]", reason)
        assert set(report.NUMBER_RE.findall(reason)) <= set(
            report.NUMBER_RE.findall(r.message))
        assert not re.match(r"^[A-Za-z ]*t = ", reason), reason


def test_end_section_remarks_compare_with_the_run_without_interaction(repro):
    section = repro.report.read_text().split(f"## {report_markdown.END_SECTION}")[1] \
        .split("\n## ")[0]
    remarks = [ln for ln in section.splitlines() if ln.startswith("- elbow")]
    with_runs = [r for r in repro.end_runs.values() if r.interaction]
    assert len(remarks) == len(with_runs)
    for r in with_runs:
        o = next(x for x in repro.end_runs.values() if not x.interaction and x.elbow == r.elbow)
        t_w = r.stop_time if r.stop_time is not None else r.t[-1]
        t_o = o.stop_time if o.stop_time is not None else o.t[-1]
        line = next(ln for ln in remarks if ln.startswith(f"- {_label(r)}: {r.status} at"))
        nums = _floats(line.split(":", 1)[1])
        assert nums[0] == pytest.approx(t_w, rel=1e-5)
        assert nums[1] == pytest.approx(abs(t_o - t_w), rel=1e-3)
        assert ("before" if t_o > t_w else "after") in line
        assert ("never falls below its initial value 1" in line) == (r.servo.margin.min() >= 1)


def test_servo_margin_figure_draws_margins_threshold_and_stops(repro):
    runs = {f"elbow {r.elbow:+d}": r for r in repro.end_runs.values() if r.interaction}
    fig = report_figures.servo_margin_figure(runs)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    assert ax.get_xlabel() == pinmm.signals.SIGNALS["t"].label
    assert f"[{pinmm.signals.SIGNALS['servo_margin'].unit}]" in ax.get_ylabel()
    lines = ax.get_lines()
    for label, r in runs.items():
        curve = next(ln for ln in lines if ln.get_label() == f"{label} ({r.status})")
        np.testing.assert_array_equal(curve.get_xdata(), r.t)
        np.testing.assert_array_equal(curve.get_ydata(), r.servo.margin)
        mark = next(ln for ln in lines if ln.get_label().startswith(f"{label}: {r.status}"))
        if r.status == "impasse":  # a located stop: where the margin reaches the threshold
            assert mark.get_marker() == "X"
            assert (mark.get_xdata()[0], mark.get_ydata()[0]) == (r.stop_time, r.impasse_tol)
        else:  # any other stop: the last sample
            assert mark.get_marker() == "o"
            assert (mark.get_xdata()[0], mark.get_ydata()[0]) == (r.t[-1], r.servo.margin[-1])
    threshold = [ln for ln in lines if ln.get_label().startswith("impasse threshold")]
    tols = {r.impasse_tol for r in runs.values()}
    assert sorted(ln.get_ydata()[0] for ln in threshold) == sorted(tols)
    assert any(ln.get_label().startswith("end of the paper's") and
               ln.get_xdata()[0] == report.T_END for ln in lines)
    without = {k: r for k, r in repro.end_runs.items() if not r.interaction}
    with pytest.raises(InputError, match="servo margin"):
        report_figures.servo_margin_figure(without)
    # written by reproduce as a PNG, from the same runs
    path = repro.out_dir / report_files.SERVO_MARGIN_FIGURE
    assert repro.files[report_files.SERVO_MARGIN_FIGURE] == path
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_short_reason_keeps_one_sentence_of_the_message():
    msg = ("impasse at t = 1.5 s: the margin fell to 0.01 (threshold 0.01) with theta2 = 0.2 "
           "rad. The effective inertia vanishes there")
    assert report_text.short_reason(msg) == ("The margin fell to 0.01 (threshold 0.01) with "
                                             "theta2 = 0.2 rad.")
    msg = "stopped near t = 2 s: target at distance 1.5 m, outside the reach [0, 1.4] m (|a|)"
    assert report_text.short_reason(msg) == ("Target at distance 1.5 m, outside the reach "
                                             "[0, 1.4] m.")
    assert report_text.short_reason("reached t_end = 14 s") == "Reached t_end = 14 s."
    assert report_text.short_reason("") == ""


def test_reach_margin_positive_inside_zero_on_the_edge_negative_outside():
    model = pinmm.MobileManipulator(Params())
    p = model.params
    q = np.array([0.3, 0.01, 0.02, 0.4, 0.5])
    base = model.frame_positions(q)["joint1"]
    for dist in (0.3, p.l1 + p.l2, 1.6):
        target = base + dist * np.array([math.cos(0.7), math.sin(0.7)])
        d, m = report.reach_margin(model, q, target)
        assert d == pytest.approx(dist, rel=1e-12)
        assert m == pytest.approx(min(p.l1 + p.l2 - dist, dist - abs(p.l1 - p.l2)), abs=1e-12)


def test_report_units_and_labels_come_from_the_signal_registry(monkeypatch):
    """The report keeps no table of units: display factors and units of its quantities, the
    extremes' names and units are the registry's (only y's mm prefix is the report's)."""
    S = pinmm.signals.SIGNALS
    for k in report_definitions.NAMES:
        prefix, factor = report_definitions.PREFIXES.get(k, ("", 1.0))
        assert report_definitions.DISPLAY[k] == (S[k].display_scale * factor,
                                                 prefix + S[k].display_unit)
    assert report_definitions.DISPLAY["y"] == (1e3, "m" + S["y"].unit)
    for key, (kind, name) in report_numbers.EXTREMES.items():
        assert name in S and key == f"{kind}_{name}"
        assert report_markdown.extreme_header(key).endswith(f"{name} [{S[name].unit}]")
    # change a unit in the registry: the report's headers and symbols follow it
    monkeypatch.setitem(S, "tau1", dataclasses.replace(S["tau1"], unit="kN m"))
    assert report_markdown.extreme_header("max_abs_tau1") == "max abs tau1 [kN m]"
    assert report_markdown.extreme_symbol("max_abs_tau1") == ("|tau1|", "kN m")
    assert report_markdown.extreme_symbol("min_N1") == ("N1", S["N1"].unit)


# --------------------------------------------------------------------------- compare_numbers
def _compare(tmp_path, old, new, *extra):
    import subprocess
    from pathlib import Path
    tool = Path(__file__).resolve().parents[1] / "tools" / "compare_numbers.py"
    (tmp_path / "old.json").write_text(json.dumps(old))
    (tmp_path / "new.json").write_text(json.dumps(new))
    p = subprocess.run([sys.executable, str(tool), str(tmp_path / "old.json"),
                        str(tmp_path / "new.json"), *extra], capture_output=True, text=True)
    return p.returncode, p.stdout


def test_compare_numbers_flags_every_changed_or_missing_value(tmp_path):
    old = {"a": {"x": 1.0, "s": "finished", "l": [0.5, [2.0, "higher below"]], "n": None},
           "runs": {"r": {"wall_time": 0.1, "v": 3.0}}, "timings_s": {"total": 1.0}}
    same = json.loads(json.dumps(old))
    same["runs"]["r"]["wall_time"], same["timings_s"]["total"] = 9.0, 5.0  # measured: ignored
    same["a"]["x"] = 1.0 + 1e-13  # within rtol 1e-12
    same["extra"] = {"k": 1.0}  # added keys are allowed
    rc, out = _compare(tmp_path, old, same)
    assert rc == 0 and "added: extra.k" in out and "differs" not in out
    changed = json.loads(json.dumps(same))
    changed["a"]["l"][1][0] = 2.0 * (1 + 1e-11)
    changed["a"]["s"] = "stopped"
    del changed["runs"]["r"]["v"]
    rc, out = _compare(tmp_path, old, changed)
    assert rc == 1
    assert "differs: a.l[1][0]" in out and "differs: a.s: 'finished' -> 'stopped'" in out
    assert "missing: runs.r.v" in out
    rc, out = _compare(tmp_path, old, changed, "--rtol", "1e-10", "--ignore", "s", "runs.r.v")
    assert rc == 0, out
    noise = json.loads(json.dumps(old))
    noise["a"]["l"][0] = 0.5 + 3e-15
    assert _compare(tmp_path, old, noise, "--rtol", "0")[0] == 1
    assert _compare(tmp_path, old, noise, "--rtol", "0", "--atol", "1e-14")[0] == 0


# --------------------------------------------------------------------------- real roads
def _real_section(text: str) -> str:
    return text.split(f"## {report_markdown.REAL_SECTION}")[1].split("\n## ")[0]


def _tables(section: str) -> list:
    """Every markdown table of a section: [(header cells, [row cells, ...]), ...]."""
    tables, cur = [], None
    for line in section.splitlines():
        if not line.startswith("|"):
            cur = None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cur is None:
            cur = (cells, [])
            tables.append(cur)
        elif not line.startswith("|---"):
            cur[1].append(cells)
    return tables


def _at(speeds, v):
    i = np.flatnonzero(np.isclose(speeds, v, rtol=1e-12, atol=0.0))
    assert i.size == 1, (v, speeds)
    return int(i[0])


def _close(cell: str, value, what):
    if value is None or not np.isfinite(value):
        assert not _floats(cell), (what, cell)
        return
    (x,) = _floats(cell)
    assert x == pytest.approx(value, rel=1e-3, abs=1e-300), (what, cell, value)


def test_real_roads_are_the_studies_they_say(repro):
    """The four lift-off maps and the ISO 8608 responses of the report are what
    pinmm.studies.liftoff and pinmm.linear.random_response give for the same inputs."""
    from pinmm.linear import random_response
    from pinmm.road import ISO8608Road
    from pinmm.studies.liftoff import lift_off_map
    real = repro.real
    table = np.array(TABLE_SPEEDS)
    np.testing.assert_array_equal(real["table_speeds"], table)
    lo = real["lift_off"]
    assert set(lo) == {"linear_with", "linear_without", "time_with", "time_without"}
    t_speeds = np.union1d(ROAD_SPEEDS, TABLE_SPEEDS)
    task = example_task(1)
    for key, m in lo.items():
        assert m.method == key.split("_")[0] and m.interaction == key.endswith("_with")
        assert m.params == Params() and m.task == task
    for key in ("time_with", "time_without"):
        np.testing.assert_array_equal(lo[key].speeds, t_speeds)
        assert lo[key].rel_tol == report_definitions.LIFT_OFF_REL_TOL
    for key in ("linear_with", "linear_without"):
        m = lo[key]
        assert m.speeds.size >= report_definitions.LIFT_OFF_LINEAR_SPEEDS
        assert m.speeds.min() == pytest.approx(0.05) and m.speeds.max() == pytest.approx(1.5)
        assert all(_at(m.speeds, v) is not None for v in t_speeds)
        again = lift_off_map(m.speeds, task, Params(), interaction=m.interaction)
        np.testing.assert_allclose(m.U0, again.U0, rtol=1e-12)
    # one time-domain speed recomputed (the speeds are independent of each other)
    again = lift_off_map([1.5], task, Params(), interaction=False, method="time",
                         rel_tol=report_definitions.LIFT_OFF_REL_TOL, max_workers=1)
    i = _at(lo["time_without"].speeds, 1.5)
    assert lo["time_without"].U0[i] == pytest.approx(again.U0[0], rel=1e-12)
    assert lo["time_without"].status[i] == again.status[0] == "finished"
    iso = real["iso8608"]
    assert list(iso) == list(report_definitions.ISO_CLASSES + report_definitions.ISO_EXTRA_CLASSES)
    for c, rr in iso.items():
        assert rr.interaction and rr.road.road_class == c
        assert tuple(rr.band) == report_definitions.ISO_BAND
        assert rr.speeds.size >= report_definitions.ISO_SPEEDS
    rr = iso["C"]
    again = random_response(table, task, ISO8608Road("C", n_min=0.05, n_max=10.0), Params())
    for k in ("y", "psi", "tau1", "tau2"):
        np.testing.assert_allclose([rr.rms[k][_at(rr.speeds, v)] for v in table],
                                   again.rms[k], rtol=1e-9)


def test_lift_off_table_recomputed_from_the_maps(repro):
    lo = repro.real["lift_off"]
    section = _real_section(repro.report.read_text())
    (header, rows), *_ = _tables(section)
    assert header[0] == "v [m/s]" and all("[m]" in h for h in header[1:5])
    assert [float(r[0]) for r in rows] == TABLE_SPEEDS

    def u(key, v):
        m = lo[key]
        return m.U0[_at(m.speeds, v)]

    for r in rows:
        v = float(r[0])
        vals = [u("linear_with", v), u("linear_without", v), u("time_with", v),
                u("time_without", v)]
        ratios = [vals[0] / vals[1], vals[2] / vals[3], vals[2] / vals[0], vals[3] / vals[1]]
        for cell, x, what in zip(r[1:9], vals + ratios, header[1:9]):
            _close(cell, x, f"{what} at {v}")
        wheels = [lo[k].wheel[_at(lo[k].speeds, v)] for k in ("time_with", "time_without")]
        assert r[9] == "/".join(wheels)
    # the bisection's result brackets a zero of the smallest load: time and linear agree
    # as the numbers say, and numbers.json holds the same values
    nums = json.loads((repro.out_dir / "numbers.json").read_text())["real_roads"]
    assert nums == json.loads(json.dumps(repro.numbers["real_roads"]))
    for row, v in zip(nums["lift_off"]["table"], TABLE_SPEEDS):
        assert row["speed_m_s"] == v
        assert row["time_with_m"] == pytest.approx(u("time_with", v), rel=1e-15)
        assert row["with_over_without_time"] == pytest.approx(
            u("time_with", v) / u("time_without", v), rel=1e-12)


def test_speeds_where_the_arm_stops_first_are_said_and_have_no_amplitude(repro):
    """At 0.05 m/s the road that would lift a wheel moves the vehicle by metres: the runs
    stop (the arm leaves its workspace or is singular) and the map says so, with no U0."""
    lo = repro.real["lift_off"]
    section = _real_section(repro.report.read_text())
    nums = repro.numbers["real_roads"]["lift_off"]
    for key in ("time_with", "time_without"):
        m = lo[key]
        stopped = [float(v) for v, st in zip(m.speeds, m.status) if st != "finished"]
        assert 0.05 in stopped  # the linear estimate there is metres of road amplitude
        assert lo["linear_with" if m.interaction else "linear_without"].U0[0] > 1.0
        for v, u, st in zip(m.speeds, m.U0, m.status):
            assert np.isfinite(u) == (st == "finished"), (v, st)
        assert nums[key]["stopped_speeds_m_s"] == stopped
        assert [x is None for x in nums[key]["U0_m"]] == [st != "finished" for st in m.status]
        line = next(x for x in section.splitlines() if x.startswith(
            f"- {'With' if m.interaction else 'Without'} interaction, at "))
        assert "no wheel lifts before the run stops" in line
        kinds = {report_markdown.stop_kind(st) for st in m.status if st != "finished"}
        assert all(k in line for k in kinds)
        assert all(k in ("left workspace", "arm singular", "singular", "impasse")
                   for k in kinds), kinds


def _probability_cell(cell: str, p: float, what: str) -> None:
    """A lift-off probability of the report: below 1e-9 (exact zeros included) it reads
    "< 1e-9" (a Gaussian tail that far out has no meaningful digits), else its value."""
    if p < 1e-9:
        assert cell == "< 1e-9", (what, cell, p)
    else:
        assert float(cell) == pytest.approx(p, rel=5e-3), (what, cell, p)


def test_lift_off_probabilities_below_1e_9_are_not_printed_as_digits(repro):
    """No probability in the real-roads section carries digits below 1e-9 (the fixture's
    classes A-D have P of 1e-262 and exact zeros at the table speeds), and the section
    says how they are printed."""
    section = _real_section(repro.report.read_text())
    iso = repro.real["iso8608"]
    tiny = [c for c in iso if np.any(iso[c].lift_off_probability < 1e-9)]
    assert tiny  # the premise
    assert "< 1e-9" in section and 'printed as "< 1e-9"' in section
    for x in _floats(section):
        assert not (0.0 < abs(x) < 1e-9), x


def test_iso8608_table_recomputed_from_the_responses(repro):
    iso = repro.real["iso8608"]
    S = pinmm.signals.SIGNALS
    section = _real_section(repro.report.read_text())
    tables = _tables(section)
    header, rows = next(t for t in tables if t[0][:2] == ["class", "G_d(n0) [m^3]"])
    assert [r[0] for r in rows] == [c for c in report_definitions.ISO_CLASSES
                                    for _ in TABLE_SPEEDS]
    scale = {k: report_definitions.display(k, 1.0)[0] for k in ("y", "psi", "tau1", "tau2")}
    assert scale["psi"] == S["psi"].display_scale and scale["tau1"] == S["tau1"].display_scale
    assert header[4:8] == [f"RMS {k} [{report_definitions.display(k, 1.0)[1]}]"
                           for k in ("y", "psi", "tau1", "tau2")]
    for r in rows:
        rr, v = iso[r[0]], float(r[3])
        i = _at(rr.speeds, v)
        _close(r[1], rr.road.Gd_n0, "Gd_n0")
        _close(r[2], rr.road.rms * scale["y"], "road rms")
        for cell, k in zip(r[4:8], ("y", "psi", "tau1", "tau2")):
            _close(cell, rr.rms[k][i] * scale[k], f"{k} class {r[0]} at {v}")
        _probability_cell(r[8], rr.lift_off_probability[i], f"P class {r[0]} at {v}")
    # the rougher classes' probabilities and the first class where lift-off is likely
    header, rows = next(t for t in tables if t[0][:2] == ["class", "road RMS [mm]"])
    assert [r[0] for r in rows] == list(report_definitions.ISO_EXTRA_CLASSES)
    nums = repro.numbers["real_roads"]["iso8608"]
    order = report_definitions.ISO_CLASSES + report_definitions.ISO_EXTRA_CLASSES
    for k, v in enumerate(TABLE_SPEEDS):
        ps = {c: iso[c].lift_off_probability[_at(iso[c].speeds, v)] for c in order}
        first = next((c for c in order if ps[c] >= report_definitions.LIKELY_P), None)
        assert nums["likely_from_class"][k] == first
        for r in rows:
            _probability_cell(r[1 + 1 + k], ps[r[0]], f"P class {r[0]} at {v}")
    # the long-wave share of the variance, from the closed form of G_d ~ n^-2
    n0, n1 = report_definitions.ISO_BAND
    a = Params().a
    share = (1 / n0 - a) / (1 / n0 - 1 / n1)
    for c in order:
        assert nums["classes"][c]["long_wave_fraction"] == pytest.approx(share, rel=1e-8)


def test_real_roads_conclusions_follow_from_the_numbers(repro):
    lo = repro.real["lift_off"]
    iso = repro.real["iso8608"]
    section = _real_section(repro.report.read_text())
    bullet = next(x for x in section.splitlines()
                  if x.startswith("- **The arm's interaction and lift-off.**"))
    nums = _floats(bullet)
    expected = []
    for v in TABLE_SPEEDS:
        tw, to = lo["time_with"], lo["time_without"]
        expected += [tw.U0[_at(tw.speeds, v)] / to.U0[_at(to.speeds, v)], v]
    for p, e in zip(nums, expected):
        assert p == pytest.approx(e, rel=1e-3)
    # the crossover of the linear curves: where with - without changes sign
    lw, lwo = lo["linear_with"], lo["linear_without"]
    d = lw.U0 - lwo.U0
    k = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    assert k.size, "the curves cross in 0.05-1.5 m/s"
    cross = nums[len(expected)]  # root-found: the linear maps change order right there
    assert lw.speeds[k[0]] < cross < lw.speeds[k[0] + 1]
    u = {i: [pinmm.studies.liftoff.lift_off_map([v], interaction=i).U0[0]
             for v in (cross * (1 - 1e-3), cross * (1 + 1e-3))] for i in (True, False)}
    assert (u[True][0] - u[False][0]) * (u[True][1] - u[False][1]) < 0
    assert "root-found on the linear map" in bullet
    below = "smaller" if d[k[0]] < 0 else "larger"
    assert f"the arm makes the amplitude that lifts a wheel {below}" in bullet
    bullet = next(x for x in section.splitlines() if x.startswith("- **ISO 8608.**"))
    worst = max(report_definitions.ISO_CLASSES,
                key=lambda c: iso[c].lift_off_probability.max())
    pmax = iso[worst].lift_off_probability.max()
    stays = bullet.split("is at most ", 1)[1].split(" (class")[0]
    if pmax < 1e-9:
        assert stays == "< 1e-9"
    else:
        assert float(stays) == pytest.approx(pmax, rel=1e-3)
    assert f"(class {worst}" in bullet
    assert ("not likely" in bullet) == (pmax < report_definitions.LIKELY_P)
    assert "Where the linear picture stops holding" in section


def test_real_roads_figures_draw_the_maps_and_responses(repro):
    lo, iso = repro.real["lift_off"], repro.real["iso8608"]
    fig = report_figures.lift_off_figure(lo)
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and "[m]" in ax.get_ylabel() and "[m/s]" in ax.get_xlabel()
    curves = {ln.get_label(): ln for ln in ax.get_lines()}
    for key, m in lo.items():
        inter = "with" if m.interaction else "without"
        label = next(k for k in curves if k.startswith("linear" if m.method == "linear"
                                                       else "time") and f", {inter} " in k)
        ok = np.isfinite(m.U0)
        np.testing.assert_array_equal(curves[label].get_xdata(), m.speeds[ok])
        np.testing.assert_array_equal(curves[label].get_ydata(), m.U0[ok])
    crosses = curves["linear estimate not reached (the run stops first)"]
    assert 0.05 in crosses.get_xdata()
    hatched = [p for p in ax.patches if p.get_hatch()]
    assert hatched, "the speeds where the arm stops first are hatched"
    fig = report_figures.iso8608_figure(iso)
    axes = fig.axes
    S = pinmm.signals.SIGNALS
    for ax, k in zip(axes, ("y", "psi", "tau1", "tau2")):
        assert ax.get_ylabel() == f"RMS {S[k].symbol} [{S[k].display_unit}]"
        lines = [ln for ln in ax.get_lines()]
        assert len(lines) == len(report_definitions.ISO_CLASSES)
        for ln, c in zip(lines, report_definitions.ISO_CLASSES):
            np.testing.assert_allclose(ln.get_ydata(), iso[c].rms[k] * S[k].display_scale)
    axp = axes[4]
    assert axp.get_yscale() == "log"
    drawn = [c for c in report_definitions.ISO_CLASSES
             if np.any(iso[c].lift_off_probability >= 1e-9)]
    lines = [ln for ln in axp.get_lines() if ln.get_label().startswith("class ")]
    assert [ln.get_label() for ln in lines] == [f"class {c}" for c in drawn]
    for ln, c in zip(lines, drawn):
        p_ = iso[c].lift_off_probability
        np.testing.assert_allclose(ln.get_ydata(), np.where(p_ >= 1e-9, p_, np.nan))
    legend = axes[5].get_legend()
    assert "band 0.05-10 cycles/m" in legend.get_title().get_text()
    with pytest.raises(InputError, match="none of"):
        report_figures.iso8608_figure({"F": iso["F"]})
    with pytest.raises(InputError, match="none of"):
        report_figures.lift_off_figure({})
    doc = json.loads((repro.out_dir / report_files.REAL_ROADS_JSON).read_text())
    assert doc["lift_off"]["time_with"]["U0_m"] == [
        None if not np.isfinite(u) else u for u in lo["time_with"].U0.tolist()]
    np.testing.assert_allclose(doc["iso8608"]["E"]["rms"]["tau2"], iso["E"].rms["tau2"])


def test_speed_runs_are_the_runs_of_true_entries():
    from pinmm.studies.sweep import speed_runs
    assert speed_runs([]) == []
    assert speed_runs([False, False]) == []
    assert speed_runs([True]) == [(0, 0)]
    assert speed_runs(np.array([True, True, False, True, False, True, True])) == \
        [(0, 1), (3, 3), (5, 6)]


def test_stopped_spans_cover_runs_of_stopped_speeds():
    v = [0.1, 0.2, 0.4, 0.6, 0.8]
    assert report_figures.stopped_spans(v, [True, True, False, True, False]) == [
        (0.1, pytest.approx(0.3)), (pytest.approx(0.5), pytest.approx(0.7))]
    assert report_figures.stopped_spans(v, [False] * 5) == []
    assert report_figures.stopped_spans(v, [False, False, False, False, True]) == [
        (pytest.approx(0.7), 0.8)]


def test_stop_kind_is_the_simulation_status_inside_the_reason():
    st = ("no lift-off amplitude: at U0 = 2.848 m the run stopped before a wheel left the "
          "ground (left workspace: stopped near t = 0.08 s: target out of reach)")
    assert report_markdown.stop_kind(st) == "left workspace"
    assert report_markdown.stop_kind("something else") == "something else"


def test_real_road_failures_give_notes_and_an_unavailable_section(monkeypatch):
    def broken(*args, **kwargs):
        raise pinmm.errors.SimulationError("broken on purpose")

    monkeypatch.setattr(report_runs, "lift_off_map", broken)
    monkeypatch.setattr(report_runs, "random_response", broken)
    real, notes = report_runs.real_road_runs(Params(), None, [0.5], [1.0])
    assert real["lift_off"] == {} and real["iso8608"] == {}
    n_parts = 4 + len(report_definitions.ISO_CLASSES + report_definitions.ISO_EXTRA_CLASSES)
    assert len(notes) == n_parts and all("broken on purpose" in x for x in notes)
    numbers = {"real_roads": report_numbers.real_road_numbers(real)}
    text = "\n".join(report_markdown.real_roads_section(numbers, Params()))
    assert "lift-off maps are unavailable" in text and "responses are unavailable" in text
    # without their data the two figures have no render jobs (the rest are unaffected)
    assert _real_jobs(real) == []


def _real_jobs(real):
    """The render jobs of the real-road figures for ``real`` (the other jobs only carry
    their runs and sweeps, so placeholders do)."""
    from pathlib import Path
    names = {report_files.LIFT_OFF_FIGURE, report_files.ISO8608_FIGURE}
    results = {k: object() for k in ("ex1_with", "ex1_without", "ex2_with", "ex2_without")}
    jobs = report_files.render_jobs(Path("."), results, {"time_with": None,
                                                        "time_without": None}, (), False,
                                    None, real)
    return [j for j in jobs if j[3].name in names]


def test_real_road_figures_have_render_jobs_with_their_data(repro):
    jobs = _real_jobs(repro.real)
    assert [j[0] for j in jobs] == ["lift_off_figure", "iso8608_figure"]
    assert jobs[0][1][0] is repro.real["lift_off"]
    assert list(jobs[1][1][0]) == list(report_definitions.ISO_CLASSES
                                       + report_definitions.ISO_EXTRA_CLASSES)
    assert jobs[1][2] == {"extra": report_definitions.ISO_EXTRA_CLASSES}


def _luminance(rgba) -> float:
    """Relative luminance (ITU-R BT.709 weights on linearised sRGB) of a colour."""
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgba[:3]]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def test_iso8608_figure_colours_classes_in_order_and_draws_no_floor(repro):
    """Classes A-E (and the rougher F-H of the probability panel) darken in class order;
    the probability axis starts at 1e-9, nothing is drawn below it (A-D stood on a 1e-30
    floor) and the figure names the classes that never reach it."""
    import matplotlib.colors as mcolors
    iso = repro.real["iso8608"]
    extra = report_definitions.ISO_EXTRA_CLASSES
    fig = _drawn(report_figures.iso8608_figure(iso, extra=extra))
    axes = fig.axes
    colours = [mcolors.to_rgba(ln.get_color()) for ln in axes[0].get_lines()]
    lum = [_luminance(c) for c in colours]
    assert all(a > b for a, b in zip(lum, lum[1:])), lum
    axp = axes[4]
    lines = {ln.get_label(): ln for ln in axp.get_lines() if ln.get_label().startswith("class")}
    order = report_definitions.ISO_CLASSES + extra
    seen = [c for c in order if f"class {c}" in lines]
    lum_p = [_luminance(mcolors.to_rgba(lines[f"class {c}"].get_color())) for c in seen]
    assert all(a > b for a, b in zip(lum_p, lum_p[1:])), lum_p
    assert axp.get_ylim()[0] >= 1e-9
    for ln in lines.values():
        y = np.asarray(ln.get_ydata(), dtype=float)
        assert np.all(y[np.isfinite(y)] >= 1e-9)
    never = [c for c in order if np.all(iso[c].lift_off_probability < 1e-9)]
    assert never  # the premise: the smooth classes
    text = " ".join(t.get_text() for ax in axes for t in ax.texts)
    assert "P < 1e-9 (negligible) at every speed, not drawn" in text
    assert all(f"class {c}" not in lines for c in never)


def test_reproduce_rejects_bad_road_speeds(tmp_path):
    with pytest.raises(InputError, match="lift_off_speeds"):
        report.reproduce(tmp_path, speeds=SPEEDS, progress=False, lift_off_speeds=[-0.1])
    with pytest.raises(InputError, match="table_speeds"):
        report.reproduce(tmp_path, speeds=SPEEDS, progress=False, table_speeds=[])


# --------------------------------------------------------------------------- controller comparison
def _ee(r):
    """The end effector (N, 2) [m] in {S} of every sample of ``r``, from MODEL.md: {0} at the
    body point (c, e) of {B}, theta1 from the vehicle's x-axis, theta2 relative to link 1."""
    p = r.params
    x, y, psi, th1, th2 = (r.q[:, i] for i in range(5))
    bx = x + p.c * np.cos(psi) - p.e * np.sin(psi)
    by = y + p.c * np.sin(psi) + p.e * np.cos(psi)
    a1, a2 = psi + th1, psi + th1 + th2
    return np.column_stack([bx + p.l1 * np.cos(a1) + p.l2 * np.cos(a2),
                            by + p.l1 * np.sin(a1) + p.l2 * np.sin(a2)])


def _control_rows(text: str) -> list[list[str]]:
    section = text.split(f"## {report_markdown.CONTROL_SECTION}")[1].split("\n## ")[0]
    table = section.split("| example |")[1].split("\n\n")[0]
    return [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in table.splitlines()[2:] if line.startswith("| ")]


def _control_section(repro) -> str:
    return repro.report.read_text().split(f"## {report_markdown.CONTROL_SECTION}")[1] \
        .split("\n## ")[0]


def test_closed_form_end_effector_is_the_servo_runs(repro):
    """The test's own end effector (MODEL.md geometry) lies on the servo runs' targets: the
    check the recomputations below stand on."""
    for k in ("ex1_with", "ex2_without"):
        r = repro.results[k]
        assert np.max(np.linalg.norm(_ee(r) - r.desired, axis=1)) < 1e-8, k


def test_control_runs_are_each_example_controller_interaction_and_limits(repro):
    """24 runs: Examples 1 and 2, three controllers, with and without interaction, without
    limits and with 110 % of the demand, the servo run's peak |tau_i| over t = 1-10 s (same
    example and interaction), each as pinmm.simulate gives it for the same inputs."""
    names = report_definitions.CONTROLLER_NAMES
    assert len(repro.control) == 2 * 3 * 2 * 2
    for cr in repro.control.values():
        r = cr.result
        assert r.t[-1] == pytest.approx(CONTROL_T_END)
        servo = repro.results[f"ex{cr.example}_{'with' if cr.interaction else 'without'}"]
        peaks = _demand(servo)
        if cr.limited:
            np.testing.assert_allclose(cr.torque_limits, [1.1 * p for p in peaks],
                                       rtol=1e-15)
            np.testing.assert_allclose(r.controller.torque_limits, cr.torque_limits, rtol=1e-15)
            assert np.all(np.abs(r.tau1) <= cr.torque_limits[0] * (1 + 1e-12))
        else:
            assert cr.torque_limits is None and not r.controller.limited
        d = r.controller.spec
        assert d["kind"] == ("pd_gravity" if cr.controller == "pd_gravity"
                             else "computed_torque"), cr.key
        if cr.controller != "pd_gravity":
            assert d["base"] == {"ct_coupled": "coupled", "ct_kinematic": "kinematic"}[
                cr.controller]
        assert cr.controller in names and r.interaction == cr.interaction
    for key in ("ex1_with_pd_gravity_limited", "ex2_without_ct_kinematic"):
        cr = repro.control[key]
        again = simulate(example_task(cr.example), t_end=CONTROL_T_END,
                         interaction=cr.interaction,
                         controller=pinmm.control.controller_from_dict(
                             cr.result.controller.spec),
                         torque_limits=cr.torque_limits, progress=False,
                         integrator=report_runs.CONTROL_INTEGRATOR)
        assert cr.result.integrator == report_runs.CONTROL_INTEGRATOR == "LSODA"
        np.testing.assert_array_equal(cr.result.q, again.q)
        np.testing.assert_array_equal(cr.result.tau1, again.tau1)


def _demand(servo):
    """The servo run's peak |tau1|, |tau2| [N m] after the start-up transient, t >= 1 s."""
    late = servo.t >= 1.0 - 1e-9
    return [np.max(np.abs(servo.tau1[late])), np.max(np.abs(servo.tau2[late]))]


def test_limits_come_from_the_demand_not_the_start_up_sample(repro):
    """Example 1's whole-run peak |tau1| is its t = 0 start-up sample (the premise), 15 %
    above what the arm needs later; the limits are set on the later demand, and the report
    says which window and names the start-up peaks."""
    s = repro.results["ex1_with"]
    assert np.argmax(np.abs(s.tau1)) == 0 and np.max(np.abs(s.tau1)) > 1.1 * _demand(s)[0]
    cc = repro.numbers["controller_comparison"]
    assert cc["demand_window_s"] == [1.0, 10.0] and cc["limit_fraction"] == 1.1
    for tag, p in cc["servo_peaks"].items():
        np.testing.assert_allclose(p["demand_Nm"], _demand(repro.results[tag]), rtol=1e-15)
        np.testing.assert_allclose(p["limits_Nm"], [1.1 * x for x in p["demand_Nm"]],
                                   rtol=1e-15)
    text = _control_section(repro)
    assert "110 % of the *demand*: the servo run's peak |tau_i| over t = 1 to 10 s" in text
    assert "ex1_with tau1 10.7 N m at t = 0 s" in text


def test_limit_sweep_runs_numbers_report_and_figure(repro):
    """The limit sweep: Examples 1 and 2 with interaction, each controller at 80-120 % of the
    demand (the table's 110 % runs reused), each run as pinmm.simulate gives it; its curves
    recomputed from the runs' errors (RMS over the window, 'tracks' = max error <= 10 mm)
    and where tracking is lost; the report's table and the figure show those numbers."""
    ls = repro.numbers["controller_comparison"]["limit_sweep"]
    fractions = [0.8, 0.9, 1.0, 1.05, 1.1, 1.2]
    assert ls["fractions"] == fractions
    assert len(repro.limit_sweep) == 2 * 3 * (len(fractions) - 1)
    every = {**repro.control, **repro.limit_sweep}
    for ex in (1, 2):
        servo = repro.results[f"ex{ex}_with"]
        for ck in report_definitions.CONTROLLER_NAMES:
            c = ls["curves"][f"ex{ex}"][ck]
            assert c["fractions"] == fractions
            rms, track = [], []
            for f, key in zip(fractions, c["keys"]):
                cr = every[key]
                assert cr.interaction and cr.controller == ck and cr.example == ex
                np.testing.assert_allclose(cr.torque_limits, [f * d for d in _demand(servo)],
                                           rtol=1e-15)
                e = np.linalg.norm(_ee(cr.result) - cr.result.desired, axis=1)
                sel = cr.result.t >= cr.result.t[-1] - min(4.0, cr.result.t[-1]) - 1e-12
                rms.append(np.sqrt(np.mean(e[sel] ** 2)))
                track.append(bool(np.max(e[sel]) <= 0.01))
            np.testing.assert_allclose(c["rms_m"], rms, rtol=1e-9, atol=1e-15)
            assert c["tracks"] == track
            lost = [f for f, t in zip(fractions, track) if not t]
            assert c["lost_at"] == (max(lost) if lost else None)
            kept = [f for f, t in zip(fractions, track) if t and (not lost or f > max(lost))]
            assert c["tracks_from"] == (min(kept) if kept else None)
    cr = repro.limit_sweep["ex1_with_pd_gravity_limit0.9"]
    again = simulate(example_task(1), t_end=CONTROL_T_END, controller=pinmm.control
                     .controller_from_dict(cr.result.controller.spec),
                     torque_limits=cr.torque_limits, progress=False,
                     integrator=report_runs.CONTROL_INTEGRATOR)
    np.testing.assert_array_equal(cr.result.q, again.q)
    # the report's table
    text = _control_section(repro)
    table = text.split("**Limit sweep**")[1].split("\n\n")[1]
    rows = [[x.strip() for x in ln.strip().strip("|").split("|")] for ln in table.splitlines()
            if ln.startswith("| Example")]
    assert len(rows) == 6
    for row in rows:
        ex = int(row[0].split()[-1])
        ck = next(k for k, n in report_definitions.CONTROLLER_NAMES.items() if n == row[1])
        c = ls["curves"][f"ex{ex}"][ck]
        for cell, r, t in zip(row[2:], c["rms_m"], c["tracks"]):
            assert float(cell.split()[0]) == pytest.approx(r, rel=1e-2)
            assert cell.endswith("(lost)") == (not t)
    assert "**Where tracking is lost as the limit falls.**" in text
    # the figure
    fig = report_figures.control_limits_figure(ls["curves"], 1.1, 0.01)
    for ax, ex in zip([a for a in fig.axes if a.lines], ("ex1", "ex2")):
        for ck, c in ls["curves"][ex].items():
            name = report_definitions.CONTROLLER_NAMES[ck]
            ok = next(ln for ln in ax.lines if ln.get_label() == f"{name}: tracks")
            lost = next(ln for ln in ax.lines if ln.get_label() == f"{name}: line lost")
            want = np.array(c["rms_m"])
            np.testing.assert_allclose(ok.get_ydata(), want[np.array(c["tracks"])])
            np.testing.assert_allclose(lost.get_ydata(), want[~np.array(c["tracks"])])
        assert ax.get_yscale() == "log"
    assert report_files.CONTROL_LIMITS_FIGURE in repro.files


def test_control_gains_have_the_same_bandwidth_and_the_modes_say_so(repro):
    """kp = w_n^2, kd = 2 w_n (computed torque) and w_n^2 M_ii, 2 w_n M_ii (PD + gravity, M_ii
    of the mass matrix at the servo run's initial q), w_n = 2 pi 3 Hz; coupled computed
    torque's closed loop has two arm modes at exactly f_n with damping 1, and the modes in
    numbers.json and the report are those pinmm.modes gives."""
    w = 2 * math.pi * report_definitions.CONTROL_BANDWIDTH_HZ
    cc = repro.numbers["controller_comparison"]
    mm = pinmm.MobileManipulator()
    for cr in repro.control.values():
        d = cr.result.controller.spec
        m_ii = np.diag(mm.mass_matrix(repro.results[f"ex{cr.example}_with"].q[0]))[3:]
        scale = m_ii if cr.controller == "pd_gravity" else np.ones(2)
        np.testing.assert_allclose(d["kp"], w * w * scale, rtol=1e-12)
        np.testing.assert_allclose(d["kd"], 2 * w * scale, rtol=1e-12)
        np.testing.assert_allclose(cc["gains"][f"ex{cr.example}"]["M_ii_kg_m2"], m_ii,
                                   rtol=1e-12)
    ct = pinmm.control.ComputedTorque(w * w, 2 * w, base="coupled")
    md = pinmm.modes(example_task(1), controller=ct)
    arm = np.argsort(md.natural_frequencies)[-2:]
    np.testing.assert_allclose(md.natural_frequencies[arm], 3.0, rtol=1e-6)
    np.testing.assert_allclose(md.damping_ratios[arm], 1.0, atol=1e-4)
    modes = cc["closed_loop_modes_ex1"]
    np.testing.assert_allclose(modes["ct_coupled"]["natural_frequencies_hz"],
                               md.natural_frequencies, rtol=1e-12)
    section = _control_section(repro)
    for ck, m in modes.items():
        line = next(ln for ln in section.splitlines()
                    if ln.startswith(f"| {report_definitions.CONTROLLER_NAMES[ck]} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        _assert_numbers(_floats(cells[1]), m["natural_frequencies_hz"], ck)
        _assert_numbers(_floats(cells[2]), m["damping_ratios"], ck)
        assert cells[3] == ", ".join(m["dominant"])
        _assert_numbers(_floats(cells[4]), sorted(m["natural_frequencies_hz"])[-2:], ck)


def test_control_table_recomputed_from_the_runs(repro):
    """Every row of the report's table and numbers.json: RMS and max error over the last
    min(4 s, run) and RMS along / across the line from the run's q (MODEL.md geometry), peak
    torques, saturated fraction, the time the line is lost and the status."""
    nums = json.loads((repro.out_dir / "numbers.json").read_text())["controller_comparison"]
    rows = _control_rows(repro.report.read_text())
    assert len(rows) == len(repro.control)
    names = report_definitions.CONTROLLER_NAMES
    for cr in repro.control.values():
        r = cr.result
        diff = _ee(r) - r.desired
        e = np.linalg.norm(diff, axis=1)
        phi = math.atan(example_task(cr.example).alpha)
        along = diff @ [math.cos(phi), math.sin(phi)]
        across = diff @ [-math.sin(phi), math.cos(phi)]
        sel = r.t >= r.t[-1] - min(4.0, r.t[-1]) - 1e-12
        sat = r.controller.saturated
        lost = np.flatnonzero(e > 0.01)
        want = {"rms_m": np.sqrt(np.mean(e[sel] ** 2)), "max_m": np.max(e[sel]),
                "rms_along_m": np.sqrt(np.mean(along[sel] ** 2)),
                "rms_across_m": np.sqrt(np.mean(across[sel] ** 2)),
                "max_abs_tau1_Nm": np.max(np.abs(r.tau1)),
                "max_abs_tau2_Nm": np.max(np.abs(r.tau2)),
                "saturated_fraction": np.mean(sat.any(axis=1))}
        rn = nums["runs"][cr.key]
        for k, v in want.items():
            assert rn[k] == pytest.approx(v, rel=1e-9, abs=1e-13), (cr.key, k)
        assert rn["t_lost_s"] == (None if not lost.size else pytest.approx(r.t[lost[0]]))
        assert rn["status"] == r.status
        inter = "with" if cr.interaction else "without"
        row = next(rw for rw in rows if rw[:3] == [f"Example {cr.example}", inter,
                                                   names[cr.controller]]
                   and (rw[3] == "none") == (not cr.limited))
        if cr.limited:
            _assert_numbers(_floats(row[3]), cr.torque_limits, cr.key)
        _assert_numbers([float(x) for x in row[4:11]], list(want.values()), cr.key)
        assert row[11] == ("never" if not lost.size else row[11])
        if lost.size:
            assert float(row[11]) == pytest.approx(r.t[lost[0]], rel=1e-3)
        assert row[12] == r.status


def test_coupled_computed_torque_reproduces_the_servo_run(repro):
    """Without limits coupled computed torque stays on the line (error < 1e-8 m) and on the
    servo run's coordinates; numbers.json and the report say the same."""
    cc = repro.numbers["controller_comparison"]
    text = _control_section(repro)
    worst = 0.0
    for ex in (1, 2):
        for inter in ("with", "without"):
            cr = repro.control[f"ex{ex}_{inter}_ct_coupled"]
            servo = repro.results[f"ex{ex}_{inter}"]
            n = cr.result.t.size
            e = np.linalg.norm(_ee(cr.result) - cr.result.desired, axis=1)
            dq = np.max(np.abs(cr.result.q - servo.q[:n]), axis=0)
            assert np.max(e) < 1e-8 and np.all(dq < 1e-8), (ex, inter, np.max(e), dq)
            ch = cc["servo_check"][f"ex{ex}_{inter}"]
            assert ch["max_error_m"] == pytest.approx(np.max(e), rel=1e-6, abs=1e-15)
            np.testing.assert_allclose(list(ch["max_dq"].values()), dq[1:], rtol=1e-9,
                                       atol=1e-15)
            worst = max(worst, np.max(e))
    sentence = text.split("**Coupled computed torque reproduces the servo run**")[1]
    assert _floats(sentence.split(" and its coordinates")[0])[-1] == pytest.approx(
        worst, rel=1e-2)


def test_control_conclusions_follow_from_the_numbers(repro):
    """The errors the conclusions quote are those of the table's runs (mm), their ratios
    are recomputed, and the verdict on the limits matches whether every limited run loses
    the line."""
    cc = repro.numbers["controller_comparison"]
    text = _control_section(repro)
    for inter in ("With", "Without"):
        para = text.split(f"**{inter} interaction, at the same bandwidth.**")[1] \
            .split("\n")[0]
        for ex in (1, 2):
            part = para.split(f"Example {ex}: ")[1].split("; Example")[0]
            rn = {ck: cc["runs"][f"ex{ex}_{inter.lower()}_{ck}"]
                  for ck in report_definitions.CONTROLLER_NAMES}
            fmt = report_text.fmt
            c, k, p = (rn[ck]["rms_m"] for ck in ("ct_coupled", "ct_kinematic", "pd_gravity"))
            assert (f"RMS error {fmt(c, 3)} m" in part) == (c < report_markdown.EXACT_ERROR)
            assert f"the kinematic base leaves {fmt(1e3 * k, 3)} mm" in part
            assert f"PD + gravity {fmt(1e3 * p, 3)} mm ({fmt(p / k, 3)} times" in part
    limited = [cr for cr in repro.control.values() if cr.limited]
    all_lost = all(np.max(np.linalg.norm(_ee(cr.result) - cr.result.desired, axis=1)) > 0.01
                   for cr in limited)
    assert ("Every controller loses the line" in text) == all_lost


def test_stored_error_remark_names_the_runs_that_differ(repro):
    """The report remarks on the runs whose own ee_error differs from the error recomputed
    from q (and on no others)."""
    differ = [cr.key for cr in repro.control.values()
              if np.max(np.abs(cr.result.ee_error - np.linalg.norm(
                  _ee(cr.result) - cr.result.desired, axis=1))) > 1e-9]
    text = _control_section(repro)
    if differ:
        assert f"differs from the error recomputed from q in {len(differ)} runs" in text
    else:
        assert "differs from the error recomputed" not in text


def test_control_figure_draws_every_controller_with_and_without_limits(repro):
    """Two panels (Examples 1 and 2, with interaction), each with the three controllers
    solid (no limits) and dashed (limits), the errors drawn above the floor."""
    panels = report_files.control_panels(repro.control)
    assert list(panels) == ["Example 1", "Example 2"]
    fig = report_figures.control_error_figure(panels)
    axes = [ax for ax in fig.axes if ax.lines]
    assert len(axes) == 2
    for ax, (name, rows) in zip(axes, panels.items()):
        assert ax.get_yscale() == "log" and ax.get_title() == name
        assert len(ax.lines) == 6
        for line, (ck, limited, t, err) in zip(ax.lines, rows):
            assert line.get_linestyle() == ("--" if limited else "-")
            np.testing.assert_array_equal(line.get_ydata(),
                                          np.maximum(err, report_figures.ERROR_FLOOR))
            assert line.get_label().startswith(report_definitions.CONTROLLER_NAMES[ck])
    with pytest.raises(InputError, match="empty"):
        report_figures.control_error_figure({})
    with pytest.raises(InputError, match="unknown controller"):
        report_figures.control_error_figure({"x": [("lqr", False, [0.0], [1.0])]})


def test_overlapping_control_curves_say_so_and_stay_visible(repro):
    """Curves of one panel that coincide (within 5 % on 95 % of the samples, checked here
    independently) are not drawn alike: the later one's legend names the earlier and the two
    differ in marker or line width. (The limited runs of 80 % overlapped completely.)"""
    fig = report_figures.control_error_figure(report_files.control_panels(repro.control))
    found = 0
    for ax in (a for a in fig.axes if a.lines):
        lines = ax.lines
        for j, b in enumerate(lines):
            for a in lines[:j]:
                ya, yb = np.asarray(a.get_ydata()), np.asarray(b.get_ydata())
                if np.mean(np.abs(ya - yb) <= 0.05 * np.maximum(ya, yb)) < 0.95:
                    continue
                found += 1
                assert "overlaps" in b.get_label() or "overlaps" in a.get_label()
                assert (a.get_marker(), a.get_linewidth()) != (b.get_marker(),
                                                               b.get_linewidth())
    t = np.linspace(0.0, 1.0, 50)
    same = [("pd_gravity", False, t, 1e-3 + t), ("pd_gravity", True, t, 1e-3 + t),
            ("ct_coupled", False, t, 1e-11 + 0 * t)]
    (ax,) = [a for a in report_figures.control_error_figure({"x": same}).axes if a.lines]
    assert ax.lines[1].get_label() == "PD + gravity, torque limits (overlaps PD + gravity)"
    assert ax.lines[1].get_marker() not in (None, "None", "")
    assert "overlaps" not in ax.lines[2].get_label()
    assert found >= 1  # the fixture's runs do overlap somewhere


def _differing_fields(a, b, prefix: str = "") -> list:
    """Names of the fields of two SimulationResults that are not equal (arrays bit for bit,
    NaN equal to NaN; the sub-records field by field, as "record.field")."""
    out = []
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if dataclasses.is_dataclass(x) and type(x) is type(y) and not isinstance(x, Params):
            out += _differing_fields(x, y, f"{prefix}{f.name}.")
            continue
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            same = (isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
                    and x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"))
        else:
            same = x == y
        if not same:
            out.append(prefix + f.name)
    return out


def test_peak_recorder_passes_every_call_on_and_keeps_the_largest_torques():
    """PeakRecorder returns the controller's value unchanged, keeps max |tau_i| over the calls
    (inf after a value that is not two finite numbers), and describes itself as the
    controller; a run under it is the run under the controller itself."""
    from pinmm.apps.report.controllers import PeakRecorder
    values = iter([(3.0, -5.0), np.array([-4.0, 2.0]), (1.0, math.nan), (9.0, 1.0)])
    rec = PeakRecorder(lambda t, state: next(values))
    seen = [rec(0.0, None) for _ in range(2)]
    assert seen[0] == (3.0, -5.0) and seen[1].tolist() == [-4.0, 2.0]
    assert rec.peak == [4.0, 5.0]
    rec(0.0, None)
    assert rec.peak == [4.0, math.inf]
    rec(0.0, None)
    assert rec.peak == [9.0, math.inf]
    c = pinmm.control.ComputedTorque(355.0, 37.7, base="coupled")
    rec = PeakRecorder(c)
    assert rec.describe() == c.describe() and rec.to_dict() == c.to_dict()
    task = example_task(1)
    a = simulate(task, t_end=0.5, controller=rec, progress=False)
    b = simulate(task, t_end=0.5, controller=c, progress=False)
    assert _differing_fields(a, b) == ["wall_time"]
    assert max(rec.peak) < math.inf
    assert np.all(np.max(np.abs(b.controller.tau_commanded), axis=0) <= rec.peak)


def test_a_limited_run_whose_limits_clip_nothing_is_its_unlimited_twin():
    """A limited job whose unlimited twin never commanded more than the limits is the twin's
    run with the limits recorded: the same as integrating the limited run (every field but
    the wall time); limits below the twin's peak are integrated (and clip)."""
    c = pinmm.control.PDGravity([850.0, 130.0], [90.0, 14.0])
    params = Params()
    job = ("ex1_with_pd_gravity", 1, True, "pd_gravity", c, params, 1.0, None, None)
    twin = report_runs.run_control(job)
    assert twin.peak_commanded is not None and max(twin.peak_commanded) < math.inf
    for fraction in (1.0, 1.2, 0.99):
        key = f"ex1_with_pd_gravity_limit{fraction:g}"
        limited = (key, 1, True, "pd_gravity", c, params, 1.0, fraction, twin.peak_commanded)
        reused = report_runs.run_control(limited, twin)
        run = report_runs.run_control(limited)
        assert _differing_fields(reused.result, run.result) == ["wall_time"]
        assert (reused.key, reused.limited, reused.fraction) == (key, True, fraction)
        assert reused.torque_limits == run.torque_limits == run.result.controller.torque_limits
        for name in ("ee", "error", "error_line"):
            np.testing.assert_array_equal(getattr(reused, name), getattr(run, name))
        if fraction < 1.0:  # it clips: integrated, not the twin
            assert reused.result is not twin.result and run.result.controller.saturated.any()
            assert _differing_fields(reused.result, twin.result) != [
                "wall_time", "controller.torque_limits"]
        else:
            assert reused.result.wall_time == twin.result.wall_time
            assert _differing_fields(reused.result, twin.result) == ["controller.torque_limits"]


def test_limited_runs_get_the_error_when_they_cannot_be_queued():
    """The dispatch of the limited runs: a pool that takes no more work (shut down) makes
    each limited run's future raise its error instead of leaving the collector waiting."""
    from concurrent.futures import Future, ThreadPoolExecutor
    pool = ThreadPoolExecutor(max_workers=1)
    pool.shutdown()
    twin = Future()
    twin.set_exception(pinmm.errors.SimulationError("the twin failed"))
    job = ("ex1_with_ct_limited", 1, True, "ct", None, Params(), 1.0, 1.1, (1.0, 1.0))
    futures = {"ex1_with_ct_limited": Future()}
    with pytest.raises(RuntimeError, match="shutdown"):  # the dispatch thread's own end
        report_runs._dispatch(pool, {"ex1_with_ct": twin}, {"ex1_with_ct_limited": job},
                              futures)
    with pytest.raises(RuntimeError, match="shutdown"):
        futures["ex1_with_ct_limited"].result(timeout=5)


def test_reproduce_rejects_a_bad_control_t_end(tmp_path):
    for bad in (0.0, -1.0, math.inf, "ten"):
        with pytest.raises(InputError, match="control_t_end"):
            report.reproduce(tmp_path, speeds=SPEEDS, progress=False, control_t_end=bad)


# --------------------------------------------------------------------------- design study

def _design(repro) -> dict:
    return json.loads((repro.out_dir / "numbers.json").read_text())["design_study"]


@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0])
@pytest.mark.parametrize("zeta", [0.1, 0.5, 1.0])
def test_design_params_give_the_heave_mode_its_damping_ratio(scale, zeta):
    """k1, k2 scaled together, c1 b = c2 (a - b) kept, and pinmm.modes finds the heave mode
    of the vehicle alone with the damping ratio zeta (and the pitch mode uncoupled)."""
    base = Params()
    p = report_design.design_params(base, scale, zeta, 0.65)
    assert p.k1 == scale * base.k1 and p.k2 == scale * base.k2
    assert p.v == p.v_f == 0.65
    assert math.isclose(p.c1 * p.b, p.c2 * (p.a - p.b), rel_tol=1e-12)
    md = pinmm.modes(None, p)
    heave = list(md.dominant).index("heave")
    assert md.damping_ratios[heave] == pytest.approx(zeta, rel=1e-9)
    # the undamped heave frequency sqrt((k1 + k2) / m_B) [rad/s]
    assert md.natural_frequencies[heave] * 2 * math.pi == pytest.approx(
        math.sqrt((p.k1 + p.k2) / p.m_B), rel=1e-9)


def test_design_study_numbers_are_recomputed_from_its_runs(repro):
    """Every cell of numbers.json's design_study: peak |tau1|, |tau2| and the minimum load
    margin over t >= 6 s of its run, recomputed from the run's arrays."""
    ds, study = _design(repro), repro.design
    assert ds["scales"] == list(DESIGN_GRID["scales"])
    assert ds["damping_ratios"] == list(DESIGN_GRID["zetas"])
    assert ds["speeds_m_s"] == list(DESIGN_GRID["speeds"])
    assert ds["runs"] == len(study.results) == 16
    assert ds["window_s"] == [report.T_END - report.EX1_WINDOW, report.T_END]
    for (i, j, k, inter), r in study.results.items():
        tag = "with" if inter else "without"
        assert r.interaction == inter and r.road.road_class == "C" and r.road.seed == 0
        assert r.params == report_design.design_params(
            Params(), ds["scales"][i], ds["damping_ratios"][j], ds["speeds_m_s"][k])
        assert r.t[-1] == pytest.approx(report.T_END)
        w = r.t >= ds["window_s"][0] - 1e-9
        n1, n2 = r.signal("N1")[w], r.signal("N2")[w]
        assert ds[tag]["status"][i][j][k] == r.status == "finished"
        assert ds[tag]["tau1_peak_n_m"][i][j][k] == np.max(np.abs(r.tau1[w]))
        assert ds[tag]["tau2_peak_n_m"][i][j][k] == np.max(np.abs(r.tau2[w]))
        assert ds[tag]["min_load_margin"][i][j][k] == pytest.approx(
            np.min(2 * np.minimum(n1, n2) / (n1 + n2)), rel=1e-12)


def test_design_study_runs_in_one_batch(repro):
    """All runs batched (none met an event), and the count in numbers.json says so."""
    ds = _design(repro)
    assert ds["batched"] == repro.design.batched == sum(
        "batched" in r.integrator for r in repro.design.results.values())
    assert ds["batched"] == ds["runs"] and ds["not_finished"] == []


def test_design_study_extremes_are_the_grid_extremes(repro):
    ds = _design(repro)
    for tag in ("with", "without"):
        m = np.array(ds[tag]["min_load_margin"])
        t1 = np.array(ds[tag]["tau1_peak_n_m"])
        for k, row in enumerate(ds["extremes"][tag]):
            assert row["speed_m_s"] == ds["speeds_m_s"][k]
            for name, arr, want in (("best_margin", m, np.max), ("worst_margin", m, np.min),
                                    ("lowest_tau1", t1, np.min), ("highest_tau1", t1, np.max)):
                pt = row[name]
                i = ds["scales"].index(pt["scale"])
                j = ds["damping_ratios"].index(pt["damping_ratio"])
                assert arr[i, j, k] == want(arr[:, :, k])
                assert pt["min_load_margin"] == m[i, j, k]
                assert pt["tau1_peak_n_m"] == t1[i, j, k]


def test_design_study_heave_damping_check_in_numbers(repro):
    ds = _design(repro)
    for row in ds["heave_damping"]:
        np.testing.assert_allclose(row, ds["damping_ratios"], rtol=1e-9)


def test_design_study_section_of_the_report(repro):
    """The section: the grid, the table (one row per speed and interaction, its numbers those
    of numbers.json) and the conclusions recomputed from the arrays."""
    ds = _design(repro)
    text = repro.report.read_text()
    section = text.split(f"## {report_markdown.DESIGN_SECTION}\n")[1].split("\n## ")[0]
    assert "c1 + c2 = 2 zeta sqrt((k1 + k2) m_B)" in section
    assert f"{ds['runs']} runs in one `pinmm.studies.batch.run_batch` call" in section
    rows = [ln for ln in section.splitlines() if ln.startswith("| ") and "[m/s]" not in ln]
    assert len(rows) == 2 * len(ds["speeds_m_s"])
    for ln in rows:
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        v, tag = float(cells[0]), cells[1]
        row = ds["extremes"][tag][ds["speeds_m_s"].index(v)]
        assert cells[2] == report_markdown._design_cell(row["best_margin"])
        assert cells[3] == report_markdown._design_cell(row["worst_margin"])
        nums = [float(x) for x in report_text.NUMBER_RE.findall(cells[2])]
        assert nums[:3] == pytest.approx([row["best_margin"]["scale"],
                                          row["best_margin"]["damping_ratio"],
                                          row["best_margin"]["min_load_margin"]], rel=1e-3)
    mw, mo = np.array(ds["with"]["min_load_margin"]), np.array(ds["without"]["min_load_margin"])
    shift = np.mean(mw - mo)
    assert f"changes the minimum load margin by {shift:+.3f} on average" in section
    best = np.mean(mw, axis=0)  # (zeta, speed)
    for k, v in enumerate(ds["speeds_m_s"]):
        z = ds["damping_ratios"][int(np.argmax(best[:, k]))]
        assert f"{report_text.fmt(z)} at {report_text.fmt(v)} m/s" in section
    assert report_files.DESIGN_FIGURE in section
    assert report_markdown.design_section({}) == []


def test_design_margin_shift_separates_the_arms_weight_from_its_motion(repro):
    """The arm's effect on the minimum load margin is split into its static part (its weight
    evens the wheel loads: the static margins recomputed here from runs on a flat road,
    U0 = 0, settled 10 s, and for the vehicle alone from the lever rule 2 min(b, a - b) / a)
    and the dynamic rest; the two add up to the mean shift, and the report gives all three."""
    ds = _design(repro)
    p = Params()
    for i, s_ in enumerate(ds["scales"]):
        flat = report_design.design_params(p, s_, 1.0, 0.3).replace(U0=0.0)
        r = simulate(example_task(1), flat, t_end=10.0, progress=False)
        n1, n2 = r.wheel_loads[-1]
        assert ds["static_margin"]["with"][i] == pytest.approx(2 * min(n1, n2) / (n1 + n2),
                                                               rel=1e-6)
        assert ds["static_margin"]["without"][i] == pytest.approx(
            2 * min(p.b, p.a - p.b) / p.a, rel=1e-12)
    mw, mo = np.array(ds["with"]["min_load_margin"]), np.array(ds["without"]["min_load_margin"])
    static = np.array(ds["static_margin"]["with"]) - np.array(ds["static_margin"]["without"])
    ms = ds["margin_shift"]
    assert ms["total"] == pytest.approx(np.mean(mw - mo), rel=1e-12)
    assert ms["static"] == pytest.approx(np.mean(static), rel=1e-12)
    assert ms["static"] + ms["dynamic"] == pytest.approx(ms["total"], rel=1e-12)
    assert ms["static"] > 0.1  # the arm's weight evens the loads: most of the shift
    section = repro.report.read_text().split(f"## {report_markdown.DESIGN_SECTION}\n")[1]
    assert f"Of that, {ms['static']:+.3f} is static" in section
    assert f"{ms['dynamic']:+.3f} is dynamic" in section
    assert "dynamic interaction shifts" not in section


def test_design_figure_is_written_and_shows_the_figure_speed(repro):
    path = repro.files[report_files.DESIGN_FIGURE]
    assert path.read_bytes()[:8] == PNG_MAGIC
    args = report_files.design_figure_args(repro.design)
    scales, zetas, stiffness, t1, mg, speed = args
    assert speed == 0.65  # the grid speed nearest DESIGN_FIGURE_SPEED
    k = list(repro.design.speeds).index(speed)
    assert stiffness == [s * (Params().k1 + Params().k2) for s in scales]
    fig = report_figures.design_study_figure(*args)
    images = [ax.images[0] for ax in fig.axes if ax.images]
    assert len(images) == 4
    for n, im in enumerate(images):
        want = (repro.design.tau1_peak if n % 2 == 0 else repro.design.min_load_margin)
        np.testing.assert_array_equal(np.asarray(im.get_array()), want[n // 2, :, :, k])
    labelled = [ax for ax in fig.axes if ax.images]
    assert all("[-]" in ax.get_xlabel() and "[N/m]" in ax.get_ylabel() for ax in labelled)
    with pytest.raises(InputError, match="shape"):
        report_figures.design_study_figure(scales, zetas, stiffness, t1[0], mg, speed)


def test_design_study_matches_the_single_path():
    """One design run through run_batch agrees with pinmm.simulate (the batch's accuracy:
    1e-6 of each signal's range, tests/test_batch.py)."""
    keys, jobs = report_design.design_jobs(Params(), (2.0,), (0.1,), (0.65,))
    job = jobs[keys.index((0, 0, 0, True))]
    job = {**job, "t_end": 3.0}
    batched = run_batch([job])[0]
    single = simulate(**job, progress=False)
    assert "batched" in batched.integrator
    for name in ("tau1", "tau2", "load_margin"):
        a, b = batched.signal(name), single.signal(name)
        assert np.max(np.abs(a - b)) <= 1e-6 * (np.ptp(b) + 1e-12), name


@pytest.mark.parametrize("bad", [{"zetas": [-0.1]}, {"scales": []}, {"speeds": [math.nan]},
                                 {"stiffness": [1.0]}, "all", {"zetas": ["x"]}])
def test_reproduce_rejects_a_bad_design_grid(tmp_path, bad):
    with pytest.raises(InputError, match="design"):
        report.reproduce(tmp_path, speeds=SPEEDS, progress=False, design=bad)


def test_design_grid_defaults_and_none():
    assert report_design.check_design_grid(None) is None
    d = report_definitions
    assert report_design.check_design_grid(True) == (d.DESIGN_SCALES, d.DESIGN_ZETAS,
                                                     d.DESIGN_SPEEDS)
    assert report_design.check_design_grid({"speeds": [1.0, 0.3, 1.0]})[2] == (0.3, 1.0)
