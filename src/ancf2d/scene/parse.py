"""TOML text to plain data, with bounded nesting.

One concept: reading TOML safely. ``_parse_toml`` is :func:`tomllib.loads` with the parser's
non-TOML failures (deep recursion, huge integer literals) turned into ``_TooDeep``;
``_check_nesting`` bounds the depth of data that did not come from a file. Both bounds are
:data:`ancf2d.limits.MAX_NESTING`.
"""

from __future__ import annotations

import sys
from typing import Any

from ancf2d import limits
from ancf2d.errors import InputError

from .validate import _join

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib


class _TooDeep(Exception):
    """Internal: a TOML document nested beyond what its parser (or the schema) handles."""


def _parse_toml(text: str) -> dict:
    """``tomllib.loads`` with its non-TOML failures turned into :class:`_TooDeep` / errors.

    tomllib recurses once per nesting level (RecursionError on a few hundred nested arrays)
    and converts integer literals with ``int`` (ValueError beyond 4300 digits).
    """
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise _TooDeep(f"arrays or tables nested too deeply (at most "
                       f"{limits.MAX_NESTING} levels)") from None
    except tomllib.TOMLDecodeError:
        raise
    except ValueError:  # int("1" * 100000): the digits limit of int conversion
        raise _TooDeep("an integer literal of more than 4300 digits") from None


def _check_nesting(data: Any) -> None:
    """Raise InputError if tables or arrays nest beyond :data:`limits.MAX_NESTING` levels."""
    stack = [(data, "", 0)]
    while stack:
        node, key, depth = stack.pop()
        if depth > limits.MAX_NESTING:
            raise InputError(f"{key or 'the scene'}: arrays or tables nested more than "
                             f"{limits.MAX_NESTING} levels deep")
        if isinstance(node, dict):
            stack.extend((v, _join(key, k), depth + 1) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((v, _join(key, i), depth + 1) for i, v in enumerate(node))
