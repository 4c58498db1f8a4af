"""casadi_pm's own exceptions.

Every error a user can cause or meet is one of these, so a Python caller can catch one
family and the CLI can turn it into a one-paragraph message and an exit code (mapped
only in :mod:`casadi_pm.cli.optimize`).  Each subclasses the builtin a Python caller would expect
(ValueError for bad input, RuntimeError for a numerical failure, OSError for the
machine), in the spirit of python-control's ``control/exception.py``.
"""


def printable(text, keep="\n\t") -> str:
    """``text`` with every non-printable character (ESC, CR, NUL, bidi overrides, ...) but
    those in ``keep`` shown as its Python escape (``\\x1b``), so that a key name or a file
    name from a problem file cannot move the cursor, recolour or rewrite the terminal."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or c in keep else repr(c)[1:-1] for c in text)


class PMError(Exception):
    """Base class of every casadi_pm error; its text never holds a control character
    (:func:`printable`): newlines and tabs of a multi-line message (a compiler's output) stay."""

    def __str__(self):
        return printable(super().__str__())


class ProblemError(PMError, ValueError):
    """The problem file (or a mapping or value given to the Python API) is malformed.

    ``path`` is the key path inside the file, e.g. ``matrices.A_16.alpha``.
    """

    def __init__(self, path, message, source=None):
        self.path = printable(path or "<top level>", keep="")  # a key path is one line
        self.message = message
        self.source = source
        where = f"{printable(source, keep='')}: " if source else ""
        super().__init__(f"{where}{self.path}: {message}")


class ExpressionError(ProblemError):
    """An expression in the problem file uses something the whitelisted parser refuses."""


class KinematicsError(PMError, RuntimeError):
    """A kinematic computation could not produce a trustworthy answer."""


class AssemblyError(KinematicsError):
    """The mechanism cannot be assembled (no real solution found) at the requested input."""


class SingularPoseError(KinematicsError):
    """The closure Jacobian is (nearly) singular: derivatives would be meaningless."""

    def __init__(self, message, condition=None, sigma_min=None):
        self.condition = condition
        self.sigma_min = sigma_min
        super().__init__(message)


class SetupError(PMError):
    """The machine cannot do what was asked: no working compiler, an unwritable output."""


class CompilerError(SetupError, RuntimeError):
    """Generated C code failed to compile; the compiler's output is in the message."""


class OutputError(SetupError, OSError):
    """An output file or folder cannot be written; the message names it and the reason."""


class ResultWarning(UserWarning):
    """A warning about a result a Python caller gets back (``warnings.warn``): the solve did
    not converge, the result is worse than the start, the start violates constraints, the
    final design violates them, design variables ended on their bounds, singular poses.  The
    same words as report.md's "Warnings and diagnostics"; the command line prints them once
    itself and does not issue them.  ``warnings.simplefilter("error", casadi_pm.ResultWarning)``
    turns them into exceptions, ``"ignore"`` silences them."""
