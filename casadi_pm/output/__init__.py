"""Output: a result into files and pictures: result.json (``io``), the atomic output set
(``outputs``), report.md and its sections (``report`` and the ``*_report`` modules), the
figures (``plots``, ``region_figure``, the figure pool), the 3D view (``view3d``) and the
calibration's files.  What the numbers are is :mod:`casadi_pm.results`'s."""
