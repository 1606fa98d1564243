"""Scene files: read, override and validate the TOML input of ``ancf2d run``.

A scene file is the public contract of the command line
``ancf2d run SCENE.toml [--json] [--set KEY=VALUE ...]``. This module reads it, applies the
``--set`` overrides, checks every key against a declarative schema and returns a
:class:`Scene`: a validated, normalised description. It does not build the model.

The format (SI units)::

    title = "..."                       # optional, default ""
    [mesh]
    element = "2432"                    # "2312" | "2412" | "2332" | "2432" | "1222"
    rectangle = { length = 0.5, height = 0.05, nx = 4, ny = 1 }
    # line = { length = 2.0, n = 16, height = 0.1 }   # element "1222" only
    # file = "beam.msh"                # relative to the scene file
    # (exactly one of rectangle / line / file)
    [material]
    E = 2.0e6                           # Pa, > 0
    nu = 0.3                            # -1 < nu < 0.5
    thickness = 0.01                    # m, > 0
    density = 7800                      # kg/m^3, > 0, optional; a gravity load needs it
    [[support]]                         # zero or more
    on = "left"                         # a boundary name, or at = [x, y]: exactly one
    fix = "clamp"                       # "clamp" | "pin" | "x" | "y"
    [[load]]                            # zero or more, exactly one kind per entry:
    at = [0.5, 0.0]                     #   at = [x, y] with force = [fx, fy]       (N)
    force = [0.0, -0.0125]              #   on = "right" with traction = [tx, ty]   (N/m^2)
                                        #   gravity = [gx, gy]                       (m/s^2)
    [analysis]
    type = "static"                     # optional, default "static"
    load_steps = 10                     # int >= 1, default 10
    tolerance = 1e-10                   # 0 < tolerance < 1, default 1e-10
    max_iterations = 25                 # int >= 1, default 25
    control = "load"                    # "load" | "arc-length" | "auto", default "load"
    line_search = false                 # bool, default false
    max_arc_steps = 500                 # int >= 1, default 500
    # or type = "buckling", modes = 1   # int >= 1: lowest critical load factors
    [probes]                            # optional: name (an identifier) -> [x, y]
    tip = [0.5, 0.025]

Sections ``mesh``, ``material`` and ``analysis`` are required. Unknown keys anywhere are errors.

Type rules
----------
* Integers (``nx``, ``ny``, ``n``, ``load_steps``, ``max_iterations``) must be TOML integers:
  booleans and floats are rejected, *including integral floats such as* ``4.0``.
* Floats accept integers and are normalised to ``float``.
* Booleans (``line_search``) must be TOML ``true`` or ``false``.
* 2-vectors are arrays of exactly two numbers, normalised to a tuple of two floats.
* Every number must be finite: ``nan`` and ``inf`` are rejected.
* The element code may be the string ``"2432"`` or the integer ``2432`` (what ``--set
  mesh.element=2432`` gives); it is normalised to the string.
* ``mesh.file`` is resolved against the scene file's directory to an absolute path and must
  name an existing file.

Errors
------
Every problem raises :class:`ancf2d.errors.InputError` with a one-line message that names the
culprit: a value error starts with the dotted key (``material.nu = 0.7: must satisfy
-1 < nu < 0.5``), an unknown key reads ``unknown key 'mesh.rectangle.nz'``, a missing section
reads ``missing section [analysis]``, file errors start with the file name. Messages carry
**no** ``"error: "`` prefix: the command line prints ``error: <message>`` and exits with
status 2.

Extending the schema
--------------------
The schema is data: :class:`Key` describes one value, :class:`Table` a table of keys,
:class:`TableArray` an ``[[array]]`` of tables, :class:`MapOf` a table of user-named entries,
:class:`Variants` a table whose kind is given by which of its marker keys is present (loads)
and :class:`Tagged` a table whose ``type`` key selects a sub-schema (analysis). One generic
validator (each spec's ``validate``) walks the data. A new key is one more entry in a
``Table``; a new analysis type is one more entry in :data:`ANALYSIS_TYPES` (see its comment).
Rules that involve several keys are plain functions listed in a table's ``checks``.
"""

from __future__ import annotations

import copy
import math
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ancf2d import limits
from ancf2d.errors import InputError, quote
from ancf2d.io.inputs import read_input_file

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "ANALYSIS_TYPES",
    "BEAM_ELEMENT",
    "ELEMENTS",
    "SCHEMA",
    "Key",
    "MapOf",
    "Range",
    "Scene",
    "Section",
    "Table",
    "TableArray",
    "Tagged",
    "Type",
    "Variants",
    "apply_override",
    "load_scene",
    "parse_override",
    "validate_scene",
]

#: Element codes accepted by ``mesh.element``.
ELEMENTS = ("2312", "2412", "2332", "2432", "1222")
#: The planar ANCF beam: the only element meshed with ``mesh.line``, never with a rectangle.
BEAM_ELEMENT = "1222"

_OMIT = object()  # marks a value left out of Scene.raw (an absent optional key)


# ------------------------------------------------------------------------------------------
# Normalised, read-only views
# ------------------------------------------------------------------------------------------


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
class Scene:
    """A validated, normalised scene.

    Attributes
    ----------
    path : pathlib.Path or None
        Absolute path of the scene file (``None`` for :func:`validate_scene` without a path).
    title : str
        The title, ``""`` if the scene has none.
    mesh : Section
        ``element`` (str, one of :data:`ELEMENTS`), and exactly one non-``None`` of
        ``rectangle`` (Section: ``length``, ``height``, ``nx``, ``ny``), ``line`` (Section:
        ``length``, ``n``, ``height``) and ``file`` (absolute :class:`pathlib.Path`).
    material : Section
        ``E``, ``nu``, ``thickness`` (floats) and ``density`` (float or ``None``).
    supports : tuple of Section
        Each has ``on`` (str or ``None``), ``at`` ((x, y) or ``None``; exactly one of the two is
        set) and ``fix`` (``"clamp"``, ``"pin"``, ``"x"`` or ``"y"``).
    loads : tuple of Section
        Each has ``kind`` and that kind's keys: ``"force"``: ``at``, ``force``;
        ``"traction"``: ``on``, ``traction``; ``"gravity"``: ``gravity``. Vectors are
        ``(float, float)``.
    analysis : Section
        ``type`` (``"static"``) and that type's keys; static: ``load_steps``, ``tolerance``,
        ``max_iterations``, ``control``, ``line_search``, ``max_arc_steps``; buckling:
        ``modes``.
    probes : Section
        Probe name -> (x, y); empty if the scene has none.
    raw : dict
        The validated scene as plain data (dicts, lists, str, int, float), defaults filled in,
        absent optional keys left out, ``mesh.file`` as an absolute path string, TOML key
        names (``support``, ``load``). JSON-serialisable, for results that echo the scene.
    source : dict
        The data as given (after overrides, before defaults): what :meth:`replace` edits, so
        that a switched variant takes its own defaults.
    notes : tuple of str
        What the overrides did besides setting a value: the keys a variant switch dropped.

    Examples
    --------
    >>> scene = load_scene("studies/scenes/small_cantilever.toml")   # doctest: +SKIP
    >>> finer = scene.replace("mesh.rectangle.nx", 16)               # doctest: +SKIP
    >>> relaxed = scene.replace("analysis.type", "relaxation")       # doctest: +SKIP
    """

    path: Path | None
    title: str
    mesh: Section
    material: Section
    supports: tuple[Section, ...]
    loads: tuple[Section, ...]
    analysis: Section
    probes: Section
    raw: dict = field(repr=False, compare=False)
    source: dict = field(default_factory=dict, repr=False, compare=False)
    notes: tuple[str, ...] = field(default=(), repr=False, compare=False)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], path: str | os.PathLike | None = None) -> Scene:
        """Validate scene data (the TOML document as a dict); see :func:`validate_scene`."""
        return validate_scene(data, path)

    @classmethod
    def from_file(cls, path: str | os.PathLike, overrides=(), unset=()) -> Scene:
        """Read and validate a scene file; see :func:`load_scene`."""
        return load_scene(path, overrides, unset=unset)

    def replace(self, key: str | Mapping[str, Any], value: Any = _OMIT) -> Scene:
        """A new validated scene with ``key`` (dotted, e.g. ``"mesh.rectangle.nx"``) set.

        ``key`` may also be a mapping of several dotted keys to values, applied in order.
        Setting a key that selects a variant (``analysis.type``, the mesh source
        ``mesh.rectangle`` / ``mesh.line`` / ``mesh.file``, a load's kind, a support's
        ``on`` / ``at``) drops the keys the new variant does not take; :attr:`notes` of the
        new scene lists them. Raises :class:`~ancf2d.errors.InputError` if the result is
        invalid.
        """
        if isinstance(key, Mapping):
            if value is not _OMIT:
                raise TypeError("replace(mapping) takes no value")
            pairs = list(key.items())
        elif value is _OMIT:
            raise TypeError("replace(key, value): value missing")
        else:
            pairs = [(key, value)]
        data = copy.deepcopy(self.source)
        notes = [note for k, v in pairs for note in set_key(data, k, v)]
        return validate_scene(data, self.path, notes=notes)

    def without(self, *keys: str) -> Scene:
        """A new validated scene with the dotted ``keys`` removed (their defaults apply)."""
        data = copy.deepcopy(self.source)
        for key in keys:
            unset_key(data, key)
        return validate_scene(data, self.path)


# ------------------------------------------------------------------------------------------
# Schema building blocks
# ------------------------------------------------------------------------------------------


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


def _exactly_one(key: str, names: Sequence[str], present: Sequence[str]) -> InputError:
    found = "none given" if not present else "got " + " and ".join(present)
    return InputError(f"{key}: exactly one of {', '.join(names)} is required; {found}")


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
                raise InputError(f"unknown key '{_join(key, name)}'")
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
            if name not in spec.keys and any(name in t.keys for t in self.variants.values()):
                raise InputError(f"{_join(key, name)}: not allowed for {tag_key} = {_fmt(tag)}")
        norm, plain = spec.validate(rest, key, ctx)
        return Section({self.tag: tag, **norm}), {self.tag: tag, **plain}

    def absent(self, key: str, ctx: _Context) -> tuple[Any, Any]:
        """Raise for a required table; an optional one that is absent is ``None``."""
        if self.required:
            raise InputError(f"missing section [{key}]")
        return None, _OMIT


# ------------------------------------------------------------------------------------------
# Cross-key rules
# ------------------------------------------------------------------------------------------


def _check_mesh_shape(key: str, mesh: Mapping[str, Any]) -> None:
    """Element 1222 (a beam) is meshed by a line or a file; a line is for 1222 only."""
    element = mesh["element"]
    if element == BEAM_ELEMENT and mesh["rectangle"] is not None:
        raise InputError(
            f'{key}.rectangle: element "{BEAM_ELEMENT}" is a beam element; '
            f"give {key}.line or {key}.file instead"
        )
    if element != BEAM_ELEMENT and mesh["line"] is not None:
        raise InputError(
            f'{key}.line: only for element "{BEAM_ELEMENT}" ({key}.element = "{element}"); '
            f"give {key}.rectangle or {key}.file instead"
        )


def _check_gravity_density(key: str, scene: Mapping[str, Any]) -> None:
    """A gravity load needs the material density."""
    if scene["material"]["density"] is not None:
        return
    for i, load in enumerate(scene["load"]):
        if load["kind"] == "gravity":
            raise InputError(
                f"{_join(key, 'material.density')}: required by the gravity load "
                f"{_join(key, f'load.{i}')}; give the density in kg/m^3"
            )


def _check_dynamic_density(key: str, scene: Mapping[str, Any]) -> None:
    """A dynamic analysis needs the mass: material.density."""
    if scene["analysis"]["type"] == "dynamic" and scene["material"]["density"] is None:
        raise InputError(
            f"{_join(key, 'material.density')}: required by analysis.type = \"dynamic\"; "
            "give the density in kg/m^3"
        )


def _check_work(key: str, scene: Mapping[str, Any]) -> None:
    """The counts that the keys imply together (cells, steps, samples) and the memory.

    Single counts are bounded by their keys' ``limit``; this bounds their products and
    quotients, before anything is built (see :mod:`ancf2d.limits`).
    """
    mesh, analysis = scene["mesh"], scene["analysis"]
    cells = nodes = None
    shape = ""
    if mesh["rectangle"] is not None:
        from ancf2d.elements import get_element

        nx, ny = mesh["rectangle"]["nx"], mesh["rectangle"]["ny"]
        triangles = get_element(mesh["element"]).cell == "tri"  # two per rectangle
        cells = nx * ny * (2 if triangles else 1)
        nodes = (nx + 1) * (ny + 1)
        shape, corners = f"{nx} x {ny}", 3 if triangles else 4
        where = _join(key, "mesh.rectangle")
    elif mesh["line"] is not None:
        cells = mesh["line"]["n"]
        nodes = cells + 1
        shape, corners = f"{cells}", 2
        where = _join(key, "mesh.line")
    if cells is not None and cells > limits.MAX_CELLS:
        raise InputError(f"{where}: {shape} gives {cells:,} cells, more than the "
                         f"{limits.MAX_CELLS:,} allowed")
    samples = 1
    period = analysis.get("period")
    if period is not None and period < limits.MIN_PERIOD:
        raise InputError(f"{_join(key, 'analysis.period')} = {_fmt(period)}: must be at least "
                         f"{limits.MIN_PERIOD:g} s (the bound on it, see README 'Limits')")
    if analysis["type"] == "dynamic":
        t_end = analysis["t_end"]
        where_a = _join(key, "analysis")
        steps = t_end / analysis["dt"]
        bound = limits.MAX_TIME_STEPS if analysis["integrator"] != "rk45" else 1e15
        if not steps <= bound:
            raise InputError(f"{where_a}.dt = {_fmt(analysis['dt'])}: t_end / dt = {steps:.3g} "
                             f"steps, more than the {bound:,.0f} allowed")
        samples = t_end / analysis["output_dt"]
        if not samples <= limits.MAX_SAMPLES:
            raise InputError(f"{where_a}.output_dt = {_fmt(analysis['output_dt'])}: "
                             f"t_end / output_dt = {samples:.3g} output samples, more than the "
                             f"{limits.MAX_SAMPLES:,} allowed")
        samples = math.ceil(samples) + 1
    if cells is not None:
        from ancf2d.elements import get_element

        per_node = get_element(mesh["element"]).nodal_coordinates
        need = limits.model_bytes(cells, corners * per_node, nodes * per_node, samples)
        limits.require_memory(need, f"{where}: element {mesh['element']} on {shape} cells",
                              "use fewer cells")


# ------------------------------------------------------------------------------------------
# The schema
# ------------------------------------------------------------------------------------------

_POSITIVE = Range(gt=0)
_AT_LEAST_ONE = Range(ge=1)

#: Analysis types: ``analysis.type`` -> the spec of the other ``[analysis]`` keys.
#:
#: A new type adds one entry here; keys it shares with another type are simply listed again.
#: Keys of another type are reported as "not allowed for analysis.type = ...", unknown keys as
#: unknown. For example, a dynamic analysis::
#:
#:     "dynamic": Table({
#:         "end_time": Key(FLOAT, required=True, range=Range(gt=0), doc="s"),
#:         "time_step": Key(FLOAT, required=True, range=Range(gt=0), doc="s"),
#:         "rho_inf": Key(FLOAT, default=0.8, range=Range(ge=0, le=1),
#:                        doc="generalized-alpha spectral radius at infinity"),
#:         "tolerance": Key(FLOAT, default=1e-10, range=Range(gt=0, lt=1)),
#:         "max_iterations": Key(INT, default=25, range=Range(ge=1)),
#:     }),
#:
#: A rule that spans sections (say, dynamic needs ``material.density``) is one more function
#: in the root table's ``checks`` (see ``_check_gravity_density``). ``Scene.analysis`` then
#: carries ``type == "dynamic"`` and the new keys, with no change to :class:`Scene`.
ANALYSIS_TYPES: dict[str, Table] = {
    "static": Table(
        {
            "load_steps": Key(
                INT, default=10, range=_AT_LEAST_ONE, limit=limits.MAX_LOAD_STEPS,
                doc="number of load increments",
            ),
            "tolerance": Key(
                FLOAT,
                default=1e-10,
                range=Range(gt=0, lt=1),
                doc="Newton tolerance on the relative residual",
            ),
            "max_iterations": Key(
                INT, default=25, range=_AT_LEAST_ONE, limit=limits.MAX_ITERATIONS,
                doc="Newton iterations allowed per load step",
            ),
            "control": Key(
                STR,
                default="load",
                choices=("load", "arc-length", "auto"),
                doc="load steps, arc-length continuation, or load steps switching to "
                "arc-length where a load step fails",
            ),
            "line_search": Key(
                BOOL, default=False, doc="energy line search on the Newton correction"
            ),
            "max_arc_steps": Key(
                INT, default=500, range=_AT_LEAST_ONE, limit=limits.MAX_LOAD_STEPS,
                doc="arc-length steps allowed",
            ),
            "allow_inverted": Key(
                BOOL, default=False,
                doc="accept an answer with inverted elements (det F <= 0); else exit 3",
            ),
        },
        doc="quasi-static, load-incremented Newton solution",
    ),
    "buckling": Table(
        {
            "modes": Key(
                INT, default=1, range=_AT_LEAST_ONE, limit=limits.MAX_MODES,
                doc="number of critical load factors",
            ),
        },
        doc="linear buckling: critical load factors of the loads and their mode shapes",
    ),
    "relaxation": Table(
        {
            "tolerance": Key(
                FLOAT,
                default=1e-10,
                range=Range(gt=0, lt=1),
                doc="relative residual at rest",
            ),
            "period": Key(
                FLOAT, range=_POSITIVE, limit=limits.MAX_PERIOD,
                doc="s, period of the lowest mode; skips the estimate (at least "
                    "limits.MIN_PERIOD, checked with the counts)",
            ),
            "period_method": Key(
                STR,
                default="eigen",
                choices=("eigen", "trial"),
                doc="estimate of the period: lowest eigenvalue, or an undamped trial run",
            ),
            "steps_per_period": Key(
                INT, default=20, range=Range(ge=4), limit=limits.MAX_STEPS_PER_PERIOD,
                doc="pseudo-time steps per period",
            ),
            "max_steps": Key(
                INT, default=10000, range=_AT_LEAST_ONE, limit=limits.MAX_PSEUDO_STEPS,
                doc="pseudo-time steps allowed",
            ),
            "allow_inverted": Key(
                BOOL, default=False,
                doc="accept an answer with inverted elements (det F <= 0); else exit 3",
            ),
        },
        doc="statics by damped dynamic relaxation, D = (4 pi / T) M (Eqs. 23-24)",
    ),
    "dynamic": Table(
        {
            "integrator": Key(
                STR,
                default="generalized-alpha",
                choices=("generalized-alpha", "rk45", "central-difference"),
                doc="time integrator",
            ),
            "t_end": Key(FLOAT, required=True, range=_POSITIVE, doc="s, end time"),
            "dt": Key(FLOAT, default=1e-3, range=_POSITIVE, doc="s, step (first step of rk45)"),
            "rho_inf": Key(
                FLOAT, default=0.9, range=Range(ge=0, le=1),
                doc="generalized-alpha spectral radius at infinity",
            ),
            "rtol": Key(FLOAT, default=1e-6, range=Range(gt=0, lt=1), doc="rk45 tolerance"),
            "atol": Key(FLOAT, default=1e-9, range=_POSITIVE, doc="rk45 absolute tolerance"),
            "damping": Key(
                FLOAT, default=0.0, range=Range(ge=0), doc="1/s, mass-proportional D = alpha M"
            ),
            "output_dt": Key(FLOAT, default=0.01, range=_POSITIVE, doc="s, output sampling"),
            "tolerance": Key(
                FLOAT, default=1e-8, range=Range(gt=0, lt=1),
                doc="generalized-alpha Newton tolerance (relative residual)",
            ),
            "max_iterations": Key(
                INT, default=25, range=_AT_LEAST_ONE, limit=limits.MAX_ITERATIONS,
                doc="Newton iterations per step",
            ),
        },
        doc="transient dynamics from rest in the undeformed state",
    ),
}

MESH = Table(
    {
        "element": Key(CODE, required=True, choices=ELEMENTS, doc="element code"),
        "rectangle": Table(
            {
                "length": Key(FLOAT, required=True, range=_POSITIVE, doc="m, along x"),
                "height": Key(FLOAT, required=True, range=_POSITIVE, doc="m, along y"),
                "nx": Key(INT, required=True, range=_AT_LEAST_ONE, limit=limits.MAX_DIVISIONS,
                          doc="elements along x"),
                "ny": Key(INT, required=True, range=_AT_LEAST_ONE, limit=limits.MAX_DIVISIONS,
                          doc="elements along y"),
            },
            doc="structured rectangle [0, length] x [0, height]",
        ),
        "line": Table(
            {
                "length": Key(FLOAT, required=True, range=_POSITIVE, doc="m, along x"),
                "n": Key(INT, required=True, range=_AT_LEAST_ONE, limit=limits.MAX_DIVISIONS,
                         doc="beam elements"),
                "height": Key(FLOAT, required=True, range=_POSITIVE, doc="m, cross-section height"),
            },
            doc="straight beam from (0, 0) to (length, 0); element 1222 only",
        ),
        "file": Key(FILE, doc="mesh file, relative to the scene file"),
    },
    required=True,
    one_of=(("rectangle", "line", "file"),),
    checks=(_check_mesh_shape,),
)

MATERIAL = Table(
    {
        "E": Key(FLOAT, required=True, range=_POSITIVE, doc="Young's modulus, Pa"),
        "nu": Key(FLOAT, required=True, range=Range(gt=-1, lt=0.5), doc="Poisson's ratio"),
        "thickness": Key(FLOAT, required=True, range=_POSITIVE, doc="m, out of plane"),
        "density": Key(FLOAT, range=_POSITIVE, doc="kg/m^3; needed by gravity"),
    },
    required=True,
)

SUPPORT = Table(
    {
        "on": Key(STR, doc="boundary name"),
        "at": Key(VEC2, doc="m, the node nearest this point"),
        "fix": Key(
            STR,
            required=True,
            choices=("clamp", "pin", "x", "y"),
            doc="clamp: all coordinates; pin: position; x / y: one displacement",
        ),
    },
    one_of=(("on", "at"),),
)

LOAD = Variants(
    {
        "force": Table(
            {
                "at": Key(VEC2, required=True, doc="m, the node nearest this point"),
                "force": Key(VEC2, required=True, doc="N"),
            }
        ),
        "traction": Table(
            {
                "on": Key(STR, required=True, doc="boundary name"),
                "traction": Key(VEC2, required=True, doc="N/m^2"),
            }
        ),
        "gravity": Table(
            {
                "gravity": Key(VEC2, required=True, doc="m/s^2"),
            }
        ),
    }
)

#: The whole scene file.
SCHEMA = Table(
    {
        "title": Key(TEXT, default="", doc="free text"),
        "mesh": MESH,
        "material": MATERIAL,
        "support": TableArray(SUPPORT),
        "load": TableArray(LOAD),
        "analysis": Tagged(ANALYSIS_TYPES, tag="type", default="static", required=True),
        "probes": MapOf(Key(VEC2, required=True), doc="m, points to report"),
    },
    checks=(_check_gravity_density, _check_dynamic_density, _check_work),
)


# ------------------------------------------------------------------------------------------
# Public functions
# ------------------------------------------------------------------------------------------


def validate_scene(data: Mapping[str, Any], path: str | os.PathLike | None = None,
                   notes: Iterable[str] = ()) -> Scene:
    """Validate scene data (as read from TOML) and return the normalised :class:`Scene`.

    Parameters
    ----------
    data : Mapping
        The parsed TOML document, overrides already applied.
    path : path-like, optional
        The scene file; relative mesh files are resolved against its directory (the current
        directory without it).
    notes : iterable of str, optional
        What the overrides did (kept as :attr:`Scene.notes`).

    Returns
    -------
    Scene

    Raises
    ------
    InputError
        One-line message naming the offending key, without an ``"error: "`` prefix.
    """
    scene_path = Path(os.path.abspath(path)) if path is not None else None
    base_dir = scene_path.parent if scene_path is not None else Path.cwd()
    _check_nesting(data)
    norm, plain = SCHEMA.validate(dict(data), "", _Context(base_dir))
    return Scene(
        path=scene_path,
        title=norm["title"],
        mesh=norm["mesh"],
        material=norm["material"],
        supports=norm["support"],
        loads=norm["load"],
        analysis=norm["analysis"],
        probes=norm["probes"],
        raw=plain,
        source=copy.deepcopy(dict(data)),
        notes=tuple(notes),
    )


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


def load_scene(
    path: str | os.PathLike,
    overrides: Iterable[str | tuple[str | Sequence[str], Any]] = (),
    unset: Iterable[str] = (),
) -> Scene:
    """Read a scene file, apply overrides, validate it and return the :class:`Scene`.

    Parameters
    ----------
    path : path-like
        The TOML scene file.
    overrides : iterable
        ``"KEY=VALUE"`` strings as given to ``--set`` (see :func:`parse_override`), or
        already parsed ``(key, value)`` pairs; applied in order, before validation. An
        override that switches a variant drops the keys the new variant does not take (see
        :func:`set_key`); :attr:`Scene.notes` says which.
    unset : iterable of str
        Dotted keys removed before the overrides (``--unset``); absent keys are ignored.

    Returns
    -------
    Scene

    Raises
    ------
    InputError
        The file is missing, unreadable or not valid TOML (the message starts with the file
        name; a syntax error carries tomllib's line and column), an override is malformed,
        or the scene is invalid (the message names the key). Messages are one line and carry
        no ``"error: "`` prefix: the command line adds it.
    """
    path = Path(path)
    name = quote(path)
    text = read_input_file(path, limits.MAX_SCENE_BYTES, "scene file")
    try:
        data = _parse_toml(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError(f"{name}: scene file is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{name}: invalid TOML: {quote(exc)}") from None
    except _TooDeep as exc:
        raise InputError(f"{name}: invalid TOML: {exc}") from None
    for key in unset:
        unset_key(data, key)
    notes = []
    for override in overrides:
        key, value = parse_override(override) if isinstance(override, str) else override
        notes += set_key(data, key, value)
    return validate_scene(data, path, notes=notes)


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
