"""Every solution of the forward kinematics of a general 6-6 Gough-Stewart platform by a
parameter homotopy in Study coordinates (being split into one module per concept)."""

from .tracker import *  # noqa: F403
from .tracker import __all__  # noqa: F401
from .tracker import _merge as _merge
from .tracker import _pose_keys as _pose_keys
