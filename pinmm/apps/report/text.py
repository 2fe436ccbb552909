"""Number formatting, markdown tables and short stop reasons shared by the claims and the
report writer."""

from __future__ import annotations

import math
import re

__all__ = ["NUMBER_RE", "fmt", "fmt_percent", "fmt_probability", "fmt_floor", "markdown_table",
           "short_reason"]

#: Numbers in a table cell: what the tests parse (no digits appear in the cells' words).
NUMBER_RE = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def fmt(x, sig: int = 4) -> str:
    """x with ``sig`` significant digits; 'n/a' for None or NaN."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):.{sig}g}"


def fmt_percent(x) -> str:
    """``x`` as a signed percentage, '+8.711 %'; 'n/a' for None or NaN."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):+.4g} %"


def fmt_probability(p, floor: float, sig: int = 3) -> str:
    """A probability ``p`` [-] with ``sig`` significant digits, or "< ``floor``" (e.g.
    "< 1e-9") when it lies below ``floor`` [-], exact zeros included; 'n/a' for None or
    NaN."""
    if p is None or not math.isfinite(float(p)):
        return "n/a"
    return f"< {fmt_floor(floor)}" if float(p) < floor else fmt(p, sig)


def fmt_floor(x: float) -> str:
    """A threshold ``x`` (any unit) as one writes it: "1e-9", "1e-12", "0.01"."""
    return re.sub(r"e([-+])0*(\d)", lambda m: "e" + m.group(1).replace("+", "") + m.group(2),
                  f"{float(x):g}")


def markdown_table(rows, header) -> str:
    """A markdown table of ``rows`` (sequences of cells) under ``header``; a '|' inside a cell
    is written as '/'."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "/") for c in r) + " |")
    return "\n".join(out)


#: A leading "impasse at t = 10.9 s: " / "stopped near t = 11.46 s: " of a result's message
#: (the table gives the time in its own column).
_WHEN = re.compile(r"^[A-Za-z ]*\bt = [-+0-9.e]+ s:\s*")
#: The end of a message's first sentence: a full stop followed by a capital letter.
_SENTENCE_END = re.compile(r"\.\s+(?=[A-Z])")
#: A parenthetical aside at the end of a sentence, e.g. "(|l1 - l2|, l1 + l2)".
_TRAILING_ASIDE = re.compile(r"\s*\([^()]*\)\s*$")


def short_reason(message: str) -> str:
    """The reason of a :class:`pinmm.SimulationResult`'s ``message`` in one sentence: its first
    sentence, without a leading "... t = T s: " (the stop time) and a trailing parenthetical
    aside, capitalised and ending with a full stop ("" for an empty message)."""
    text = _SENTENCE_END.split(str(message).strip(), maxsplit=1)[0].strip().rstrip(".")
    short = _TRAILING_ASIDE.sub("", _WHEN.sub("", text)).strip()
    if not short:
        short = text
    return (short[:1].upper() + short[1:] + ".") if short else ""
