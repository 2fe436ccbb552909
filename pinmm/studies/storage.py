"""The results of a parameter study: a CSV table, its spec beside it, and a Parquet copy.

Files (``path`` the CSV table, e.g. ``study.csv``):

- ``path``: a plain CSV table (UTF-8, one physical line per row) that ``pandas.read_csv(path)``
  reads as it is: line 1 is the header (``run``, the grid keys, the outputs, ``status``,
  ``message``), then one line per finished run. While the study runs each finished run is
  appended (and flushed) as soon as it ends, in the order the runs finish: a crash loses at
  most the runs in flight. When the study ends, the table is rewritten sorted by run (an
  atomic replace), so identical studies write identical files whatever the executor. Floats
  are written with ``repr`` (they read back bit for bit; grid ranges hold short decimals,
  :mod:`pinmm.studies.spec`); an empty cell is a value that could not be computed.
- ``path`` + ``.json`` (the spec file, e.g. ``study.csv.json``): ``{"hash": ..., "spec":
  {...}}``, the canonical spec and its hash (:func:`pinmm.studies.spec.spec_hash`), written
  (atomically) before the table: a table is only resumed by the same spec.

A resumed study reads the complete lines, drops an incomplete last line (a line without its
newline: the write in flight at a crash) and truncates the file there, and runs only the
missing runs. Read a table with its column types with :func:`read_study` (or
``pandas.read_csv(path)``).

The Parquet copy (``path`` with the suffix ``.parquet``, when pyarrow is installed) holds the
same table with its column types; it is rewritten atomically (at most every
``PARQUET_INTERVAL`` seconds while the study runs, and at its end).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import csv
import io
import json
import os
import time
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path


from .._checks import check_output_path
from ..errors import InputError, OutputError
from .outputs import parse_outputs
from .spec import spec_diff

if TYPE_CHECKING:  # pandas itself is imported on first use (start-up cost)
    import pandas

__all__ = ["Column", "StudyFile", "read_study", "to_frame", "table_columns", "spec_path",
           "HEADER_PREFIX", "SPEC_SUFFIX", "PARQUET_INTERVAL", "HAVE_PYARROW"]

#: The first line of a study table written by pinmm before the spec moved beside it (such a
#: table is refused for resuming; :func:`read_study` still reads it).
HEADER_PREFIX = "# pinmm study "
#: Appended to the table's file name for its spec file (``study.csv`` -> ``study.csv.json``).
SPEC_SUFFIX = ".json"
#: Minimum interval [s] between two rewrites of the Parquet copy while a study runs.
PARQUET_INTERVAL = 2.0
#: True when pyarrow (and so the Parquet copy) is available.
HAVE_PYARROW = find_spec("pyarrow") is not None

_DTYPES = {"float": "float64", "int": "int64", "bool": "bool", "nfloat": "Float64",
           "nint": "Int64", "str": "string"}


@dataclass(frozen=True)
class Column:
    """A column of the table: ``name`` and ``kind``: "float", "int", "bool" (grid keys, never
    empty), "nfloat", "nint" (outputs, possibly empty) or "str"."""

    name: str
    kind: str

    def format(self, value) -> str:
        """The CSV cell of ``value`` (empty for None; floats by repr)."""
        if value is None:
            return ""
        if self.kind in ("float", "nfloat"):
            return repr(float(value))
        if self.kind == "str":
            return " ".join(str(value).splitlines())
        return str(value)

    def parse(self, text: str):
        """The value of the CSV cell ``text`` (None for an empty output cell)."""
        if text == "" and self.kind in ("nfloat", "nint"):
            return None
        if self.kind in ("float", "nfloat"):
            return float(text)
        if self.kind in ("int", "nint"):
            return int(text)
        if self.kind == "bool":
            if text not in ("True", "False"):
                raise ValueError(f"{text!r} is not True or False")
            return text == "True"
        return text


def table_columns(grid_keys, outputs) -> list[Column]:
    """The columns of a study table: ``run``, the ``grid_keys`` (``seed``, ``elbow`` integers,
    ``interaction`` booleans, the rest floats in SI units), the outputs (floats, counts as
    integers, possibly empty), ``status`` and ``message``."""
    kinds = {"seed": "int", "elbow": "int", "interaction": "bool"}
    return ([Column("run", "int")] + [Column(k, kinds.get(k, "float")) for k in grid_keys]
            + [Column(o.name, "nint" if o.integer else "nfloat") for o in outputs]
            + [Column("status", "str"), Column("message", "str")])


def to_frame(rows, columns) -> "pandas.DataFrame":
    """The table of ``rows`` (dicts {column: value}, sorted by run) with the column types of
    ``columns`` (empty output cells are pandas NA), indexed by ``run``."""
    import pandas as pd  # imported on first use: pandas costs ~0.25 s of pinmm's start-up
    data = {c.name: pd.array([r[c.name] for r in rows], dtype=_DTYPES[c.kind])
            for c in columns}
    return pd.DataFrame(data, columns=[c.name for c in columns]).set_index("run")


def spec_path(path) -> Path:
    """The spec file beside the study table ``path``: its name + :data:`SPEC_SUFFIX`.

    Args:
        path: the study table (CSV) file.
    """
    p = Path(os.fspath(path))
    return p.with_name(p.name + SPEC_SUFFIX)


def _replace_atomically(path: Path, text: str, what: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and os.replace (a reader sees the
    old file or the new one, never a part)."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with tmp.open("w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"cannot write the {what} {str(path)!r}: {exc}") from exc


def _read_spec_file(path: Path, table: Path) -> dict:
    """The {"hash", "spec"} of the spec file ``path`` beside ``table`` (InputError when it is
    missing or damaged)."""
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
        meta["hash"], meta["spec"]["grid"], meta["spec"]["outputs"]
    except FileNotFoundError:
        raise InputError(f"{str(table)!r} has no spec beside it ({str(path)!r} is missing): "
                         "it is not a pinmm study table, or its spec file was removed; remove "
                         "the table or choose another path") from None
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"{str(path)!r}, the spec of the study table {str(table)!r}, is not "
                         "a valid study spec (damaged file): remove both to start the study "
                         "again") from None
    return meta


def _csv_line(cells) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


class StudyFile:
    """The results table of one study and its spec file (see the module docstring).

    Args:
        path: the CSV file (its folder must exist); the spec file and the Parquet copy go
            beside it.
        spec_hash, canonical: the study's hash and canonical spec.
        columns: the table's :class:`Column` list (``run`` first).
        runs: the study's :class:`pinmm.studies.spec.Run` list (to check resumed rows).
        parquet: write the Parquet copy (when pyarrow is installed).
    """

    def __init__(self, path, spec_hash: str, canonical: dict, columns, runs,
                 parquet: bool = True):
        raw = os.fspath(path) if isinstance(path, (str, os.PathLike)) else path
        if isinstance(raw, str) and raw.endswith(".parquet"):
            raise InputError(f"path = {raw!r}: give the CSV file (e.g. study.csv); the Parquet "
                             "copy is written beside it")
        if isinstance(raw, str) and raw.endswith(SPEC_SUFFIX):
            raise InputError(f"path = {raw!r}: give the CSV file (e.g. study.csv); its spec "
                             f"is written beside it (study.csv{SPEC_SUFFIX})")
        self.path = check_output_path(path, "study table")
        self.spec_path = spec_path(self.path)
        self.parquet_path = self.path.with_suffix(".parquet") if parquet and HAVE_PYARROW \
            else None
        self.hash, self.canonical, self.columns, self.runs = spec_hash, canonical, columns, runs
        self.dropped_partial = False
        self._fh = None
        self._last_parquet = -float("inf")
        self._order: list[int] = []  # the run indices in the order of the file's lines

    # ----------------------------------------------------------------------- resume
    def load(self) -> dict[int, dict]:
        """Open the table (creating it, and its spec file first, when it is missing or empty)
        and return the rows already there, {run index: row}.

        Raises:
            InputError: the file is not a pinmm study table, has no spec beside it, was
                written by a different spec (the message names the differing keys) or has a
                damaged line (its number).
        """
        p = self.path
        names = [c.name for c in self.columns]
        header = _csv_line(names)
        try:
            data = p.read_bytes() if p.exists() else b""
        except OSError as exc:
            raise OutputError(f"cannot read the study table {str(p)!r}: {exc}") from exc
        if not data.strip():
            self._write_new()
            return {}
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            raise InputError(f"{str(p)!r} exists and is not a pinmm study table (not UTF-8 "
                             "text): remove it or choose another path") from None
        if text.startswith(HEADER_PREFIX):
            raise InputError(f"{str(p)!r} is a study table of an older pinmm (its spec on its "
                             "first line): it cannot be resumed; read it with read_study, and "
                             "move it away to run the study again")
        lines = text.split("\n")
        if len(lines) == 1 and header.startswith(text):
            # a crash while the header line was written: there are no rows to keep
            self.dropped_partial = True
            self._write_new()
            return {}
        if lines[0] + "\n" != header:
            if not self.spec_path.exists():
                raise InputError(f"{str(p)!r} exists and is not a pinmm study table (no spec "
                                 f"file {self.spec_path.name!r} beside it): remove it or choose "
                                 "another path")
            raise InputError(f"{str(p)!r}: its columns {next(csv.reader([lines[0]]))} are not "
                             f"this study's {names} (a file of another pinmm version?): use "
                             "another path")
        meta = _read_spec_file(self.spec_path, p)
        if meta["hash"] != self.hash:
            old_spec = meta["spec"]
            keys = spec_diff(old_spec, self.canonical) if isinstance(old_spec, dict) else []
            raise InputError(
                f"refusing to resume {str(p)!r}: it holds the results of a different study "
                f"spec (hash {meta['hash']}, this spec {self.hash}); they differ in "
                f"{', '.join(keys) or 'the spec hash'}: use another path, or remove the file "
                "to start again")
        complete, partial = lines[1:-1], lines[-1]
        keep = len(data) - len(partial.encode("utf-8"))
        if partial:
            self.dropped_partial = True
        rows: dict[int, dict] = {}
        for lineno, line in enumerate(complete, start=2):
            row = self._parse(lineno, next(csv.reader([line]), []))
            i = row["run"]
            if i in rows:
                raise InputError(f"{str(p)!r} line {lineno}: run {i} appears twice (a damaged "
                                 "file): remove the duplicate line")
            rows[i] = row
            self._order.append(i)
        if partial:
            self._truncate(keep)
        self._fh = None
        return rows

    def _parse(self, lineno: int, cells: list[str]) -> dict:
        where = f"{str(self.path)!r} line {lineno}"
        if len(cells) != len(self.columns):
            raise InputError(f"{where} has {len(cells)} cells, expected {len(self.columns)}: "
                             "the file is damaged (remove that line to recompute its run)")
        row = {}
        for c, cell in zip(self.columns, cells):
            try:
                row[c.name] = c.parse(cell)
            except ValueError:
                raise InputError(f"{where}: column {c.name!r} holds {cell!r}, not a "
                                 f"{c.kind} value: the file is damaged") from None
        i = row["run"]
        if not 0 <= i < len(self.runs):
            raise InputError(f"{where}: run {i} is not a run of this study (0 .. "
                             f"{len(self.runs) - 1})")
        for key, value in self.runs[i].point.items():
            if row[key] != value:
                raise InputError(f"{where}: run {i} has {key} = {row[key]!r} but this study's "
                                 f"run {i} has {key} = {value!r}: the file is damaged")
        return row

    def _write_new(self) -> None:
        """The spec file (first), then the table's header line."""
        spec = json.dumps({"hash": self.hash, "spec": self.canonical}, indent=1,
                          allow_nan=False) + "\n"
        _replace_atomically(self.spec_path, spec, "study spec")
        names = [c.name for c in self.columns]
        try:
            with self.path.open("w", encoding="utf-8", newline="") as fh:
                fh.write(_csv_line(names))
        except OSError as exc:
            raise OutputError(f"cannot write the study table {str(self.path)!r}: {exc}") \
                from exc

    def _truncate(self, size: int) -> None:
        try:
            with self.path.open("r+b") as fh:
                fh.truncate(size)
        except OSError as exc:
            raise OutputError(f"cannot truncate the study table {str(self.path)!r}: {exc}") \
                from exc

    def _append_text(self, text: str) -> None:
        try:
            if self._fh is None:
                self._fh = self.path.open("a", encoding="utf-8", newline="")
            self._fh.write(text)
            self._fh.flush()
        except OSError as exc:
            raise OutputError(f"cannot append to the study table {str(self.path)!r}: {exc}") \
                from exc

    # ----------------------------------------------------------------------- append
    def append(self, row: dict) -> None:
        """Append one finished run's row (flushed at once)."""
        self._append_text(_csv_line([c.format(row[c.name]) for c in self.columns]))
        self._order.append(row["run"])

    def sort(self, rows_sorted) -> None:
        """Rewrite the table sorted by run (atomically) when its lines are in another order
        (the order the runs finished); ``rows_sorted()`` returns the rows sorted by run."""
        self.close()
        if self._order == sorted(self._order):
            return
        text = _csv_line([c.name for c in self.columns]) + "".join(
            _csv_line([c.format(row[c.name]) for c in self.columns]) for row in rows_sorted())
        _replace_atomically(self.path, text, "study table")
        self._order.sort()

    def write_parquet(self, rows_sorted, force: bool = False) -> Path | None:
        """Rewrite the Parquet copy (atomically) with the rows that ``rows_sorted()`` returns
        (sorted by run; called only when the copy is rewritten); skipped when the last
        rewrite is less than PARQUET_INTERVAL s old, unless ``force``."""
        if self.parquet_path is None:
            return None
        now = time.monotonic()
        if not force and now - self._last_parquet < PARQUET_INTERVAL:
            return None
        self._last_parquet = now
        df = to_frame(rows_sorted(), self.columns)
        tmp = self.parquet_path.with_name(self.parquet_path.name + ".tmp")
        try:
            df.to_parquet(tmp)
            os.replace(tmp, self.parquet_path)
        except OSError as exc:
            raise OutputError(f"cannot write the Parquet copy {str(self.parquet_path)!r}: "
                              f"{exc}") from exc
        return self.parquet_path

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def read_study(path) -> "tuple[pandas.DataFrame, dict]":
    """Read the study table at ``path`` written by :meth:`pinmm.Study.run`: (the table as a
    DataFrame indexed by ``run``, with empty cells as pandas NA; the canonical spec it was run
    with, from the spec file beside it). Column types follow the spec (grid keys and outputs
    numeric, status and message text); an incomplete last line is ignored. A table of an
    older pinmm (its spec on its first line) is read too.

    Args:
        path: the study table (CSV) file.
    """
    p = Path(os.fspath(path))
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read the study table {str(p)!r}: {exc}") from exc
    if text.startswith(HEADER_PREFIX):  # an older pinmm's table: its spec on line 1
        first, _, text = text.partition("\n")
        try:
            spec = json.loads(first[len(HEADER_PREFIX):])["spec"]
        except (ValueError, KeyError, TypeError):
            raise InputError(f"{str(p)!r}: its first line is not a valid study spec") from None
        start = 2
    else:
        spec = _read_spec_file(spec_path(p), p)["spec"]
        start = 1
    try:
        columns = table_columns([k for k, _ in spec["grid"]], parse_outputs(spec["outputs"]))
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{str(p)!r}: its spec is not a valid study spec") from None
    lines = text.split("\n")[:-1]  # the last element is "" or an incomplete line
    if not lines:
        raise InputError(f"{str(p)!r} has no header line")
    rows = []
    for lineno, line in enumerate(lines[1:], start=start + 1):
        cells = next(csv.reader([line]), [])
        if len(cells) != len(columns):
            raise InputError(f"{str(p)!r} line {lineno} has {len(cells)} cells, expected "
                             f"{len(columns)}")
        rows.append({c.name: c.parse(x) for c, x in zip(columns, cells)})
    rows.sort(key=lambda r: r["run"])
    return to_frame(rows, columns), spec
