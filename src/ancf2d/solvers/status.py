"""The status codes of the compiled solver loops: one set for all of them, and
:class:`Record`, the base of the solvers' counters.

:class:`Status` is the enum (made at its first use); the module constants are its values as
plain integers, which is what the compiled (numba) loops return.
"""

#: The codes, by name: how a compiled loop (static Newton, a time-step loop) ended.
_CODES = {
    "CONVERGED": 0,  # reached its target (converged step, end of the interval)
    "NOT_CONVERGED": 1,  # Newton did not converge within its iterations, or diverged
    "SINGULAR": 2,  # a tangent could not be factorised
    "NON_FINITE": 3,  # the state or an update became non-finite
    "RUNNING": 4,  # stopped after the iterations asked for, to be resumed (the Newton core)
}

CONVERGED = _CODES["CONVERGED"]
NOT_CONVERGED = _CODES["NOT_CONVERGED"]
SINGULAR = _CODES["SINGULAR"]
NON_FINITE = _CODES["NON_FINITE"]
RUNNING = _CODES["RUNNING"]


def __getattr__(name):
    """``Status``, the :class:`enum.IntEnum` of the codes, made at its first use: a class of
    the enum module costs a fresh process about 0.25 ms, in the set-up of every static scene,
    and the solvers use the plain integers."""
    if name != "Status":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from enum import IntEnum

    status = IntEnum("Status", _CODES, module=__name__, qualname="Status")
    status.__doc__ = "How a compiled loop (static Newton, a time-step loop) ended."
    globals()["Status"] = status
    return status


class Record:
    """A plain record (the solvers' counters and samples): attributes set by ``__init__``,
    shown by ``repr`` as a dataclass shows its fields. Not a dataclass: its generated methods
    (compiled from source as the class is made) cost a fresh process 0.2-0.9 ms per class,
    in the set-up of every scene."""

    __hash__ = None  # mutable, compared by value: as a dataclass

    def __repr__(self):
        fields = ", ".join(f"{key}={value!r}" for key, value in vars(self).items()
                           if not key.startswith("_"))
        return f"{type(self).__name__}({fields})"

    def __eq__(self, other):
        if type(other) is not type(self):
            return NotImplemented
        return vars(self) == vars(other)
