"""``python -m casadi_pm.cli``: ``pm-optimize``, with its Ctrl-C handling in place before the imports."""

from casadi_pm.startup import install

install("pm-optimize")

import sys  # noqa: E402

from casadi_pm.cli.optimize import main  # noqa: E402

sys.exit(main())
