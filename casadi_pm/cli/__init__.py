"""The command lines, thin layers over the API: ``pm-optimize`` (``optimize``: options, messages,
exit codes), the lines it prints of a result (``report``) and ``pm-calibrate`` (``calibrate``).
``python -m casadi_pm.cli`` is ``pm-optimize``."""
