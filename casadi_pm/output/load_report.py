"""report.md's "Precision under load" tables (the ``loads`` section, results/loads.py): per
leg its actuator and length range against the stroke, its worst static force with the pose
and its stiffness; per axis the smallest stiffness and the worst deflection with the pose;
the smallest eigenvalue of the translational stiffness; the first natural frequency."""

from __future__ import annotations

import math

ROTATION_AXES = ("rx", "ry", "rz")


def _g(v, digits=4) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}g}"


def _legs(rec) -> list:
    u = rec.units["length"]
    lines = [
        f"| leg | actuator range ({u}) | stroke ({u}) | leg length range ({u}) | worst static force (N) | at pose "
        f"| k ({rec.units['stiffness']}) |",
        "|---|---|---|---|---|---|---|",
    ]
    for leg in rec.legs:
        stroke = "-" if leg.stroke is None else f"[{leg.stroke[0]:g}, {leg.stroke[1]:g}]"
        lo, hi = leg.stiffness_range
        k = "-" if rec.stiffness_given is None else (_g(lo) if math.isclose(lo, hi) else f"{_g(lo)} .. {_g(hi)}")
        lines.append(
            f"| {leg.leg} ({leg.actuator}) | {_g(leg.actuator_range[0], 6)} .. {_g(leg.actuator_range[1], 6)} | "
            f"{stroke} | {_g(leg.length_range[0], 6)} .. {_g(leg.length_range[1], 6)} | {leg.worst_force:+.4g} | "
            f"{leg.worst_force_pose} | {k} |"
        )
    return lines


def _axes(rec) -> list:
    u = rec.units
    lines = [
        "| axis | smallest stiffness K_ii | at pose | worst deflection | at pose |",
        "|---|---|---|---|---|",
    ]
    for ax in rec.axes:
        rot = ax.axis in ROTATION_AXES
        k_unit = u["rotational_stiffness"] if rot else u["stiffness"]
        d = ax.deflection_worst
        d_text = f"{d:+.4g} rad ({math.degrees(d):+.4g} deg)" if rot else f"{d:+.4g} {u['length']}"
        k_text = f"{_g(ax.stiffness_min)} {k_unit}"
        lines.append(f"| {ax.axis} | {k_text} | {ax.stiffness_min_pose} | {d_text} | {ax.deflection_worst_pose} |")
    return lines


def _design(tag, rec) -> list:
    u = rec.units
    lines = [f"### {tag} design", ""]
    lines += _legs(rec) + [""]
    if rec.stiffness_given is None:
        return lines + ["No stiffness: given (leg forces only).", ""]
    lines += _axes(rec) + [""]
    lines.append(
        f"- smallest eigenvalue of the translational stiffness K[:3, :3]: {_g(rec.translational_eigenvalues_min)} "
        f"{u['stiffness']} (pose {rec.translational_eigenvalues_pose}); of the full K (mixed units): "
        f"{_g(rec.stiffness_eigenvalues_min)}"
    )
    if rec.first_frequency_hz is not None:
        lines.append(
            f"- first natural frequency (rigid platform and payload on {_leg_masses(rec)}): "
            f"{_g(rec.first_frequency_hz)} Hz "
            f"at pose {rec.first_frequency_pose}; the six there: "
            + ", ".join(_g(f) for f in rec.frequencies_hz)
            + " Hz"
        )
        firsts = rec.first_frequencies_hz
        hi = int(max(range(len(firsts)), key=lambda k: firsts[k]))
        line = (
            f"- first natural frequency per pose over the {len(firsts)} poses: {_g(rec.first_frequency_hz, 6)} Hz "
            f"(pose {rec.first_frequency_pose}) .. {_g(float(firsts[hi]), 6)} Hz (pose {rec.poses[hi]})"
        )
        if rec.min_frequency is not None:
            f_min = rec.min_frequency

            def listed(poses):
                return f"{len(poses)} pose(s){': ' + ', '.join(map(str, poses[:8])) if poses else ''}"

            # below the limit is a violation; within 1e-6 above it, binding (not the same thing)
            below = [rec.poses[k] for k, f in enumerate(firsts) if f < f_min * (1 - 1e-9)]
            binding = [rec.poses[k] for k, f in enumerate(firsts) if f_min * (1 - 1e-9) <= f < f_min * (1 + 1e-6)]
            verdict = "BELOW, violated at " + listed(below) if below else "within"
            line += (
                f"; constraints.min_frequency {f_min:g} Hz: {verdict} "
                f"(worst margin {100 * (rec.first_frequency_hz / f_min - 1):+.3g} %"
                + (f", binding within 1e-6 at {listed(binding)}" if binding else "")
                + ")"
            )
        lines.append(line)
    limits = []
    if rec.max_deflection is not None:
        limits.append(f"max_deflection {rec.max_deflection:g} {u['length']}")
    if rec.max_leg_force is not None:
        limits.append(f"max_leg_force {rec.max_leg_force:g} N")
    if rec.min_frequency is not None:
        limits.append(f"min_frequency {rec.min_frequency:g} Hz")
    if limits:
        lines.append("- constraints: " + ", ".join(limits) + " (violations are listed under the warnings)")
    return lines + [""]


def report_lines(result) -> list:
    """The section's lines, or [] without a ``loads`` section."""
    if not result.loads:
        return []
    first = next(iter(result.loads.values()))
    lines = ["## Precision under load (stiffness and payload)", ""]
    pay = first.payload
    what = (
        "the file's load only"
        if pay is None
        else (
            f"payload {pay['mass']:g} kg at {pay['center_of_mass']} ({first.units['length']}, platform frame), "
            f"gravity {pay['gravity']} m/s^2, plus the file's load"
        )
    )
    given = {"k": "k per leg", "E, area": "k_i = E A / L_i at each pose"}.get(first.stiffness_given or "", "none")
    if first.joint_stiffness is not None:
        js = first.joint_stiffness
        k_j = _g(js[0]) if all(math.isclose(v, js[0]) for v in js) else ", ".join(_g(v) for v in js)
        given += (
            f", in series with the joints' axial stiffness {k_j} {first.units['stiffness']} "
            "(1/k = 1/k_leg + 1/k_joints: the k in the table is the effective one)"
        )
    lines += [
        f"Load case: {what}. Leg stiffness: {given}. Deflections of the platform point P (X, Y, Z in "
        f"{first.units['length']}) and its small rotation (rx, ry, rz, base frame); static leg forces by virtual "
        "work, > 0 pushing. Over the regular poses; casadi_pm/precision/stiffness.py.",
        "",
    ]
    for tag, rec in result.loads.items():
        lines += _design(tag, rec)
    return lines


def _leg_masses(rec) -> str:
    """How the legs enter the frequencies: massless, or their midpoint masses (precision/leg_masses.py)."""
    bodies = (rec.payload or {}).get("leg_bodies")
    if bodies:
        cyl, pis = bodies["cylinder"]["mass"], bodies["piston"]["mass"]
        return (
            f"legs as cylinder ({', '.join(f'{v:g}' for v in sorted(set(cyl)))} kg) and piston "
            f"({', '.join(f'{v:g}' for v in sorted(set(pis)))} kg) bodies turning about their base joints "
            f"({bodies['given']}; their inertia in M, their weights in f)"
        )
    legs = (rec.payload or {}).get("leg_mass")
    if not legs:
        return "massless legs"
    return "legs of " + ", ".join(f"{v:g}" for v in legs) + " kg at mid-leg (m/4 at each platform joint; weights in f)"
