"""Certificates over continuous boxes of platform poses for a given design (issue 22): a
rigorous upper bound of the objective entries and proofs of the strokes, joint cones and
regularity of A = dq/dx, by interval arithmetic with branch and bound."""

from .certificate import certify_box
from .verdicts import Certificate

__all__ = ["Certificate", "certify_box"]
