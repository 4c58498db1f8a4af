"""The optional extras of the test suite, one marker each, and what each needs.

A test that needs an optional extra carries its marker (``@pytest.mark.needs_mujoco``,
``@pytest.mark.needs_browser``; registered in pyproject.toml, ``--strict-markers`` refuses a
misspelt one); ``tests/conftest.py`` skips it with the reason :func:`missing` gives when the
extra is not installed (the pattern of python-control's ``tests/conftest.py``: marks that
skip when an optional package is missing), or fails it under ``--require-extras`` (what
``.ci/run`` passes: CI installs every extra, so a missing one there is a broken install,
not a skip).  A module that uses an extra at import time imports it through
:func:`optional_module`, so that collection does not fail before the marker can skip.
"""

from __future__ import annotations

import importlib
import shutil
from typing import Optional

CHROMIUM_NAMES = ("chromium", "chromium-browser")  # Debian's package installs /usr/bin/chromium
CHROMEDRIVER_NAMES = ("chromedriver",)  # Debian's chromium-driver, the same version as chromium


def optional_module(name: str):
    """The module ``name``, or None if it is not installed."""
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def _binary(names) -> Optional[str]:
    return next((path for path in map(shutil.which, names) if path), None)


def chromium_binary() -> Optional[str]:
    return _binary(CHROMIUM_NAMES)


def chromedriver_binary() -> Optional[str]:
    return _binary(CHROMEDRIVER_NAMES)


def _mujoco() -> Optional[str]:
    if optional_module("mujoco") is None:
        return "the mujoco package is not installed (pip install '.[mujoco]')"
    return None


def _browser() -> Optional[str]:
    if optional_module("selenium") is None:
        return "the selenium package is not installed (pip install '.[browser]')"
    if chromium_binary() is None:
        return f"no chromium binary on PATH ({', '.join(CHROMIUM_NAMES)}; apt-get install chromium chromium-driver)"
    if chromedriver_binary() is None:
        return "no chromedriver binary on PATH (apt-get install chromium-driver)"
    return None


EXTRAS = {"needs_mujoco": _mujoco, "needs_browser": _browser}


def missing(marker: str) -> Optional[str]:
    """Why the extra of ``marker`` cannot run here ("needs_browser: no chromium binary ..."),
    or None when it can."""
    reason = EXTRAS[marker]()
    return None if reason is None else f"{marker}: {reason}"
