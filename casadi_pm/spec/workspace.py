"""Poses of a problem: actuator values, platform poses, or a workspace (a grid of points
times orientations, or a trajectory through waypoints) sampled into platform poses.

Sizes are checked before any pose is built: at most :data:`MAX_POSES` in all.
"""

from __future__ import annotations

import numpy as np

from ..errors import ProblemError
from .checks import mapping, number, show, type_name, vector
from .magnitudes import angles, lengths
from .schema import OUTPUT_ROWS, ActuatorPose, PlatformPose, WorkspaceBox
from .units import RADIAN_METRES, Units, euler_angles, refuse_pi_in_degrees

MAX_BOX_SAMPLES = 65_536  # Sobol samples per round of a box search: batched, ~1 ms per 1000 poses
MAX_CERTIFY_BOXES = 10_000_000  # boxes of a certificate's branch and bound (~200 bytes each when open)
ANGLE_ROWS = OUTPUT_ROWS[3:]  # phi, psi, theta: the Euler angles of a pose, in order
MAX_POSES = 20_000  # the NLP assembled from pose blocks solves 10,000 poses in minutes (benchmarks)


def _point(x, path) -> tuple:
    """A position [x, y, z]: three numbers, each a length within the magnitude limits."""
    return lengths(vector(x, path, 3), path)


def _euler(x, path, unit: Units) -> tuple:
    """Euler angles [phi, psi, theta] as written (within the magnitude limits), in radians
    (spec/units.py: degrees converted, degree-looking radians refused, pi in degrees refused)."""
    refuse_pi_in_degrees(x, path, unit)
    return euler_angles(angles(vector(x, path, 3), path), path, unit)


# the families whose template gives platform poses an initial configuration (model/rus_ik.py,
# model/delta_ik.py, planar_3rpr_ik.py, planar_3rrr_ik.py, prs3_ik.py); a lower-mobility one
# prescribes only its platform.dof coordinates
PLATFORM_POSE_FAMILIES = ("rus_hexapod", "delta", "planar_3rpr", "planar_3rrr", "prs3")
TASK_AXES = ("X", "Y", "Z")  # the position rows of OUTPUT_ROWS; the angles follow them


def fixed_coordinate(point, euler, dof) -> tuple | None:
    """The first coordinate a pose (point, euler) sets to other than 0 that ``dof`` (a
    lower-mobility platform's task coordinates) leaves to the mechanism: ("point", i) or
    ("euler", i); None if there is none (or the platform has all six)."""
    if dof is None or len(dof) == 6:
        return None
    for kind, values, names in (("point", point, TASK_AXES), ("euler", euler, ANGLE_ROWS)):
        for i, (v, name) in enumerate(zip(values, names)):
            if name not in dof and float(v) != 0.0:
                return kind, i
    return None


def refuse_fixed(point, euler, dof, family, point_path, euler_path) -> None:
    """ProblemError at the key that prescribes a coordinate the mechanism sets itself."""
    hit = fixed_coordinate(point, euler, dof)
    if hit is None:
        return
    kind, i = hit
    name = (TASK_AXES if kind == "point" else ANGLE_ROWS)[i]
    path = point_path(i) if kind == "point" else euler_path(i)
    raise ProblemError(
        path,
        f"{name} is not a task coordinate of the {family or 'mechanism'}'s platform (platform.dof: "
        f"{', '.join(dof)}): the mechanism sets it, a pose cannot prescribe it; give 0 there",
    )


def _places_platform(model, family) -> bool:
    """Whether platform poses can be solved: the hexapod front end, or a family of
    :data:`PLATFORM_POSE_FAMILIES`."""
    return model == "hexapod" or family in PLATFORM_POSE_FAMILIES


def poses(node, n_act, model, unit: Units = RADIAN_METRES, family: str = "", dof=None) -> tuple:
    """``poses:`` either actuator values ``{q: [...]}`` or platform poses ``{point, euler}``
    (of a lower-mobility platform, ``dof``: only its task coordinates, the others 0)."""
    if node == [] or node is None:
        return ()
    if not isinstance(node, list):
        raise ProblemError("poses", f"expected a list of poses, found {type_name(node)}")
    if len(node) > MAX_POSES:
        raise ProblemError("poses", f"{len(node)} poses; at most {MAX_POSES} are supported")
    out: list = []
    for i, pose in enumerate(node):
        path = f"poses[{i}]"
        if isinstance(pose, dict) and "q" in pose:
            mapping(pose, path, ("q",))
            out.append(ActuatorPose(vector(pose["q"], f"{path}.q", n_act)))
        else:
            mapping(pose, path, ("point",), ("euler",))
            out.append(
                PlatformPose(
                    _point(pose["point"], f"{path}.point"), _euler(pose.get("euler", [0, 0, 0]), f"{path}.euler", unit)
                )
            )
        if type(out[-1]) is not type(out[0]):
            raise ProblemError(
                path, "all poses must be of one kind: actuator values (q) or platform poses (point, euler)"
            )
    if isinstance(out[0], PlatformPose) and not _places_platform(model, family):
        raise ProblemError(
            "poses",
            f"platform poses (solved by inverse kinematics) need model: hexapod or a family of "
            f"{', '.join(PLATFORM_POSE_FAMILIES)}; for DH loops give actuator values q",
        )
    for i, pose in enumerate(out):
        if isinstance(pose, PlatformPose):
            refuse_fixed(
                pose.point,
                pose.euler,
                dof,
                family,
                lambda j, i=i: f"poses[{i}].point[{j}]",
                lambda j, i=i: f"poses[{i}].euler[{j}]",
            )
    return tuple(out)


def workspace(node, model, unit: Units = RADIAN_METRES, family: str = "", dof=None) -> tuple:
    """Platform poses of a workspace: a grid of points times a list of orientations, a
    trajectory through waypoints (pose = point + Euler angles, linearly interpolated), or a
    continuous box (its starting pose set: :func:`box_start_poses`)."""
    mapping(node, "workspace", (), ("grid", "euler", "orientations", "trajectory", "box", "box_search"))
    if not _places_platform(model, family):
        raise ProblemError(
            "workspace",
            f"a workspace of platform poses needs model: hexapod or a family of {', '.join(PLATFORM_POSE_FAMILIES)}",
        )
    kinds = [k for k in ("grid", "trajectory", "box") if k in node]
    if len(kinds) != 1:
        raise ProblemError("workspace", f"give exactly one of grid, trajectory or box, found {kinds or 'none'}")
    if "box_search" in node and "box" not in node:
        raise ProblemError("workspace.box_search", "box_search sets how a box workspace is searched; give box")
    lower = dof is not None and len(dof) < 6
    if "box" in node and lower:
        raise ProblemError(
            "workspace.box",
            f"a box workspace is searched over all six coordinates; the {family}'s platform moves "
            f"{', '.join(dof)} only: give a grid or a trajectory",
        )
    if "box" in node:
        if "euler" in node or "orientations" in node:
            raise ProblemError("workspace", "a box sets its orientations by phi, psi, theta ranges; drop euler")
        return box_start_poses(workspace_box(node, unit))
    if "trajectory" in node:
        out = _trajectory(node["trajectory"], unit)
        if lower:  # the waypoints' coordinates; the samples lie between them
            tr = node["trajectory"]
            for i, (pt, eu) in enumerate(zip(tr["points"], tr.get("euler", [[0, 0, 0]] * len(tr["points"])))):
                refuse_fixed(
                    _point(pt, ""),
                    _euler(eu, "", unit),
                    dof,
                    family,
                    lambda j, i=i: f"workspace.trajectory.points[{i}][{j}]",
                    lambda j, i=i: f"workspace.trajectory.euler[{i}][{j}]",
                )
        return out
    out = _grid(node, unit)
    if lower:  # the grid's ranges, then each orientation
        grid, zero = node["grid"], (0.0, 0.0, 0.0)
        for end in (0, 1):
            corner = tuple(float(grid[k][end]) for k in "xyz")
            refuse_fixed(corner, zero, dof, family, lambda j: f"workspace.grid.{'xyz'[j]}", str)
        ors = node["orientations"] if "orientations" in node else [node.get("euler", [0, 0, 0])]
        for i, eu in enumerate(ors):
            where = f"workspace.orientations[{i}]" if "orientations" in node else "workspace.euler"
            refuse_fixed(zero, _euler(eu, where, unit), dof, family, str, lambda j, w=where: f"{w}[{j}]")
    return out


def _trajectory(node, unit) -> tuple:
    tr = mapping(node, "workspace.trajectory", ("points", "samples"), ("euler", "duration"))
    pts = tr["points"]
    if not isinstance(pts, list) or len(pts) < 2 or len(pts) > MAX_POSES:
        raise ProblemError(
            "workspace.trajectory.points", f"expected 2..{MAX_POSES} waypoints [x, y, z], found {show(pts)}"
        )
    pts = [_point(v, f"workspace.trajectory.points[{i}]") for i, v in enumerate(pts)]
    eul = tr.get("euler", [[0, 0, 0]] * len(pts))
    if not isinstance(eul, list) or len(eul) != len(pts):
        raise ProblemError(
            "workspace.trajectory.euler",
            f"expected one [phi, psi, theta] per waypoint ({len(pts)}), found {show(eul)}",
        )
    eul = [_euler(v, f"workspace.trajectory.euler[{i}]", unit) for i, v in enumerate(eul)]
    n = number(tr["samples"], "workspace.trajectory.samples", positive=True, integer=True)
    if n < 2 or n > MAX_POSES:
        raise ProblemError("workspace.trajectory.samples", f"expected 2..{MAX_POSES} samples, found {n}")
    if trajectory_times(node) is not None and n > len(pts):  # checked with the rest
        from ..notices import notice

        # between two waypoints the path is a straight segment at constant speed: a sample at a
        # corner sees the change of velocity in one step, an acceleration that grows with samples
        notice(
            f"warning: workspace.trajectory: {n} samples on {len(pts)} waypoints; the path is straight between "
            "waypoints, so the accelerations (and dynamic leg forces) at its corners are artefacts of the "
            "sampling that grow with the samples; give one waypoint per sample for a smooth manoeuvre"
        )
    # samples evenly spaced in the waypoint parameter (0 .. number of segments)
    out = []
    for k in range(n):
        s_ = k * (len(pts) - 1) / (n - 1)
        i = min(int(s_), len(pts) - 2)
        f = s_ - i
        out.append(
            PlatformPose(
                tuple(a + f * (b - a) for a, b in zip(pts[i], pts[i + 1])),
                tuple(a + f * (b - a) for a, b in zip(eul[i], eul[i + 1])),
            )
        )
    return tuple(out)


MAX_DURATION = 86_400.0  # s: a trajectory's duration (a day; a manoeuvre lasts seconds)
MIN_TIMED_SAMPLES = 4  # the one-sided second-order acceleration at an end needs four samples


def trajectory_times(node) -> tuple | None:
    """The sample times (s) of ``workspace.trajectory`` with ``duration: T``, or None without it.

    The samples are evenly spaced in time, t_k = k T / (samples - 1), as they are in the
    waypoint parameter: waypoint i is passed at i T / (points - 1), so each segment takes
    T / (points - 1) at constant speed along it (a smooth manoeuvre is given by many waypoints)."""
    if not isinstance(node, dict) or "duration" not in node:
        return None
    path = "workspace.trajectory.duration"
    duration = number(node["duration"], path, positive=True)
    if duration > MAX_DURATION:
        raise ProblemError(path, f"expected a duration in seconds of at most {MAX_DURATION:g}, found {duration:g}")
    n = int(number(node["samples"], "workspace.trajectory.samples", positive=True, integer=True))
    if n < MIN_TIMED_SAMPLES:
        raise ProblemError(
            "workspace.trajectory.samples",
            f"a timed trajectory (duration) needs at least {MIN_TIMED_SAMPLES} samples for its accelerations "
            f"(second-order differences, one-sided at the ends), found {n}",
        )
    return tuple(k * duration / (n - 1) for k in range(n))


def _grid(node, unit) -> tuple:
    if "euler" in node and "orientations" in node:
        raise ProblemError("workspace", "give euler (one orientation) or orientations (a list), not both")
    grid = mapping(node["grid"], "workspace.grid", ("x", "y", "z"))
    ranges = []
    for k in ("x", "y", "z"):
        lo, hi, n = vector(grid[k], f"workspace.grid.{k}", 3)
        lengths((lo, hi), f"workspace.grid.{k}")
        if not float(n).is_integer() or n < 1 or n > 1000:
            raise ProblemError(
                f"workspace.grid.{k}", f"expected [lo, hi, n] with 1 <= n <= 1000, found {show(grid[k])}"
            )
        if lo > hi:
            raise ProblemError(f"workspace.grid.{k}", f"lo {lo} is above hi {hi}")
        ranges.append((lo, hi, int(n)))
    if "orientations" in node:
        ors = node["orientations"]
        if not isinstance(ors, list) or not ors or len(ors) > MAX_POSES:
            raise ProblemError(
                "workspace.orientations", f"expected a list of 1..{MAX_POSES} [phi, psi, theta], found {show(ors)}"
            )
        eulers = [_euler(v, f"workspace.orientations[{i}]", unit) for i, v in enumerate(ors)]
    else:
        eulers = [_euler(node.get("euler", [0, 0, 0]), "workspace.euler", unit)]
    count = len(eulers) * ranges[0][2] * ranges[1][2] * ranges[2][2]
    if count > MAX_POSES:  # counted before a single pose is built
        raise ProblemError("workspace.grid", f"{count} poses; at most {MAX_POSES} are supported")
    axes = [[lo] if n == 1 else [lo + (hi - lo) * i / (n - 1) for i in range(n)] for lo, hi, n in ranges]
    return tuple(PlatformPose((x, y, z), e) for e in eulers for z in axes[2] for y in axes[1] for x in axes[0])


BOX_AXES = ("x", "y", "z", "phi", "psi", "theta")
BOX_START_MAX_CORNERS = 64  # 2^6: every corner of a 6-D box


def workspace_box(node, unit: Units = RADIAN_METRES) -> WorkspaceBox:
    """``workspace.box: {x: [lo, hi], y, z, phi, psi, theta}`` (an angle left out is fixed at
    0; lengths in the file's unit, angles in its angle unit) and ``workspace.box_search``."""
    box = mapping(node["box"], "workspace.box", ("x", "y", "z"), ("phi", "psi", "theta"))
    lo, hi = [], []
    for k in BOX_AXES:
        path = f"workspace.box.{k}"
        if k not in ("x", "y", "z"):
            refuse_pi_in_degrees(box.get(k, [0, 0]), path, unit)
        a, b = vector(box.get(k, [0, 0]), path, 2)
        if a > b:  # said in the numbers as written (degrees in a degree file)
            raise ProblemError(path, f"lo {a:g} is above hi {b:g}")
        if k in ("x", "y", "z"):
            a, b = lengths((a, b), path)
        else:
            a, b = euler_angles(angles((a, b, 0), path), path, unit)[:2]
        lo.append(float(a))
        hi.append(float(b))
    search = mapping(
        node.get("box_search") or {},
        "workspace.box_search",
        (),
        ("samples", "rtol", "max_rounds", "certify_seconds", "certify_boxes", "map_cells", "map_rtol", "map_seconds"),
    )
    samples = number(search.get("samples", 1024), "workspace.box_search.samples", positive=True, integer=True)
    if not 16 <= samples <= MAX_BOX_SAMPLES:
        raise ProblemError(
            "workspace.box_search.samples", f"expected 16 .. {MAX_BOX_SAMPLES} samples per round, found {samples}"
        )
    rtol = number(search.get("rtol", 1e-3), "workspace.box_search.rtol", positive=True)
    if not rtol < 1:
        raise ProblemError("workspace.box_search.rtol", f"expected a relative tolerance below 1, found {rtol}")
    rounds = number(search.get("max_rounds", 12), "workspace.box_search.max_rounds", positive=True, integer=True)
    if rounds > 100:
        raise ProblemError("workspace.box_search.max_rounds", f"expected at most 100 rounds, found {rounds}")
    seconds = number(search.get("certify_seconds", 60), "workspace.box_search.certify_seconds")
    if not 0 <= seconds <= 86_400:
        raise ProblemError(
            "workspace.box_search.certify_seconds", f"expected 0 (no certificate) .. 86400 s, found {seconds}"
        )
    boxes = number(
        search.get("certify_boxes", 200_000), "workspace.box_search.certify_boxes", positive=True, integer=True
    )
    if boxes > MAX_CERTIFY_BOXES:  # each open box is kept in memory: bounded before the run
        raise ProblemError(
            "workspace.box_search.certify_boxes", f"expected at most {MAX_CERTIFY_BOXES} boxes, found {boxes}"
        )
    cells = number(search.get("map_cells", 8), "workspace.box_search.map_cells", integer=True)
    if not 0 <= cells <= MAX_MAP_CELLS:
        raise ProblemError(
            "workspace.box_search.map_cells", f"expected 0 (no map) .. {MAX_MAP_CELLS} cells per axis, found {cells}"
        )
    map_rtol = number(search.get("map_rtol", 0.05), "workspace.box_search.map_rtol", positive=True)
    if not map_rtol < 1:
        raise ProblemError("workspace.box_search.map_rtol", f"expected a relative gap below 1, found {map_rtol}")
    map_seconds = number(search.get("map_seconds", 10), "workspace.box_search.map_seconds")
    if not 0 <= map_seconds <= 86_400:
        raise ProblemError("workspace.box_search.map_seconds", f"expected 0 .. 86400 s, found {map_seconds}")
    return WorkspaceBox(
        tuple(lo),
        tuple(hi),
        int(samples),
        float(rtol),
        int(rounds),
        float(seconds),
        int(boxes),
        int(cells),
        float(map_rtol),
        float(map_seconds),
    )


MAX_MAP_CELLS = 32  # per axis: 1,024 cells in result.json at most


def check_box_objective(problem) -> None:
    """A box workspace is designed through the closed-form maps (design/pose_map.py), which
    know the precision and force objectives only."""
    if problem.workspace_box is not None and problem.objective.kind not in ("precision", "force"):
        raise ProblemError(
            "objective.kind",
            f"a box workspace is designed for objective precision or force (its closed-form maps), "
            f"found {problem.objective.kind}; use a grid workspace for it",
        )


def box_start_poses(box: WorkspaceBox) -> tuple:
    """The starting pose set of a box: its centre and every corner of its non-degenerate axes."""
    import itertools

    lo, hi = np.array(box.lo), np.array(box.hi)
    free = np.flatnonzero(hi > lo)
    centre = (lo + hi) / 2
    out = [centre]
    for signs in itertools.product((0, 1), repeat=free.size) if free.size else ():  # a point box: its centre
        x = centre.copy()
        x[free] = np.where(np.array(signs, bool), hi[free], lo[free])
        out.append(x)
    return tuple(PlatformPose(tuple(map(float, x[:3])), tuple(map(float, x[3:]))) for x in out)
