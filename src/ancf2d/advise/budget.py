"""The budgets and thresholds of the ``ancf2d advise`` search (package docstring, "Choice and
budget" and "Refinement"); a module of its own so that the command line reads its defaults
without importing the solvers."""

__all__ = ["BEAM_OWN_SHARE", "DEFAULT_MAX_DOFS", "DEFAULT_MAX_TIME", "MAX_LEVELS", "MAX_RESTARTS",
           "REPEAT_BELOW_S", "RETIME_FACTOR", "RETIME_LIMIT_S", "TIME_SHARE"]

MAX_LEVELS = 8
#: times a mesh sequence restarts at a shorter step after a finer mesh failed
MAX_RESTARTS = 3
TIME_SHARE = 0.1
#: re-time levels whose solver time is within this factor of the fastest eligible one
RETIME_FACTOR = 3.0
RETIME_LIMIT_S = 1.0
#: runs faster than this (elapsed) are timed twice
REPEAT_BELOW_S = 0.25
#: a beam whose own error is below this share of tol stops refining (its model error is left)
BEAM_OWN_SHARE = 0.1
DEFAULT_MAX_DOFS = 50_000
DEFAULT_MAX_TIME = 600.0
