"""The calibration's reports in markdown: calibration.md (what was identified, what could
not be, the residuals) and calibration_poses.md (the chosen poses and their observability),
rendered from the records of :mod:`casadi_pm.precision.calibration.result`;
:mod:`.calibration_outputs` writes them."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from ..precision.calibration.result import CalibrationResult, PoseSelection


def _g(v) -> str:
    return f"{v:.4g}"


def render_markdown(result: CalibrationResult, files: Sequence[str] = ()) -> str:
    """calibration.md: what was identified, what could not be, the residuals."""
    r = result
    out = [f"# Calibration of {r.problem}", ""]
    if r.warnings:
        out += ["## Warnings", ""] + [f"- **{w}**" for w in r.warnings] + [""]
    out += [
        f"- measurements: {r.n_measurements} {'full poses' if r.kind == 'pose' else 'points'} "
        f"({r.n_equations} equations); {r.method}",
        f"- parameters: {len(r.parameters)}, identifiable combinations: {r.rank} "
        f"(singular values below {r.threshold:g} x the largest count as unidentifiable)",
        f"- Gauss-Newton: {r.iterations} iterations, {'converged' if r.converged else 'NOT converged'}",
        f"- residual RMS {_g(r.before.rms)} -> {_g(r.after.rms)}, max {_g(r.before.max)} -> {_g(r.after.max)} "
        f"({r.residual_unit}); weighted RMS {_g(r.before.weighted_rms)} -> {_g(r.after.weighted_rms)}",
        f"- variance factor s0^2 = {_g(r.variance_factor)}"
        + (" (near 1 when the stated sigmas are right)" if r.weighted else " (no sigmas: the residual variance)"),
        f"- observability: O1 = {_g(r.observability['O1'])}, smallest identifiable singular value "
        f"{_g(r.observability['O3_smallest_sv'])}, condition {_g(r.observability['condition'])}",
        "",
    ]
    if r.weakest is not None:
        out += [
            f"Least well identified combination (of deviation / scale): `{r.weakest[0].formula()}`, "
            f"standard deviation {r.weakest[1]:.3g} (scale units: the tolerance, else 1); measure where it "
            "moves the residuals most (pm-calibrate --select-poses) to shrink it.",
            "",
        ]
    if r.unidentifiable:
        out += ["## Not identifiable from these measurements", ""]
        out += [
            "Left at the drawing (the estimate has no component along them); the measurements are the same "
            "whatever their value.  The estimates of the parameters they involve hold in that convention "
            "(e.g. P relative to the platform joints), and so does calibrated.yaml:",
            "",
        ]
        for c in r.unidentifiable:
            out.append(f"- {c.description}: `{c.formula()}`")
        out.append("")
    out += ["## Identified deviations", "", "| parameter | estimate | std |", "|---|---:|---:|"]
    for n, e, s in zip(r.parameters, r.estimate, r.std):
        out.append(f"| {n} | {e:.4g} | {s:.3g} |")
    out += ["", "## Singular values of the identification Jacobian", ""]
    out.append(", ".join(f"{v:.3g}" for v in r.singular_values))
    out.append("")
    if r.leg_offsets:
        out += [
            "Leg offsets identified (leg length = sign * (q + offset); calibrated.yaml adds them to "
            "`hexapod.offsets`): " + ", ".join(f"{k} {v:.4g}" for k, v in r.leg_offsets.items()),
            "",
        ]
    if files:
        out += ["Files: " + ", ".join(files), ""]
    return "\n".join(out)


def selection_markdown(problem_name: str, sel: PoseSelection) -> str:
    idx = sel.index
    lines = [
        f"# Calibration poses for {problem_name}",
        "",
        f"{len(sel.indices)} of {sel.n_candidates} usable workspace poses, measured as "
        f"{'full poses' if sel.kind == 'pose' else 'points'}, chosen to maximise the observability index "
        "O1 = (s_1 ... s_r)^(1/r) / sqrt(N) (Borm and Menq 1991) over the "
        f"{sel.rank} identifiable singular values (greedy D-optimal selection, then exchanges).",
        "",
        f"- selected: O1 = {idx['O1']:.4g}, smallest singular value {idx['O3_smallest_sv']:.4g}, "
        f"condition {idx['condition']:.4g}",
        f"- all {sel.n_candidates} candidates: O1 = {sel.index_all['O1']:.4g}, condition "
        f"{sel.index_all['condition']:.4g}",
        "",
    ]
    if sel.skipped:
        lines += ["Left out: " + "; ".join(sel.skipped[:20]) + (" ..." if len(sel.skipped) > 20 else ""), ""]
    return "\n".join(lines)
