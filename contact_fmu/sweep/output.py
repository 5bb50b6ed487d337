"""The sweep's result table: columns (with units), an incremental CSV writer and a reader.

One row per case.  Rows are appended and flushed as cases finish, so a killed sweep keeps
every finished case; a sidecar ``<table>.meta.json`` records the spec hash and the FMU's
GUID and digest, which a resume must match.  Floats are written with ``repr`` (exact round
trip), missing values as empty fields, booleans as ``True``/``False``, and text on one
line: a line break or other control character in a message (an FMU log, a traceback) is
written as its backslash escape (``\\n``, ``\\r``, ``\\x00``, …), so that every row is one
physical line.  A resume keeps the complete rows and drops a torn last row (a kill in the
middle of a write), whatever it holds — an unclosed quote, a line break inside quotes from
an older table, a cut multi-byte character.  When a sweep
completes the table is rewritten sorted by case id (atomically), so the same spec gives
the same bytes whether it ran serially or on a cluster.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import unicodedata
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from .spec import CYCLE, PARAMETERS, SweepSpec

__all__ = ["Column", "COLUMNS", "COLUMN_NAMES", "TABLE_FORMAT", "ResultsTable", "read_table",
           "ResumeError"]

TABLE_FORMAT = "contact_fmu-sweep-table-1"


@dataclass(frozen=True)
class Column:
    name: str
    dtype: str          # "str" | "float" | "int" | "bool"
    unit: str
    description: str


def _param_columns() -> list[Column]:
    cols = []
    for p in PARAMETERS + CYCLE:
        dtype = {"real": "float", "int": "int", "bool": "bool", "control": "str"}[p.kind]
        unit = p.unit
        if unit == "cycle":
            unit = "cycle units (see cycle_units)"
        cols.append(Column(p.column, dtype, unit, p.description))
    return cols


COLUMNS: tuple[Column, ...] = tuple(
    [Column("case_id", "str", "", "case id, deterministic from the spec (c000000, ...)"),
     Column("status", "str", "", "ok, or error (the case failed; see error)"),
     Column("error", "str", "", "error message of a failed case (FMU log and exception), on "
            "one line: line breaks and control characters as backslash escapes"),
     Column("warnings", "str", "", "notes on an ok case, e.g. no zero-load crossing or no "
            "pull-off within the cycle (then the quantities are empty)")]
    + _param_columns()
    + [Column("cycle_units", "str", "", "units of start/approach/retract: jkr (depth and z "
              "in delta_s = a_s^2/(3R), load in P_s = 3 pi R W/2) or si (m, N)"),
       Column("omega", "float", "1", "elasto-capillary number (29a), FMU output"),
       Column("a0_m", "float", "m", "zero-load contact radius on the retract branch: the FMU "
              "input where F = 0, solved by peeking at its outputs (interpolated if "
              "refine = false); 0 for W = 0"),
       Column("a0_over_R", "float", "1", "a0/R (small-strain theory wants <= 0.2)"),
       Column("F_pulloff_N", "float", "N", "contact force just before pull-off"),
       Column("depth_pulloff_m", "float", "m", "indentation depth just before pull-off"),
       Column("a_pulloff_m", "float", "m", "contact radius just before pull-off"),
       Column("input_pulloff_si", "float", "m or N", "control input at pull-off (delta or z "
              "[m], F_applied [N])"),
       Column("F_jumpin_N", "float", "N", "contact force just after jump-in"),
       Column("a_jumpin_m", "float", "m", "contact radius just after jump-in"),
       Column("E_released_J", "float", "J", "energy released at jumps over the cycle (FMU)"),
       Column("W_ext_J", "float", "J", "external work over the cycle, integral F d(depth) (FMU)"),
       Column("events", "int", "", "jump-ins + pull-offs over the cycle (FMU)"),
       Column("a_max_m", "float", "m", "largest contact radius over the cycle"),
       Column("a_max_over_R", "float", "1", "largest a/R over the cycle"),
       Column("small_strain_ok", "bool", "", "FMU flag a/R <= 0.2 held at every step"),
       Column("a0_theory_m", "float", "m", "zero-load radius from the law's theory, eq. (32) "
              "(cross-check; empty if output.theory = false)"),
       Column("F_pulloff_theory_N", "float", "N", "pull-off force of this control mode from "
              "the theory's critical points (dP/da = 0 or ddelta/da = 0; compliant: the "
              "law's dz/da = 0)"),
       Column("input_pulloff_theory_si", "float", "m or N", "pull-off input from the same "
              "critical point")])
COLUMN_NAMES = tuple(c.name for c in COLUMNS)
_DTYPE = {c.name: c.dtype for c in COLUMNS}


class ResumeError(ValueError):
    """An existing table in the output folder belongs to another spec or FMU."""


def one_line(text: str) -> str:
    """``text`` with every line break and control character (Unicode categories Cc, Zl, Zp:
    ``\\n``, ``\\r``, ``\\t``, NUL, U+2028, …) replaced by its backslash escape, so that a
    CSV field holds no record separator and the row stays one physical line."""
    if text.isprintable():             # the usual case: nothing to escape
        return text
    return "".join(ch.encode("unicode_escape").decode("ascii")
                   if unicodedata.category(ch) in ("Cc", "Zl", "Zp") else ch for ch in text)


def _format(value: Any, dtype: str) -> str:
    if value is None:
        return ""
    if dtype == "float":
        v = float(value)
        return repr(v) if math.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    if dtype == "int":
        return str(int(value))
    if dtype == "bool":
        return "True" if value else "False"
    return one_line(str(value))


def _parse(text: str, dtype: str):
    if text == "":
        return None
    if dtype == "float":
        return float(text)
    if dtype == "int":
        return int(text)
    if dtype == "bool":
        if text not in ("True", "False"):
            raise ValueError(f"not a boolean: {text!r}")
        return text == "True"
    return text


def format_row(row: dict[str, Any]) -> str:
    """One CSV line (with newline) for a result row (missing keys: empty)."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(
        [_format(row.get(c.name), c.dtype) for c in COLUMNS])
    return buf.getvalue()


def _header() -> str:
    return ",".join(COLUMN_NAMES) + "\n"


def _meta(spec: SweepSpec, fmu_info: dict) -> dict:
    from .. import __version__
    return {
        "format": TABLE_FORMAT,
        "spec_sha256": spec.sha256,
        "spec_name": spec.name,
        "n_cases": spec.n_cases,
        "fmu": fmu_info,
        "contact_fmu_version": __version__,
        "spec": spec.canonical(),
        "columns": [{"name": c.name, "type": c.dtype, "unit": c.unit,
                     "description": c.description} for c in COLUMNS],
    }


class ResultsTable:
    """The CSV table of one sweep in an output folder, written incrementally.

    Parameters
    ----------
    path : Path
        The CSV file; its sidecar :attr:`meta_path` is ``<path>.meta.json``.
    spec : SweepSpec
    fmu_info : dict
        ``{"guid": ..., "sha256": ...}`` of the FMU the cases run on.
    resume : bool
        Keep the rows of an existing table of the same spec and FMU (a partial last line,
        from a kill during a write, is dropped); False starts afresh.

    Raises
    ------
    ResumeError
        ``resume`` and the existing table was made by another spec or FMU, or has another
        layout.
    """

    def __init__(self, path: Path, spec: SweepSpec, fmu_info: dict, resume: bool = True):
        self.path = Path(path)
        self.meta_path = self.path.with_name(self.path.name + ".meta.json")
        self.spec = spec
        self.done: dict[str, str] = {}          # case_id -> status
        meta = _meta(spec, fmu_info)
        if resume and self.path.exists():
            self._check_resumable(meta)
            self._load_existing()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            tmp = self.path.with_name(self.path.name + ".partial")
            tmp.write_text(_header(), encoding="utf-8")
            os.replace(tmp, self.path)
        _write_json(self.meta_path, meta)
        self._fh = open(self.path, "a", encoding="utf-8", newline="")

    # ---------------------------------------------------------------------------------
    def _check_resumable(self, meta: dict) -> None:
        hint = "use another --out folder or --no-resume to start afresh"
        try:
            old = json.loads(self.meta_path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ResumeError(f"{self.path} exists without {self.meta_path.name}: cannot tell "
                              f"which spec made it; {hint}") from None
        except json.JSONDecodeError as exc:
            raise ResumeError(f"{self.meta_path} is not valid JSON ({exc}); {hint}") from None
        if old.get("format") != TABLE_FORMAT:
            raise ResumeError(f"{self.path} has table format {old.get('format')!r}, not "
                              f"{TABLE_FORMAT!r}; {hint}")
        if old.get("spec_sha256") != meta["spec_sha256"]:
            raise ResumeError(f"{self.path} was made by another spec (spec hash "
                              f"{str(old.get('spec_sha256'))[:12]}…, this spec "
                              f"{meta['spec_sha256'][:12]}…); {hint}")
        if old.get("fmu", {}).get("sha256") != meta["fmu"]["sha256"]:
            raise ResumeError(f"{self.path} was made with another FMU (guid "
                              f"{old.get('fmu', {}).get('guid')}, this one "
                              f"{meta['fmu']['guid']}); {hint}")
        with open(self.path, encoding="utf-8", newline="") as fh:
            header = fh.readline()
        if header != _header():
            raise ResumeError(f"{self.path} has other columns than this version writes; {hint}")

    def _load_existing(self) -> None:
        raw = self.path.read_bytes()
        try:
            cut = intact_length(raw)
        except ValueError as exc:
            raise ResumeError(f"{self.path}: {exc}; use another --out folder or --no-resume "
                              "to start afresh") from None
        if cut < len(raw):                  # killed in the middle of a row: drop the fragment
            with open(self.path, "r+b") as fh:
                fh.truncate(cut)
        for row in read_table_rows(self.path):
            self.done[row["case_id"]] = row["status"]

    # ---------------------------------------------------------------------------------
    def append(self, row: dict[str, Any]) -> bool:
        """Write one finished case and flush; a case id already present is skipped (False)."""
        cid = row["case_id"]
        if cid in self.done:
            return False
        self._fh.write(format_row(row))
        self._fh.flush()
        self.done[cid] = row["status"]
        return True

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()

    def finalize(self) -> None:
        """Close and rewrite the table sorted by case id (atomic replace)."""
        self.close()
        rows = read_table_rows(self.path)
        rows.sort(key=lambda r: r["case_id"])
        tmp = self.path.with_name(self.path.name + ".partial")
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(_header())
            for row in rows:
                fh.write(format_row(row))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=False) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def intact_length(raw: bytes) -> int:
    """Length in bytes of the header and the complete rows at the start of a table's bytes.

    A row is complete when it has every column and ends with a newline outside quotes.  Only
    the last record may be incomplete (torn by a kill during its write): its length is left
    out, whatever it contains.  An incomplete record followed by more data is corruption,
    not a torn write, and raises ValueError (naming the line).
    """
    pos = 0

    def lines():
        nonlocal pos
        for line in io.BytesIO(raw):     # splits after b"\n" only, never inside a character
            pos += len(line)
            yield line.decode("utf-8", "surrogateescape")

    reader = csv.reader(lines(), strict=True)
    good, line_no, ncols = 0, 1, None
    while True:
        try:
            record = next(reader)
        except StopIteration:
            return good
        except csv.Error as exc:         # an unclosed quote: torn if it runs to the end
            if pos == len(raw):
                return good
            raise ValueError(f"line {line_no}: {exc}") from None
        if ncols is None:
            ncols = len(record)          # the header
        if len(record) != ncols or raw[pos - 1:pos] != b"\n":
            if pos == len(raw):
                return good
            raise ValueError(f"line {line_no} has {len(record)} fields, expected {ncols}")
        good = pos
        line_no = reader.line_num + 1


def read_table_rows(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The rows of a result table as typed dicts (missing values None)."""
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        unknown = [h for h in header if h not in _DTYPE]
        if unknown:
            raise ValueError(f"{path}: unknown columns {unknown}")
        rows = []
        for line in reader:
            if len(line) != len(header):
                raise ValueError(f"{path}: line {reader.line_num} has {len(line)} fields, "
                                 f"expected {len(header)}")
            rows.append({h: _parse(v, _DTYPE[h]) for h, v in zip(header, line)})
    return rows


def read_table(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The table as columns: float/int/bool columns as float arrays (missing → nan), text
    columns as object arrays."""
    rows = read_table_rows(path)
    return columns_of(rows)


def columns_of(rows: Iterable[dict[str, Any]]) -> dict[str, np.ndarray]:
    rows = list(rows)
    out = {}
    for c in COLUMNS:
        vals = [r.get(c.name) for r in rows]
        if c.dtype == "str":
            out[c.name] = np.array(vals, dtype=object)
        else:
            out[c.name] = np.array([np.nan if v is None else float(v) for v in vals], dtype=float)
    return out
