#!/usr/bin/env python3
"""Compare two numbers.json files of ``pinmm reproduce``, key by key.

    python tools/compare_numbers.py OLD NEW [--rtol 1e-12] [--atol 0] [--ignore KEY ...]

Every leaf of OLD (a number, string, bool or null, addressed by its path of keys and list
indices, e.g. ``example1.exact.change_percent.y`` or ``sweep.peaks.theta1.time_with[0][1]``)
must be in NEW with an equal value: numbers within ``rtol`` relative (|new - old| <=
max(rtol max(|old|, |new|), atol); NaN equals NaN; ``atol`` 0 unless given, e.g. for values
that are rounding noise such as an end-effector error of 1e-15 m), anything else exactly. Keys only in NEW are
listed as added and are allowed. Measured wall times (``timings_s`` and every ``wall_time``)
differ from run to run and are ignored by default; ``--ignore`` adds key names or paths.

Prints every differing, missing and added key; exits 1 if any value of OLD differs or is
missing, 0 otherwise (2 for an unreadable file).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

DEFAULT_IGNORE = ("timings_s", "wall_time")


def leaves(doc, path=""):
    """(path, value) of every leaf of a JSON document; an empty list or dict is a leaf."""
    if isinstance(doc, dict) and doc:
        for k, v in doc.items():
            yield from leaves(v, f"{path}.{k}" if path else str(k))
    elif isinstance(doc, list) and doc:
        for i, v in enumerate(doc):
            yield from leaves(v, f"{path}[{i}]")
    else:
        yield path, doc


def _ignored(path: str, ignore) -> bool:
    parts = path.replace("[", ".[").split(".")
    return any(path == ig or path.startswith(ig + ".") or path.startswith(ig + "[")
               or ig in parts for ig in ignore)


def _equal(a, b, rtol: float, atol: float = 0.0) -> bool:
    num = (int, float)
    if isinstance(a, bool) or isinstance(b, bool) or not (isinstance(a, num)
                                                          and isinstance(b, num)):
        return a == b and type(a) is type(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= max(rtol * max(abs(a), abs(b)), atol)


def compare(old: dict, new: dict, rtol: float = 1e-12, ignore=DEFAULT_IGNORE,
            atol: float = 0.0):
    """(differing, missing, added): lists of (path, old value, new value) / paths."""
    o = {p: v for p, v in leaves(old) if not _ignored(p, ignore)}
    n = {p: v for p, v in leaves(new) if not _ignored(p, ignore)}
    differing = [(p, o[p], n[p]) for p in o if p in n and not _equal(o[p], n[p], rtol, atol)]
    missing = [p for p in o if p not in n]
    added = [p for p in n if p not in o]
    return differing, missing, added


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--rtol", type=float, default=1e-12,
                    help="relative tolerance of numbers (default 1e-12)")
    ap.add_argument("--atol", type=float, default=0.0,
                    help="absolute tolerance of numbers (default 0: relative only)")
    ap.add_argument("--ignore", nargs="*", default=[],
                    help="more key names or paths to ignore (timings_s and wall_time always)")
    args = ap.parse_args(argv)
    for name in ("rtol", "atol"):
        value = getattr(args, name)
        if not (value >= 0 and math.isfinite(value)):
            print(f"compare_numbers: error: --{name} = {value} must be finite and >= 0",
                  file=sys.stderr)
            return 2
    docs = []
    for path in (args.old, args.new):
        try:
            with open(path) as fh:
                docs.append(json.load(fh))
        except (OSError, ValueError) as exc:
            print(f"compare_numbers: error: cannot read {path}: {exc}", file=sys.stderr)
            return 2
    differing, missing, added = compare(*docs, rtol=args.rtol,
                                        ignore=(*DEFAULT_IGNORE, *args.ignore), atol=args.atol)
    for p, a, b in differing:
        rel = ""
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and a:
            rel = f" (relative {abs(b - a) / abs(a):.3g})"
        print(f"differs: {p}: {a!r} -> {b!r}{rel}")
    for p in missing:
        print(f"missing: {p}")
    for p in added:
        print(f"added: {p}")
    n_old = sum(1 for p, _ in leaves(docs[0]) if not _ignored(p, (*DEFAULT_IGNORE,
                                                                    *args.ignore)))
    print(f"{len(differing)} differing, {len(missing)} missing, {len(added)} added of "
          f"{n_old} compared values (rtol {args.rtol:g}, atol {args.atol:g}; ignored: "
          f"{', '.join((*DEFAULT_IGNORE, *args.ignore))})")
    return 1 if differing or missing else 0


if __name__ == "__main__":
    sys.exit(main())
