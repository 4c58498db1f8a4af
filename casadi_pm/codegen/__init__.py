"""Generated C: the content-addressed compile cache that runs the hot Functions as C
(``cache``).  The self-contained C export of a design is :mod:`casadi_pm.exports.c`."""
