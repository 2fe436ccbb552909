"""Number formatting and markdown tables shared by the claims and the report writer."""

from __future__ import annotations

import math
import re

__all__ = ["NUMBER_RE", "fmt", "fmt_percent", "markdown_table"]

#: Numbers in a table cell: what the tests parse (no digits appear in the cells' words).
NUMBER_RE = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def fmt(x, sig: int = 4) -> str:
    """x with ``sig`` significant digits; 'n/a' for None or NaN."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):.{sig}g}"


def fmt_percent(x) -> str:
    """A signed percentage, '+8.711 %'; 'n/a' for None or NaN."""
    if x is None or not math.isfinite(float(x)):
        return "n/a"
    return f"{float(x):+.4g} %"


def markdown_table(rows, header) -> str:
    """A markdown table of ``rows`` (sequences of cells) under ``header``; a '|' inside a cell
    is written as '/'."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(c).replace("|", "/") for c in r) + " |")
    return "\n".join(out)
