"""Roads from text specifications (the CLI's ``--road``) and from ``to_dict()`` dicts.

Specification grammar: one or more parts joined by ``+`` (their sum); a part is a kind followed
by ``:``-separated ``key=value`` options::

    flat
    harmonic:U0=0.03:wavelength=0.3[:phase=0]            U0, wavelength [m], phase [rad]
    iso8608[:<class A-H>][:seed=0][:n_min=0.05][:n_max=10][:n_harmonics=2000]
            [:max_harmonics=100000]                       (the limit on n_harmonics)
    iso8608:Gd0=1e-4[:seed=..][...]                       Gd0 [m^3] instead of a class
    bump:height=0.05:length=0.5[:at=0]                    half-cosine bump [m]
    ramp:height=0.05:length=0.5[:at=0]                    smooth step [m]
    csv:<path>[:max_bytes=N][:max_samples=N]              measured profile (X,U lines [m])

e.g. ``"harmonic:U0=0.03:wavelength=0.3+bump:height=0.05:length=0.5:at=2"``. Whitespace around
``+`` is ignored. ``+`` separates parts only where the text after it starts with a kind name
(so ``1e+3`` and most paths containing ``+`` are safe); everything after ``csv:`` up to such a
``+`` is the path, less trailing ``:max_bytes=N`` / ``:max_samples=N`` options (the limits of
:meth:`pinmm.road.MeasuredRoad.from_csv`).
"""

from __future__ import annotations

import math
import re

from ..errors import InputError, PinmmError
from .base import Road, RoadSum
from .harmonic import FlatRoad, HarmonicRoad, HarmonicSumRoad
from .iso8608 import ISO8608_CLASSES, ISO8608Road
from .measured import MeasuredRoad
from .shapes import Bump, Ramp

__all__ = ["road_from_spec", "road_from_dict", "ROAD_SPEC_HELP", "ROAD_TYPES"]

#: to_dict() "type" -> class
ROAD_TYPES = {cls.kind: cls for cls in (HarmonicRoad, HarmonicSumRoad, FlatRoad, ISO8608Road,
                                        MeasuredRoad, Bump, Ramp, RoadSum)}

# kind -> {key: (parser, required, unit)}
_FLOAT, _INT = "number", "integer"
_SPEC_KEYS = {
    "flat": {},
    "harmonic": {"U0": (_FLOAT, True, "m"), "wavelength": (_FLOAT, True, "m"),
                 "phase": (_FLOAT, False, "rad")},
    "iso8608": {"seed": (_INT, False, ""), "n_min": (_FLOAT, False, "cycles/m"),
                "n_max": (_FLOAT, False, "cycles/m"), "n_harmonics": (_INT, False, ""),
                "Gd0": (_FLOAT, False, "m^3"), "max_harmonics": (_INT, False, "")},
    "bump": {"height": (_FLOAT, True, "m"), "length": (_FLOAT, True, "m"),
             "at": (_FLOAT, False, "m")},
    "ramp": {"height": (_FLOAT, True, "m"), "length": (_FLOAT, True, "m"),
             "at": (_FLOAT, False, "m")},
    "csv": {},
}
_KINDS = tuple(_SPEC_KEYS)

#: One-paragraph help for the CLI's --road option.
ROAD_SPEC_HELP = (
    "road profile: 'flat', 'harmonic:U0=<m>:wavelength=<m>[:phase=<rad>]', "
    "'iso8608[:<class A-H>][:seed=<int>][:n_min=<cycles/m>][:n_max=<cycles/m>]"
    "[:n_harmonics=<int>][:max_harmonics=<int>]' or 'iso8608:Gd0=<m^3>[:...]', "
    "'bump:height=<m>:length=<m>[:at=<m>]', 'ramp:height=<m>:length=<m>[:at=<m>]', "
    "'csv:<path>[:max_bytes=<int>][:max_samples=<int>]' (lines 'X,U' in m); join parts with '+' to add them, e.g. "
    "'harmonic:U0=0.03:wavelength=0.3+bump:height=0.05:length=0.5:at=2'")

# a '+' that separates parts: followed by a kind name (then ':', '+' or the end), by another
# '+' or by the end (the last two make an empty part, which is refused)
# a trailing limit of a csv part: ':max_bytes=N' or ':max_samples=N'
_CSV_LIMIT = re.compile(r":\s*(max_bytes|max_samples)\s*=\s*(\d+)\s*$")
_SPLIT = re.compile(r"\+(?=\s*(?:(?:" + "|".join(_KINDS) + r")\s*(?::|\+|$)|\+|$))")


def _allowed(kind: str) -> str:
    keys = _SPEC_KEYS[kind]
    if kind == "iso8608":
        return ("an optional class (one of " + ", ".join(ISO8608_CLASSES) + ") and keys "
                + ", ".join(_key_help(k, t, u) for k, (t, _, u) in keys.items()))
    if kind == "csv":
        return "a path: csv:<path>[:max_bytes=<int>][:max_samples=<int>]"
    if not keys:
        return "no options"
    return "keys " + ", ".join(_key_help(k, t, u) + ("" if req else " (optional)")
                               for k, (t, req, u) in keys.items())


def _key_help(key: str, kind: str, unit: str) -> str:
    return f"{key}=<{kind}{' ' + unit if unit else ''}>"


def road_from_spec(text) -> Road:
    """Build a road from a text specification (grammar in the module docstring).

    Raises:
        InputError: an unknown kind, key or class, a value that is not a number/integer, a
            missing or repeated key, an empty part, or a value the road refuses; the message
            names the bad part and lists what is allowed.
    """
    if not isinstance(text, str):
        raise InputError(f"road spec must be a string, got {text!r}; {ROAD_SPEC_HELP}")
    if not text.strip():
        raise InputError(f"road spec is empty; {ROAD_SPEC_HELP}")
    parts = _SPLIT.split(text.strip())
    for i, p in enumerate(parts):
        if not p.strip():
            raise InputError(f"road spec {text!r}: part {i + 1} of {len(parts)} is empty (a "
                             f"leading, trailing or doubled '+'); {ROAD_SPEC_HELP}")
    roads = [_part(p, text) for p in parts]
    return roads[0] if len(roads) == 1 else RoadSum(tuple(roads))


def _part(part: str, text: str) -> Road:
    where = f"road spec part {part!r}" + (f" of {text!r}" if part != text.strip() else "")
    kind, _, rest = part.strip().partition(":")
    kind = kind.strip()
    if kind not in _SPEC_KEYS:
        raise InputError(f"{where}: unknown road kind {kind!r}; allowed kinds: "
                         f"{', '.join(_KINDS)} ({ROAD_SPEC_HELP})")
    if kind == "csv":
        path, limits = rest.strip(), {}
        while (m := _CSV_LIMIT.search(path)) is not None:
            key = m.group(1)
            if key in limits:
                raise InputError(f"{where}: key {key!r} given twice")
            limits[key] = int(m.group(2))
            path = path[:m.start()].rstrip()
        if not path:
            raise InputError(f"{where}: the csv road needs a path: csv:<path>")
        try:
            return MeasuredRoad.from_csv(path, **limits)
        except PinmmError as exc:
            raise InputError(f"{where}: {exc}") from None
    keys = _SPEC_KEYS[kind]
    kwargs: dict = {}
    fields = rest.split(":") if rest else []
    if ":" in part and not rest.strip():
        raise InputError(f"{where}: nothing after ':'; {kind} takes {_allowed(kind)}")
    for i, field in enumerate(fields):
        field = field.strip()
        if not field:
            raise InputError(f"{where}: empty option (a doubled ':' or a trailing ':'); {kind} "
                             f"takes {_allowed(kind)}")
        key, eq, value = field.partition("=")
        key, value = key.strip(), value.strip()
        if not eq:
            if kind == "iso8608" and i == 0:
                if key.upper() not in ISO8608_CLASSES:
                    raise InputError(f"{where}: road class {key!r} is not one of "
                                     f"{', '.join(ISO8608_CLASSES)}; iso8608 takes "
                                     f"{_allowed(kind)}")
                kwargs["road_class"] = key.upper()
                continue
            raise InputError(f"{where}: option {field!r} is not key=value; {kind} takes "
                             f"{_allowed(kind)}")
        if key not in keys:
            raise InputError(f"{where}: unknown key {key!r}; {kind} takes {_allowed(kind)}")
        if key in kwargs:
            raise InputError(f"{where}: key {key!r} given twice")
        kwargs[key] = _value(where, key, value, keys[key][0])
    missing = [k for k, (_, req, _u) in keys.items() if req and k not in kwargs]
    if missing:
        raise InputError(f"{where}: missing {', '.join(missing)}; {kind} takes {_allowed(kind)}")
    if kind == "iso8608" and "Gd0" in kwargs:
        if "road_class" in kwargs:
            raise InputError(f"{where}: give a road class or Gd0, not both")
        kwargs["road_class"] = None
    try:
        return _BUILD[kind](**kwargs)
    except PinmmError as exc:
        raise InputError(f"{where}: {exc}") from None


def _value(where: str, key: str, value: str, kind: str):
    if kind == _INT:
        if not re.fullmatch(r"[+-]?\d+", value):
            raise InputError(f"{where}: {key} = {value!r} is not an integer")
        return int(value)
    try:
        x = float(value)
    except ValueError:
        raise InputError(f"{where}: {key} = {value!r} is not a number") from None
    if not math.isfinite(x):
        raise InputError(f"{where}: {key} = {value!r} is not finite")
    return x


_BUILD = {"flat": FlatRoad, "harmonic": HarmonicRoad, "iso8608": ISO8608Road, "bump": Bump,
          "ramp": Ramp}


def road_from_dict(d) -> Road:
    """The road that ``road.to_dict()`` describes (``road_from_dict(r.to_dict()) == r``).

    Args:
        d: the dict, with ``"type"`` (one of :data:`ROAD_TYPES`) and the road's own fields in
            SI units (e.g. ``{"type": "harmonic", "U0": 0.03, "wavelength": 0.3, "phase": 0}``,
            U0 and wavelength [m], phase [rad]).

    Raises:
        InputError: not a dict, an unknown ``"type"`` (the message lists the known ones) or
            arguments the road refuses.
    """
    if not isinstance(d, dict) or "type" not in d:
        raise InputError(f"a road dict must be a dict with a 'type' key (one of "
                         f"{', '.join(ROAD_TYPES)}), got {d!r}")
    kind = d["type"]
    if kind not in ROAD_TYPES:
        raise InputError(f"road dict type {kind!r} is unknown; known types: "
                         f"{', '.join(ROAD_TYPES)}")
    args = {k: v for k, v in d.items() if k != "type"}
    try:
        if kind == "sum":
            if set(args) != {"parts"} or not isinstance(args["parts"], list):
                raise InputError(f"a 'sum' road dict needs exactly a list 'parts', got {d!r}")
            return RoadSum(tuple(road_from_dict(p) for p in args["parts"]))
        return ROAD_TYPES[kind](**args)
    except TypeError as exc:
        raise InputError(f"road dict {d!r} has the wrong keys for type {kind!r}: {exc}") \
            from None
    except PinmmError as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"road dict of type {kind!r}: {exc}") from None
