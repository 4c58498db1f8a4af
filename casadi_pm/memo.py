"""The one in-process cache of casadi_pm: a bounded LRU memo keyed by a content digest.

Every cache that lives in a process's memory (the pose blocks, the load models, a worker's
Analyzers, the distance-leg geometry, the start systems, the compile cache's loaded
libraries) is a :class:`Memo`.  The on-disk compile cache (:mod:`casadi_pm.codegen.cache`)
has its own rules (content-addressed files, verified before every load) but keeps its
loaded libraries in a Memo too.  The policy, the same for all:

* **Keyed by content.**  A key is :func:`digest` of exactly what the cached thing is built
  from (the Functions it calls, the problem's parts it reads), never of an object's
  identity nor of the whole object when the thing depends on part of it, and never of a
  module's source text (code that derives a cached thing is keyed by :func:`code_digest`,
  its syntax tree without docstrings: a comment edit keeps the key).  :func:`digest` is
  SHA-256 of a canonical encoding (dataclasses field by field, dicts and sets sorted,
  floats exactly, NumPy arrays by dtype, shape and bytes, CasADi Functions serialized):
  equal content gives the same key in every process
  and every run (no ``hash()`` of strings, which ``PYTHONHASHSEED`` salts; no pickle, whose
  bytes depend on the order a set was filled).  A type it does not know is refused
  (:class:`TypeError`), so nothing is keyed by an accident of its ``repr``.
* **Bounded, least recently used out.**  Each Memo holds at most ``bound`` entries, stated
  where it is made with the reason (what one entry costs in memory, how many distinct
  contents one run visits); the entry used longest ago goes first.  The bounds are small
  (2 to 64): a design search asks again and again for a few contents, and what falls out is
  only rebuilt, never wrong.
* **One identity shortcut.**  :meth:`Memo.get` may be given ``owner``, the immutable object
  the key is read from (a frozen Problem): the digest of the last owner is kept, so asking
  at every pose of an analysis with the same Problem costs no hashing.  Only the last owner
  is remembered (one strong reference).
* **Per process.**  Nothing is shared between processes (each Dask worker has its own), and
  nothing here is written to disk.  :func:`clear_all` empties every Memo (tests).

A ``functools.cached_property`` of an immutable object (the model's Functions, a pose
block's derivatives) is a lazy attribute, not a cache: it lives and dies with its object.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import math
import struct
import threading
import weakref
from collections import OrderedDict
from pathlib import PurePath
from typing import Any, Callable, Generic, Hashable, Optional, TypeVar

T = TypeVar("T")

_MEMOS: weakref.WeakSet[Memo] = weakref.WeakSet()
_MISSING = object()
_FIELDS: dict = {}  # dataclass type -> its field names (:func:`_encode`)


def digest(*parts: Any) -> str:
    """Hex SHA-256 of the canonical encoding of ``parts`` (the module docstring's rule): the
    same in every process for equal content, different when any part differs."""
    out: list = []
    for part in parts:
        _encode(part, out.append)
    return hashlib.sha256(b"".join(out)).hexdigest()


def code_digest(module: Any) -> str:
    """Hex SHA-256 of what ``module``'s code does: its syntax tree without docstrings
    (``ast.dump``, no line numbers), so that editing a comment or a docstring, or moving
    lines, keeps the key while any change of the code makes a new one.  Where the source
    cannot be read (a zipped install) the package's version stands in."""
    import ast
    import inspect

    try:
        tree = ast.parse(inspect.getsource(module))
    except (OSError, TypeError):
        from importlib.metadata import PackageNotFoundError, version

        try:
            return digest("no source", module.__name__, version("casadi_pm"))
        except PackageNotFoundError:
            return digest("no source, no version", module.__name__)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (
            isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            node.body = body[1:] or [ast.Pass()]
    return digest("code", ast.dump(tree, annotate_fields=False))


def _encode(x: Any, out: Callable[[bytes], Any]) -> None:
    """Write ``x`` as tagged, length-prefixed bytes (so no two values share an encoding)."""

    def chunk(tag: bytes, data: bytes) -> None:
        out(tag + struct.pack("<Q", len(data)) + data)

    if x is None:
        out(b"N")
    elif isinstance(x, bool):
        out(b"T" if x else b"F")
    elif isinstance(x, enum.Enum):
        chunk(b"E", f"{type(x).__qualname__}.{x.name}".encode())
    elif isinstance(x, int):
        chunk(b"I", str(x).encode())
    elif isinstance(x, float):
        chunk(b"D", b"nan" if math.isnan(x) else float(x).hex().encode())  # exact, one NaN
    elif isinstance(x, str):
        chunk(b"S", x.encode("utf-8", "surrogatepass"))
    elif isinstance(x, PurePath):
        chunk(b"P", str(x).encode("utf-8", "surrogatepass"))
    elif isinstance(x, (bytes, bytearray, memoryview)):
        chunk(b"B", bytes(x))
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        names = _field_names(x)
        chunk(b"C", type(x).__qualname__.encode())
        chunk(b"n", str(len(names)).encode())
        for name in names:
            chunk(b"k", name.encode())
            _encode(getattr(x, name), out)
    elif isinstance(x, (tuple, list)) and x and all(type(v) is float for v in x):  # points, angles: one chunk
        chunk(b"l" if isinstance(x, list) else b"u", struct.pack(f"<{len(x)}d", *x))
    elif isinstance(x, (tuple, list)) and len(x) > 1 and _one_dataclass(x):  # poses: field by field
        names = _field_names(x[0])
        chunk(b"V" if isinstance(x, list) else b"W", f"{type(x[0]).__qualname__}:{len(x)}:{len(names)}".encode())
        for name in names:
            chunk(b"k", name.encode())
            _encode_column([getattr(item, name) for item in x], chunk, out)
    elif isinstance(x, (tuple, list)):
        chunk(b"L" if isinstance(x, list) else b"U", str(len(x)).encode())
        for item in x:
            _encode(item, out)
    elif isinstance(x, dict):
        items = sorted((digest(k), digest(v)) for k, v in x.items())
        chunk(b"M", "".join(k + v for k, v in items).encode())
    elif isinstance(x, (set, frozenset)):
        chunk(b"Z", "".join(sorted(digest(item) for item in x)).encode())
    elif _is_array(x):
        import numpy as np

        a = np.ascontiguousarray(x)
        if a.dtype == object:
            _encode(a.tolist(), out)
        else:
            chunk(b"A", f"{a.dtype.str}{a.shape}".encode())
            chunk(b"a", a.tobytes())
    elif _is_numpy_scalar(x):
        _encode(x.item(), out)
    elif hasattr(x, "serialize") and hasattr(x, "n_in"):  # a CasADi Function
        chunk(b"X", x.serialize().encode())
    else:
        raise TypeError(f"digest: cannot key by a {type(x).__module__}.{type(x).__qualname__}")


def _field_names(x: Any) -> tuple:
    names = _FIELDS.get(type(x))
    if names is None:  # one entry per dataclass type of the code: a fixed set, not a cache of data
        names = _FIELDS[type(x)] = tuple(f.name for f in dataclasses.fields(x))
    return names


def _one_dataclass(x) -> bool:
    """Every item of the sequence ``x`` is an instance of one dataclass type."""
    kinds = set(map(type, x))
    return len(kinds) == 1 and dataclasses.is_dataclass(x[0]) and not isinstance(x[0], type)


def _encode_column(values: list, chunk: Callable[[bytes, bytes], None], out: Callable[[bytes], Any]) -> None:
    """One field over a sequence of dataclasses (:func:`_encode`'s ``V``/``W``): all None, or
    all float tuples (lists) of one length packed in one chunk, or else the list item by item.
    Which of the three depends on the values alone, and each is tagged: the encoding stays
    canonical and no two contents share one.  The H-811 grid's 15,625 poses: 1.7 s -> 0.05 s."""
    kinds = set(map(type, values))
    if kinds == {type(None)}:
        chunk(b"c", b"none")
        return
    if len(kinds) == 1 and kinds <= {tuple, list}:
        widths = set(map(len, values))
        flat = [v for item in values for v in item]
        if len(widths) == 1 and flat and set(map(type, flat)) == {float}:
            chunk(b"f" if kinds == {list} else b"g", struct.pack(f"<Q{len(flat)}d", widths.pop(), *flat))
            return
    chunk(b"c", b"items")
    _encode(values, out)


def _is_array(x: Any) -> bool:
    return type(x).__name__ == "ndarray" and type(x).__module__ == "numpy"


def _is_numpy_scalar(x: Any) -> bool:
    return type(x).__module__ == "numpy" and hasattr(x, "item") and getattr(x, "shape", None) == ()


class Memo(Generic[T]):
    """A bounded least-recently-used memo of one kind of thing (the module docstring's policy).

    ``name`` labels it (:func:`memos`), ``bound`` is the most entries it keeps and ``why``
    says why that bound (shown in :func:`memos`, the internals page lists them)."""

    def __init__(self, name: str, bound: int, why: str):
        if bound < 1:
            raise ValueError(f"Memo {name}: bound {bound} < 1")
        self.name, self.bound, self.why = name, int(bound), why
        self._entries: OrderedDict[str, T] = OrderedDict()
        self._owner: Optional[tuple] = None  # (the last owner, its key)
        self._lock = threading.RLock()
        self.hits = self.misses = self.evictions = 0
        _MEMOS.add(self)

    def key(self, *parts: Any, owner: Hashable = None) -> str:
        """The key of ``parts`` (their :func:`digest`), or the last key of ``owner``."""
        last = self._owner
        if owner is not None and last is not None and last[0] is owner:
            return last[1]
        k = digest(self.name, *parts)
        if owner is not None:
            self._owner = (owner, k)
        return k

    def get(self, parts: tuple, build: Callable[[], T], owner: Hashable = None) -> T:
        """The entry of ``parts``, built by ``build()`` on a miss (the oldest-used entry goes
        when the memo is full)."""
        return self.get_key(self.key(*parts, owner=owner), build)

    def get_key(self, key: str, build: Callable[[], T]) -> T:
        """:meth:`get` for a key made already (a digest the caller holds, e.g. the compile
        cache's content key)."""
        with self._lock:
            found = self.lookup(key)
            if found is not _MISSING:
                return found
        value = build()  # outside the lock: a build may ask another memo
        self.put(key, value)
        return value

    def lookup(self, key: str) -> Any:
        """The entry of ``key`` (now the most recently used), or :data:`MISSING`."""
        with self._lock:
            if key in self._entries:
                self.hits += 1
                self._entries.move_to_end(key)
                return self._entries[key]
            self.misses += 1
            return _MISSING

    def put(self, key: str, value: T) -> None:
        """Keep ``value`` under ``key`` (the most recently used); the oldest-used go past the bound."""
        with self._lock:
            self._entries[key] = value
            self._entries.move_to_end(key)
            while len(self._entries) > self.bound:
                self._entries.popitem(last=False)
                self.evictions += 1

    def pop(self, key: str) -> Any:
        """Drop the entry of ``key`` and return it (:data:`MISSING` if there is none)."""
        with self._lock:
            return self._entries.pop(key, _MISSING)

    def clear(self) -> None:
        """Drop every entry and the remembered owner."""
        with self._lock:
            self._entries.clear()
            self._owner = None

    def __len__(self) -> int:
        return len(self._entries)

    def __contains__(self, key: object) -> bool:
        return key in self._entries

    def __repr__(self) -> str:
        return f"Memo({self.name!r}, {len(self)}/{self.bound})"


MISSING = _MISSING  # what :meth:`Memo.lookup` returns on a miss


def memos() -> list:
    """Every live Memo of this process, by name: (name, bound, why)."""
    return sorted((m.name, m.bound, m.why) for m in list(_MEMOS))


def clear_all() -> None:
    """Empty every Memo of this process (a test's fresh start)."""
    for m in list(_MEMOS):
        m.clear()
