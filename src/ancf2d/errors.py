"""Exceptions that the command line turns into exit codes.

``InputError`` means the user's input is wrong (exit status 2); ``SolverError`` means a valid
problem could not be solved (exit status 3). Both carry a one-line message meant for a person.
A ``SolverError`` raised by :meth:`ancf2d.Problem.solve` also keeps what was computed before
the failure, so that a study can report or plot up to it without parsing the message.

Below the scene layer (mesh, model, constraints, elements, solvers, output) a bad argument is
an ``ArgumentError``, a plain ``ValueError`` that names the Python argument and no scene key
or command-line option, and a bad input file (a mesh file) is a ``FileError``, a
``ValueError`` that names the file. :mod:`ancf2d.problem` and :mod:`ancf2d.scene`, where scene
keys become problems, say the same as an ``InputError`` with the key (a file error as it is);
the command line says it with its option.
"""


class InputError(ValueError):
    """Bad input: a scene key, a value, a mesh file. The message names the culprit."""


class ArgumentError(ValueError):
    """A bad argument of a library function: ``points[2] = [0.9, 0.025]: the point lies
    outside the body``.

    The parts are kept apart so that a caller can name its own argument (:meth:`renamed`) or
    a scene key (:meth:`keyed`) instead of this one.

    Parameters
    ----------
    argument : str
        The Python argument, e.g. ``"points"`` (an attribute as ``"material.density"``).
    value : str or None
        The offending value as text (a point as ``[0.9, 0.025]``), or None when the reason
        says it all.
    reason : str
        What is wrong with it.
    index : int, optional
        The offending entry of an array argument.
    """

    def __init__(self, argument, value, reason, index=None):
        self.argument = argument
        self.value = value
        self.reason = reason
        self.index = index
        where = argument if index is None else f"{argument}[{index}]"
        super().__init__(self.keyed(where))

    def keyed(self, key) -> str:
        """The message with ``key`` in place of the argument: ``key = value: reason``."""
        if self.value is None:
            return f"{key}: {self.reason}"
        return f"{key} = {self.value}: {self.reason}"

    def for_option(self, option) -> str:
        """The message about the command-line ``option`` that gave the value: ``option value:
        reason`` (``--png out.xyz: unknown file type '.xyz' (use .png)``)."""
        if self.value is None:
            return f"{option}: {self.reason}"
        return f"{option} {self.value}: {self.reason}"

    def renamed(self, argument, index=None) -> "ArgumentError":
        """The same error about the caller's ``argument`` (through which the value came)."""
        return ArgumentError(argument, self.value, self.reason, index)

    def __reduce__(self):  # pickled whole (a sweep's worker), not from the message alone
        return ArgumentError, (self.argument, self.value, self.reason, self.index)


class FileError(ValueError):
    """A bad input file given to a function below the scene layer (a mesh file): missing,
    unreadable, or wrong inside. The message starts with the file's name: ``beam.msh: quad
    cell 3 is inverted: ...``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    reason : str
        What is wrong with it.
    """

    def __init__(self, path, reason):
        self.path = path
        self.reason = reason
        super().__init__(f"{quote(path)}: {reason}")

    def __reduce__(self):  # pickled whole, not from the message alone
        return FileError, (self.path, self.reason)


class SolverError(RuntimeError):
    """A solver failed after its recovery attempts. The message says what was last converged.

    Parameters
    ----------
    message : str
        One line for a person.
    load_factor : float, optional
        Statics: the last converged load factor λ (0 if no step converged).
    displacement : ndarray, optional
        Statics and relaxation: the displacement u of all coordinates at the last converged
        state, m (slopes dimensionless).
    time : float, optional
        Dynamics: the time at which the failure was detected, s.

    Attributes
    ----------
    result : ancf2d.Result or None
        Filled in by :meth:`ancf2d.Problem.solve`: the result of the last converged state (for
        dynamics the trajectory up to the failure), with the solver's counters in ``stats``.
    """

    def __init__(self, message, *, load_factor=None, displacement=None, time=None):
        super().__init__(message)
        self.load_factor = load_factor
        self.displacement = displacement
        self.time = time
        self.result = None


def quote(text) -> str:
    """A name from the user (a key, a probe, a file) as it may go into a one-line message.

    Printable text is returned unchanged; a newline, another control character or an
    unprintable character is written as its Python escape (``bad\\nkey``), so that a
    message stays one line and still shows what was given.
    """
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def one_line(message) -> str:
    """``message`` made safe to print as one line (see :func:`quote`).

    The command line passes every message through this before printing it, so that no name
    echoed by a message, whichever module built it, can break the one-line contract.
    """
    return quote(message)
