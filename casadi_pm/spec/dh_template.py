"""What every family template (:mod:`.planar_3rpr`, :mod:`.delta`, :mod:`.rus_hexapod`)
shares: its ``platform`` section checked, and the DH-loop problem it hands on.

A template writes the ``joints``, ``actuators``, ``matrices``, ``loops``, ``platform``
and ``legs`` of the DH-loop front end; the other sections of the file are copied as they
are (the loader reads them as for any DH problem).
"""

from __future__ import annotations

from ..errors import ProblemError
from .checks import identifier, show


def actuator_names(node: dict, family: str, default: list, what: str) -> list:
    """``<family>.actuators``: ``len(default)`` identifiers (``what`` they are, for the message)."""
    acts = node.get("actuators", default)
    if not isinstance(acts, list) or len(acts) != len(default):
        raise ProblemError(f"{family}.actuators", f"expected {len(default)} names ({what}), found {show(acts)}")
    for i, a in enumerate(acts):
        identifier(a, f"{family}.actuators[{i}]")
    return list(acts)


def platform_section(data: dict, family: str) -> dict:
    """A copy of the file's ``platform`` mapping (empty if not given); ``frame`` is refused:
    the template places the platform frame itself."""
    node = data.get("platform")
    if node is not None and not isinstance(node, dict):
        raise ProblemError("platform", f"expected a mapping, found {show(node)}")
    platform = dict(node or {})
    if "frame" in platform:
        raise ProblemError("platform.frame", f"the {family} template places the platform frame itself")
    return platform


def dh_problem(data: dict, family: str, *, joints, actuators, matrices, loops, platform, legs) -> dict:
    """The DH-loop problem: ``data`` without ``model``, the family's section and ``platform``,
    plus what the template wrote."""
    out = {k: v for k, v in data.items() if k not in ("model", family, "platform")}
    out.update(
        model="dh_loops",
        joints=list(joints),
        actuators=list(actuators),
        matrices=matrices,
        loops=loops,
        platform=platform,
        legs=legs,
    )
    return out
