"""The base of every result record: :class:`Record` (``to_dict`` walks its dataclass fields in
order, a one-line repr), :func:`to_plain` (JSON-ready values) and ``_omit_none`` (a field left
out of the JSON when None).  Its own module so that the records of results/types.py and
results/box_types.py share it without importing each other."""

from __future__ import annotations

import math
from dataclasses import field, fields

import numpy as np


def _omit_none(**kw):
    return field(default=None, metadata={"omit_none": True}, **kw)


class Record:
    """Base of every result dataclass: ``to_dict`` walks the fields in order; the repr is one
    line, each field by its size (``Mode(joints={6 keys}, platform_point=array(3), ...)``)."""

    def __repr__(self) -> str:
        parts = ", ".join(f"{name}={brief(getattr(self, name))}" for name, _, _ in _layout(type(self)))
        text = f"{type(self).__name__}({parts})"
        return text if len(text) <= REPR_WIDTH else text[: REPR_WIDTH - 5] + " ...)"

    def to_dict(self) -> dict:
        out = {}
        for name, key, omit_none in _layout(type(self)):
            value = getattr(self, name)
            if value is None and omit_none:
                continue
            out[key] = value if type(value) is float and math.isfinite(value) else to_plain(value)
        return out


_LAYOUTS: dict = {}


def _layout(cls) -> list:
    """(field name, JSON key, omitted when None) of a Record class, read once per class: a
    10,000-pose result has 230k Records, and dataclasses.fields() per Record cost seconds."""
    if cls not in _LAYOUTS:
        _LAYOUTS[cls] = [
            (f.name, f.metadata.get("key", f.name), bool(f.metadata.get("omit_none")))
            for f in fields(cls)  # every subclass of Record is a dataclass
        ]
    return _LAYOUTS[cls]


REPR_WIDTH = 240  # a Record's repr is cut to this many characters


def brief(x) -> str:
    """A field in a repr: numbers and short strings as they are, containers by their size."""
    if x is None or isinstance(x, (bool, int, np.integer)):
        return repr(x)
    if isinstance(x, (float, np.floating)):
        return f"{float(x):.6g}"
    if isinstance(x, str):
        return repr(x) if len(x) <= 40 else repr(x[:37] + "...")
    if isinstance(x, np.ndarray):
        return f"array({', '.join(map(str, x.shape))})"
    if isinstance(x, Record):
        return f"{type(x).__name__}(...)"
    if isinstance(x, dict):
        return f"{{{len(x)} keys}}"
    if isinstance(x, (list, tuple)):
        return f"[{len(x)} items]"
    return type(x).__name__


def to_plain(x):
    """JSON-ready value: Records to dicts, arrays to lists, non-finite floats to strings."""
    if type(x) is float:  # the common leaf first (a workspace result holds millions)
        return x if math.isfinite(x) else str(x)
    if isinstance(x, Record):
        return x.to_dict()
    if isinstance(x, dict):
        return {str(k): v if type(v) is float and math.isfinite(v) else to_plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [v if type(v) is float and math.isfinite(v) else to_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fiub" and np.isfinite(x).all():
            return x.tolist()  # already plain Python numbers: no walk element by element
        return to_plain(x.tolist())
    if isinstance(x, float):  # np.float64 is a float too
        return x if math.isfinite(x) else str(x)  # JSON has no inf/nan
    if isinstance(x, np.floating):
        return to_plain(float(x))
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x
