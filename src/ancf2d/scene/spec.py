"""The schema language: the building blocks of a declarative schema and their validator.

One concept: the kinds of table a scene is made of. :class:`Key` describes one value,
:class:`Table` a table of keys, :class:`TableArray` an ``[[array]]`` of tables,
:class:`MapOf` a table of user-named entries, :class:`Variants` a table whose kind is given
by which of its marker keys is present and :class:`Tagged` a table whose ``type`` key selects
a sub-schema. Each spec's ``validate`` walks its part of the data and returns the normalised
:class:`Section` and the plain data for ``Scene.raw``. The scene's own keys, written in this
language, are in :mod:`ancf2d.scene.schema`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from ancf2d.errors import InputError

from .validate import (
    STR,
    Range,
    Type,
    _Context,
    _exactly_one,
    _fmt,
    _Invalid,
    _join,
    _last,
    _unknown_key,
)

_OMIT = object()  # marks a value left out of Scene.raw (an absent optional key)


class Section(Mapping):
    """A read-only table of a validated scene: a mapping with attribute access.

    ``scene.material.E`` and ``scene.material["E"]`` are the same. Every key of the schema is
    present; an optional key without a default that the scene leaves out is ``None``. Use
    item access for a key that collides with a mapping method (``keys``, ``items``, ...).

    Parameters
    ----------
    data : Mapping
        The normalised entries, in schema order.
    """

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_data", dict(data))

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._data[name]
        except KeyError:
            raise AttributeError(f"scene section has no key {name!r}") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("scene sections are read-only")

    def __repr__(self) -> str:
        return f"Section({self._data!r})"

    def __reduce__(self):  # pickled (sweeps send results between processes) as its data
        return (Section, (self._data,))


@dataclass(frozen=True)
class Key:
    """One value.

    Parameters
    ----------
    type : Type
        Its type (``INT``, ``FLOAT``, ``STR`` (non-empty), ``TEXT``, ``CODE``, ``VEC2``,
        ``FILE``).
    required : bool
        Whether the key must be given.
    default : object, optional
        Value used when the key is absent; ``None`` means absent stays ``None`` (and is left
        out of ``Scene.raw``).
    choices : tuple, optional
        Allowed values (after conversion).
    range : Range, optional
        Numeric range check (after conversion).
    limit : float, optional
        Upper bound of a count (see :mod:`ancf2d.limits`), reported as "at most".
    doc : str
        What the key means, with its unit.
    """

    type: Type
    required: bool = False
    default: Any = None
    choices: tuple = ()
    range: Range | None = None
    limit: float | None = None
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Check and normalise ``value`` found at dotted ``key``; return (normalised, plain)."""
        try:
            norm, plain = self.type.convert(value, ctx)
        except _Invalid as exc:
            raise InputError(f"{key} = {_fmt(value)}: {exc}") from None
        if self.choices and norm not in self.choices:
            allowed = ", ".join(_fmt(c) for c in self.choices)
            raise InputError(f"{key} = {_fmt(value)}: must be one of {allowed}")
        if self.range is not None and not self.range.contains(norm):
            reason = self.range.describe(_last(key))
            raise InputError(f"{key} = {_fmt(value)}: must {reason}")
        if self.limit is not None and norm > self.limit:
            bound = f"{self.limit:,}" if isinstance(self.limit, int) else f"{self.limit:g}"
            raise InputError(f"{key} = {_fmt(value)}: must be at most {bound} "
                             "(the bound on it, see README 'Limits')")
        return norm, plain

    def absent(self, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Return (normalised, plain) for a key the scene leaves out, or raise if required."""
        if self.required:
            raise InputError(f"{key}: required key is missing")
        if self.default is None:
            return None, _OMIT
        return self.validate(self.default, key, ctx)


Check = Callable[[str, Mapping[str, Any]], None]


@dataclass(frozen=True)
class Table:
    """A table of known keys.

    Parameters
    ----------
    keys : Mapping[str, spec]
        Key name -> :class:`Key` or nested spec, in the order the normalised table lists them.
    required : bool
        Whether the table must be present.
    one_of : tuple of tuple of str
        Groups of keys of which exactly one must be given.
    checks : tuple of callable
        Cross-key rules ``check(dotted_key, normalised_table)`` that raise ``InputError``; run
        after every key is validated.
    doc : str
        What the table describes.
    """

    keys: Mapping[str, Any]
    required: bool = False
    one_of: tuple[tuple[str, ...], ...] = ()
    checks: tuple[Check, ...] = ()
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[Section, dict]:
        """Check and normalise the table ``value`` at dotted ``key``."""
        if not isinstance(value, dict):
            raise InputError(f"{key} = {_fmt(value)}: must be a table")
        for name in value:
            if name not in self.keys:
                raise _unknown_key(key, name, tuple(self.keys))
        for group in self.one_of:
            present = [name for name in group if name in value]
            if len(present) != 1:
                raise _exactly_one(key, group, present)
        norm: dict[str, Any] = {}
        plain: dict[str, Any] = {}
        for name, spec in self.keys.items():
            child = _join(key, name)
            if name in value:
                n, p = spec.validate(value[name], child, ctx)
            else:
                n, p = spec.absent(child, ctx)
            norm[name] = n
            if p is not _OMIT:
                plain[name] = p
        for check in self.checks:
            check(key, norm)
        return Section(norm), plain

    def absent(self, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Raise for a required table; an optional one that is absent is ``None``."""
        if self.required:
            raise InputError(f"missing section [{key}]")
        return None, _OMIT


@dataclass(frozen=True)
class TableArray:
    """An array of tables (``[[support]]``), each checked by ``item``; absent means empty.

    Parameters
    ----------
    item : Table or Variants
        The spec of one entry. Entry ``i`` of ``key`` is reported as ``key.i``.
    doc : str
        What an entry describes.
    """

    item: Any
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[tuple, list]:
        """Check and normalise every entry."""
        if isinstance(value, dict):
            raise InputError(f"{key}: must be an array of tables: write [[{key}]], not [{key}]")
        if not isinstance(value, list):
            raise InputError(f"{key} = {_fmt(value)}: must be an array of tables ([[{key}]])")
        pairs = [self.item.validate(entry, _join(key, i), ctx) for i, entry in enumerate(value)]
        return tuple(n for n, _ in pairs), [p for _, p in pairs]

    def absent(self, key: str, ctx: _Context) -> tuple[tuple, list]:
        """An absent array is empty."""
        return (), []


def _identifier(name: str) -> str | None:
    if name.isidentifier():
        return None
    return "name must be an identifier (letters, digits and _, not starting with a digit)"


@dataclass(frozen=True)
class MapOf:
    """A table of user-named entries (``[probes]``); absent means empty.

    Parameters
    ----------
    value : Key
        The spec of every entry's value.
    name_rule : callable
        ``name_rule(name) -> reason or None``; checks the user's entry names.
    doc : str
        What an entry describes.
    """

    value: Key
    name_rule: Callable[[str], str | None] = _identifier
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[Section, dict]:
        """Check every entry name and value."""
        if not isinstance(value, dict):
            raise InputError(f"{key} = {_fmt(value)}: must be a table")
        norm: dict[str, Any] = {}
        plain: dict[str, Any] = {}
        for name, item in value.items():
            child = _join(key, name)
            reason = self.name_rule(name)
            if reason:
                raise InputError(f"{child}: {reason}")
            norm[name], plain[name] = self.value.validate(item, child, ctx)
        return Section(norm), plain

    def absent(self, key: str, ctx: _Context) -> tuple[Section, dict]:
        """An absent map is empty."""
        return Section({}), {}


@dataclass(frozen=True)
class Variants:
    """A table whose kind is whichever of the marker keys it holds (a ``[[load]]`` entry).

    Exactly one marker must be present; it selects ``variants[marker]`` and is recorded in the
    normalised table as ``kind`` (not in ``Scene.raw``). A key of another kind is reported as
    not allowed together with this kind.

    Parameters
    ----------
    variants : Mapping[str, Table]
        Marker key -> the table spec of that kind (which must list the marker itself).
    doc : str
        What an entry describes.
    """

    variants: Mapping[str, Table]
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[Section, dict]:
        """Select the kind, then check the table against it."""
        if not isinstance(value, dict):
            raise InputError(f"{key} = {_fmt(value)}: must be a table")
        present = [marker for marker in self.variants if marker in value]
        if len(present) != 1:
            raise _exactly_one(key, list(self.variants), present)
        kind = present[0]
        spec = self.variants[kind]
        for name in value:
            if name not in spec.keys and any(name in t.keys for t in self.variants.values()):
                raise InputError(f"{_join(key, name)}: not allowed together with {kind}")
        norm, plain = spec.validate(value, key, ctx)
        return Section({"kind": kind, **norm}), plain

    def absent(self, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Variants are only used as array entries, which are never absent."""
        raise InputError(f"missing section [{key}]")


@dataclass(frozen=True)
class Tagged:
    """A table whose ``tag`` key selects a sub-schema (``[analysis]`` with ``type``).

    Parameters
    ----------
    variants : Mapping[str, Table]
        Tag value -> the table spec of the other keys. The mapping is read at validation time.
    tag : str
        The selecting key.
    default : str, optional
        Tag value used when the tag key is absent; ``None`` makes the tag required.
    required : bool
        Whether the table must be present.
    doc : str
        What the table describes.
    """

    variants: Mapping[str, Table]
    tag: str = "type"
    default: str | None = None
    required: bool = False
    doc: str = ""

    def validate(self, value: Any, key: str, ctx: _Context) -> tuple[Section, dict]:
        """Read the tag, then check the other keys against the selected sub-schema."""
        if not isinstance(value, dict):
            raise InputError(f"{key} = {_fmt(value)}: must be a table")
        tag_key = _join(key, self.tag)
        tag_spec = Key(
            STR, required=self.default is None, default=self.default, choices=tuple(self.variants)
        )
        if self.tag in value:
            tag, _ = tag_spec.validate(value[self.tag], tag_key, ctx)
        else:
            tag, _ = tag_spec.absent(tag_key, ctx)
        spec = self.variants[tag]
        rest = {name: v for name, v in value.items() if name != self.tag}
        for name in rest:
            if name in spec.keys:
                continue
            if any(name in t.keys for t in self.variants.values()):
                raise InputError(f"{_join(key, name)}: not allowed for {tag_key} = {_fmt(tag)}")
            raise _unknown_key(key, name, (self.tag, *spec.keys))
        norm, plain = spec.validate(rest, key, ctx)
        return Section({self.tag: tag, **norm}), {self.tag: tag, **plain}

    def absent(self, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Raise for a required table; an optional one that is absent is ``None``."""
        if self.required:
            raise InputError(f"missing section [{key}]")
        return None, _OMIT
