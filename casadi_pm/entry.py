"""The console scripts ``pm-optimize`` and ``pm-calibrate``: Ctrl-C handling first
(:mod:`.startup`), then the imports of the command line and its run."""

from __future__ import annotations

from .startup import install


def pm_optimize() -> int:
    install("pm-optimize")
    from .cli.optimize import main

    return main()


def pm_calibrate() -> int:
    install("pm-calibrate")
    from .cli.calibrate import main

    return main()
