"""view.html: an interactive 3D view of a result (plotly), offline.

One 3D scene per design (initial, and final after an optimisation), side by side with
the same axes: the base and the platform as filled polygons in two colours (with their
outlines), the legs (each as its chain of links when the Problem is given: the crank and
rod of a 6-RUS, the elbow of a 3-RRR, the rail and rod of a 3-PRS, the Delta's crank and
parallelogram; :mod:`casadi_pm.model.chains`), the joint centres and the platform point P, a legend (click an
entry to hide it in both scenes) and a slider over the poses (each pose is a plotly
frame).  A singular pose is drawn from the configuration inverse kinematics reached
there and titled as singular.  Lengths are labelled with ``result.units``.

The figure is a plain dict (``view_figure``), embedded as JSON in a
``<script type="application/json" id="casadi-pm-view">`` block.  plotly.js (4.8 MB) is not
inlined: the page loads ``plotly.min.js`` from its own folder, where :func:`write_view`
writes it (from the installed ``plotly`` package, as plotly's own
``include_plotlyjs="directory"`` does) as a file of the same output set, so the page opens
without a network and a run's folder holds one plotly.js, not one per page.  A page whose
plotly.min.js is missing (view.html copied alone) says so instead of drawing nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..atomic import write_atomic
from ..results.types import PoseDesign, Result, SingularPose, to_plain
from .plots import BASE_COLOUR, LEG_COLOUR, PLATFORM_COLOUR, POINT_COLOUR, polygon_order
from .report_text import euler_text, vector_text

VIEW_ID = "casadi-pm-view"
PLOTLY_JS = "plotly.min.js"  # beside view.html, in the same output set
TRACES = ("base", "base outline", "platform", "platform outline", "legs", "joint centres", "P")
# The most poses the slider holds (one plotly frame each, ~8 kB of JSON for a hexapod's two
# designs).  A 15,625-pose grid drew every pose: a view of 130 MB that took most of the
# figures' 48 s; 500 frames keep the page near 4 MB and the slider usable (:func:`shown_poses`).
MAX_VIEW_POSES = 500


def _where(point, euler) -> str:
    return f"P = {vector_text(point)}, {euler_text(euler)}"


def _pose_geometry(rec):
    """(base, platform, point, status) of one design at one pose, or None where nothing can be drawn."""
    if isinstance(rec, PoseDesign):
        m = rec.selected
        point = np.asarray(m.platform_point, float).ravel()
        return (
            np.asarray(m.joint_centres.base, float),
            np.asarray(m.joint_centres.platform, float),
            point,
            f"objective {m.objective:.4g}<br>{_where(point, m.euler)}",
        )
    if isinstance(rec, SingularPose) and rec.joint_centres is not None:
        point = np.asarray(rec.point, float).ravel()
        return (
            np.asarray(rec.joint_centres.base, float),
            np.asarray(rec.joint_centres.platform, float),
            point,
            f"SINGULAR (cond {rec.condition:.3g}), not analysed<br>{_where(point, rec.euler)}",
        )
    return None


def _polygon(pts, colour, name, outline, scene, show):
    """A filled polygon (a fan of triangles about the centroid) through ``pts`` and its outline."""
    ring = pts[polygon_order(pts)]
    c = ring.mean(axis=0)
    verts = np.vstack([c, ring])
    n = len(ring)
    return [
        {
            "type": "mesh3d",
            "name": name,
            "legendgroup": name,
            "showlegend": show,
            "scene": scene,
            "x": verts[:, 0],
            "y": verts[:, 1],
            "z": verts[:, 2],
            "i": [0] * n,
            "j": list(range(1, n + 1)),
            "k": [(t % n) + 1 for t in range(1, n + 1)],
            "color": colour,
            "opacity": 0.45,
            "flatshading": True,
            "hoverinfo": "name",
        },
        {
            "type": "scatter3d",
            "mode": "lines",
            "name": outline,
            "legendgroup": name,
            "showlegend": False,
            "scene": scene,
            "x": np.append(ring[:, 0], ring[0, 0]),
            "y": np.append(ring[:, 1], ring[0, 1]),
            "z": np.append(ring[:, 2], ring[0, 2]),
            "line": {"color": colour, "width": 5},
            "hoverinfo": "skip",
        },
    ]


def _empty(kind, name, scene, show, **style):
    trace = {
        "type": kind,
        "name": name,
        "legendgroup": name.replace(" outline", ""),
        "showlegend": show,
        "scene": scene,
        "x": [],
        "y": [],
        "z": [],
        **style,
    }
    if kind == "mesh3d":
        trace.update(i=[], j=[], k=[])
    return trace


def design_traces(geometry, tag, scene, units, show_legend, chains=None) -> list:
    """The seven traces (``TRACES``) of one design at one pose; empty ones if ``geometry`` is None.
    ``chains``: (leg polylines, extra polylines), each an (n, 3) array, drawn as the legs
    (:mod:`casadi_pm.model.chains`); None: each leg the line of its joint centres."""
    names = [f"{t} ({tag})" for t in TRACES]
    show = [show_legend and t in ("base", "platform", "legs", "joint centres", "P") for t in TRACES]
    if geometry is None:
        return [
            _empty("mesh3d", names[0], scene, show[0], color=BASE_COLOUR),
            _empty("scatter3d", names[1], scene, False, mode="lines"),
            _empty("mesh3d", names[2], scene, show[2], color=PLATFORM_COLOUR),
            _empty("scatter3d", names[3], scene, False, mode="lines"),
            _empty("scatter3d", names[4], scene, show[4], mode="lines"),
            _empty("scatter3d", names[5], scene, show[5], mode="markers"),
            _empty("scatter3d", names[6], scene, show[6], mode="markers"),
        ]
    base, plat, point, _ = geometry
    out = _polygon(base, BASE_COLOUR, names[0], names[1], scene, show[0])
    out += _polygon(plat, PLATFORM_COLOUR, names[2], names[3], scene, show[2])
    lx: list = []
    ly: list = []
    lz: list = []
    text: list = []
    if chains is None:
        for k in range(len(base)):
            length = float(np.linalg.norm(plat[k] - base[k]))
            for axis, lst in enumerate((lx, ly, lz)):
                lst += [base[k][axis], plat[k][axis], None]
            text += [f"leg {k + 1}: length {length:.5g} {units}"] * 2 + [None]
    else:
        legs, extras = chains
        named = [(f"leg {k + 1}", line) for k, line in enumerate(legs)] + [("links", line) for line in extras]
        for name, line in named:
            links = np.linalg.norm(np.diff(line, axis=0), axis=1)
            if len(links) == 1:
                label = f"{name}: length {links[0]:.5g} {units}"
            else:
                label = f"{name}: links {', '.join(f'{x:.5g}' for x in links)} {units}"
            for axis, lst in enumerate((lx, ly, lz)):
                lst += list(line[:, axis]) + [None]
            text += [label] * len(line) + [None]
    out.append(
        {
            "type": "scatter3d",
            "mode": "lines",
            "name": names[4],
            "legendgroup": names[4],
            "showlegend": show[4],
            "scene": scene,
            "x": lx,
            "y": ly,
            "z": lz,
            "text": text,
            "hoverinfo": "text",
            "line": {"color": LEG_COLOUR, "width": 7},
        }
    )
    joints = np.vstack([base, plat])
    labels = [f"B{k + 1}" for k in range(len(base))] + [f"P{k + 1}" for k in range(len(plat))]
    out.append(
        {
            "type": "scatter3d",
            "mode": "markers+text",
            "name": names[5],
            "legendgroup": names[5],
            "showlegend": show[5],
            "scene": scene,
            "x": joints[:, 0],
            "y": joints[:, 1],
            "z": joints[:, 2],
            "text": labels,
            "textposition": "top center",
            "textfont": {"size": 9},
            "marker": {"size": 4, "color": [BASE_COLOUR] * len(base) + [PLATFORM_COLOUR] * len(plat)},
        }
    )
    out.append(
        {
            "type": "scatter3d",
            "mode": "markers",
            "name": names[6],
            "legendgroup": names[6],
            "showlegend": show[6],
            "scene": scene,
            "x": [point[0]],
            "y": [point[1]],
            "z": [point[2]],
            "marker": {"size": 6, "color": POINT_COLOUR, "symbol": "diamond"},
            "hovertext": [f"P = ({point[0]:.5g}, {point[1]:.5g}, {point[2]:.5g}) {units}"],
            "hoverinfo": "text",
        }
    )
    return out


def _tags(result: Result) -> list:
    return ["initial"] + (["final"] if result.optimized else [])


def active_poses(result: Result) -> dict:
    """1-based pose -> the objective entries active there at the optimum ("pose 15 dY/dq4")."""
    out: dict = {}
    for label in (result.objective.active_entries or []) if result.optimized else []:
        head, _, entry = label.partition(" ")[2].partition(" ")
        if head.isdigit():
            out.setdefault(int(head), []).append(entry)
    return out


def _titles(result: Result, k: int, geometries, active: dict) -> list:
    out = []
    for tag, geo in zip(_tags(result), geometries):
        status = geo[3] if geo is not None else "not analysed"
        mark = f" (active at the optimum: {', '.join(active[k + 1])})" if tag == "final" and k + 1 in active else ""
        out.append(f"{tag} design, pose {k + 1}: {status}{mark}")
    return out


def _annotations(titles) -> list:
    n = len(titles)
    return [
        {
            "text": t,
            "x": (i + 0.5) / n,
            "y": 1.0,
            "xref": "paper",
            "yref": "paper",
            "showarrow": False,
            "xanchor": "center",
            "yanchor": "bottom",
            "font": {"size": 13},
        }
        for i, t in enumerate(titles)
    ]


def shown_poses(result: Result, limit: int = MAX_VIEW_POSES) -> list:
    """The 0-based poses the view shows: every pose up to ``limit``; beyond, the rule is
    pose 1, each design's worst pose, the poses active at the optimum and the singular ones
    (at most ``limit`` of these, in that order), then poses evenly spaced over the file's
    order (``numpy.linspace`` over the indices) until ``limit``; shown in the file's order."""
    n = len(result.poses)
    if n <= limit:
        return list(range(n))
    must = [0]
    for w in (result.objective.worst_pose or {}).values():
        must.append(w.pose - 1)
    must += [k - 1 for k in sorted(active_poses(result))]
    must += [k - 1 for k in (result.diagnostics.singular_poses if result.diagnostics else [])]
    chosen = list(dict.fromkeys(k for k in must if 0 <= k < n))[:limit]
    taken = set(chosen)
    spread = np.unique(np.linspace(0, n - 1, limit).round().astype(int))
    for k in spread:
        if len(chosen) >= limit:
            break
        if int(k) not in taken:
            chosen.append(int(k))
            taken.add(int(k))
    return sorted(chosen)


def chain_lines(result: Result, problem, shown, tags) -> dict:
    """(pose, tag) -> (leg polylines, extra polylines) of the selected mode of each design at
    each pose of ``shown`` that has one (:mod:`casadi_pm.model.chains`, one mapped
    evaluation per design); a singular pose (no passive joint values) is not in it."""
    from ..model.chains import leg_chains

    chains = leg_chains(problem)
    mech = problem.mechanism
    out: dict = {}
    for tag in tags:
        values = getattr(result.design, tag)
        ks = [k for k in shown if isinstance(getattr(result.poses[k], tag), PoseDesign)]
        if values is None or not ks:
            continue
        modes = [getattr(result.poses[k], tag).selected for k in ks]
        thetas = [[m.joints[n] for n in mech.joints] for m in modes]
        qs = [[m.actuators[n] for n in mech.actuators] for m in modes]
        ps = [problem.design_vector(values)] * len(ks)
        pts = chains.points_at(thetas, qs, ps)
        tol = 1e-9 * max(float(np.max(np.abs(pts), initial=0.0)), 1.0)
        for k, block in zip(ks, pts):
            out[(k, tag)] = chains.polylines(block, tol)
    return out


def view_figure(result: Result, problem=None) -> dict:
    """The plotly figure (a dict: data, layout, frames) of ``result``: one scene per design,
    one frame per pose shown (:func:`shown_poses`: all up to :data:`MAX_VIEW_POSES`).
    With ``problem`` (the Problem of ``result``) each leg is drawn as its chain of links
    (:func:`chain_lines`: the crank and rod of a 6-RUS, the elbow of a 3-RRR, the Delta's
    parallelograms); without, as the line of its joint centres."""
    tags, units = _tags(result), result.units
    scenes = ["scene" if i == 0 else f"scene{i + 1}" for i in range(len(tags))]
    shown = shown_poses(result, MAX_VIEW_POSES)
    per_pose = [(k, [_pose_geometry(getattr(result.poses[k], tag)) for tag in tags]) for k in shown]
    lines = chain_lines(result, problem, shown, tags) if problem is not None else {}
    active = active_poses(result)  # marked on the slider (*) and in the frame's title
    frames: list = []
    allp: list = []
    for k, geos in per_pose:
        data = []
        for i, (tag, geo) in enumerate(zip(tags, geos)):
            chain = lines.get((k, tag))
            data += design_traces(geo, tag, scenes[i], units, show_legend=True, chains=chain)
            if geo is not None:
                allp.append(np.vstack([geo[0], geo[1], geo[2][None]]))
            if chain is not None:
                allp += chain[0] + chain[1]
        frames.append(
            {
                "name": f"pose {k + 1}",
                "data": data,
                "layout": {"annotations": _annotations(_titles(result, k, geos, active))},
            }
        )
    pts = np.vstack(allp) if allp else np.zeros((1, 3))
    c, half = pts.mean(axis=0), max((pts.max(axis=0) - pts.min(axis=0)).max() / 2, 1e-9) * 1.1
    n_poses = len(result.poses)
    count = f"{n_poses} pose{'s' if n_poses != 1 else ''}"
    if len(shown) < n_poses:
        count = (
            f"{len(shown)} of {n_poses} poses: pose 1, the worst, the active and singular ones, the rest evenly spaced"
        )
    layout = {
        "title": {
            "text": f"{result.problem}: {'initial and final design' if result.optimized else 'initial design'}"
            f" ({count}); lengths in {units}",
            "x": 0.5,
        },
        "legend": {
            "orientation": "h",
            "x": 0.5,
            "xanchor": "center",
            "y": 0.0,
            "yanchor": "bottom",
            "groupclick": "togglegroup",
        },
        "margin": {"l": 0, "r": 0, "t": 90, "b": 110},
        "annotations": frames[0]["layout"]["annotations"],
        "height": 680,
    }
    n = len(scenes)
    for i, s in enumerate(scenes):
        axes = {
            f"{a}axis": {"title": {"text": f"{a.upper()} [{units}]"}, "range": [c[j] - half, c[j] + half]}
            for j, a in enumerate("xyz")
        }
        layout[s] = {"domain": {"x": [i / n, (i + 1) / n], "y": [0.08, 1.0]}, "aspectmode": "cube", **axes}
    if len(frames) > 1:
        anim = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
        layout["sliders"] = [
            {
                "active": 0,
                "pad": {"t": 10},
                "currentvalue": {"prefix": "pose (* active at the optimum) "},
                "len": 0.9,
                "x": 0.05,
                "y": 0.0,
                "yanchor": "top",
                "steps": [
                    {
                        "label": f"{k + 1}*" if k + 1 in active else str(k + 1),
                        "method": "animate",
                        "args": [[f["name"]], anim],
                    }
                    for k, f in zip(shown, frames)
                ],
            }
        ]
    return to_plain({"data": frames[0]["data"], "layout": layout, "frames": frames})


def plotly_js() -> str:
    """plotly.js of the installed ``plotly`` package (what ``include_plotlyjs`` writes)."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError:  # a declared dependency; say what to install if it is missing
        raise RuntimeError("view.html needs the plotly package (pip install plotly)") from None
    return get_plotlyjs()


MISSING_PLOTLY = (
    f"This 3D view needs {PLOTLY_JS} in the same folder as this page; pm-optimize writes it beside "
    "view.html (the folder was copied without it, or the view was written without it): run pm-optimize again "
    "into this folder."
)


def render_html(figure: dict, title: str) -> str:
    """An HTML page that loads plotly.js from ``PLOTLY_JS`` beside it (no network), the
    figure as embedded JSON."""
    payload = json.dumps(figure, separators=(",", ":")).replace("</", "<\\/")
    safe = title.replace("&", "&amp;").replace("<", "&lt;")
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{safe}</title>
<script type="text/javascript" src="{PLOTLY_JS}" charset="utf-8"></script>
<style>body {{ margin: 0; font-family: sans-serif; }} #plot {{ width: 100vw; height: 96vh; }}</style>
</head>
<body>
<div id="plot"></div>
<script type="application/json" id="{VIEW_ID}">{payload}</script>
<script type="text/javascript">
(function () {{
  if (typeof Plotly === "undefined") {{
    document.getElementById("plot").textContent = {json.dumps(MISSING_PLOTLY)};
    return;
  }}
  var fig = JSON.parse(document.getElementById("{VIEW_ID}").textContent);
  Plotly.newPlot("plot", fig.data, fig.layout, {{responsive: true, displaylogo: false}}).then(function () {{
    if (fig.frames && fig.frames.length > 1) {{ Plotly.addFrames("plot", fig.frames); }}
  }});
}})();
</script>
</body>
</html>
"""


def read_view_figure(html: str) -> dict:
    """The figure embedded in a view.html (for tests and tools)."""
    start = html.index(f'id="{VIEW_ID}">') + len(f'id="{VIEW_ID}">')
    return json.loads(html[start : html.index("</script>", start)])  # JSON reads the escaped "<\\/" itself


def write_view(path, result: Result, problem=None) -> list:
    """view.html of ``result`` at ``path`` and plotly.js beside it (``PLOTLY_JS``), each
    written atomically; into an output set's staging folder they are moved in together with
    the rest of the set.  ``problem``: the Problem of ``result``, to draw each leg as its
    chain of links (:func:`view_figure`).  Returns the two names."""
    path = Path(path)
    write_atomic(path.parent / PLOTLY_JS, plotly_js())
    write_atomic(path, render_html(view_figure(result, problem), f"{result.problem}: 3D view"))
    return [path.name, PLOTLY_JS]
