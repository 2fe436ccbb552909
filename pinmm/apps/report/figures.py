"""Figures of the report that :mod:`pinmm.plots` does not draw: the servo margin of Example 2
run to its end, the lift-off map, the RMS response to ISO 8608 roads and the end-effector
error under the compared controllers and the suspension design study's heat maps. Each
function
returns a :class:`matplotlib.figure.Figure` built without
pyplot (rendered with Agg by ``fig.savefig``); labels and units come from the signal registry
(:data:`pinmm.signals.SIGNALS`)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ...errors import InputError
from ...signals import SIGNALS
from ...studies import speed_runs
from .text import fmt_floor
from .definitions import (CONTROLLER_NAMES, EX1_WINDOW, ISO_CLASSES, LIKELY_P, P_PRINT_FLOOR,
                          T_END)

__all__ = ["servo_margin_figure", "stop_point", "lift_off_figure", "iso8608_figure",
           "stopped_spans", "class_colors", "control_error_figure", "ERROR_FLOOR",
           "design_study_figure", "control_limits_figure", "overlapping", "OVERLAP_REL",
           "OVERLAP_SHARE"]

#: End-effector errors below this [m] are drawn at it (a log axis cannot show 0).
ERROR_FLOOR = 1e-16

_COLORS = ("tab:blue", "tab:green", "tab:purple", "tab:orange")


def stop_point(result) -> tuple[float, float, bool]:
    """(t [s], servo margin [1], located) where ``result`` stops: the located stopping event
    (an impasse: t = ``stop_time``, the margin = ``impasse_tol``, located True), or else its
    last sample (located False)."""
    margin = SIGNALS["servo_margin"].values(result)
    if margin is None:
        raise InputError("the result has no servo margin (a run without interaction)")
    if result.stop_time is not None and result.status == "impasse":
        return float(result.stop_time), float(result.impasse_tol), True
    return float(result.t[-1]), float(margin[-1]), False


def servo_margin_figure(runs: dict, title: str = "Example 2 run to its end") -> Figure:
    """The servo margin det S / det S(0) [1] against t [s] (log scale) of the runs with
    dynamic interaction in ``runs`` (label -> :class:`pinmm.SimulationResult`; ``title``
    begins the axes' title), with the
    impasse threshold ``impasse_tol`` drawn (dashed), each stop marked (a cross at a located
    impasse, where the margin reaches the threshold; a circle at the last sample of any other
    stop, with its status) and the end of the paper's ``T_END`` = 10 s (dotted grey).

    Raises:
        InputError: no run of ``runs`` has a servo margin (all without interaction).
    """
    sig = SIGNALS["servo_margin"]
    chosen = {k: r for k, r in runs.items() if sig.values(r) is not None}
    if not chosen:
        raise InputError(f"no run of {sorted(runs)} has a servo margin: the figure needs runs "
                         "with dynamic interaction")
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.subplots()
    tols = set()
    for (label, r), color in zip(chosen.items(), _COLORS * len(chosen)):
        m = sig.values(r)
        ok = np.isfinite(m) & (m > 0)  # a log axis shows positive values only
        ax.plot(r.t[ok], m[ok], "-", color=color, lw=1.3, label=f"{label} ({r.status})")
        t_s, m_s, located = stop_point(r)
        if located:
            ax.plot([r.t[-1], t_s], [m[-1], m_s], ":", color=color, lw=1.0)
            ax.plot([t_s], [m_s], "X", color=color, ms=9,
                    label=f"{label}: {r.status} at t = {t_s:.6g} s")
        elif r.status != "finished":
            ax.plot([t_s], [m_s], "o", color=color, ms=7, mfc="none",
                    label=f"{label}: {r.status} after the last sample t = {t_s:.6g} s")
        tol = r.impasse_tol
        if tol is not None and math.isfinite(tol):
            tols.add(float(tol))
    for tol in sorted(tols):
        ax.axhline(tol, color="tab:red", ls="--", lw=1.0,
                   label=f"impasse threshold impasse_tol = {tol:g}")
    ax.axvline(T_END, color="0.5", ls=":", lw=0.9, label=f"end of the paper's {T_END:g} s")
    ax.set_yscale("log")
    ax.set_xlabel(SIGNALS["t"].label)
    ax.set_ylabel(f"{sig.symbol} det S / det S(0) [{sig.display_unit}]")
    ax.set_title(f"{title}: servo margin with dynamic interaction", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    return fig


def stopped_spans(speeds, stopped) -> list[tuple[float, float]]:
    """Speed intervals [m/s] covering each run of consecutive ``stopped`` speeds (sorted
    ``speeds``, bool mask), from the midpoint to the neighbouring speed below to the midpoint
    to the one above (the end speed itself at either end of the range)."""
    v = np.asarray(speeds, dtype=float)
    spans = []
    for i, j in speed_runs(stopped):
        lo = v[i] if i == 0 else 0.5 * (v[i - 1] + v[i])
        hi = v[j] if j == v.size - 1 else 0.5 * (v[j] + v[j + 1])
        spans.append((float(lo), float(hi)))
    return spans


def lift_off_figure(maps: dict, title: str = "Example 1, v_f = v") -> Figure:
    """The lift-off map: the smallest road amplitude U0 [m] (log axis) at which a wheel leaves
    the ground against the travel speed v [m/s], one curve per map of ``maps`` (keys
    "linear_with", "linear_without", "time_with", "time_without" of
    :func:`pinmm.apps.report.runs.real_road_runs`, values
    :class:`pinmm.studies.liftoff.LiftOffMap`): linear estimates as lines, time-domain values
    as markers on lines; with interaction solid, without dashed. Speeds where a time-domain
    run stops (the arm leaves its workspace or is singular) before a wheel lifts are hatched
    and marked with a cross at the linear estimate, which is then not reachable. ``title``
    names the case in the axes' title.

    Raises:
        InputError: ``maps`` holds none of those keys.
    """
    styles = {"linear_with": ("tab:blue", "-", None), "linear_without": ("tab:blue", "--", None),
              "time_with": ("tab:red", "-", "o"), "time_without": ("tab:red", "--", "s")}
    chosen = {k: m for k, m in maps.items() if k in styles}
    if not chosen:
        raise InputError(f"maps {sorted(maps)} hold none of {sorted(styles)}")
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.subplots()
    for key, m in chosen.items():
        color, ls, marker = styles[key]
        ok = np.isfinite(m.U0)
        inter = "with" if m.interaction else "without"
        label = (f"{m.method}, {inter} interaction" if m.method == "linear" else
                 f"time domain (bilateral runs), {inter} interaction")
        ax.plot(m.speeds[ok], m.U0[ok], ls=ls, color=color, marker=marker, ms=5,
                mfc="none" if key == "time_without" else color, lw=1.4 if marker else 1.2,
                label=label)
    # speeds where a time-domain run stopped before a wheel lifted
    hatched, crossed, spans = False, False, set()
    for key in ("time_with", "time_without"):
        m = chosen.get(key)
        if m is None:
            continue
        stopped = np.array([st != "finished" for st in m.status])
        if not stopped.any():
            continue
        for lo, hi in stopped_spans(m.speeds, stopped):
            if (lo, hi) in spans:
                continue
            spans.add((lo, hi))
            ax.axvspan(lo, hi, facecolor="none", edgecolor="0.6", hatch="//", lw=0.0,
                       label=None if hatched else "a time-domain run stops first (arm "
                       "leaves its workspace or is singular): no lift-off")
            hatched = True
        lin = chosen.get("linear_with" if m.interaction else "linear_without")
        if lin is not None:
            u = np.interp(m.speeds[stopped], lin.speeds, lin.U0)
            ax.plot(m.speeds[stopped], u, "x", color="k", ms=8,
                    label=None if crossed else "linear estimate not reached (the run stops "
                    "first)")
            crossed = True
    ax.set_yscale("log")
    ax.set_xlabel("travel speed v [m/s] (v_f = v)")
    ax.set_ylabel("lift-off road amplitude U0 [m]")
    ax.set_title(f"Lift-off map, {title}: smallest road amplitude that lifts a wheel",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=7)
    return fig


def class_colors(classes) -> dict:
    """A colour per ISO 8608 class of ``classes`` (letters, any order), in the order of the
    classes A-H: a sequential colour map from light (smooth, A) to dark (rough, H), so that
    the roughness reads off the colour."""
    from matplotlib import colormaps  # the registry only; no pyplot
    order = "ABCDEFGH"
    cmap = colormaps["viridis_r"]
    return {c: cmap(0.2 + 0.75 * order.index(c) / (len(order) - 1)) for c in classes}


def iso8608_figure(responses: dict, classes=ISO_CLASSES,
                   outputs=("y", "psi", "tau1", "tau2"), extra=()) -> Figure:
    """RMS of ``outputs`` (display units of the signal registry: y [m], psi [deg],
    tau1, tau2 [N m]) and the probability that a wheel is unloaded, P(N1 < 0 or N2 < 0) [-],
    against the travel speed v [m/s] for the ISO 8608 ``classes`` of ``responses`` (class ->
    :class:`pinmm.linear.RandomResponse`), coloured in class order (:func:`class_colors`);
    the rougher classes ``extra`` present in ``responses`` only in the probability panel
    (dashed), for the onset of lift-off. The probability axis is logarithmic from
    :data:`pinmm.apps.report.definitions.P_PRINT_FLOOR` (1e-9) to 1: smaller values are not drawn
    (a Gaussian tail that far out only says "negligible"), and the panel names the classes
    that stay below it at every speed; the level :data:`LIKELY_P` is dotted.

    Raises:
        InputError: ``responses`` holds none of ``classes``, or an output is unknown.
    """
    chosen = [c for c in classes if c in responses]
    if not chosen:
        raise InputError(f"responses hold none of the classes {list(classes)} (have "
                         f"{sorted(responses)})")
    rough = [c for c in extra if c in responses and c not in chosen]
    fig = Figure(figsize=(9.0, 7.5), layout="constrained")
    outputs = tuple(outputs)
    unknown = [o for o in outputs if o not in SIGNALS or o not in responses[chosen[0]].rms]
    if unknown:
        raise InputError(f"outputs {unknown} are not random-response outputs with a signal; "
                         f"valid: {[k for k in responses[chosen[0]].rms if k in SIGNALS]}")
    axes = fig.subplots(-(-(len(outputs) + 2) // 2), 2).ravel()
    colors = class_colors(chosen + rough)
    axp = axes[len(outputs)]
    bands, below = set(), []
    for c in chosen + rough:
        rr = responses[c]
        bands.add(tuple(float(b) for b in rr.band))
        v = rr.speeds
        if c in chosen:
            for ax, name in zip(axes, outputs):
                sig = SIGNALS[name]
                ax.plot(v, rr.rms[name] * sig.display_scale, color=colors[c], lw=1.4,
                        label=f"class {c}")
        p = np.asarray(rr.lift_off_probability, dtype=float)
        shown = p >= P_PRINT_FLOOR
        if not shown.any():
            below.append(c)
            continue
        axp.semilogy(v, np.where(shown, p, np.nan), color=colors[c], lw=1.4,
                     ls="-" if c in chosen else "--", label=f"class {c}")
    for ax, name in zip(axes, outputs):
        sig = SIGNALS[name]
        ax.set_ylabel(f"RMS {sig.symbol} [{sig.display_unit}]")
        ax.grid(True, alpha=0.3)
    likely = axp.axhline(LIKELY_P, color="k", ls=":", lw=1.0, label=f"P = {LIKELY_P:g} (likely)")
    axp.legend(handles=[likely] + [ln for ln in axp.get_lines() if ln is not likely
                                   and ln.get_label() in {f"class {c}" for c in rough}],
               loc="lower right", fontsize=7)
    axp.set_ylabel("P(N1 < 0 or N2 < 0) [-]")
    axp.set_ylim(P_PRINT_FLOOR, 1.0)
    axp.grid(True, which="both", alpha=0.3)
    for ax in axes[:len(outputs) + 1]:
        ax.set_xlabel("travel speed v [m/s] (v_f = v)")
    leg = axes[len(outputs) + 1]
    for ax in axes[len(outputs) + 2:]:
        ax.axis("off")
    handles, labels = axes[0].get_legend_handles_labels()
    leg.axis("off")
    band = ", ".join(f"{lo:g}-{hi:g}" for lo, hi in sorted(bands))
    leg.legend(handles, labels, loc="center", title=f"ISO 8608, band {band} cycles/m",
               fontsize=8)
    notes = []
    if rough:
        notes.append(f"dashed: rougher class{'es' if len(rough) > 1 else ''} "
                     f"{_letters(rough)}, probability only")
    if below:
        notes.append(f"P < {fmt_floor(P_PRINT_FLOOR)} (negligible) at every speed, not drawn: "
                     f"class{'es' if len(below) > 1 else ''} {_letters(below)}")
    if notes:
        leg.text(0.5, 0.02, "\n".join(notes), ha="center", va="bottom",
                 transform=leg.transAxes, fontsize=7)
    fig.suptitle("Random response (linear, stationary) to ISO 8608 roads, Example 1 with "
                 "interaction, v_f = v", fontsize=10)
    return fig


def _letters(classes) -> str:
    """'A-D' for consecutive class letters, else 'A, C'."""
    order = "ABCDEFGH"
    idx = sorted(order.index(c) for c in classes)
    if len(idx) > 2 and idx == list(range(idx[0], idx[-1] + 1)):
        return f"{order[idx[0]]}-{order[idx[-1]]}"
    return ", ".join(order[i] for i in idx)


_CONTROL_COLORS = dict(zip(CONTROLLER_NAMES, ("tab:blue", "tab:orange", "tab:green")))
_CONTROL_MARKERS = dict(zip(CONTROLLER_NAMES, ("o", "s", "^")))
_OVERLAP_MARKERS = ("o", "s", "^", "v", "D")

#: Two error curves overlap when they agree within this relative difference [-] ...
OVERLAP_REL = 0.05
#: ... on at least this share [-] of their samples.
OVERLAP_SHARE = 0.95


def overlapping(a, b, rel: float = OVERLAP_REL, share: float = OVERLAP_SHARE) -> bool:
    """True when the curves ``a`` and ``b`` (same samples, same unit, > 0 as drawn on a log
    axis) agree within the relative difference ``rel`` [-] on at least ``share`` [-] of their
    samples: drawn alike, one would hide the other."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.size == 0:
        return False
    close = np.abs(a - b) <= rel * np.maximum(np.abs(a), np.abs(b))
    return bool(np.mean(close) >= share)


def control_error_figure(panels: dict, title: str = "with dynamic interaction") -> Figure:
    """The end-effector error norm [m] (log axis, values below :data:`ERROR_FLOOR` drawn at
    it) against t [s], one panel per entry of ``panels`` (panel title -> list of
    (controller key of :data:`pinmm.apps.report.definitions.CONTROLLER_NAMES`, limited, t (N,)
    [s], error (N,) [m])): one colour per controller, solid without torque limits, dashed
    with. ``title`` ends the figure's title.

    Raises:
        InputError: ``panels`` is empty, or a controller key is unknown.
    """
    if not panels:
        raise InputError("panels is empty: the figure needs at least one panel of runs")
    bad = sorted({c for rows in panels.values() for c, *_ in rows
                  if c not in CONTROLLER_NAMES})
    if bad:
        raise InputError(f"unknown controller keys {bad}: valid {list(CONTROLLER_NAMES)}")
    fig = Figure(figsize=(11.0, 3.2 * len(panels)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    for ax, (name, rows) in zip(axes, panels.items()):
        labels = [CONTROLLER_NAMES[ck] + (", torque limits" if limited else "")
                  for ck, limited, _, _ in rows]
        drawn = [np.maximum(np.asarray(err, dtype=float), ERROR_FLOOR) for *_, err in rows]
        # a curve that lies on an earlier one says so, and gets markers to stay visible
        under = {}
        for j in range(len(rows)):
            i = next((i for i in range(j) if i not in under and overlapping(drawn[i], drawn[j])),
                     None)
            if i is not None:
                under[j] = i
        for j, ((ck, limited, t, _), y) in enumerate(zip(rows, drawn)):
            style = {"lw": 1.2}
            if j in under:
                style = {"lw": 0.9, "marker": _OVERLAP_MARKERS[len([k for k in under if k < j])
                                                               % len(_OVERLAP_MARKERS)],
                         "ms": 4, "markevery": max(1, len(y) // 25), "mfc": "none"}
            elif j in under.values():
                style = {"lw": 3.0, "alpha": 0.45}
            label = labels[j] + (f" (overlaps {labels[under[j]]})" if j in under else "")
            ax.semilogy(t, y, color=_CONTROL_COLORS[ck], ls="--" if limited else "-",
                        label=label, **style)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel("end-effector error |e| [m]")
        ax.set_ylim(bottom=ERROR_FLOOR / 3)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False,
                  title=f"errors below {ERROR_FLOOR:g} m drawn at it", title_fontsize=7)
    axes[-1].set_xlabel(SIGNALS["t"].label)
    fig.suptitle(f"End-effector error under the compared controllers, {title}", fontsize=10)
    return fig


def control_limits_figure(curves: dict, limit_fraction: float | None = None,
                          criterion: float | None = None) -> Figure:
    """The limit sweep: the RMS end-effector error [m] over the comparison's window (log
    axis) against the torque limit as a percentage of the demand, one panel per example of
    ``curves`` (``numbers["controller_comparison"]["limit_sweep"]["curves"]``: example ->
    controller key -> {"fractions" [-], "rms_m" [m], "tracks" [bool]}), one colour and
    marker per controller, a run that loses the line drawn as a cross; the demand (100 %)
    dotted, ``limit_fraction`` [-] (the table's limits) dashed, ``criterion`` [m] (the
    tracking criterion on the window's largest error) as a grey line.

    Raises:
        InputError: ``curves`` is empty, or a controller key is unknown.
    """
    if not curves:
        raise InputError("curves is empty: the figure needs at least one example")
    bad = sorted({ck for c in curves.values() for ck in c if ck not in CONTROLLER_NAMES})
    if bad:
        raise InputError(f"unknown controller keys {bad}: valid {list(CONTROLLER_NAMES)}")
    fig = Figure(figsize=(7.5, 3.0 * len(curves)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(curves), 1, sharex=True))
    for ax, (ex, by) in zip(axes, curves.items()):
        for n, (ck, c) in enumerate(by.items()):
            x = 100.0 * np.asarray(c["fractions"], dtype=float)
            y = np.asarray(c["rms_m"], dtype=float)
            ok = np.asarray(c["tracks"], dtype=bool)
            color = _CONTROL_COLORS[ck]
            ax.semilogy(x, y, "-", color=color, lw=1.0)
            ax.semilogy(x[ok], y[ok], ls="none", color=color, marker=_CONTROL_MARKERS[ck],
                        ms=6, mfc="none", label=f"{CONTROLLER_NAMES[ck]}: tracks")
            # lost runs end about equally far off: crosses of decreasing size stay visible
            ax.semilogy(x[~ok], y[~ok], ls="none", color=color, marker="x", ms=11 - 3 * n,
                        mew=1.6, label=f"{CONTROLLER_NAMES[ck]}: line lost")
        ax.axvline(100.0, color="0.3", ls=":", lw=1.0, label="limit = demand")
        if limit_fraction is not None:
            ax.axvline(100.0 * limit_fraction, color="0.3", ls="--", lw=1.0,
                       label=f"the table's limits ({100 * limit_fraction:g} %)")
        if criterion is not None:
            ax.axhline(criterion, color="0.6", lw=1.0,
                       label=f"{1e3 * criterion:g} mm (tracking: max error below it)")
        ax.set_title(ex.replace("ex", "Example ") + ", with dynamic interaction", fontsize=10)
        ax.set_ylabel("RMS end-effector error [m]")
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].set_xlabel("torque limit [% of the demand, per joint]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=3, fontsize=7,
               frameon=False)
    fig.suptitle("Where tracking is lost as the torque limit falls (RMS error over the "
                 "window)", fontsize=10)
    return fig


def design_study_figure(scales, zetas, stiffness, tau1_peak, margin, speed: float) -> Figure:
    """Heat maps of the suspension design study at one speed: rows with and without dynamic
    interaction, columns the peak |tau1| [N m] and the minimum wheel-load margin [-] over the
    steady window; x the heave damping ratio zeta [-] (``zetas``), y the stiffness scale s
    [-] (``scales``) with k1 + k2 [N/m] (``stiffness``, one per scale). ``tau1_peak`` and
    ``margin`` are arrays (2, n_scales, n_zetas), index 0 with interaction; NaN cells (runs
    that did not finish) are left blank. ``speed`` [m/s] goes into the title.

    Raises:
        InputError: the arrays do not have the shape (2, len(scales), len(zetas)).
    """
    shape = (2, len(scales), len(zetas))
    t1, mg = np.asarray(tau1_peak, dtype=float), np.asarray(margin, dtype=float)
    if t1.shape != shape or mg.shape != shape or len(stiffness) != len(scales):
        raise InputError(f"tau1_peak {t1.shape} and margin {mg.shape} must have the shape "
                         f"{shape} and stiffness one value per scale ({len(scales)})")
    fig = Figure(figsize=(9.0, 6.4), layout="constrained")
    axes = fig.subplots(2, 2)
    ylabels = [f"{s:g} ({k:.0f})" for s, k in zip(scales, stiffness)]
    for r, tag in enumerate(("with interaction", "without interaction")):
        for c, (arr, label, cmap, fmt_) in enumerate((
                (t1[r], f"peak |tau1| [{SIGNALS['tau1'].unit}]", "viridis", "{:.2f}"),
                (mg[r], "min load margin [-]", "magma", "{:.3f}"))):
            ax = axes[r, c]
            im = ax.imshow(np.ma.masked_invalid(arr), origin="lower", aspect="auto", cmap=cmap)
            fig.colorbar(im, ax=ax, label=label)
            finite = arr[np.isfinite(arr)]
            mid = 0.5 * (finite.min() + finite.max()) if finite.size else 0.0
            for i in range(arr.shape[0]):
                for j in range(arr.shape[1]):
                    if np.isfinite(arr[i, j]):
                        # inside its cell: no part of the layout (not measured there)
                        ax.text(j, i, fmt_.format(arr[i, j]), ha="center", va="center",
                                fontsize=6.5, color="white" if arr[i, j] < mid else "black",
                                in_layout=False)
            ax.set_xticks(range(len(zetas)), [f"{z:g}" for z in zetas])
            ax.set_yticks(range(len(scales)), ylabels)
            ax.set_xlabel("heave damping ratio zeta [-]")
            ax.set_ylabel("stiffness scale s [-] (k1 + k2 [N/m])")
            ax.set_title(f"{label.split(' [')[0]}, {tag}", fontsize=9)
    fig.suptitle(f"Suspension design study, Example 1 on ISO 8608 class C, v = v_f = "
                 f"{speed:g} m/s, window t = {T_END - EX1_WINDOW:g}-{T_END:g} s; load "
                 "margin = 2 min(N1, N2) / (N1 + N2)", fontsize=9)
    return fig
