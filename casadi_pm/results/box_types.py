"""The typed records of a box workspace's result (``workspace.box``): ``result.workspace_box``
(the exchange's rounds and the box search, design/box_exchange.py) and ``result.certificate``
(what the interval certificate proved over the box, certify/section.py certificate_record).

Built from the plain sections those modules compute (:func:`box_search_record`,
:func:`certificate_detail`, :func:`certificate_summary`), so that ``to_dict`` gives result.json's layout key for key;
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
class CertifiedBox(Record):
    """The box the certificate's branch and bound covered (x, y, z in the file's length unit,
    phi, psi, theta in rad)."""

    lo: List[float]
    hi: List[float]
    coordinates: List[str]


@dataclass(repr=False)
class UndecidedBoxes(Record):
    """The boxes neither proved nor disproved within the budget."""

    count: int
    volume_fraction: float  # of the box's volume, over its non-degenerate coordinates
    listed: List[dict]  # the worst ones (lo, hi, widths, bound, undecided), certify/verdicts.py listed_boxes


@dataclass(repr=False)
class MonotoneFaces(Record):
    """Faces enclosed by the monotonicity test (certify/monotone.py) and the boxes holding one."""

    boxes: int
    faces: int


@dataclass(repr=False)
class CertificateDetail(Record):
    """``result.workspace_box.certificate``: the interval certificate's full record
    (certify/verdicts.py Certificate.to_dict and certify/section.py certificate_section), of
    which ``result.certificate`` (:class:`BoxCertificate`) is the summary.  Not computed
    (``computed`` False): only ``why``.  Per property in ``status`` and ``counterexamples``:
    objective, regularity, strokes, joint_cones, leg_clearance, interference."""

    problem: Optional[str] = None
    box: Optional[CertifiedBox] = None
    target: Optional[float] = None  # the objective the final design reached on its pose set; None: an analysis
    rtol: Optional[float] = None
    bound: Optional[float] = None  # rigorous upper bound of max |entry| over the box; None: not finite
    reached: Optional[float] = None  # max |entry| reached at a pose of the box (a lower bound of the maximum)
    reached_pose: Optional[List[float]] = None  # x, y, z, phi, psi, theta (rad)
    status: Optional[Dict[str, str]] = None  # property -> proved | disproved | undecided
    proved: Optional[bool] = None  # every property proved
    counterexamples: Optional[Dict[str, dict]] = None  # property -> pose (rad), pose_file_units, detail
    undecided_boxes: Optional[UndecidedBoxes] = None
    boxes_processed: Optional[int] = None
    monotone: Optional[MonotoneFaces] = None
    seconds: Optional[float] = None
    boxes_per_second: Optional[float] = None
    budget_exhausted: Optional[bool] = None
    volume_shares: Optional[Dict[str, dict]] = None  # property -> proved / disproved / undecided shares, sampled
    region_map: Optional[dict] = None  # certify/region_map.py RegionMap.to_dict: bounds per (x, y) cell
    computed: bool = False
    engine: Optional[str] = None  # "in-process" or the Dask cluster's description
    not_certified: Optional[List[str]] = None  # constraints of the problem the certificate does not cover
    pose_units: Optional[str] = None
    lines: Optional[List[str]] = None  # report.md's sentences
    map_bound: Optional[float] = None  # the certified map's largest cell bound, where its cells cover the box
    why: Optional[str] = _omit_none()  # not computed: why (what the certificate cannot treat)

    def to_dict(self) -> dict:
        """result.json's layout: every key of a computed certificate (null where None), or
        ``computed`` and ``why``."""
        if not self.computed:
            return {"computed": False, "why": self.why}
        return super().to_dict()


@dataclass(repr=False)
class BoxSearchRecord(Record):
    """``result.workspace_box``: the box, the exchange's rounds (``converged`` None for an
    analysis: no design solved), the box search at the last design and the certificate's full
    record (``certificate``, :class:`CertificateDetail`; None where none was asked for)."""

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
    certificate: Optional[CertificateDetail] = None


def _build(cls, plain: dict):
    names = {f.name for f in fields(cls)}
    extra = set(plain) - names
    if extra:  # a key the record does not know would be lost from result.json
        raise ValueError(f"{cls.__name__}: unknown keys {sorted(extra)}")
    return cls(**plain)


def box_search_record(plain: dict) -> BoxSearchRecord:
    """The typed ``workspace_box`` of a plain section (design/box_exchange.py _summary)."""
    d = dict(plain)
    if d.get("certificate") is not None:
        d["certificate"] = certificate_detail(d["certificate"])
    return _build(BoxSearchRecord, d)


def certificate_detail(plain: dict) -> CertificateDetail:
    """The typed ``workspace_box.certificate`` of certify/section.py certificate_section's
    mapping (or of its result.json form)."""
    d = dict(plain)
    for key, cls in (("box", CertifiedBox), ("undecided_boxes", UndecidedBoxes), ("monotone", MonotoneFaces)):
        if d.get(key) is not None:
            d[key] = _build(cls, d[key])
    return _build(CertificateDetail, d)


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
