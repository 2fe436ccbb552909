"""The paper's figures (Figs. 3-16) and a force overview, as matplotlib Figures.

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot: no window is
opened, no global figure registry grows, and ``fig.savefig("x.png")`` renders with Agg. Angles
are drawn in degrees, lengths in metres, forces in newtons and torques in newton metres.

The paper's convention is kept: solid lines are *with* dynamic interaction, dashed lines
*without* (the vehicle alone, the arm following by kinematics).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ._checks import output_path
from .errors import InputError
from .signals import signal

__all__ = ["COLORS", "quantity", "line_text", "task_text", "rounding_noise", "NOISE_REL",
           "sweep_values", "trajectory_figure", "time_history_figure", "amplitude_figure",
           "forces_figure", "save_figure"]

#: Line colours: with interaction, without interaction, desired path.
COLORS = {"with": "tab:blue", "without": "tab:red", "desired": "0.35"}

#: A signal whose largest magnitude is at most this fraction [-] of its scale (e.g. an
#: end-effector error against the size of the path) is rounding noise: about 5000 times
#: the double precision (2.2e-16), well below any integrator tolerance the runs use.
NOISE_REL = 1e-12


def rounding_noise(values, scale: float, rel: float = NOISE_REL) -> bool:
    """True when every finite sample of ``values`` (any unit) is at most ``rel`` [-] times
    ``scale`` (same unit, > 0) in magnitude: the signal is identically zero to rounding and
    a curve of it would draw noise as if it were a signal. False for an empty signal."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    return bool(v.size) and float(np.max(np.abs(v))) <= rel * abs(float(scale))


def quantity(result, name: str) -> np.ndarray:
    """The samples of signal ``name`` (:data:`pinmm.signals.SIGNALS`) of a
    :class:`pinmm.SimulationResult`, in display units (angles converted from rad to [deg],
    everything else SI). Returns a new float array of shape (N,).

    Raises:
        InputError: ``name`` is not a signal, or the result lacks it.
    """
    return signal(name).display(result)


def sweep_values(sweep, name: str) -> np.ndarray:
    """Amplitudes of ``name`` from a :class:`pinmm.results.SweepResult` in display units:
    angles (stored in rad) converted to [deg], others as stored ("y" [m], torques [N m],
    loads [N]).

    Args:
        sweep: the :class:`pinmm.results.SweepResult` whose ``amplitudes`` are read.
        name: the amplitude's signal name (a key of ``sweep.amplitudes``, e.g. "psi").

    Raises:
        InputError: the sweep has no amplitude ``name``.
    """
    if name not in sweep.amplitudes:
        raise InputError(f"the sweep has no amplitude {name!r}; it has {sorted(sweep.amplitudes)}")
    return signal(name).display_scale * np.array(sweep.amplitudes[name], dtype=float)


def _number(x: float) -> str:
    """``x`` with up to 4 significant digits, without a trailing zero or a negative zero."""
    text = f"{float(x):.4g}"
    return "0" if text in ("-0", "0") else text


def line_text(alpha: float, beta: float, unit: str = "m") -> str:
    """The line Y = alpha X + beta in words as one reads it: a zero slope or offset left
    out, a slope of +-1 written as X, a negative offset subtracted, e.g. "Y = 1.2 m",
    "Y = 0.35 X + 0.4 m", "Y = -X - 0.2 m", "Y = 0.5 X".

    Args:
        alpha: slope [-].
        beta: offset [``unit``].
        unit: unit of Y and beta (default "m").
    """
    a, b = float(alpha), float(beta)
    if _number(a) == "0":
        return f"Y = {_number(b)} {unit}"
    slope = {"1": "X", "-1": "-X"}.get(_number(a), f"{_number(a)} X")
    if _number(b) == "0":
        return f"Y = {slope}"
    sign = "-" if b < 0 else "+"
    return f"Y = {slope} {sign} {_number(abs(b))} {unit}"


def task_text(task) -> str:
    """A task in words for a figure's title: a :class:`pinmm.StraightLine` (``alpha`` [-],
    ``beta`` [m], ``v_f`` [m/s] or None) as :func:`line_text` and its speed, e.g.
    "Y = 1.2 m at v_f = 0.3 m/s"; any other task by its ``describe()`` (or repr)."""
    if all(hasattr(task, k) for k in ("alpha", "beta", "v_f")):
        v = "params.v_f" if task.v_f is None else f"{task.v_f:g} m/s"
        return f"{line_text(task.alpha, task.beta)} at v_f = {v}"
    describe = getattr(task, "describe", None)
    return describe() if callable(describe) else repr(task)


def _title(result) -> str:
    name = getattr(result.task, "name", "") or ""
    line = task_text(result.task)
    return f"{name}: {line}" if name else line


def trajectory_figure(with_result, without_result) -> Figure:
    """Figs. 3 and 8: the desired line and the actual end-effector path in {S} (X vs Y [m]),
    with interaction (solid) and without (dashed); below, the tracking error |ee - desired|
    [m] against time [s].

    Args:
        with_result, without_result: :class:`SimulationResult` of the same task with and
            without dynamic interaction.
    """
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax, ax_err = fig.subplots(2, 1, height_ratios=(3, 1.3))
    d = with_result.desired
    ax.plot(d[:, 0], d[:, 1], "-", color=COLORS["desired"], lw=4.0, alpha=0.35,
            label="desired line")
    ax.plot(with_result.ee[:, 0], with_result.ee[:, 1], "-", color=COLORS["with"], lw=1.4,
            label="actual, with interaction")
    ax.plot(without_result.ee[:, 0], without_result.ee[:, 1], "--", color=COLORS["without"],
            lw=1.4, label="actual, without interaction")
    ax.set_xlabel("X in {S} [m]")
    ax.set_ylabel("Y in {S} [m]")
    ax.set_title("End-effector trajectory — " + _title(with_result), fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    scale = max(float(np.max(np.abs(r.desired))) for r in (with_result, without_result))
    noise = [rounding_noise(r.ee_error, scale) for r in (with_result, without_result)]
    for r, ls, key, quiet in ((with_result, "-", "with", noise[0]),
                              (without_result, "--", "without", noise[1])):
        if not quiet:
            ax_err.plot(r.t, r.ee_error, ls, color=COLORS[key], lw=1.0,
                        label=f"{key} interaction")
    if any(noise):
        which = ("both runs" if all(noise) else
                 "with interaction" if noise[0] else "without interaction")
        top = max(float(np.max(r.ee_error)) for r, q in zip((with_result, without_result),
                                                            noise) if q)
        ax_err.text(0.5, 0.5, f"tracking error ({which}) identically zero to rounding: "
                    f"max {top:.2g} m, below {NOISE_REL:g} of the path's size {scale:.3g} m",
                    ha="center", va="center", transform=ax_err.transAxes, fontsize=8)
    if all(noise):
        ax_err.set_yticks([])
        ax_err.set_xlim(float(with_result.t[0]), float(with_result.t[-1]))
    else:
        ax_err.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    ax_err.set_xlabel("t [s]")
    ax_err.set_ylabel(signal("ee_error").label)
    ax_err.grid(True, alpha=0.3)
    return fig


def time_history_figure(with_result, without_result, name: str) -> Figure:
    """Figs. 4-7 and 9-12: quantity ``name`` (see :func:`quantity`) against time [s], solid
    with dynamic interaction and dashed without, as in the paper.

    Args:
        with_result: the :class:`SimulationResult` with dynamic interaction (solid line).
        without_result: the :class:`SimulationResult` of the same task without dynamic
            interaction (dashed line).
        name: the signal drawn (:data:`pinmm.signals.SIGNALS`, e.g. "psi"), in display units.
    """
    sig = signal(name)
    fig = Figure(figsize=(7.0, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(with_result.t, quantity(with_result, name), "-", color=COLORS["with"], lw=1.2,
            label="with dynamic interaction")
    ax.plot(without_result.t, quantity(without_result, name), "--", color=COLORS["without"],
            lw=1.2, label="without dynamic interaction")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(sig.label)
    ax.set_title(_title(with_result), fontsize=10)
    ax.grid(True, alpha=0.3)
    # outside the axes: inside, "best" still covers the curves somewhere (Figs. 4, 5)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncols=2,
               fontsize=8, frameon=False)
    return fig


def amplitude_figure(sweep_with, sweep_without, name: str, linear_with=None,
                     linear_without=None, marks=()) -> Figure:
    """Figs. 13-16: amplitude (half peak-to-peak, display units of :func:`sweep_values`) of
    ``name`` against travel speed v [m/s]. Time-domain sweeps are drawn with markers, solid
    with interaction and dashed without; optional linear frequency responses as thin lines of
    the same colours (solid with, dashed without).

    Args:
        sweep_with, sweep_without: :class:`SweepResult` (method "time") with / without
            interaction.
        name: "y", "psi", "theta1", "theta2" (or any other key of both sweeps).
        linear_with, linear_without: optional :class:`SweepResult` (method "linear").
        marks: speeds [m/s] to mark with vertical dotted lines (e.g. v = f_n lambda).
    """
    fig = Figure(figsize=(7.0, 3.8), layout="constrained")
    ax = fig.subplots()
    ax.plot(sweep_with.speeds, sweep_values(sweep_with, name), "-o", color=COLORS["with"],
            lw=1.6, ms=3.5, label="with interaction (time domain)")
    ax.plot(sweep_without.speeds, sweep_values(sweep_without, name), "--s",
            color=COLORS["without"], lw=1.6, ms=3.5, label="without interaction (time domain)")
    if linear_with is not None:
        ax.plot(linear_with.speeds, sweep_values(linear_with, name), "-", color=COLORS["with"],
                lw=0.7, label="with interaction (linear)")
    if linear_without is not None:
        ax.plot(linear_without.speeds, sweep_values(linear_without, name), "--",
                color=COLORS["without"], lw=0.7, label="without interaction (linear)")
    first = True
    for v in marks:
        if v is not None and math.isfinite(v):
            ax.axvline(v, color="0.5", ls=":", lw=0.9,
                       label=r"v = $f_n \lambda$ (vehicle alone)" if first else None)
            first = False
    ax.set_xlabel("vehicle speed v [m/s] (v_f = v)")
    sig = signal(name)
    ax.set_ylabel(sig.amplitude_label)
    ax.set_title(f"Amplitude of {sig.symbol} against speed", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return fig


def forces_figure(result) -> Figure:
    """Actuator torques tau1, tau2 [N m], the rear-axle traction [N] and the wheel loads N1, N2
    [N] (with a zero line: a wheel lifts off where its load reaches it) against time [s]; the
    first lift-off, if any, is marked by a vertical line.

    Args:
        result: the :class:`SimulationResult` drawn.
    """
    fig = Figure(figsize=(7.0, 7.0), layout="constrained")
    ax_tau, ax_f, ax_n = fig.subplots(3, 1, sharex=True)
    ax_tau.plot(result.t, quantity(result, "tau1"), "-", color="tab:blue", lw=1.1,
                label=r"$\tau_1$")
    ax_tau.plot(result.t, quantity(result, "tau2"), "-", color="tab:green", lw=1.1,
                label=r"$\tau_2$")
    ax_tau.set_ylabel("actuator torque [N m]")
    ax_f.plot(result.t, quantity(result, "traction"), "-", color="tab:purple", lw=1.1,
              label="traction f")
    ax_f.set_ylabel(signal("traction").label)
    ax_n.plot(result.t, quantity(result, "N1"), "-", color="tab:orange", lw=1.1,
              label="N1 (rear)")
    ax_n.plot(result.t, quantity(result, "N2"), "-", color="tab:brown", lw=1.1,
              label="N2 (front)")
    ax_n.axhline(0.0, color="k", lw=0.8, label="zero (lift-off)")
    ax_n.set_ylabel("wheel load [N]")
    margin = signal("load_margin")
    ax_m = ax_n.twinx()
    ax_m.plot(result.t, margin.display(result), ":", color="tab:gray", lw=1.1,
              label="load margin (right axis)")
    ax_m.set_ylabel(margin.label)
    ax_m.set_ylim(0.0, 1.05)
    ax_m.legend(loc="lower right", fontsize=8)
    ax_n.set_xlabel("t [s]")
    for ax in (ax_tau, ax_f, ax_n):
        if result.lift_off is not None:
            ax.axvline(result.lift_off, color="k", ls=":", lw=0.9)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    mode = "with" if result.interaction else "without"
    ax_tau.set_title(f"Forces — {_title(result)} ({mode} interaction)", fontsize=10)
    return fig


def save_figure(fig: Figure, path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, e.g. PNG) at ``dpi`` dots per inch;
    the folder must exist (:class:`pinmm.OutputError` otherwise, naming it); returns the path.
    The figure is not kept anywhere by matplotlib afterwards.

    A figure with a layout engine (``layout="constrained"``) is laid out here once, at
    ``dpi``, and then drawn once: ``savefig`` would lay it out in a first draw with the
    rendering turned off and draw it again (the same pixels, about a tenth more time). A
    raster figure is laid out and drawn by one Agg renderer, so that the drawing reuses the
    text extents the layout measured, and every figure of this process shares one mathtext
    parser (:func:`_mathtext`), whose cache then keeps the parsed labels (log-axis ticks,
    symbols) from one figure to the next (the same pixels: the renderer and the parser keep
    no other state)."""
    engine = fig.get_layout_engine()
    with output_path(path, "figure") as p:
        if engine is None:
            fig.savefig(p, dpi=dpi)
            return p
        shown, canvas = fig.dpi, fig.canvas
        agg = _raster_canvas(fig, p)
        fig.dpi = dpi  # the layout measures the text at the dpi it is drawn at
        try:
            if agg is not None:
                agg.get_renderer().mathtext_parser = _mathtext()
            engine.execute(fig)
        except ValueError:  # what Figure.draw tolerates of a layout engine
            pass
        finally:
            fig.dpi = shown
        fig.set_layout_engine(None)  # laid out: savefig draws once
        try:
            fig.savefig(p, dpi=dpi)
        finally:
            fig.set_layout_engine(engine)
            if agg is not None:
                fig.set_canvas(canvas)
    return p


#: Suffixes of the files :func:`save_figure` draws on one Agg canvas (raster formats).
_RASTER = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".raw", ".rgba")


def _raster_canvas(fig: Figure, path: Path):
    """An Agg canvas set on ``fig`` for a raster ``path`` (its layout and its drawing then
    share the canvas's renderer), or None (another format: savefig picks the backend)."""
    if Path(path).suffix.lower() not in _RASTER:
        return None
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    return FigureCanvasAgg(fig)


_MATHTEXT_PARSER = []
# a forked child (a process pool's worker) makes its own: the parser's cached fonts read their
# font files through file offsets the fork shares with the parent and the other children
# (FreeType then loads broken glyphs, "invalid outline"), as matplotlib's own font cache is
# cleared at a fork for the same reason
os.register_at_fork(after_in_child=_MATHTEXT_PARSER.clear)


def _mathtext():
    """The one mathtext parser of the Agg renderers of :func:`save_figure` in this process."""
    if not _MATHTEXT_PARSER:
        from matplotlib.mathtext import MathTextParser
        _MATHTEXT_PARSER.append(MathTextParser("path"))
    return _MATHTEXT_PARSER[0]
