"""The design page's text: the error line, the linear model's banners (where the linear
picture does not hold) and the time-domain run's line, and the table of modes, as HTML."""

from __future__ import annotations

import html
import math

from .panels import DesignPanels

__all__ = ["fmt", "modes_html", "banner_html"]


def fmt(x: float, digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits, "-" for None or a non-finite value.

    Args:
        x: the number (any unit).
        digits: significant digits.
    """
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def modes_html(d: DesignPanels) -> str:
    """The coupled and vehicle-alone modes of ``d`` (a :class:`DesignPanels`) as an HTML table:
    natural frequency [Hz], damping ratio [-], critical speed [m/s], dominant coordinate."""
    def rows(m, label):
        if m is None:
            return f"<tr><td colspan='5'>{html.escape(label)}: no operating point</td></tr>"
        out = []
        for k in range(m.natural_frequencies.size):
            out.append(f"<tr><td>{html.escape(label)} {k + 1} ({m.dominant[k]})</td>"
                       f"<td>{fmt(m.natural_frequencies[k])}</td>"
                       f"<td>{fmt(m.damping_ratios[k], 3)}</td>"
                       f"<td>{fmt(m.critical_speeds[k], 3)}</td></tr>")
        return "".join(out)
    return ("<table id='pinmm-modes' style='width:100%;font-size:0.8em;border-collapse:collapse'>"
            "<tr style='text-align:left'><th>mode</th><th>f_n [Hz]</th><th>zeta [-]</th>"
            "<th>v_crit [m/s]</th></tr>"
            + rows(d.modes, "coupled") + rows(d.modes_alone, "vehicle alone") + "</table>")


def banner_html(d: DesignPanels | None, error: str | None, run_text: str,
                element_id: str) -> str:
    """The error line, the linear model's banners (when ``d`` is given) and the time-domain
    run's line, in a div of id ``element_id`` (each id once on the page).

    Args:
        d: the panels whose banners are shown, or None.
        error: the error line, or None.
        run_text: the time-domain run's line ("" for none).
        element_id: the div's HTML id.
    """
    parts = []
    if error:
        parts.append(f"<div class='pinmm-error' style='background:#fde2e1;color:#8a1c14;"
                     f"padding:6px;border-radius:4px;margin-bottom:4px'><b>error:</b> "
                     f"{html.escape(error)}</div>")
    if d is not None:
        for kind, text in d.banners:
            parts.append(f"<div class='pinmm-banner' data-kind='{kind}' style='background:#fff3cd;"
                         f"color:#664d03;padding:6px;border-radius:4px;margin-bottom:4px'>"
                         f"<b>{html.escape(kind)}:</b> {html.escape(text)}</div>")
        if not d.banners:
            parts.append("<div class='pinmm-ok' style='color:#0f5132;font-size:0.85em'>linear "
                         "picture holds: both wheels stay loaded, no impasse, target in reach"
                         "</div>")
    if run_text:
        parts.append(f"<div id='pinmm-run' style='font-size:0.8em;color:#444'>"
                     f"{html.escape(run_text)}</div>")
    return f"<div id='{element_id}'>" + "".join(parts) + "</div>"
