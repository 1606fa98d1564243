"""Scene values: their types, ranges and how a message names them.

One concept: checking a single value. A :class:`Type` converts a TOML value to its normalised
form (and the plain form kept in ``Scene.raw``) or says why it cannot; :class:`Range` is a
numeric bound; ``_fmt`` and ``_join`` write the value and its dotted key path into the
one-line messages of :class:`~ancf2d.errors.InputError`. The tables built from these values
are in :mod:`ancf2d.scene.spec`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ancf2d.errors import InputError, quote


@dataclass(frozen=True)
class _Context:
    """What conversions need besides the value: the directory relative paths start from."""

    base_dir: Path


class _Invalid(Exception):
    """Internal: a value failed a type check; the message is the reason only."""


@dataclass(frozen=True)
class Type:
    """A value type: a name and a converter.

    Parameters
    ----------
    name : str
        Short name, for documentation.
    convert : callable
        ``convert(value, context) -> (normalised, plain)``; raises ``_Invalid(reason)``.
    """

    name: str
    convert: Callable[[Any, _Context], tuple[Any, Any]]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _convert_int(value: Any, ctx: _Context) -> tuple[int, int]:
    if isinstance(value, int) and not isinstance(value, bool):
        return value, value
    if isinstance(value, float) and value.is_integer():
        raise _Invalid(f"must be an integer (write {int(value)}, not {value!r})")
    raise _Invalid("must be an integer")


def _convert_float(value: Any, ctx: _Context) -> tuple[float, float]:
    if not _is_number(value):
        raise _Invalid("must be a number")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise _Invalid("must be finite")
    return number, number


def _convert_str(value: Any, ctx: _Context) -> tuple[str, str]:
    if not isinstance(value, str):
        raise _Invalid("must be a string")
    if not value:
        raise _Invalid("must not be empty")
    return value, value


def _convert_text(value: Any, ctx: _Context) -> tuple[str, str]:
    if not isinstance(value, str):
        raise _Invalid("must be a string")
    return value, value


def _convert_code(value: Any, ctx: _Context) -> tuple[str, str]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = str(value)
    if not isinstance(value, str):
        raise _Invalid('must be an element code such as "2432"')
    return value, value


def _convert_vec2(value: Any, ctx: _Context) -> tuple[tuple[float, float], list[float]]:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 2
        or not all(_is_number(c) for c in value)
    ):
        raise _Invalid("must be a list of 2 numbers [x, y]")
    try:
        x, y = float(value[0]), float(value[1])
    except OverflowError:
        x = y = math.inf
    if not (math.isfinite(x) and math.isfinite(y)):
        raise _Invalid("components must be finite")
    return (x, y), [x, y]


def _convert_bool(value: Any, ctx: _Context) -> tuple[bool, bool]:
    if not isinstance(value, bool):
        raise _Invalid("must be true or false")
    return value, value


def _convert_file(value: Any, ctx: _Context) -> tuple[Path, str]:
    if not isinstance(value, str) or not value:
        raise _Invalid("must be a file name (a string)")
    path = Path(value)
    if not path.is_absolute():
        path = ctx.base_dir / path
    path = Path(os.path.normpath(path))
    if not path.is_file():
        if path.exists():
            raise _Invalid(f"not a regular file: {quote(path)}")
        raise _Invalid(f"no such file: {quote(path)}")
    return path, str(path)


INT = Type("int", _convert_int)
FLOAT = Type("float", _convert_float)
STR = Type("str", _convert_str)  # non-empty
BOOL = Type("bool", _convert_bool)
TEXT = Type("text", _convert_text)  # any string, "" included
CODE = Type("element code", _convert_code)
VEC2 = Type("[x, y]", _convert_vec2)
FILE = Type("file", _convert_file)


@dataclass(frozen=True)
class Range:
    """A numeric range check; ``None`` bounds are open-ended.

    Parameters
    ----------
    gt, ge, lt, le : float, optional
        The value must be ``> gt``, ``>= ge``, ``< lt`` and ``<= le``.
    """

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None

    def contains(self, x: float) -> bool:
        """Return whether ``x`` lies in the range."""
        return (
            (self.gt is None or x > self.gt)
            and (self.ge is None or x >= self.ge)
            and (self.lt is None or x < self.lt)
            and (self.le is None or x <= self.le)
        )

    def describe(self, name: str) -> str:
        """Return the requirement as text, e.g. ``"satisfy -1 < nu < 0.5"`` or ``"be > 0"``."""
        low = f"{self.gt!r} < " if self.gt is not None else ""
        low = f"{self.ge!r} <= " if self.ge is not None else low
        high = f" < {self.lt!r}" if self.lt is not None else ""
        high = f" <= {self.le!r}" if self.le is not None else high
        if low and high:
            return f"satisfy {low}{name}{high}"
        if low:
            bound, op = low.split()
            return f"be {'>' if op == '<' else '>='} {bound}"
        return f"be{high}"


def _fmt(value: Any, limit: int = 60) -> str:
    """Write a value the way TOML would (roughly), shortened to ``limit`` characters."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    elif isinstance(value, float):
        text = repr(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_fmt(v, limit) for v in value) + "]"
    elif isinstance(value, Mapping):
        text = "{ " + ", ".join(f"{k} = {_fmt(v, limit)}" for k, v in value.items()) + " }"
    elif isinstance(value, int) and value.bit_length() > 200:
        text = f"(an integer of {_digits(value)} digits)"
    else:
        text = str(value)
    text = quote(" ".join(text.split()))  # one line, always
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _digits(value: int) -> int:
    return max(1, math.ceil(abs(value).bit_length() * math.log10(2)))


def _join(prefix: str, key: str | int) -> str:
    key = quote(key)  # a user's name with a newline must not break the one-line message
    return f"{prefix}.{key}" if prefix else key


def _last(key: str) -> str:
    return key.rsplit(".", 1)[-1]


def _unknown_key(key: str, name: Any, known: Sequence[str]) -> InputError:
    """``unknown key 'KEY.NAME'`` with the closest known key, or else the keys the table
    takes (``key`` "" is the scene's top level)."""
    import difflib

    close = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    if close:
        hint = f"did you mean '{_join(key, close[0])}'?"
    else:
        hint = f"{key or 'a scene'} takes {', '.join(known)}"
    return InputError(f"unknown key '{_join(key, name)}'; {hint}")


def _exactly_one(key: str, names: Sequence[str], present: Sequence[str]) -> InputError:
    found = "none given" if not present else "got " + " and ".join(present)
    return InputError(f"{key}: exactly one of {', '.join(names)} is required; {found}")
