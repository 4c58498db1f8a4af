"""The typed records of a box workspace's result (``workspace.box``): ``result.workspace_box``
(the exchange's rounds and the box search, design/box_exchange.py) and ``result.certificate``
(what the interval certificate proved over the box, certify/section.py certificate_record).

Built from the plain sections those modules compute (:func:`box_search_record`,
:func:`certificate_summary`), so that ``to_dict`` gives result.json's layout key for key;
read through attributes (``result.certificate.constraints.singularity.margin``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Dict, List, Optional

from .record import Record, _omit_none


@dataclass(repr=False)
class CertificateRegion(Record):
    lo: List[float]  # x, y, z in the file's length unit, phi, psi, theta in rad
    hi: List[float]
    coordinates: List[str]
    units: str


@dataclass(repr=False)
class Singularity(Record):
    certified: bool  # regularity of dq/dx proved over the whole box
    status: Optional[str]
    margin: Optional[float]  # a sampled value, not a bound (margin_is)
    margin_is: str


@dataclass(repr=False)
class CertifiedConstraints(Record):
    """Per constraint: proved, disproved, undecided, or "none in the problem"."""

    stroke: str
    joint_cones: str
    clearance: str
    interference: str
    singularity: Singularity


@dataclass(repr=False)
class CounterExample(Record):
    pose: List[float]  # in the file's units (BoxCertificate.pose_units)
    detail: Optional[str]


@dataclass(repr=False)
class SampledViolation(Record):
    """A disproved stroke or cone over Sobol poses of the box (an estimate, not a bound)."""

    share_violating: float
    samples: int
    worst_violation: float  # in worst_violation_unit: mm beyond a stroke, deg beyond a cone
    worst_violation_unit: str
    worst_at: str  # the actuator or the joint
    worst_pose: List[float]  # in the file's units


@dataclass(repr=False)
class ConstraintVerdict(Record):
    status: str  # proved | disproved | undecided
    volume_shares: Dict[str, float]  # proved, disproved, undecided: shares of the box's volume
    counterexample: Optional[CounterExample] = _omit_none()
    sampled: Optional[SampledViolation] = _omit_none()


@dataclass(repr=False)
class BoxCertificate(Record):
    """``result.certificate``: what is proved over which region (issue 22's summary; the full
    record is ``result.workspace_box.certificate``)."""

    region: CertificateRegion
    objective_bound: Optional[float]  # rigorous upper bound of max |entry| over the box
    objective_bound_from: Optional[str]  # the branch and bound, or the certified map's cells
    objective_sampled_max: Optional[float]
    objective_pose_set: Optional[float]
    certified: bool  # every property the certificate covers proved (not_covered: the ones it does not)
    constraints: CertifiedConstraints
    verdicts: Dict[str, ConstraintVerdict]  # per property but the objective
    pose_units: str
    boxes_proven: int
    boxes_undecided: int
    rounds: int
    poses_used: int
    wall_s: Optional[float]
    # the file's constraints the certificate does not evaluate (checked by the box search only)
    not_covered: List[str] = field(default_factory=list)


@dataclass(repr=False)
class BoxSearchRecord(Record):
    """``result.workspace_box``: the box, the exchange's rounds (``converged`` None for an
    analysis: no design solved), the box search at the last design and the certificate's full
    record (``certificate``: a mapping, certify/verdicts.py Certificate.to_dict and
    certify/section.py; None where none was computed)."""

    lo: List[float]
    hi: List[float]
    samples_per_round: int
    rtol: float
    converged: Optional[bool]
    stop_reason: str
    final_poses: int
    largest_found: Optional[float]
    largest_pose: Optional[List[float]]
    min_singular_value: Optional[float]  # sampled, not a bound
    # the load constraints (design/box_loads.py): NLP rows at the pose set, checked by the box
    # search's samples and local searches, not covered by the interval certificate
    checked_at_found_poses_only: List[str] = field(default_factory=list)
    worst_slack: Optional[Dict[str, float]] = _omit_none()  # an analysis: per constraint kind
    violations_found: Optional[List[dict]] = _omit_none()  # an analysis: the violating poses found
    rounds: List[dict] = field(default_factory=list)  # design/box_exchange.py BoxRound.to_dict
    certificate: Optional[dict] = None


def _build(cls, plain: dict):
    names = {f.name for f in fields(cls)}
    extra = set(plain) - names
    if extra:  # a key the record does not know would be lost from result.json
        raise ValueError(f"{cls.__name__}: unknown keys {sorted(extra)}")
    return cls(**plain)


def box_search_record(plain: dict) -> BoxSearchRecord:
    """The typed ``workspace_box`` of a plain section (design/box_exchange.py _summary)."""
    return _build(BoxSearchRecord, dict(plain))


def certificate_summary(plain: dict) -> BoxCertificate:
    """The typed ``certificate`` of certify/section.py certificate_record's mapping."""
    d = dict(plain)
    c = dict(d["constraints"])
    c["singularity"] = _build(Singularity, c["singularity"])
    d["region"] = _build(CertificateRegion, d["region"])
    d["constraints"] = _build(CertifiedConstraints, c)
    verdicts = {}
    for name, v in d["verdicts"].items():
        v = dict(v)
        if "counterexample" in v:
            v["counterexample"] = _build(CounterExample, v["counterexample"])
        if "sampled" in v:
            v["sampled"] = _build(SampledViolation, v["sampled"])
        verdicts[name] = _build(ConstraintVerdict, v)
    d["verdicts"] = verdicts
    return _build(BoxCertificate, d)
