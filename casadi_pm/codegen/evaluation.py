"""The evaluation path of a run, decided here and nowhere else.

Two choices make a run's evaluation path; both are taken by the functions of this module
and recorded as they ran in ``result.json`` (``evaluation``) and ``report.md``:

* **the kinematics** (Newton FK, the platform Jacobian: :data:`KINEMATICS_PATHS`):
  generated C (``"C"``) where code generation is on (``CASADI_PM_CODEGEN``, the caller's
  ``codegen``), a C compiler is found and the build succeeded; else CasADi's virtual
  machine (``"VM"``);
* **the design NLP** (:data:`NLP_PATHS`): up to :data:`EXPAND_MAX_POSES` poses, one
  expanded SX graph whose derivatives nlpsol builds (``"expanded_sx"``); more poses, the
  pose block mapped over the poses with its derivatives assembled per pose, as generated C
  (``"block_c"``: code generation on, a compiler, and a block of at most
  :data:`COMPILE_MAX_INSTRUCTIONS` SX instructions, or its library already cached) or on
  the virtual machine (``"block_vm"``).

A :class:`Choice` carries the path's code, a description for people (the compiler and
flags, or why the VM) and is what :class:`casadi_pm.results.types.Evaluation` records.
"""

from __future__ import annotations

from dataclasses import dataclass

from .cache import BLOCK_FLAGS, FLAGS, describe_backend

# Up to this many poses: one expanded SX NLP, derived by nlpsol.  For the paper's example (one
# pose of 219 variables, a block Hessian of 302k instructions) that is faster than deriving,
# compiling or even evaluating the block separately (benchmarks/run.py).
EXPAND_MAX_POSES = 4
# Pose blocks whose derivative Functions exceed this many SX instructions run on the VM:
# the paper example's block (436k instructions, 10 MB of C) compiles in 20 s at -O0 but gcc
# then needs 1.4 GB; the hexapod's (70k) in seconds.
COMPILE_MAX_INSTRUCTIONS = 250_000

KINEMATICS_PATHS = {"C": "generated C", "VM": "CasADi virtual machine"}
NLP_PATHS = {
    "expanded_sx": "one expanded SX NLP, exact Hessian by nlpsol",
    "block_c": "pose block as generated C, exact Hessian assembled per pose",
    "block_vm": "pose block on CasADi's virtual machine, exact Hessian assembled per pose",
}


@dataclass(frozen=True)
class Choice:
    """One evaluation path: ``path`` a key of :data:`KINEMATICS_PATHS` or :data:`NLP_PATHS`,
    ``description`` what ran, for people (with the compiler and flags, or why the VM)."""

    path: str
    description: str


def _vm_reason(codegen: bool, flags) -> str:
    """Why the VM where C was not had: code generation off, no compiler, or a failed build."""
    if not codegen:
        return "CasADi virtual machine (code generation off)"
    said = describe_backend(flags)
    return said if said.startswith("CasADi") else "CasADi virtual machine (the C build failed)"


def kinematics_choice(codegen: bool, compiled: bool) -> Choice:
    """The kinematics' path as it ran: ``codegen`` the caller's switch, ``compiled`` whether
    the compiled library was had (the compile cache returns None without a compiler, with
    ``CASADI_PM_CODEGEN=0`` or when the build fails)."""
    if codegen and compiled:
        return Choice("C", describe_backend(FLAGS))
    return Choice("VM", _vm_reason(codegen, FLAGS))


def nlp_expanded(n_poses: int) -> bool:
    """One expanded SX NLP (True) or the pose block mapped over the poses (False)."""
    return n_poses <= EXPAND_MAX_POSES


def block_compilable(instructions: int) -> bool:
    """Whether a pose block of this many SX instructions is worth compiling."""
    return instructions <= COMPILE_MAX_INSTRUCTIONS


def nlp_choice(expanded: bool, codegen: bool = False, compiled: bool = False, instructions: int = 0) -> Choice:
    """The NLP's path as it ran: expanded, or the block compiled or on the VM (and why:
    ``instructions`` > 0 when the block was too large to compile)."""
    if expanded:
        return Choice("expanded_sx", f"CasADi virtual machine ({NLP_PATHS['expanded_sx']})")
    what = "(exact Hessian assembled from one pose block)"
    if codegen and compiled:
        return Choice("block_c", f"{describe_backend(BLOCK_FLAGS)} {what}")
    if codegen and instructions and not block_compilable(instructions):
        why = f"CasADi virtual machine (the block's {instructions} instructions exceed {COMPILE_MAX_INSTRUCTIONS})"
    else:
        why = _vm_reason(codegen, BLOCK_FLAGS)
    return Choice("block_vm", f"{why} {what}")
