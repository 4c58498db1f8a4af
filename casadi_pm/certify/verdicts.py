"""What a certificate over a box of poses says: the dataclass, its result.json form, its
report sentences, and the counterexamples (a stroke or cone violated at a pose, a singular
pose between two poses whose ``det A`` signs differ)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..design.exchange import VIOLATION_RTOL

MAX_LISTED_BOXES = 20
COORDINATES = ("X", "Y", "Z", "phi", "psi", "theta")


@dataclass
class Certificate:
    """The outcome of :func:`casadi_pm.certify.certify_box`.

    ``status[name]`` is ``proved`` (holds on the whole box), ``disproved`` (a counterexample
    pose in ``counterexamples[name]``) or ``undecided`` (some box in ``open_boxes`` neither
    proved nor disproved within the budget), for ``objective`` (max |entry| <= target (1 +
    rtol); without a target: the bound within rtol of the value reached), ``regularity``,
    ``strokes``, ``joint_cones``, ``leg_clearance`` and ``interference`` (the last four only
    when the problem has them).
    ``bound`` is a rigorous upper bound of max |entry| over the box (inf when A may be singular).
    """

    problem: str
    lo: np.ndarray
    hi: np.ndarray
    target: Optional[float]
    rtol: float
    bound: float
    reached: float  # max |entry| certainly reached at some pose (a lower bound of the maximum)
    reached_pose: Optional[list]
    status: dict
    counterexamples: dict
    open_boxes: list  # (bound, lo, hi, [pending property names]), all of them
    boxes: int
    seconds: float
    budget_exhausted: bool
    leg_length: float  # scales angles to lengths when choosing the widest coordinate
    notes: list = field(default_factory=list)
    region: Optional[dict] = None  # RegionMap.to_dict (certify/region_map.py): bounds per (x, y) cell
    monotone_faces: int = 0  # faces enclosed by the monotonicity test (certify/monotone.py)
    monotone_boxes: int = 0  # boxes with at least one such face
    # per property: share of the box's volume proved / disproved (boxes holding a violating pose) /
    # undecided, from the branch and bound's boxes (certify/certificate.py _shares)
    shares: dict = field(default_factory=dict)

    @property
    def proved(self) -> bool:
        return all(s == "proved" for s in self.status.values())

    def open_volume_fraction(self) -> float:
        """Share of the box's volume (over its non-degenerate coordinates) still undecided."""
        free = self.hi > self.lo
        if not free.any():
            return 1.0 if self.open_boxes else 0.0
        total = float(np.prod((self.hi - self.lo)[free]))
        return float(sum(np.prod((hi - lo)[free]) for _, lo, hi, _ in self.open_boxes) / total)

    def listed_boxes(self) -> list:
        """The worst open boxes (largest bound, then largest), at most ``MAX_LISTED_BOXES``."""
        ranked = sorted(self.open_boxes, key=lambda b: (-b[0], -float(np.sum(b[2] - b[1]))))
        return [
            {
                "lo": lo.tolist(),
                "hi": hi.tolist(),
                "widths": (hi - lo).tolist(),
                "bound": _finite(b),
                "undecided": names,
            }
            for b, lo, hi, names in ranked[:MAX_LISTED_BOXES]
        ]

    def to_dict(self) -> dict:
        """For result.json: plain types, infinities as None (JSON has none)."""
        return _plain(self._record())

    def _record(self) -> dict:
        return {
            "problem": self.problem,
            "box": {"lo": self.lo.tolist(), "hi": self.hi.tolist(), "coordinates": list(COORDINATES)},
            "target": self.target,
            "rtol": self.rtol,
            "bound": _finite(self.bound),
            "reached": _finite(self.reached),
            "reached_pose": self.reached_pose,
            "status": dict(self.status),
            "proved": self.proved,
            "counterexamples": self.counterexamples,
            "undecided_boxes": {
                "count": len(self.open_boxes),
                "volume_fraction": self.open_volume_fraction(),
                "listed": self.listed_boxes(),
            },
            "boxes_processed": self.boxes,
            "monotone": {"boxes": self.monotone_boxes, "faces": self.monotone_faces},
            "seconds": self.seconds,
            "boxes_per_second": self.boxes / self.seconds if self.seconds > 0 else None,
            "budget_exhausted": self.budget_exhausted,
            "volume_shares": self.shares,
            "region_map": self.region,
        }

    def lines(self, length: str = "", degrees: bool = False) -> list:
        """Report sentences; poses in the problem file's units (``length``: its length unit,
        ``degrees``: angles in degrees; both said), else as computed (angles in rad)."""

        def pose(x) -> str:
            return format_pose(x, length, degrees)

        angle = "deg" if degrees else "rad"
        box = ", ".join(
            f"{n} in [{_v(a, i, degrees):.6g}, {_v(b, i, degrees):.6g}]"
            for i, (n, a, b) in enumerate(zip(COORDINATES, self.lo, self.hi))
        )
        units = f" ({length + ' for X, Y, Z; ' if length else ''}{angle} for phi, psi, theta)"
        out = [f"Certificate over the pose box {box}{units} ({self.boxes} boxes, {self.seconds:.1f} s)."]
        if np.isfinite(self.bound):
            out.append(
                f"max |objective entry| over the box <= {self.bound:.6g} (rigorous); "
                f"{self.reached:.6g} reached at pose {pose(self.reached_pose)}."
            )
        else:
            out.append("No finite bound of the objective entries: A = dq/dx is not proved regular on the whole box.")
        if self.target is None:
            objective = f"objective bound within {self.rtol:g} (relative) of the value reached"
        else:
            objective = f"objective <= {self.target:.6g} (1 + {self.rtol:g})"
        for name, state in self.status.items():
            what = {
                "objective": objective,
                "regularity": "regularity of A",
                "strokes": f"strokes (to {VIOLATION_RTOL:g} of each stroke's width)",
                "joint_cones": f"joint cones (to {VIOLATION_RTOL:g} of each cone's angle)",
                "leg_clearance": f"leg clearance (to {VIOLATION_RTOL:g} of the clearance)",
                "interference": f"the interference rule (to {VIOLATION_RTOL:g} of d_min)",
            }.get(name, name)
            sentence = f"{what}: {state}"
            cx = self.counterexamples.get(name)
            if state == "disproved" and cx:
                sentence += f", at pose {pose(cx['pose'])}"
                if "detail" in cx:
                    sentence += f" ({cx['detail']})"
            share = self.shares.get(name)
            if share and state != "proved":
                sentence += f" [{share_text(share, pose)}]"
            out.append(sentence + ".")
        if self.open_boxes:
            out.append(
                f"{len(self.open_boxes)} boxes undecided ({100 * self.open_volume_fraction():.3g} % of the volume)"
                + (", budget exhausted" if self.budget_exhausted else "")
                + "; the worst:"
            )
            for b in self.listed_boxes()[:5]:
                centre = 0.5 * (np.array(b["lo"]) + np.array(b["hi"]))
                widths = ", ".join(f"{_v(w, i, degrees):.6g}" for i, w in enumerate(b["widths"]))
                out.append(f"  centre {pose(centre)}, widths ({widths}): {', '.join(b['undecided'])} undecided")
        return out + list(self.notes)


def share_text(share: dict, pose=None) -> str:
    """``of the box's volume: 0.2 % proved, 99.8 % in boxes holding a violating pose, 0 % undecided;
    sampled: 41 % of 4096 poses violate, the worst q1 13.3 mm beyond its stroke at (...)``;
    ``pose``: formats a pose (the file's units)."""
    names = {
        "proved": "proved",
        "disproved": "disproved (boxes each holding a violating pose)",
        "undecided": "undecided",
    }
    text = "of the box's volume: " + ", ".join(
        f"{_percent(share[k])} {names[k]}" for k in ("proved", "disproved", "undecided") if k in share
    )
    found = share.get("sampled")
    if found:
        text += (
            f"; sampled: {_percent(found['share'])} of {found['samples']} Sobol poses violate, the worst "
            f"{found['detail']} at {(pose or _pose)(found['worst_pose'])}"
        )
    return text


def _percent(v: float) -> str:
    return f"{100 * v:.3g} %" if v >= 1e-6 else "0 %"


def _v(value, i: int, degrees: bool) -> float:
    """Coordinate ``i`` of a pose (X Y Z phi psi theta) in the file's units."""
    return float(np.degrees(value)) if degrees and i >= 3 else float(value)


def format_pose(x, length: str = "", degrees: bool = False) -> str:
    """A pose ``(X, Y, Z, phi, psi, theta)`` as the file writes it, units said:
    ``(-10, -10, 260) mm, (phi, psi, theta) = (5, -4, 4) deg``; without a length unit and
    in radians, the bare tuple as computed."""
    if x is None:
        return "-"
    if not length and not degrees:
        return _pose(x)
    point = ", ".join(f"{v:.6g}" for v in x[:3])
    angles = ", ".join(f"{_v(v, 3, degrees):.6g}" for v in x[3:])
    return f"({point}){' ' + length if length else ''}, (phi, psi, theta) = ({angles}) {'deg' if degrees else 'rad'}"


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _finite(v):
    return float(v) if np.isfinite(v) else None


def _pose(x) -> str:
    return "(" + ", ".join(f"{v:.6g}" for v in x) + ")"


def stroke_violation(maps, design, pose) -> dict:
    q = np.asarray(maps.actuators(design, pose), float).ravel()
    stroke = np.asarray(maps.problem.constraints.stroke, float)
    excess = np.maximum(stroke[:, 0] - q, q - stroke[:, 1])
    k = int(np.argmax(excess))
    return {
        "pose": list(map(float, pose)),
        "leg": k + 1,
        "q": float(q[k]),
        "stroke": stroke[k].tolist(),
        "detail": f"q{k + 1} = {q[k]:.6g} outside [{stroke[k, 0]:.6g}, {stroke[k, 1]:.6g}]",
    }


def cone_violation(maps, design, pose) -> dict:
    g = np.asarray(maps.cones(design, pose), float).ravel()
    k = int(np.argmin(g))
    cone = maps.problem.constraints.joint_cones[k]
    # the row is u.n - cos(max angle) (design/pose_map.py): the bend is acos(row + cos(max angle))
    bend = float(np.degrees(np.arccos(np.clip(g[k] + np.cos(cone.max_angle), -1.0, 1.0))))
    return {
        "pose": list(map(float, pose)),
        "row": k + 1,
        "joint": f"{cone.side} {cone.leg + 1}",
        "value": float(g[k]),
        "bend_deg": bend,
        "detail": f"joint {cone.side} {cone.leg + 1} bends {bend:.4g} deg > its cone "
        f"{np.degrees(cone.max_angle):.4g} deg",
    }


def locate_sign_change(maps, design, pose_a, pose_b, steps: int = 60) -> dict:
    """A singular pose between two poses whose ``det A`` signs differ (proved by intervals):
    bisection of the segment on the floating-point determinant."""
    pose_a, pose_b = np.asarray(pose_a, float), np.asarray(pose_b, float)

    def det(t):
        return float(np.linalg.det(np.asarray(maps.inverse_jacobian(design, pose_a + t * (pose_b - pose_a)))))

    d_a, d_b = det(0.0), det(1.0)
    t0, t1 = 0.0, 1.0
    for _ in range(steps):
        t = 0.5 * (t0 + t1)
        if np.sign(det(t)) == np.sign(d_a):
            t0 = t
        else:
            t1 = t
    pose = pose_a + 0.5 * (t0 + t1) * (pose_b - pose_a)
    return {
        "pose": pose.tolist(),
        "between": [pose_a.tolist(), pose_b.tolist()],
        "det": [d_a, d_b],
        "detail": f"det A changes sign between two poses of the box ({d_a:.3g} and {d_b:.3g})",
    }
