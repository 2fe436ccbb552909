"""Input validation shared by the public functions (private).

* :func:`as_vector`, :func:`vectors`, :func:`as_scalar`: numbers in, finite float arrays out,
  or an :class:`InputError` naming the argument, what was given and what was expected
  (with units for the generalized coordinates q = [x, y, psi, theta1, theta2] and friends, and
  for the 3 + n coordinates [x, y, psi, theta1 .. theta_n] of an arm with n = 3 joints).
* :func:`check_output_path`, :func:`output_path`: the one rule for every file pinmm writes.
  pinmm never creates folders: a missing folder is an :class:`OutputError` naming the first
  missing one, an empty or non-path value an :class:`InputError`, and any failure while
  writing an :class:`OutputError` (an ``OSError``) naming the file.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import numbers
import os
from pathlib import Path

import numpy as np

from .errors import InputError, MissingDependencyError, OutputError, PinmmError
from .params import Params

_F64 = np.dtype(np.float64)
_ND = np.ndarray

#: Units of the vectors whose names the public API uses throughout (see MODEL.md: the minimal
#: coordinates q = [x, y, psi, theta1, theta2], their rates and generalized forces; the vehicle
#: state (y, psi, dy, dpsi) of ``simulate(y0=...)`` and of the linear model).
VECTOR_UNITS = {
    ("q", 5): "m, m, rad, rad, rad",
    ("qd", 5): "m/s, m/s, rad/s, rad/s, rad/s",
    ("qdd", 5): "m/s^2, m/s^2, rad/s^2, rad/s^2, rad/s^2",
    ("tau", 5): "N, N, N m, N m, N m",
    ("q", 6): "m, m, rad, rad, rad, rad",
    ("qd", 6): "m/s, m/s, rad/s, rad/s, rad/s, rad/s",
    ("qdd", 6): "m/s^2, m/s^2, rad/s^2, rad/s^2, rad/s^2, rad/s^2",
    ("tau", 6): "N, N, N m, N m, N m, N m",
    ("y0", 4): "m, rad, m/s, rad/s",
    ("dx", 4): "m, rad, m/s, rad/s",
    ("du", 4): "m, m, m/s, m/s",
}


def _expected(name: str, size: int, units: str | None) -> str:
    """'an array of 5 numbers [m, m, rad, rad, rad]' (the units when known)."""
    units = units if units is not None else VECTOR_UNITS.get((name, size))
    return f"an array of {size} numbers" + (f" [{units}]" if units else "")


def _given(value) -> str:
    text = repr(value.tolist() if isinstance(value, np.ndarray) else value)
    return text if len(text) <= 120 else text[:117] + "..."


def vectors(a, b, c, names: tuple[str, str, str], size: int = 5):
    """Validate three vectors of ``size`` numbers at once (the hot path of the dynamics calls;
    size 3 + n for the coordinates of an arm with n joints, 5 for the paper's).

    Fast path: float64 arrays of shape (size,) whose sum is finite (a NaN or inf anywhere
    makes the sum non-finite; a finite sum that overflows falls back to the full check)."""
    shape = (size,)
    if (type(a) is _ND and type(b) is _ND and type(c) is _ND and a.dtype is _F64
            and b.dtype is _F64 and c.dtype is _F64 and a.shape == shape and b.shape == shape
            and c.shape == shape):
        s = sum(a.tolist()) + sum(b.tolist()) + sum(c.tolist())
        if s - s == 0.0:
            return a, b, c
    return (as_vector(a, names[0], size), as_vector(b, names[1], size),
            as_vector(c, names[2], size))


def as_vector(value, name: str, size: int, units: str | None = None) -> np.ndarray:
    """Return ``value`` as a finite float array of shape ``(size,)`` or raise InputError.

    The message names the argument, its expected size and units (``units``, e.g.
    ``"m, m, rad, rad, rad"``; by default those of ``VECTOR_UNITS`` for the usual names) and
    what was given, e.g. "q must be an array of 5 numbers [m, m, rad, rad, rad], got None"."""
    if type(value) is _ND and value.dtype is _F64 and value.shape == (size,):
        s = sum(value.tolist())  # fast path: NaN/inf make the sum non-finite
        if s - s == 0.0:
            return value
    expected = f"{name} must be {_expected(name, size, units)}"
    if value is None or isinstance(value, (str, bytes, dict, set)):
        raise InputError(f"{expected}, got {_given(value)}")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{expected}, got {_given(value)}") from None
    if arr.ndim == 0:
        raise InputError(f"{expected}, got the single number {_given(value)}")
    if arr.shape != (size,):
        raise InputError(f"{name} must have shape ({size},), got shape {arr.shape}: "
                         f"{_given(value)} (expected {_expected(name, size, units)})")
    if not np.all(np.isfinite(arr)):
        bad = [i for i in range(size) if not math.isfinite(arr[i])]
        raise InputError(f"{name} must be finite, got {arr.tolist()} (non-finite at index {bad})")
    return arr


def as_scalar(value, name: str) -> float:
    """Return ``value`` as a finite float or raise InputError."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a finite number, got {value!r}") from exc
    except OverflowError as exc:  # float(10**400)
        raise InputError(f"{name} must be finite, got an integer too large for a float") from exc
    if not math.isfinite(x):
        raise InputError(f"{name} must be finite, got {x}")
    return x


def check_output_path(path, what: str = "output file") -> Path:
    """Check that the file ``path`` can be written, creating nothing; return it as a Path.

    Raises:
        InputError: ``path`` is not a str or os.PathLike, is empty or ends with a separator.
        OutputError: ``path`` is a folder, a folder on the way is missing (the message names
            the first missing one: pinmm never creates folders) or is a file, or the folder or
            the existing file is not writable.
    """
    try:
        raw = os.fspath(path)
    except TypeError:
        raise InputError(f"the {what} path {path!r} is invalid: must be a str or os.PathLike") \
            from None
    if isinstance(raw, bytes):
        raw = os.fsdecode(raw)
    if not raw.strip():
        raise InputError(f"the {what} path {raw!r} is empty: give a file name")
    if raw.endswith(("/", os.sep)):
        raise InputError(f"the {what} path {raw!r} ends with a separator: give a file name")
    p = Path(raw)
    head = f"cannot write the {what} {raw!r}"
    if p.is_dir():
        raise OutputError(f"{head}: it is a folder; give a file name")
    parent = p.parent
    if not parent.is_dir():
        # walk up to the deepest ancestor that exists; the one below it is the first missing
        missing = parent
        while not missing.parent.exists() and missing.parent != missing:
            missing = missing.parent
        above = missing.parent
        if missing.exists() or not above.is_dir():
            blocker = missing if missing.exists() else above
            raise OutputError(f"{head}: {str(blocker)!r} is a file, not a folder")
        raise OutputError(f"{head}: the folder {str(missing)!r} does not exist (pinmm does "
                          "not create folders: create it first)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{head}: the folder {str(parent)!r} is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputError(f"{head}: the file exists and is not writable")
    return p


@contextlib.contextmanager
def output_path(path, what: str = "output file"):
    """Context manager for writing one file: yield ``path`` as a Path checked by
    :func:`check_output_path` (no folder is created), and turn any ``OSError`` raised while
    writing into an :class:`OutputError` naming the file.

    >>> with output_path("/no/such/folder/r.csv", "CSV file") as p:  # doctest: +ELLIPSIS
    ...     p.write_text("x")
    Traceback (most recent call last):
    ...
    pinmm.errors.OutputError: cannot write the CSV file ...: the folder '/no' does not exist ...
    """
    p = check_output_path(path, what)
    try:
        yield p
    except PinmmError:  # already says what went wrong (e.g. ModelFileNotFoundError)
        raise
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(p)!r}: {exc.strerror or exc}") from exc


def _short_repr(value, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def positive_values(values, name: str, unit: str) -> np.ndarray:
    """``values`` (e.g. speeds [m/s]) flattened to a float array of finite numbers > 0 in
    ``unit`` (else InputError naming ``name``, the offending entries and the limit)."""
    try:
        raw = np.asarray(values)
    except (TypeError, ValueError):  # ragged nesting
        raise InputError(f"{name} = {_short_repr(values)} is invalid: must be an array of numbers "
                         f"[{unit}] (finite and > 0 {unit})") from None
    if raw.dtype.kind not in "iufO":
        raise InputError(f"{name} = {_short_repr(values)} is invalid: must be numbers [{unit}] "
                         f"(finite and > 0 {unit}), got dtype {raw.dtype}")
    try:
        if raw.dtype.kind == "O" and not all(
                isinstance(x, (numbers.Real, np.integer, np.floating))
                and not isinstance(x, (bool, np.bool_)) for x in raw.ravel()):
            raise TypeError
        arr = np.asarray(raw, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} = {_short_repr(values)} is invalid: must be numbers [{unit}] "
                         f"(finite and > 0 {unit})") from None
    if arr.size == 0:
        raise InputError(f"{name} is empty: give at least one value > 0 {unit}")
    bad = np.flatnonzero(~(np.isfinite(arr) & (arr > 0)))
    if bad.size:
        shown = ", ".join(f"{name}[{i}] = {float(arr[i])!r}" for i in bad[:5])
        more = f" (and {bad.size - 5} more)" if bad.size > 5 else ""
        raise InputError(f"{shown}{more} is invalid: every entry of {name} must be finite and "
                         f"> 0 {unit}")
    return arr


def params_or_default(params):
    """``params`` if it is a :class:`pinmm.Params`, Table I when None; else InputError."""
    if params is None:
        return Params()
    if not isinstance(params, Params):
        raise InputError(f"params must be a pinmm.Params, got {type(params).__name__}")
    return params


# ------------------------------------------------------------------- sizes and sampling
def _count_text(count: float) -> str:
    """An integer count as digits below 1e6, else in %.4g form ('1e+09')."""
    if math.isfinite(count) and abs(count) < 1e6 and float(count).is_integer():
        return str(int(count))
    return f"{count:.4g}"


def _bytes_text(nbytes: float) -> str:
    """A memory size with a decimal prefix: '14 GB', '320 MB', '12 kB'."""
    for scale, unit in ((1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.3g} bytes"


def check_size(count, limit, what: str, *, limit_name: str, cli: str | None = None,
               subject: str = "this input", detail: str = "", bytes_each: float | None = None,
               alternative: str = "") -> None:
    """The one rule for every size a user can set (harmonics, samples, profile rows and bytes,
    grid points, speeds, runs): refuse ``count`` items beyond ``limit`` BEFORE anything of that
    size is allocated, with the estimate and the option that raises the limit.

    Args:
        count: the estimated number of items (a number, possibly huge or inf) [-].
        limit: the largest number allowed [-] (an integer >= 1, or None: no limit).
        what: what is counted, plural (e.g. ``"harmonics"``, ``"samples"``).
        limit_name: the API keyword that raises the limit (e.g. ``"max_harmonics"``).
        cli: how the command line raises it (e.g. ``"--max-samples N"``), or None.
        subject: what would hold the items (e.g. ``"the ISO 8608 road"``).
        detail: how the count was estimated (e.g. ``"t_end / dt = 10 / 1e-07 s"``), or "".
        bytes_each: the estimated memory per item [bytes] (the message then gives the total),
            or None.
        alternative: another way out, appended to the advice (e.g. ``" or dt"``).

    Raises:
        InputError: ``count > limit``, or ``limit`` is not an integer >= 1 (naming
            ``limit_name``).

    >>> check_size(1e9, 100_000, "harmonics", limit_name="max_harmonics", bytes_each=200)
    Traceback (most recent call last):
    ...
    pinmm.errors.InputError: this input would hold 1e+09 harmonics, about 200 GB, more than \
the limit max_harmonics = 100000: raise max_harmonics if you mean it
    """
    if limit is None:
        return
    if isinstance(limit, bool) or not isinstance(limit, numbers.Integral) or limit < 1:
        raise InputError(f"{limit_name} = {limit!r} is invalid: must be an integer >= 1")
    try:
        n = float(count)
    except OverflowError:  # an int beyond floating point
        n = math.inf
    if n <= limit:
        return
    mem = f", about {_bytes_text(n * bytes_each)}" if bytes_each and math.isfinite(n) else ""
    how = limit_name + (f" (command line: {cli})" if cli else "")
    raise InputError(f"{subject} would hold {_count_text(n)} {what}"
                     f"{f' ({detail})' if detail else ''}{mem}, more than the limit "
                     f"{limit_name} = {limit}: raise {how}{alternative} if you mean it")


def check_resolved(frequency: float, dt: float, what: str, fix: str) -> None:
    """The one sampling rule: a motion at ``frequency`` [Hz] must lie at or below the
    sampling's Nyquist frequency 1 / (2 dt) [Hz], else its response cannot be represented
    (and an integrator would grind through it).

    Args:
        frequency: the highest frequency [Hz] the input excites, with how it was computed in
            ``what``.
        dt: the output sampling interval [s] (> 0).
        what: how ``frequency`` arises, e.g. ``"the road excites the vehicle at f = v /
            wavelength = 0.3 / 1e-09"`` (the message appends ``= <f> Hz``).
        fix: the advice, e.g. ``"a longer wavelength"`` (appended after ``use dt <= ... s
            or``).

    Raises:
        InputError: ``frequency > 1 / (2 dt)``, the message giving both and the largest dt.
    """
    nyquist = 0.5 / dt
    if not frequency > nyquist:
        return
    dt_max = 0.5 / frequency
    raise InputError(f"{what} = {frequency:.4g} Hz, above the sampling's Nyquist frequency "
                     f"1 / (2 dt) = {nyquist:.4g} Hz: the response cannot be represented; use "
                     f"dt <= {dt_max:.3g} s or {fix}")


def optional_import(module: str, extra: str, purpose: str):
    """Import the optional package ``module`` on first use.

    Args:
        module: the package to import, e.g. ``"mujoco"``.
        extra: pinmm's optional extra that installs it, e.g. ``"mujoco"`` (``pinmm[mujoco]``).
        purpose: what needs it, for the message, e.g. ``"loading the MJCF in MuJoCo"``.

    Raises:
        MissingDependencyError: (an ImportError) the package is not installed or fails to
            import; the message names it, the purpose and the extra to install.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependencyError(
            f"{purpose} needs the optional package {module!r}, which is not importable "
            f"({exc}): pip install \"pinmm[{extra}]\"") from exc
