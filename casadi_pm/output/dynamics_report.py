"""report.md's "Dynamics along the trajectory" tables (the ``dynamics`` section,
results/dynamics.py): per leg its worst static and worst dynamic force with the time and
pose where each occurs; the peak velocity and acceleration of the platform."""

from __future__ import annotations

import math

PEAK_NAMES = {
    "velocity": "velocity of P",
    "acceleration": "acceleration of P",
    "angular_velocity": "angular velocity",
    "angular_acceleration": "angular acceleration",
}


def _g(v: float) -> str:
    """4 digits; rounding noise of an angle or a coordinate that is 0 (below 1e-9) as 0."""
    return "0" if abs(v) < 1e-9 else f"{v:.4g}"


def _legs(rec) -> list:
    u = rec.units["length"]
    lines = [
        "| leg | worst static force (N) | at t (s) | sample | worst dynamic force (N) | at t (s) | sample "
        f"| P there ({u}) | Euler there (deg) | dynamic / static |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for leg in rec.legs:
        point = ", ".join(_g(v) for v in leg.worst_dynamic_point)
        euler = ", ".join(_g(math.degrees(v)) for v in leg.worst_dynamic_euler)
        ratio = "-" if leg.worst_static_force == 0 else f"{abs(leg.worst_dynamic_force / leg.worst_static_force):.4g}"
        lines.append(
            f"| {leg.leg} ({leg.actuator}) | {leg.worst_static_force:+.4g} | {leg.worst_static_time:.4g} | "
            f"{leg.worst_static_sample} | {leg.worst_dynamic_force:+.4g} | {leg.worst_dynamic_time:.4g} | "
            f"{leg.worst_dynamic_sample} | {point} | {euler} | {ratio} |"
        )
    return lines


def _peaks(rec) -> list:
    lines = ["| peak | value | at t (s) | sample |", "|---|---|---|---|"]
    for p in rec.peaks:
        name = PEAK_NAMES.get(p.quantity, p.quantity)
        lines.append(f"| {name} | {p.value:.4g} {p.unit} | {p.time:.4g} | {p.sample} |")
    return lines


def report_lines(result) -> list:
    """The section's lines, or [] without a ``dynamics`` section."""
    if not result.dynamics:
        return []
    lines = ["## Dynamics along the trajectory (payload inverse dynamics)", ""]
    first = next((r for r in result.dynamics.values() if not isinstance(r, str)), None)
    if first is not None:
        times = first.times
        lines += [
            f"{len(times)} samples over {times[-1]:.4g} s (step {times[1] - times[0]:.4g} s), payload "
            f"{first.mass:g} kg"
            + (
                ""
                if first.leg_mass is None
                else f", legs {', '.join(f'{v:g}' for v in first.leg_mass)} kg (each at the midpoint of its joints)"
            )
            + f". Velocities and accelerations by {first.method}. Leg forces > 0 push; the "
            "static ones are those of the same pose at rest (Precision under load: the payload alone).",
            "",
        ]
    for tag, rec in result.dynamics.items():
        lines += [f"### {tag} design", ""]
        if isinstance(rec, str):
            lines += [f"Dynamics {rec}.", ""]
            continue
        lines += _legs(rec) + [""] + _peaks(rec) + [""]
        if rec.max_leg_force is not None:
            worst = max(abs(leg.worst_dynamic_force) for leg in rec.legs)
            verdict = "within" if worst <= rec.max_leg_force else "BEYOND"
            lines += [
                f"- constraints.max_leg_force {rec.max_leg_force:g} N bounds the static and the dynamic forces at "
                f"every sample (NLP rows for both); the worst dynamic force {worst:.4g} N is {verdict} it.",
                "",
            ]
    return lines
