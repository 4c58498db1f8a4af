"""result.json: written from the typed :class:`~.types.Result` only, atomically."""

from __future__ import annotations

import json
from pathlib import Path

from ..atomic import write_atomic
from ..results.types import to_plain

# Indented JSON goes through the json module's pure-Python encoder (8 s for a 1000-pose
# result, measured) and is twice the size (hexapod_payload's 135 poses: 1.05 MB compact,
# 2.26 MB indented); above this many characters of compact JSON the file stays compact
# (a one-pose paper example, 27 kB, or a 64-start search, 107 kB, stays indented for reading).
INDENT_MAX_CHARS = 200_000


def write_json(path, obj) -> Path:
    plain = to_plain(obj)
    text = json.dumps(plain, separators=(",", ":"))
    if len(text) <= INDENT_MAX_CHARS:
        text = json.dumps(plain, indent=2)
    return write_atomic(path, text + "\n")


def read_json(path) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))
