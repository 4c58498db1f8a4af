"""The ``tolerances:`` section: which geometric constants of the drawing are uncertain, by
how much, and how the Monte Carlo check of the error budget is sampled.

Every numeric geometric constant has a named additive deviation
(named here by :func:`deviation_names`, from the mechanism alone; the model's
:mod:`casadi_pm.model.geometric_errors` uses the same names, so a misspelt name is refused
while the file is read, with its key path).  A tolerance is set per class (``classes``: every constant of a
kind) and may be overridden per name (``parameters``).  ``distribution`` says what a
tolerance means: ``uniform`` (the deviation is uniform in [-tol, tol], sigma = tol/sqrt(3))
or ``normal`` (tol is 3 sigma).  Example::

    tolerances:
      distribution: uniform
      classes: {joint_centres: 2.0e-5, leg_offsets: 1.0e-5}
      parameters: {base_joint_q3.x: 5.0e-5}
      monte_carlo: {samples: 2000, seed: 0, poses: worst}

Classes: hexapod ``base_joints``, ``platform_joints``, ``joint_centres`` (both; a more
specific class given too wins), ``leg_offsets``; DH loops ``dh_theta``, ``dh_s``, ``dh_a``,
``dh_alpha``; both ``platform_point``.  A constant in no given class has tolerance 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple, Union

from ..errors import ProblemError
from .checks import found, mapping, number, show

AXES = ("x", "y", "z")
DH_FIELDS = ("theta", "s", "a", "alpha")
DISTRIBUTIONS = ("uniform", "normal")
HEXAPOD_CLASSES = ("base_joints", "platform_joints", "joint_centres", "leg_offsets", "platform_point")
DH_CLASSES = ("dh_theta", "dh_s", "dh_a", "dh_alpha", "platform_point")
MAX_SAMPLES = 1_000_000
DEFAULT_SAMPLES = 2000


@dataclass(frozen=True)
class MonteCarlo:
    """Seeded samples of the deviations, each solved by the exact direct kinematics."""

    samples: int = DEFAULT_SAMPLES  # 0: no Monte Carlo
    seed: int = 0
    poses: Union[str, Tuple[int, ...]] = "worst"  # "worst" | "all" | 0-based pose indices


@dataclass(frozen=True)
class Tolerances:
    distribution: str = "uniform"
    classes: Dict[str, float] = field(default_factory=dict)
    parameters: Dict[str, float] = field(default_factory=dict)  # deviation name -> tolerance
    monte_carlo: MonteCarlo = field(default_factory=MonteCarlo)

    def values(self, names) -> Tuple[float, ...]:
        """The tolerance of each deviation in ``names``: its own entry, else its class's, else 0."""
        return tuple(self.value(n) for n in names)

    def value(self, name: str) -> float:
        if name in self.parameters:
            return self.parameters[name]
        for cls in classes_of(name):
            if cls in self.classes:
                return self.classes[cls]
        return 0.0

    def sigma(self, tol: float) -> float:
        """The standard deviation a tolerance stands for under ``distribution``."""
        return tol / 3**0.5 if self.distribution == "uniform" else tol / 3.0


def classes_of(name: str) -> Tuple[str, ...]:
    """The classes a deviation belongs to, most specific first."""
    if name.startswith("platform_point."):
        return ("platform_point",)
    if name.startswith("base_joint_"):
        return ("base_joints", "joint_centres")
    if name.startswith("platform_joint_"):
        return ("platform_joints", "joint_centres")
    if name.startswith("leg_offset_"):
        return ("leg_offsets",)
    return (f"dh_{name.rsplit('.', 1)[-1]}",)


def deviation_names(mechanism) -> Tuple[str, ...]:
    """Every geometric deviation of ``mechanism``, in the order of the model's ``e``
    (:func:`casadi_pm.model.geometric_errors.error_names` returns these)."""
    names = []
    if mechanism.kind == "hexapod":
        for side in ("base_joint", "platform_joint"):
            for k in mechanism.actuators:
                names += [f"{side}_{k}.{a}" for a in AXES]
        names += [f"leg_offset_{k}" for k in mechanism.actuators]
    else:
        for m in mechanism.matrices:
            names += [f"{m}.{f}" for f in DH_FIELDS]
    names += [f"platform_point.{a}" for a in AXES]
    return tuple(names)


def _name_rule(mechanism) -> str:
    if mechanism.kind == "hexapod":
        acts = "|".join(mechanism.actuators)
        return (
            f"base_joint_<k>.x|y|z, platform_joint_<k>.x|y|z, leg_offset_<k> for k in {acts}, and platform_point.x|y|z"
        )
    mats = ", ".join(mechanism.matrices)
    return f"<matrix>.theta|s|a|alpha for the matrices {mats}, and platform_point.x|y|z"


def _tolerance(x, path) -> float:
    v = number(x, path)
    if v < 0:
        raise ProblemError(path, f"expected a tolerance >= 0, found {v:g}")
    return v


def _monte_carlo(node, n_poses) -> MonteCarlo:
    path = "tolerances.monte_carlo"
    if node is False:
        return MonteCarlo(samples=0)
    mapping(node, path, (), ("samples", "seed", "poses"))
    samples = number(node.get("samples", DEFAULT_SAMPLES), f"{path}.samples", integer=True)
    if not (samples == 0 or 2 <= samples <= MAX_SAMPLES):  # one sample has no standard deviation
        raise ProblemError(
            f"{path}.samples", f"expected 0 (no Monte Carlo) or 2..{MAX_SAMPLES} samples, found {samples}"
        )
    seed = number(node.get("seed", 0), f"{path}.seed", integer=True)
    if not 0 <= seed < 2**32:
        raise ProblemError(f"{path}.seed", f"expected a non-negative integer below 2**32, found {seed}")
    poses = node.get("poses", "worst")
    if isinstance(poses, list) and poses:
        idx = []
        for i, v in enumerate(poses):
            k = number(v, f"{path}.poses[{i}]", integer=True)
            if not 1 <= k <= n_poses:
                raise ProblemError(f"{path}.poses[{i}]", f"expected a pose number 1..{n_poses}, found {k}")
            idx.append(k - 1)
        poses = tuple(sorted(set(idx)))
    elif poses not in ("worst", "all"):
        raise ProblemError(f"{path}.poses", f"expected worst, all or a list of pose numbers, found {found(poses)}")
    return MonteCarlo(int(samples), int(seed), poses)


def tolerances(node, mechanism, n_poses: int, objective_kind: str = "precision") -> Optional[Tolerances]:
    """``tolerances:`` checked against ``mechanism``'s constants, or None when absent (then
    ``objective.kind: robust``, which needs them, is refused)."""
    if node is None:
        if objective_kind == "robust":
            raise ProblemError(
                "objective.kind", "robust design minimises the worst-case error bound of the tolerances: add tolerances"
            )
        return None
    mapping(node, "tolerances", (), ("distribution", "classes", "parameters", "monte_carlo"))
    dist = node.get("distribution", "uniform")
    if dist not in DISTRIBUTIONS:
        raise ProblemError("tolerances.distribution", f"expected uniform or normal, found {show(dist)}")
    allowed = HEXAPOD_CLASSES if mechanism.kind == "hexapod" else DH_CLASSES
    classes = {}
    cnode = node.get("classes", {}) or {}
    if not isinstance(cnode, dict):
        raise ProblemError("tolerances.classes", f"expected a mapping class -> tolerance, found {found(cnode)}")
    for cls, v in cnode.items():
        path = f"tolerances.classes.{cls}"
        if cls not in allowed:
            raise ProblemError(path, f"unknown class for model {mechanism.kind}; the classes are {', '.join(allowed)}")
        classes[cls] = _tolerance(v, path)
    names = deviation_names(mechanism)
    known = set(names)
    params = {}
    pnode = node.get("parameters", {}) or {}
    if not isinstance(pnode, dict):
        raise ProblemError("tolerances.parameters", f"expected a mapping name -> tolerance, found {found(pnode)}")
    for name, v in pnode.items():
        path = f"tolerances.parameters.{name}"
        if name not in known:
            raise ProblemError(
                path,
                f"{show(name)} is not a geometric constant of this mechanism; the names are built from it "
                f"(casadi_pm.model.geometric_errors): {_name_rule(mechanism)}",
            )
        params[name] = _tolerance(v, path)
    raw = node.get("monte_carlo")
    mc = _monte_carlo({} if raw is None else raw, n_poses)
    return Tolerances(dist, classes, params, mc)
