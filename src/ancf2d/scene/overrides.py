"""Overrides: ``--set KEY=VALUE`` and ``--unset KEY`` on the parsed scene document.

One concept: editing scene data by dotted key before validation. :func:`parse_override`
reads ``KEY=VALUE``, :func:`apply_override` sets a key (creating tables and appending array
entries), :func:`set_key` does so and switches variants, dropping the keys the new variant
does not take (what :meth:`Scene.replace <ancf2d.scene.Scene.replace>` and ``--set`` use),
and :func:`unset_key` removes a key. Whether a key is known is left to validation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ancf2d import limits
from ancf2d.errors import InputError, quote

from .parse import _parse_toml, _TooDeep, tomllib
from .schema import SCHEMA
from .spec import Table, TableArray, Tagged, Variants
from .validate import _fmt


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split a ``--set KEY=VALUE`` argument into its dotted key and its value.

    The value is read as a TOML value (``8`` -> int, ``0.5`` -> float, ``[0, -1]`` -> list,
    ``"left"`` -> str, ``true`` -> bool); if it is not valid TOML it is taken as a plain
    string with surrounding blanks removed (``left`` -> ``"left"``). So ``mesh.element=2432``
    gives the integer 2432, which validation accepts as the element code ``"2432"``.

    Parameters
    ----------
    text : str
        ``KEY=VALUE``; KEY is dotted (``mesh.rectangle.nx``), an array entry is addressed by
        its index (``support.0.fix``). Quoted keys are not supported.

    Returns
    -------
    key : list of str
        The key's segments, e.g. ``["mesh", "rectangle", "nx"]``.
    value : object
        The parsed value.

    Raises
    ------
    InputError
        No ``=``, or an empty key or key segment.
    """
    name, sep, raw_value = text.partition("=")
    segments = [s.strip() for s in name.split(".")]
    if not sep or not all(segments):
        raise InputError(
            f"override {_short_repr(text)}: expected KEY=VALUE with a dotted KEY, e.g. "
            "mesh.rectangle.nx=8"
        )
    if len(segments) > limits.MAX_NESTING:
        raise InputError(f"override {_short_repr(text)}: a key of more than {limits.MAX_NESTING} "
                         "segments")
    try:
        parsed = _parse_toml("v = " + raw_value)
    except tomllib.TOMLDecodeError:
        return segments, raw_value.strip()
    except _TooDeep as exc:
        raise InputError(f"override {_short_repr(text)}: {exc}") from None
    if set(parsed) != {"v"}:  # e.g. a value with a newline and a second assignment
        return segments, raw_value.strip()
    return segments, parsed["v"]


def _short_repr(text: str, limit: int = 80) -> str:
    return repr(text) if len(text) <= limit else repr(text[:limit]) + "..."


def _is_index(segment: str | int) -> bool:
    """Whether a key segment addresses an array entry: ASCII digits only ("²" is not)."""
    if isinstance(segment, int) and not isinstance(segment, bool):
        return segment >= 0
    text = str(segment)
    return text.isascii() and text.isdigit() and len(text) <= 18


def apply_override(data: dict, dotted_key: str | Sequence[str | int], value: Any) -> None:
    """Set ``data[k1][k2]...[kn] = value`` in place, creating tables as needed.

    A segment that addresses an array (``support.0.fix``, ``load.1.force``) is an index;
    the index one past the end appends a new table. A missing container is created as a
    table, or as an array if the next segment is an index. Whether the key is known is left
    to validation.

    Parameters
    ----------
    data : dict
        The parsed scene document; modified in place.
    dotted_key : str or sequence of str
        ``"mesh.rectangle.nx"`` or ``["mesh", "rectangle", "nx"]``.
    value : object
        The new value.

    Raises
    ------
    InputError
        A segment goes through a value that is not a table, or an index is invalid.
    """
    segments = dotted_key.split(".") if isinstance(dotted_key, str) else list(dotted_key)
    if not segments:
        raise InputError("override: empty key")
    node: Any = data
    for depth, segment in enumerate(segments):
        here = ".".join(quote(s) for s in segments[:depth]) or "the scene"
        last = depth == len(segments) - 1
        if isinstance(node, list):
            key = ".".join(quote(s) for s in segments[: depth + 1])
            if not _is_index(segment):
                raise InputError(
                    f"{key}: {here} is an array of tables; address an entry by its index, "
                    f"e.g. {here}.0.{segment}"
                )
            index = int(segment)
            if index > len(node):
                raise InputError(
                    f"{key}: index {index} out of range ({here} has {len(node)} entries; "
                    f"index {len(node)} appends one)"
                )
            if index == len(node):
                node.append(value if last else {})
            elif last:
                node[index] = value
            node = node[index]
        elif isinstance(node, dict):
            segment = str(segment)
            if last:
                node[segment] = value
            else:
                if segment not in node:
                    node[segment] = [] if _is_index(segments[depth + 1]) else {}
                node = node[segment]
        else:
            key = ".".join(quote(s) for s in segments)
            raise InputError(f"{key}: cannot set it, {here} = {_fmt(node)} is not a table")


def _dotted(segments: Sequence[Any]) -> str:
    return ".".join(quote(s) for s in segments)


def set_key(data: dict, dotted_key: str | Sequence[str | int], value: Any) -> list[str]:
    """Set a key like :func:`apply_override`, switching variants; return what was dropped.

    When the key selects a variant, the keys the new variant does not take are removed from
    ``data``: ``analysis.type`` drops the analysis keys of other types that the new type does
    not list; one of a group of which exactly one is allowed (``mesh.rectangle`` /
    ``mesh.line`` / ``mesh.file``, a support's ``on`` / ``at``) drops the others of its group;
    a load's kind marker (``force``, ``traction``, ``gravity``) drops the keys of the other
    kinds. Keys the schema does not know are left for validation to report.

    Returns
    -------
    list of str
        One note per dropped key, ``"dropped KEY (not taken by SWITCH = VALUE)"``.
    """
    segments = dotted_key.split(".") if isinstance(dotted_key, str) else list(dotted_key)
    apply_override(data, segments, value)
    dropped: list[str] = []
    switch = f"{_dotted(segments)} = {_fmt(value)}"

    def drop(node: dict, path: list, name: str) -> None:
        del node[name]
        dropped.append(f"dropped {_dotted([*path, name])} (not taken by {switch})")

    spec: Any = SCHEMA
    node: Any = data
    path: list = []
    for segment in segments:
        if isinstance(spec, TableArray):
            if not (isinstance(node, list) and _is_index(segment)
                    and int(segment) < len(node)):
                break
            spec, node = spec.item, node[int(segment)]
            path.append(segment)
            continue
        if not isinstance(node, dict):
            break
        if isinstance(spec, Variants):
            if segment in spec.variants:
                keep = spec.variants[segment].keys
                for name in [n for n in node if n not in keep]:
                    if any(name in t.keys for t in spec.variants.values()):
                        drop(node, path, name)
            present = [marker for marker in spec.variants if marker in node]
            if len(present) != 1:
                break
            spec = spec.variants[present[0]]
        if isinstance(spec, Tagged):
            if segment == spec.tag:
                tag = node.get(spec.tag)
                chosen = spec.variants.get(tag) if isinstance(tag, str) else None
                if chosen is not None:
                    for name in [n for n in node if n != spec.tag and n not in chosen.keys]:
                        if any(name in t.keys for t in spec.variants.values()):
                            drop(node, path, name)
                break
            tag = node.get(spec.tag, spec.default)
            spec = spec.variants.get(tag) if isinstance(tag, str) else None
            if spec is None:
                break
        if not isinstance(spec, Table):
            break
        for group in spec.one_of:
            if segment in group:
                for other in group:
                    if other != segment and other in node:
                        drop(node, path, other)
        if segment not in spec.keys:
            break
        spec, node = spec.keys[segment], node.get(segment)
        path.append(segment)
    return dropped


def unset_key(data: dict, dotted_key: str | Sequence[str | int]) -> None:
    """Remove ``data[k1]...[kn]`` if it is there (``--unset``); a missing key is no error.

    Raises
    ------
    InputError
        A segment goes through a value that is not a table or an array, or an index is not
        an integer.
    """
    segments = dotted_key.split(".") if isinstance(dotted_key, str) else list(dotted_key)
    node: Any = data
    for depth, segment in enumerate(segments):
        last = depth == len(segments) - 1
        if isinstance(node, list):
            if not _is_index(segment):
                raise InputError(f"--unset {_dotted(segments)}: {_dotted(segments[:depth])} is "
                                 f"an array of tables; address an entry by its index")
            index = int(segment)
            if index >= len(node):
                return
            if last:
                del node[index]
                return
            node = node[index]
        elif isinstance(node, dict):
            if str(segment) not in node:
                return
            if last:
                del node[str(segment)]
                return
            node = node[str(segment)]
        else:
            raise InputError(f"--unset {_dotted(segments)}: {_dotted(segments[:depth])} is "
                             f"not a table")
