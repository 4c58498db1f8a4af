"""Measurement files for calibration (``pm-calibrate problem.yaml measurements.csv``) ->
a validated :class:`Measurements`.

Format: comma-separated text, UTF-8.  Lines starting with ``#`` (after blanks) and blank
lines are comments.  The first other line is the header naming the columns, in any order:

* the actuators of the problem (``q1 .. q6``): the actuator readings at the measurement;
* ``x, y, z``: the measured position of the platform point P in the fixed frame;
* optionally the measured orientation ``phi, psi, theta`` in the problem's Euler
  convention (``platform.euler``), radians, the paper's order as in ``poses[].euler``
  (for ``zyx`` also by their names ``yaw`` = phi, ``roll`` = psi, ``pitch`` = theta): all
  three make the rows *full poses*, none makes them *points*;
* optionally the standard deviations of each row's measurement: ``sigma`` (each of x, y,
  z; length), ``sigma_angle`` (each angle; rad; full poses only), ``sigma_q`` (each
  actuator reading; length).  A missing one is 0 when any is given; with none, every
  residual has the same unknown variance, estimated from the fit.

Every field is a finite decimal number (``-1.5``, ``2e-6``; ``nan``, ``inf``, ``1e999``,
``1_000`` and quotes are refused).  Every error names ``file:line:column``, what was expected and what
was found, like a problem file's errors (a :class:`~casadi_pm.errors.ProblemError`, exit
code 2).  Sizes are bounded before anything is allocated: at most :data:`MAX_FILE_BYTES`
bytes and :data:`MAX_ROWS` rows.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from ..errors import ProblemError
from .checks import show

MAX_FILE_BYTES = 32 * 1024 * 1024  # 100k rows of 15 numbers fit in ~25 MB; refuse /dev/zero and friends
MAX_ROWS = 100_000  # a calibration uses tens to thousands of measurements
MAX_COLUMNS = 64
POSITION = ("x", "y", "z")
ANGLES = ("phi", "psi", "theta")
ZYX_ALIASES = {"yaw": "phi", "roll": "psi", "pitch": "theta"}  # R = Rz(yaw) Ry(pitch) Rx(roll)
SIGMAS = ("sigma", "sigma_angle", "sigma_q")


class MeasurementError(ProblemError):
    """A measurement file is malformed; the message reads ``file:line:column: what``."""

    def __init__(self, source, line: int, column: int, message: str):
        self.line, self.column = line, column
        super().__init__(f"line {line}, column {column}", message, source=source)
        # compiler-style location, the form editors jump to
        self.args = (f"{source}:{line}:{column}: {message}",)

    def __str__(self) -> str:
        return self.args[0]


@dataclass(frozen=True)
class Measurements:
    """Validated measurements: one row per measured configuration of the machine."""

    kind: str  # "pose": full poses (P and orientation), "point": the point P only
    q: np.ndarray  # (N, m) actuator readings
    point: np.ndarray  # (N, 3) measured P, fixed frame
    euler: Optional[np.ndarray]  # (N, 3) measured (phi, psi, theta) in the problem's convention; None for points
    sigma: Optional[np.ndarray]  # (N, 3): sigma (position), sigma_angle, sigma_q per row; None: not given
    lines: Tuple[int, ...]  # the file line of each row, for messages
    source: str
    columns: Tuple[str, ...]  # the header as given
    # (N, len(columns)) 1-based character column of each field in the file, for messages; None when
    # the measurements were not read from a file
    field_columns: Optional[np.ndarray] = None

    @property
    def n(self) -> int:
        return int(self.q.shape[0])

    @property
    def canonical_columns(self) -> Tuple[str, ...]:
        """The header's columns by their canonical names (``yaw`` is ``phi``, ...)."""
        return tuple(ZYX_ALIASES.get(c, c) for c in self.columns)


def _where_fields(line: str):
    """(text, 1-based column) of each comma-separated field of ``line``."""
    out, start = [], 0
    for part in line.split(","):
        out.append((part, start + 1))
        start += len(part) + 1
    return out


# a decimal number as a measuring device or spreadsheet writes it (no nan, inf, 1_000, hex, quotes)
DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def _number(text: str, source, line, col, column_name) -> float:
    t = text.strip()
    v = float(t) if DECIMAL.fullmatch(t) else math.nan
    if not math.isfinite(v):  # also 1e999, which overflows to inf
        shown = "an empty field" if not t else show(t)
        raise MeasurementError(source, line, col, f"{column_name}: expected a finite number, found {shown}")
    return v


def read_measurements(path, actuators, euler: str = "zyx") -> Measurements:
    """Read and validate the measurement file ``path`` for a problem with these
    ``actuators`` and Euler convention (see the module docstring for the format)."""
    source = str(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ProblemError("", f"cannot read the measurement file: {exc.strerror or exc}", source=source) from None
    except ValueError as exc:  # a NUL in the path
        raise ProblemError("", f"cannot read the measurement file: {exc}", source=source) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ProblemError(
            "", f"the measurement file is larger than {MAX_FILE_BYTES // 2**20} MiB; is it a measurement file?", source
        )
    try:
        text = raw.decode("utf-8-sig")  # a BOM from a spreadsheet export is harmless
    except UnicodeDecodeError as exc:
        bad_line = raw[: exc.start].count(b"\n") + 1
        bad_col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise MeasurementError(
            source, bad_line, bad_col, f"not UTF-8 text (byte {show(raw[exc.start : exc.start + 1])})"
        ) from None
    # carriage returns not ending a line (CRs before a LF or at the end of the file are line ends)
    lone_cr = re.search(r"\r+(?![\r\n]|\Z)", text)
    if lone_cr:  # a CR-only file would read as one line of hundreds of fields
        at = lone_cr.start()
        raise MeasurementError(
            source,
            text.count("\n", 0, at) + 1,
            at - (text.rfind("\n", 0, at) + 1) + 1,
            (
                "CR-only (classic Mac) line ends: the file's lines end in a carriage return without a line feed"
                if "\n" not in text
                else "a carriage return (CR) not followed by a line feed, inside a line"
            )
            + "; expected LF or CR LF line ends (save it again as CSV with Unix or Windows line ends)",
        )
    header = None
    rows: List[List[float]] = []
    lines: List[int] = []
    starts: List[List[int]] = []
    for number, physical in enumerate(text.split("\n"), start=1):
        line = physical.rstrip("\r")
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if "\0" in line:
            raise MeasurementError(source, number, line.index("\0") + 1, "a NUL character; is it a text file?")
        fields = _where_fields(line)
        if header is None:
            header = _header(fields, number, source, actuators, euler)
            continue
        if len(fields) != len(header[0]):
            raise MeasurementError(
                source,
                number,
                1,
                f"expected {len(header[0])} fields (as the header on line {header[1]}), found {len(fields)}",
            )
        if len(rows) >= MAX_ROWS:
            raise MeasurementError(source, number, 1, f"more than {MAX_ROWS} measurement rows; at most {MAX_ROWS}")
        rows.append([_number(t, source, number, c, name) for (t, c), name in zip(fields, header[0])])
        lines.append(number)
        starts.append([c for _, c in fields])
    if header is None:
        raise ProblemError(
            "",
            "the measurement file is empty; expected a header line such as " + ",".join(actuators) + ",x,y,z",
            source,
        )
    if not rows:
        raise MeasurementError(source, header[1] + 1, 1, "expected measurement rows after the header, found none")
    names = header[0]
    data = np.array(rows, float)
    index = {n: i for i, n in enumerate(names)}
    q = data[:, [index[a] for a in actuators]]
    point = data[:, [index[a] for a in POSITION]]
    full = ANGLES[0] in index
    eul = data[:, [index[a] for a in ANGLES]] if full else None
    sig = None
    if any(s in index for s in SIGMAS):
        sig = np.column_stack([data[:, index[s]] if s in index else np.zeros(len(rows)) for s in SIGMAS])
        for s in SIGMAS:
            if s in index:
                bad = np.flatnonzero(data[:, index[s]] < 0)
                if bad.size:
                    i = int(bad[0])
                    where = _where_fields(text.split("\n")[lines[i] - 1])[index[s]][1]
                    raise MeasurementError(
                        source, lines[i], where, f"{s}: expected a standard deviation >= 0, found {data[i, index[s]]:g}"
                    )
    return Measurements(
        kind="pose" if full else "point",
        q=q,
        point=point,
        euler=eul,
        sigma=sig,
        lines=tuple(lines),
        source=source,
        columns=tuple(header[2]),
        field_columns=np.array(starts, np.int64),
    )


def _header(fields, number, source, actuators, euler):
    """(canonical column names, line, names as given) of the header line."""
    if len(fields) > MAX_COLUMNS:
        raise MeasurementError(source, number, 1, f"expected at most {MAX_COLUMNS} columns, found {len(fields)}")
    angles_expected = ", ".join(ANGLES) + (" (or yaw, roll, pitch)" if euler == "zyx" else "")
    allowed: Dict[str, str] = {a: a for a in (*actuators, *POSITION, *ANGLES, *SIGMAS)}
    if euler == "zyx":
        allowed.update(ZYX_ALIASES)
    names: List[str] = []
    given: List[str] = []
    seen: Dict[str, str] = {}
    for text, col in fields:
        name = text.strip()
        if name not in allowed:
            hint = "a number: is the header line missing?" if _is_number(name) else "unknown column"
            raise MeasurementError(
                source,
                number,
                col,
                f"{hint} {show(name)}; expected the header: {', '.join(actuators)}, x, y, z, optionally "
                f"{angles_expected} and sigma, sigma_angle, sigma_q",
            )
        canon = allowed[name]
        if canon in seen:
            raise MeasurementError(source, number, col, f"column {show(name)} is given twice (first as {seen[canon]})")
        seen[canon] = show(name)
        names.append(canon)
        given.append(name)
    missing = [a for a in (*actuators, *POSITION) if a not in seen]
    if missing:
        raise MeasurementError(
            source, number, 1, f"the header misses the column(s) {', '.join(missing)} (found {', '.join(given)})"
        )
    n_angles = sum(a in seen for a in ANGLES)
    if n_angles not in (0, 3):
        have = [a for a in ANGLES if a in seen]
        raise MeasurementError(
            source,
            number,
            1,
            f"a full pose needs all three angles {angles_expected}; the header has only {', '.join(have)}",
        )
    if n_angles == 0 and "sigma_angle" in seen:
        raise MeasurementError(source, number, 1, "sigma_angle is given but no angle columns (the rows are points)")
    return tuple(names), number, tuple(given)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def write_measurements_csv(path, header_comment: str, columns, rows) -> Path:
    """A measurement (or pose list) file in the format read here: comment lines, a header,
    one row of numbers each (``repr`` floats: read back exactly)."""
    from ..atomic import write_atomic

    lines = [f"# {c}".rstrip() for c in header_comment.splitlines()]
    lines.append(",".join(columns))
    lines += [",".join(repr(float(v)) for v in row) for row in rows]
    return write_atomic(path, "\n".join(lines) + "\n")
