"""The validated scene (:class:`Scene`) and the two ways to make one.

One concept: a scene as the rest of the package sees it. :func:`validate_scene` checks scene
data against :data:`~ancf2d.scene.schema.SCHEMA` and returns the normalised, read-only
:class:`Scene`; :func:`load_scene` reads a scene file, applies ``--unset`` and ``--set`` (see
:mod:`ancf2d.scene.overrides`) and validates it. :meth:`Scene.replace` and
:meth:`Scene.without` edit the scene's source data and validate again.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ancf2d import limits
from ancf2d.errors import FileError, InputError, quote
from ancf2d.io.inputs import read_input_file

from .overrides import parse_override, set_key, unset_key
from .parse import _check_nesting, _parse_toml, _TooDeep, tomllib
from .schema import SCHEMA
from .spec import _OMIT, Section
from .validate import _Context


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
    try:
        text = read_input_file(path, limits.MAX_SCENE_BYTES, "scene file")
    except FileError as error:
        raise InputError(str(error)) from None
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
