"""result.workspace_box.certificate as a typed record (results/box_types.py CertificateDetail):
its JSON form is the mapping it was built from, key for key; an unknown key is refused."""

import json

import pytest

from casadi_pm.results.box_types import CertificateDetail, MonotoneFaces, box_search_record, certificate_detail

COMPUTED = {
    "problem": "p",
    "box": {"lo": [0.0] * 6, "hi": [1.0] * 6, "coordinates": ["X", "Y", "Z", "phi", "psi", "theta"]},
    "target": None,
    "rtol": 0.001,
    "bound": None,
    "reached": 0.5,
    "reached_pose": [0.5] * 6,
    "status": {"objective": "undecided", "regularity": "proved"},
    "proved": False,
    "counterexamples": {},
    "undecided_boxes": {"count": 2, "volume_fraction": 0.25, "listed": [{"lo": [0.0], "hi": [1.0]}]},
    "boxes_processed": 9,
    "monotone": {"boxes": 1, "faces": 3},
    "seconds": 1.5,
    "boxes_per_second": 6.0,
    "budget_exhausted": True,
    "volume_shares": {"objective": {"proved": 0.75}},
    "region_map": None,
    "computed": True,
    "engine": "in-process",
    "not_certified": [],
    "pose_units": "mm, rad",
    "lines": ["one sentence."],
    "map_bound": None,
}


def test_a_computed_certificate_keeps_its_json_key_for_key():
    detail = certificate_detail(COMPUTED)
    assert isinstance(detail.monotone, MonotoneFaces) and detail.monotone.faces == 3
    assert detail.undecided_boxes.volume_fraction == 0.25 and detail.box.hi == [1.0] * 6
    plain = json.loads(json.dumps(detail.to_dict()))
    assert plain == COMPUTED and list(plain) == list(COMPUTED)  # nulls kept, the order kept
    assert certificate_detail(plain) == detail


def test_one_not_computed_says_why_only():
    plain = {"computed": False, "why": "the certificate treats hexapods only"}
    detail = certificate_detail(plain)
    assert not detail.computed and detail.why == plain["why"] and detail.to_dict() == plain


def test_a_section_holds_it_typed_and_an_unknown_key_is_refused():
    section = {"lo": [0.0], "hi": [1.0], "samples_per_round": 8, "rtol": 0.001, "converged": None}
    section |= {"stop_reason": "x", "final_poses": 3, "largest_found": None, "largest_pose": None}
    record = box_search_record({**section, "min_singular_value": None, "certificate": COMPUTED})
    assert isinstance(record.certificate, CertificateDetail) and record.to_dict()["certificate"] == COMPUTED
    with pytest.raises(ValueError, match="unknown keys"):
        certificate_detail({**COMPUTED, "new_key": 1})
