"""Figures of a study table: an output over one or two swept inputs (heat map or lines).

Figures are ``matplotlib.figure.Figure`` objects (no pyplot state; ``fig.savefig`` renders with
Agg). Grid keys other than the plotted ones are either fixed with ``where={key: value}`` or
reduced over with ``aggregate`` ("mean", "min", "max", "median"), which the title states. A
cell whose runs include an empty output (a run that stopped early) is left blank, not averaged
over the others; the title counts such cells.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..errors import InputError
from ..params import Params
from .outputs import parse_output
from .spec import AGGREGATES, PLOT_KINDS, check_plot
from .storage import read_study

__all__ = ["plot_study", "check_plot", "PLOT_KINDS", "AGGREGATES"]
_NOT_GRID = ("status", "message")


def _unit(key: str) -> str:
    u = Params.units().get(key, "")
    return f" [{u}]" if u else ""


def _reduce(series: pd.Series, how: str):
    if series.isna().any():
        return pd.NA
    return getattr(series.astype(float), how)()


def plot_study(table, output: str, x: str, y: str | None = None, *, kind: str | None = None,
               where: dict | None = None, aggregate: str = "mean", ax=None) -> Figure:
    """Plot ``output`` of a study table over the grid key ``x`` (and ``y``).

    Args:
        table: the DataFrame of :meth:`pinmm.Study.run` (or :func:`read_study`), or the path of
            a study CSV file.
        output: an output column, e.g. "amplitude:y" (in its SI unit).
        x, y: grid keys; with y, ``kind`` "heatmap" (default: x across, y up, colour the
            output) or "lines" (one line per y value); without y, one line.
        where: {grid key: value} fixing other grid keys (rows with other values are left out).
        aggregate: how the remaining grid keys are reduced per cell.
        ax: an Axes to draw into (default: a new Figure).

    Returns:
        The Figure.
    """
    if not isinstance(table, pd.DataFrame):
        table, _ = read_study(table)
    df = table.reset_index()
    names = [c for c in df.columns if c not in _NOT_GRID and c != "run"]
    outputs = [c for c in names if _is_output(c)]
    grid_keys = [c for c in names if c not in outputs]
    kind = check_plot(grid_keys, outputs, output, x, y, kind, where, aggregate)
    unit = parse_output(output).unit
    for key, value in (where or {}).items():
        df = df[np.isclose(df[key].astype(float), float(value), rtol=1e-12, atol=0.0)]
        if df.empty:
            raise InputError(f"plot where: no run has {key} = {value!r}")
    keys = [x] + ([y] if y is not None else [])
    reduced = [c for c in grid_keys if c not in keys and df[c].nunique() > 1]
    cells = df.groupby(keys, sort=True)[output].agg(lambda s: _reduce(s, aggregate))
    title = output + (f" ({aggregate} over {', '.join(reduced)})" if reduced else "")
    if where:
        title += "; " + ", ".join(f"{k} = {v:g}" for k, v in where.items())
    if ax is None:
        fig = Figure(figsize=(6.4, 4.4), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    label = f"{output} [{unit}]" if unit else output
    empty = int(cells.isna().sum())
    if empty:
        title += f"; {empty} empty cell(s): see status"
    if kind == "heatmap":
        xs = np.array(sorted(df[x].unique()), dtype=float)
        ys = np.array(sorted(df[y].unique()), dtype=float)
        Z = np.full((ys.size, xs.size), np.nan)
        for (xv, yv), val in cells.items():
            if val is not pd.NA and not pd.isna(val):
                Z[np.searchsorted(ys, yv), np.searchsorted(xs, xv)] = float(val)
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(Z), shading="flat")
        fig.colorbar(mesh, ax=ax, label=label)
        if ys.size <= 12:
            ax.set_yticks(ys)
        if xs.size <= 12:
            ax.set_xticks(xs)
        ax.set_ylabel(f"{y}{_unit(y)}")
    else:
        if y is None:
            vals = cells.astype("Float64").to_numpy(dtype=float, na_value=np.nan)
            ax.plot(cells.index.to_numpy(dtype=float), vals, "o-")
        else:
            for yv, sub in cells.groupby(level=1):
                vals = sub.astype("Float64").to_numpy(dtype=float, na_value=np.nan)
                ax.plot(sub.index.get_level_values(0).to_numpy(dtype=float), vals, "o-",
                        label=f"{y} = {yv:g}{_unit(y).replace('[', '').replace(']', '')}")
            ax.legend(fontsize="small")
        ax.set_ylabel(label)
    ax.set_xlabel(f"{x}{_unit(x)}")
    ax.set_title(title, fontsize="medium")
    return fig


def _is_output(name: str) -> bool:
    try:
        parse_output(name)
    except InputError:
        return False
    return True


def _edges(v: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres v: midpoints, the ends mirrored (one value: +-0.5)."""
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if v[0] == 0 else \
            np.array([v[0] * 0.9, v[0] * 1.1]) if v[0] > 0 else np.array([v[0] * 1.1, v[0] * 0.9])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
