"""Global design search: many starts and every assembly mode, on Dask.

``casadi_pm.search(problem, ...)``, this package called, is :func:`casadi_pm.api.search`.

- :mod:`.starts` the start designs (file's initial design + scrambled Sobol points)
- :mod:`.tasks` what a worker does (plan a start: its modes; solve one (start, mode))
- :mod:`.engine` where tasks run (in-process, a LocalCluster, a user's scheduler)
- :mod:`.aggregate` distinct optima, the ``search`` records, search.png and search.md
- :mod:`.driver` end to end, the best task re-run for the final design's full analysis

The public entry point is :func:`casadi_pm.api.search` (it also writes the files); the CLI's
``pm-optimize problem.yaml --starts N [--seed S] [--workers W | --scheduler ADDRESS]`` calls it.
"""

from .driver import final_result, run_search, search, settings, write_search_files

__all__ = ["final_result", "run_search", "search", "settings", "write_search_files"]
