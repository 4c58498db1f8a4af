"""``units:`` of a problem file: the length unit every length is written in, and whether
angles are written in radians or degrees.

    units: {length: mm, angle: deg}

The length unit is a label: casadi_pm computes in the file's own numbers (the design NLP
is scale-free, so a problem in mm and the same in m give the same design, scaled) and
every table, figure axis, the 3D view and result.json say it.  The angle unit is applied
when the file is read: angles written in degrees are turned into radians there, so the
model and the solvers hold radians; result.json writes them back in the file's angle unit
(results/written_units.py) and the report shows degrees.  Where ``angle: deg`` applies is listed in
:data:`DEGREE_FIELDS`; the DH loops' ``theta`` and ``alpha`` fields stay in radians
(their expressions are written with ``pi``), so a DH problem refuses ``angle: deg`` (the
``rus_hexapod``, ``prs3`` and ``planar_3rrr`` templates convert their own angles, spec/dh_template.py).

In a radian file an Euler angle beyond 2 pi in magnitude is refused: it is almost surely
a degree value (``[10, 0, 0]`` meant 10 deg), and a radian-valued workspace of several
turns has no use.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional

from ..errors import ProblemError
from .checks import mapping, show

# metres per unit: the labels a designer writes; only the name is used for computing
LENGTH_UNITS = {"m": 1.0, "dm": 0.1, "cm": 0.01, "mm": 1e-3, "um": 1e-6, "in": 0.0254, "ft": 0.3048}
ANGLE_UNITS = ("rad", "deg")
DEGREE_FIELDS = (
    "poses[].euler",
    "workspace.euler",
    "workspace.orientations",
    "workspace.trajectory.euler",
    "hexapod.layout.base_spacing",
    "hexapod.layout.platform_spacing",
    "rus_hexapod.base_half_angle",
    "rus_hexapod.platform_half_angle",
    "rus_hexapod.crank_beta",
    "poses[].q (rus_hexapod: the crank angles)",
    "constraints.stroke (rus_hexapod: the crank angles)",
    "prs3.rail_angle",
    "prs3.arm_angles",
    "poses[].q (planar_3rrr: the crank angles)",
    "constraints.stroke (planar_3rrr: the crank angles)",
)
# the models a degree file may describe: the hexapod, and the templates that convert their own angles
DEGREE_MODELS = ("hexapod", "rus_hexapod", "prs3", "planar_3rrr")
MAX_RADIAN_EULER = 2 * math.pi


@dataclass(frozen=True)
class Units:
    """The units a problem file is written in (``units:``; default metres and radians)."""

    length: str = "m"
    angle: str = "rad"
    given: tuple = ()  # the keys the file wrote (the others are defaults; the report says which)

    @property
    def degrees(self) -> bool:
        return self.angle == "deg"

    def describe(self) -> str:
        """``lengths in mm (units.length), angles in rad (the default)``."""

        def source(key):
            return f"units.{key}" if key in self.given else "the default"

        return f"lengths in {self.length} ({source('length')}), angles in {self.angle} ({source('angle')})"


RADIAN_METRES = Units()  # the defaults, for readers called without a problem's units


def units(node, model: str) -> Units:
    """Read ``units: {length, angle}``; both optional."""
    if node is None:
        return Units()
    mapping(node, "units", (), ("length", "angle"))
    length = node.get("length", "m")
    if not isinstance(length, str) or length not in LENGTH_UNITS:
        raise ProblemError("units.length", f"expected one of {', '.join(LENGTH_UNITS)}, found {show(length)}")
    angle = node.get("angle", "rad")
    if not isinstance(angle, str) or angle not in ANGLE_UNITS:
        raise ProblemError("units.angle", f"expected rad or deg, found {show(angle)}")
    if angle == "deg" and model not in DEGREE_MODELS:
        raise ProblemError(
            "units.angle",
            "angle: deg applies to platform poses, the hexapod layout and the rus_hexapod, prs3 and planar_3rrr "
            "templates' angles; the DH "
            f"loops' theta and alpha fields are in radians (write them with pi), so a {model} problem keeps angle: rad",
        )
    return Units(length, angle, given=tuple(k for k in ("length", "angle") if k in node))


def _pi_as_radians(text: str) -> bool:
    """``pi`` in ``text`` other than as a divisor (``x*180/pi`` converts radians to degrees)."""
    return any(not text[: m.start()].rstrip().endswith("/") for m in re.finditer(r"\bpi\b", text))


def refuse_pi_in_degrees(raw, path: str, unit: Optional[Units]) -> None:
    """In a degree file, an angle written as an expression with ``pi`` (``"pi/18"``) is refused:
    it would be read as degrees (0.1745 deg, not 10 deg), almost surely not what was meant;
    ``pi`` as a divisor (``"0.3*180/pi"``, radians written as degrees) is accepted.
    ``unit`` None: the value is in degrees whatever the file's unit (``max_angle_deg``)."""
    if unit is not None and not unit.degrees:
        return
    for i, v in enumerate(raw if isinstance(raw, (list, tuple)) else [raw]):
        if isinstance(v, str) and _pi_as_radians(v):
            where = f"{path}[{i}]" if isinstance(raw, (list, tuple)) else path
            raise ProblemError(
                where,
                f"{v!r} uses pi, but this value is in degrees "
                + (
                    "(units: {angle: deg}), so it would be read as degrees; write it in degrees, or declare "
                    "units: {angle: rad}"
                    if unit is not None
                    else "(the key says so); write it in degrees"
                ),
            )


def euler_angles(values: tuple, path: str, unit: Units) -> tuple:
    """Euler angles as written at ``path``, in radians: converted from degrees where the file
    says so; in a radian file an angle beyond 2 pi is refused as a likely degree value."""
    if unit.degrees:
        for i, v in enumerate(values):
            if abs(v) > 360:
                raise ProblemError(f"{path}[{i}]", f"Euler angle {v:g} deg is beyond a full turn (360 deg)")
        return tuple(math.radians(v) for v in values)
    for i, v in enumerate(values):
        if abs(v) > MAX_RADIAN_EULER:
            raise ProblemError(
                f"{path}[{i}]",
                f"Euler angle {v:g} rad is beyond 2 pi ({MAX_RADIAN_EULER:.4f}); it looks like degrees: "
                f"write it in radians ({math.radians(v):.6g}) or declare units: {{angle: deg}}",
            )
    return values


# A platform turned more than a quarter turn about one Euler axis is rare in a workspace
# requirement; in a radian file it is more often a degree value below 2 pi (5 meant as
# 5 deg reads as 286 deg).  Not refused: said before the solve and in a stroke refusal.
SUSPECT_RADIAN_EULER = math.pi / 2


def _euler_source(problem) -> str:
    """Where a problem's Euler angles come from, for a hint: its box's angle ranges, or its poses."""
    return "workspace.box phi, psi, theta" if problem.workspace_box is not None else "the platform's Euler angles"


def _largest_euler(problem) -> float:
    """The largest |Euler angle| (rad) of the poses (a box's: its corners, so its bounds)."""
    return max((abs(e) for pose in problem.poses for e in pose.euler), default=0.0)


def degree_like_euler(problem) -> str:
    """A sentence when a radian file's Euler angles (poses, workspace grid or box) reach beyond
    a quarter turn, else ''."""
    if problem.units.degrees or not problem.platform_poses:
        return ""
    largest = _largest_euler(problem)
    if largest <= SUSPECT_RADIAN_EULER:
        return ""
    return (
        f"{_euler_source(problem)} reach {largest:g} rad ({math.degrees(largest):.4g} deg), read as radians "
        f"({'units.angle: rad' if 'angle' in problem.units.given else 'the default: units.angle is not set'}); "
        "it looks like degrees: if they are, declare units: {angle: deg}"
    )


# In a degree file, an orientation range of a fifth of a degree or less is rare as a
# requirement, while radians typed into a degree file land there (a mirror's +-3 deg written
# as +-0.0524 reads +-0.0524 deg). Not refused: said before the solve.
SUSPECT_DEGREE_EULER = 0.2  # deg: radians of up to 11 deg typed as degrees


def radian_like_euler(problem) -> str:
    """A sentence when a degree file's nonzero Euler angles (poses, workspace grid or box)
    all stay within :data:`SUSPECT_DEGREE_EULER`, else ''."""
    if not problem.units.degrees or not problem.platform_poses:
        return ""
    largest = math.degrees(_largest_euler(problem))
    if not 0 < largest <= SUSPECT_DEGREE_EULER:
        return ""
    return (
        f"{_euler_source(problem)} reach only {largest:.4g} deg (units.angle: deg): an orientation range "
        f"that small looks like radians ({largest:.4g} rad = {math.degrees(largest):.4g} deg); if they are "
        "radians, write them in degrees or declare units: {angle: rad}"
    )


def angle_unit_hints(problem) -> list:
    """The angle-unit hints of a problem (degree-looking radians, radian-looking degrees), for
    the run's warnings before any solve or analysis."""
    return [h for h in (degree_like_euler(problem), radian_like_euler(problem)) if h]


def angle_expression(text, unit: Units, path: str = "hexapod.layout"):
    """A layout angle as written (a number or an expression string), in radians: degrees are
    converted by wrapping the expression, so design variables keep the file's unit."""
    if not unit.degrees:
        return text
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return math.radians(text)
    if isinstance(text, str):
        refuse_pi_in_degrees(text, path, unit)
        return f"({text})*pi/180"
    return text  # not a number nor an expression: the reader's own check reports it
