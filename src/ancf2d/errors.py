"""Exceptions that the command line turns into exit codes.

``InputError`` means the user's input is wrong (exit status 2); ``SolverError`` means a valid
problem could not be solved (exit status 3). Both carry a one-line message meant for a person.
"""


class InputError(ValueError):
    """Bad input: a scene key, a value, a mesh file. The message names the culprit."""


class SolverError(RuntimeError):
    """A solver failed after its recovery attempts. The message says what was last converged."""
