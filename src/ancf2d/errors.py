"""Exceptions that the command line turns into exit codes.

``InputError`` means the user's input is wrong (exit status 2); ``SolverError`` means a valid
problem could not be solved (exit status 3). Both carry a one-line message meant for a person.
"""


class InputError(ValueError):
    """Bad input: a scene key, a value, a mesh file. The message names the culprit."""


class SolverError(RuntimeError):
    """A solver failed after its recovery attempts. The message says what was last converged."""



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
