"""result.json and poses.npz: written from the typed :class:`~.types.Result` only, atomically;
:func:`read_result` gives back the layout of ``Result.to_dict()``.

The layout (``schema_version`` 3).  result.json is ``Result.to_dict()`` but for the arrays of
every assembly mode (``poses[i].initial.modes[j]`` and ``.final``): ``platform_point``,
``orientation``, ``euler``, ``jacobian``, ``driving_forces``, ``joints``, ``actuators`` and
``joint_centres`` are columns of ``poses.npz`` beside it, one row per mode, and each mode in
result.json keeps its scalars (``objective``, the closure's residual and condition, the
assembly sign, ...) and its ``row`` in those columns.  ``pose_arrays`` in result.json names the
file, the number of rows and each column's layout: ``null`` for an array, or for a record of
numbers (``joints``, ``euler``) the keys in order and the strings it holds (``convention``).
A column whose values do not have the same shape (or keys) in every mode stays in result.json.
:func:`read_result` puts the columns back: it returns exactly what ``Result.to_dict()`` gave,
as JSON reads it (non-finite numbers as the strings ``"inf"``, ``"nan"``).

Why: those arrays were 2/3 of result.json (hexapod_payload's 135 poses: 689 of 1046 kB; a
15,625-pose grid: 40 of 62 MB).  Written as decimal text a float64 needs up to 17 digits (the
json module already writes repr's shortest round trip, so no digit can go without losing the
value); in the npz it is its 8 bytes, compressed (zlib) across the column: 1046 kB -> 472 +
93 kB.  Nothing is rounded.  The npz is written with fixed zip timestamps, so the same result
gives the same bytes.  Per-pose records that are not arrays of a mode (the constraints'
checks, the accuracy's and the loads' tables) stay in result.json.

JSON of more than :data:`INDENT_MAX_CHARS` characters is written compact (the json module's
indenting encoder is pure Python: 8 s for a 1000-pose result, and twice the size).
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from pathlib import Path
from typing import Any, BinaryIO, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from ..atomic import write_atomic
from ..results.types import to_plain

INDENT_MAX_CHARS = 200_000
POSES_FILE = "poses.npz"
POSE_ARRAYS_KEY = "pose_arrays"
# the fields of a mode written as columns of poses.npz, in the file's order
MODE_COLUMNS = (
    "platform_point",
    "orientation",
    "euler",
    "jacobian",
    "driving_forces",
    "joints",
    "actuators",
    "joint_centres",
)
_NONFINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed: the same result gives the same npz bytes


def write_json(path, obj) -> Path:
    """``obj`` (a Record or plain data) as JSON at ``path``, atomically."""
    return write_atomic(path, _json_text(to_plain(obj)))


def result_files(result) -> List[Tuple[str, Union[str, Callable[[BinaryIO], None]]]]:
    """(file name, what to write) of ``result``'s result.json and poses.npz, the layout of the
    module docstring: text, and a function writing the npz into an open binary file (both
    for :func:`casadi_pm.atomic.write_atomic`)."""
    plain = result.to_dict()
    columns, layouts, rows = _split_modes(plain["poses"])
    out = {}
    for key, value in plain.items():
        out[key] = value
        if key == "poses":
            out[POSE_ARRAYS_KEY] = {"file": POSES_FILE, "rows": rows, "columns": layouts}
    return [("result.json", _json_text(out)), (POSES_FILE, lambda fh: _write_npz(fh, columns))]


def write_result(folder, result) -> List[Path]:
    """result.json and poses.npz of ``result`` into ``folder``, each atomically; returns their paths."""
    return [write_atomic(Path(folder) / name, data) for name, data in result_files(result)]


def read_result(path) -> Dict[str, Any]:
    """The result.json at ``path`` (or in the folder ``path``) with the columns of its
    poses.npz put back: the layout of ``Result.to_dict()``.  A result.json of schema 1 or 2
    (every array inline) is returned as it is."""
    path = Path(path)
    if path.is_dir():
        path = path / "result.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    spec = data.pop(POSE_ARRAYS_KEY, None)
    if spec is None:
        return data
    with np.load(path.parent / spec["file"], allow_pickle=False) as z:
        columns = {name: _rows(z[name], layout) for name, layout in spec["columns"].items()}
    for mode in _modes(data["poses"]):
        row = mode.pop("row")
        for name, rows in columns.items():
            mode[name] = rows[row]
    return data


# ----------------------------------------------------------------------------- helpers


def _json_text(plain) -> str:
    text = json.dumps(plain, separators=(",", ":"))
    if len(text) <= INDENT_MAX_CHARS:
        text = json.dumps(plain, indent=2)
    return text + "\n"


def _modes(poses) -> list:
    return [m for pose in poses for side in ("initial", "final") for m in (pose.get(side) or {}).get("modes", ())]


def _split_modes(poses) -> Tuple[Dict[str, np.ndarray], Dict[str, Optional[dict]], int]:
    """Take the columns out of every mode of ``poses`` (plain, changed in place); each mode
    gets its ``row``.  Returns (columns, their layouts, rows)."""
    modes = _modes(poses)
    columns: Dict[str, np.ndarray] = {}
    layouts: Dict[str, Optional[dict]] = {}
    for name in MODE_COLUMNS if modes else ():
        encoded = _column([m.get(name) for m in modes])
        if encoded is not None:  # else not one shape (or keys) in every mode: stays in result.json
            columns[name], layouts[name] = encoded
    for row, mode in enumerate(modes):
        for name in columns:
            del mode[name]
        mode["row"] = row
    return columns, layouts, len(modes)


def _column(values: list) -> Optional[Tuple[np.ndarray, Optional[dict]]]:
    """(array with one row per value, layout) of one field over every mode; None if the
    values are not all numbers of one shape, or records of numbers with the same keys."""
    first, given = values[0], values
    layout: Optional[dict] = None
    if isinstance(first, dict):
        order = list(first)
        strings = {k: v for k, v in first.items() if isinstance(v, str) and v not in _NONFINITE}
        keys = [k for k in order if k not in strings]
        same = (isinstance(v, dict) and list(v) == order and all(v[k] == s for k, s in strings.items()) for v in values)
        if not keys or not all(same):
            return None
        values = [[v[k] for k in keys] for v in values]
        layout = {"keys": keys, "strings": strings, "order": order}
    if any(v is None or isinstance(v, (str, bool, dict)) for v in values):
        return None
    try:  # NumPy reads to_plain's "inf", "-inf", "nan"; a ragged list raises
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        return None
    if np.isnan(arr).any() and _rows(arr, layout) != given:  # NumPy reads None as nan too
        return None
    return arr, layout


def _rows(column: np.ndarray, layout: Optional[dict]) -> list:
    """Every row of a column back to its JSON value (a record's keys in their order)."""
    plain = column.tolist() if np.isfinite(column).all() else to_plain(column.tolist())
    if layout is None:
        return plain
    strings, keys, order = layout["strings"], layout["keys"], layout["order"]
    if not strings and keys == order:
        return [dict(zip(keys, row)) for row in plain]
    return [(lambda d: {k: d[k] for k in order})({**strings, **dict(zip(keys, row))}) for row in plain]


def _write_npz(fh, columns: Dict[str, np.ndarray]) -> None:
    """np.savez_compressed's layout (np.load reads it), with fixed timestamps."""
    with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, arr in columns.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, buf.getvalue())
