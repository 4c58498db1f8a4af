"""The planar 3-RRR's closed-form inverse kinematics on a named working mode, as the initial
configuration of a platform pose (spec/planar_3rrr.py: ``elbows``).

Leg k: the elbow C_k is where the circle about the base joint A_k (radius ``proximal``) meets
the one about the platform joint B_k = X + R(phi) b_k (radius ``distal``); of its two points
the elbow sign picks one: ``+`` (crank x distal link > 0) right of the line A_k -> B_k, ``-``
left.  Then q_k = atan2(C_k - A_k), the elbow joint e_k is the angle from the crank to the
distal link, and the platform joint p_k = phi - q_k - e_k (the chain's angles add up to the
platform's).  The geometry is read from the template's DH matrices at the design (leg 1 out,
legs 2 and 3 walked back: spec/dh_template.py reverse_chain), so it is the model's own.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import AssemblyError, ProblemError
from .rus_ik import numeric_env


def legs(problem, design) -> list:
    """Per leg (A_k (2,), b_k (2,), proximal, distal) at ``design``."""
    env = numeric_env(problem, design)
    m = {n: mat.a.value(env) for n, mat in problem.mechanism.matrices.items()}  # each matrix's a
    out = [(np.array([m["R1_ax"], m["R1_ay"]]), np.array([-m["R1_P"], -m["R1_B"]]), m["R1_A"], m["R1_E"])]
    for k in (2, 3):  # reverse_chain: a of the matrix after the one walked back, negated
        base = np.array([-m[f"W{k}_ay"], -m[f"W{k}_A"]])
        out.append((base, np.array([m[f"W{k}_x"], m[f"W{k}_P"]]), -m[f"W{k}_E"], -m[f"W{k}_B"]))
    return out


def initial_configuration(problem, point, rot, design) -> tuple:
    """(theta, q) on the working mode ``problem.working_mode`` at the pose (point, rot);
    AssemblyError naming the leg whose links cannot reach."""
    if not problem.working_mode:  # the spec refuses platform poses without elbows; the API may get here
        raise ProblemError("planar_3rrr.elbows", "platform poses of a 3-RRR need its working mode (elbows)")
    rot = np.asarray(rot, float).reshape(3, 3)
    phi = math.atan2(rot[1, 0], rot[0, 0])
    origin = (np.asarray(point, float) - rot @ np.asarray(problem.platform.point, float))[:2]
    signs = dict(problem.working_mode)
    values, q = {}, np.zeros(3)
    for k, (a, b, l1, l2) in enumerate(legs(problem, design), start=1):
        c, s = math.cos(phi), math.sin(phi)
        bk = origin + np.array([c * b[0] - s * b[1], s * b[0] + c * b[1]])
        d = float(np.linalg.norm(bk - a))
        along = (l1 * l1 - l2 * l2 + d * d) / (2 * d) if d > 0 else math.nan
        h2 = l1 * l1 - along * along
        if not h2 >= 0:
            raise AssemblyError(
                f"planar_3rrr inverse kinematics: leg {k}'s links ({l1:.6g} and {l2:.6g}) cannot reach from its base "
                f"joint {a.round(6).tolist()} to its platform joint {bk.round(6).tolist()} ({d:.6g} apart)"
            )
        e = (bk - a) / d
        left = np.array([-e[1], e[0]])
        elbow = a + along * e - signs[f"e_{k}"] * math.sqrt(h2) * left  # +: right of A_k -> B_k
        crank, distal = elbow - a, bk - elbow
        q[k - 1] = math.atan2(crank[1], crank[0])
        ek = math.atan2(crank[0] * distal[1] - crank[1] * distal[0], crank @ distal)
        values[f"e_{k}"] = ek
        values[f"p_{k}"] = math.remainder(phi - q[k - 1] - ek, 2 * math.pi)
    return np.array([values[j] for j in problem.mechanism.joints]), q
