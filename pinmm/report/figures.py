"""Figures of the report that :mod:`pinmm.plots` does not draw: the servo margin of Example 2
run to its end. Each function returns a :class:`matplotlib.figure.Figure` built without
pyplot (rendered with Agg by ``fig.savefig``); labels and units come from the signal registry
(:data:`pinmm.signals.SIGNALS`)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from ..errors import InputError
from ..signals import SIGNALS
from .definitions import T_END

__all__ = ["servo_margin_figure", "stop_point"]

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
    dynamic interaction in ``runs`` (label -> :class:`pinmm.SimulationResult`), with the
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
