"""What a sweep runs: varied keys, sweep files, the cases (validated scenes) and their hashes.

A sweep has one or more *parts*, each a base scene and the lists of values of its varied keys
(:class:`SweepSpec`). The cases of a part are its base scene with one value of each varied key
set as by ``--set``; :func:`plan` validates every case of every part before anything runs and
names each by the SHA-256 of its validated scene and the ancf2d version (:func:`case_hash`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError

#: Row status of a case that ran, failed on its input (at build time) or in the solver.
STATUS_OK, STATUS_INPUT, STATUS_SOLVER = "ok", "input-error", "solver-failure"
#: The keys of a sweep file, and of each of its ``[[sweep]]`` parts.
SWEEP_FILE_KEYS = ("scene", "vary", "zip", "sweep")
PART_KEYS = ("scene", "vary", "zip")

_zip = zip  # the builtin, shadowed by the ``zip`` arguments


def value_text(value) -> str:
    """A varied value as text: strings as they are, numbers exactly, lists/tables as JSON."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    return repr(value)


# ------------------------------------------------------------------------------------------
# What varies
# ------------------------------------------------------------------------------------------


def parse_vary(text: str) -> tuple[str, list]:
    """Split a ``--vary KEY=V1,V2,...`` argument into its dotted key and list of values.

    The values are read as the items of a TOML array (``1,2,4`` -> ints, ``"2432","2332"`` ->
    strings, ``[0,-1],[0,-2]`` -> lists, ``{nx=2,ny=1},{nx=4,ny=1}`` -> tables); if that is not
    valid TOML, they are split at the commas and each is read as by ``--set``
    (:func:`ancf2d.scene.parse_override`: ``clamp,pin`` -> two strings).

    Raises
    ------
    InputError
        No ``=``, an empty key or no values.
    """
    from ..scene import parse_override, tomllib

    name, sep, rest = text.partition("=")
    key = name.strip()
    segments = [s.strip() for s in key.split(".")]
    if not sep or not all(segments):
        raise InputError(f"--vary {text!r}: expected KEY=V1,V2,... with a dotted KEY, e.g. "
                         f"mesh.rectangle.nx=1,2,4")
    key = ".".join(segments)
    try:
        parsed = tomllib.loads(f"v = [{rest}]")
        values = parsed["v"] if set(parsed) == {"v"} else None
    except tomllib.TOMLDecodeError:
        values = None
    if values is None:
        values = [parse_override(f"{key}={item}")[1] for item in rest.split(",")]
    if not values or (not rest.strip()):
        raise InputError(f"--vary {text!r}: no values")
    return key, values


def _flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """Dotted keys of the leaves of nested tables (TOML's bare ``a.b.c = [...]`` nests)."""
    flat = {}
    for name, value in table.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{key}."))
        else:
            flat[key] = value
    return flat


def _check_vary(vary: Mapping, where: str) -> dict[str, list]:
    checked = {}
    for key, values in vary.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise InputError(f"{where}{key}: expected a non-empty list of values, got "
                             f"{values!r}")
        checked[str(key)] = list(values)
    return checked


def merge_vary(base: Mapping, more: Mapping) -> dict[str, list]:
    """``base`` with the lists of ``more``: a key of both takes ``more``'s list and moves last
    (it then varies fastest), as ``--vary`` does to a sweep file's list."""
    merged = dict(base)
    for key, values in more.items():
        merged.pop(key, None)
        merged[key] = values
    return merged


@dataclass(frozen=True)
class SweepSpec:
    """One part of a sweep: a base scene (a file or a validated Scene), the varied keys
    (dotted key -> list of values) and whether their lists are zipped."""

    scene: Any
    vary: dict
    zip: bool = False


def _read_toml(path: Path) -> dict:
    from ..scene import tomllib

    try:
        with open(path, "rb") as stream:
            return tomllib.load(stream)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a folder, not a file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None


def _part(path: Path, table: dict, where: str, vary=None, zipped=False) -> list[SweepSpec]:
    """The parts of one ``scene``/``vary``/``zip`` table (``scene`` may name several files)."""
    scenes = table["scene"]
    if isinstance(scenes, str):
        scenes = [scenes]
    if not isinstance(scenes, list) or not scenes or \
            not all(isinstance(s, str) for s in scenes):
        raise InputError(f"{path}: {where}scene = {table['scene']!r}: expected a file name or "
                         f"a non-empty list of file names")
    zipped = table.get("zip", zipped)
    if not isinstance(zipped, bool):
        raise InputError(f"{path}: {where}zip = {zipped!r}: expected true or false")
    own = table.get("vary", {})
    if not isinstance(own, dict):
        raise InputError(f"{path}: {where}vary: expected a table of dotted keys to lists")
    merged = merge_vary(vary or {}, _check_vary(_flatten(own), f"{path}: {where}vary."))
    return [SweepSpec(path.parent / s, merged, zipped) for s in scenes]


def read_sweep_specs(path: str | os.PathLike) -> list[SweepSpec]:
    """The parts of the sweep file ``path``, or ``[SweepSpec(path, {}, False)]`` for a scene
    file (no top-level ``scene`` or ``sweep`` key: the ``--vary`` arguments say what varies).

    A sweep file has ``scene`` (a file name or a list of them, relative to the sweep file),
    an optional ``[vary]`` table (dotted keys -> lists) and ``zip``; or ``[[sweep]]`` parts,
    each with its own ``scene``, ``vary`` and ``zip``, the top-level ``vary`` and ``zip``
    applying to every part (a part's list of a key replaces the top-level one).

    Raises
    ------
    InputError
        The file is missing or not TOML, an unknown key, both ``scene`` and ``[[sweep]]``,
        ``scene`` not a file name or list of them, ``zip`` not a boolean, a ``vary`` entry not
        a non-empty list.
    """
    path = Path(path)
    data = _read_toml(path)
    if "scene" not in data and "sweep" not in data:
        return [SweepSpec(path, {}, False)]
    unknown = sorted(set(data) - set(SWEEP_FILE_KEYS))
    if unknown:
        raise InputError(f"{path}: unknown key {unknown[0]!r} in a sweep file (expected "
                         f"{', '.join(SWEEP_FILE_KEYS)})")
    if "sweep" not in data:
        return _part(path, data, "")
    if "scene" in data:
        raise InputError(f"{path}: a sweep file has either scene = ... or [[sweep]] parts, "
                         f"not both")
    parts = data["sweep"]
    if not isinstance(parts, list) or not parts or not all(isinstance(p, dict) for p in parts):
        raise InputError(f"{path}: sweep: expected [[sweep]] tables (scene = ..., [sweep.vary])")
    top = data.get("vary", {})
    if not isinstance(top, dict):
        raise InputError(f"{path}: vary: expected a table of dotted keys to lists")
    top = _check_vary(_flatten(top), f"{path}: vary.")
    zipped = data.get("zip", False)
    if not isinstance(zipped, bool):
        raise InputError(f"{path}: zip = {zipped!r}: expected true or false")
    specs = []
    for number, part in enumerate(parts):
        where = f"sweep.{number}."
        unknown = sorted(set(part) - set(PART_KEYS))
        if unknown:
            raise InputError(f"{path}: unknown key {where}{unknown[0]} (expected "
                             f"{', '.join(PART_KEYS)})")
        if "scene" not in part:
            raise InputError(f"{path}: {where}scene: missing (the part's base scene)")
        specs += _part(path, part, where, top, zipped)
    return specs


def read_sweep_spec(path: str | os.PathLike) -> SweepSpec:
    """The one part of ``path`` (a sweep file of one base scene, or a scene file); see
    :func:`read_sweep_specs`, which also reads sweep files of several scenes.

    Raises
    ------
    InputError
        As :func:`read_sweep_specs`, and a sweep file of several base scenes.
    """
    specs = read_sweep_specs(path)
    if len(specs) > 1:
        raise InputError(f"{path}: names {len(specs)} base scenes (read_sweep_specs reads "
                         f"them all)")
    return specs[0]


def specs_of(scene, vary=None, zip: bool = False) -> list[SweepSpec]:
    """The parts of the ``scene`` argument of :func:`ancf2d.sweep`: a scene or sweep file, a
    validated Scene, a ``(scene, vary)`` pair, a :class:`SweepSpec`, or a list of those.

    ``vary`` applies to every part (a key the part varies too takes ``vary``'s list), ``zip``
    zips every part's lists (a sweep file's ``zip = true`` zips its own in any case).
    """
    items = scene if isinstance(scene, list) else [scene]
    if not items:
        raise InputError("sweep: no scene")
    extra = _check_vary(dict(vary or {}), "vary: ")
    specs = []
    for item in items:
        if isinstance(item, SweepSpec):
            found = [item]
        elif isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], Mapping):
            found = [SweepSpec(item[0], _check_vary(dict(item[1]), "vary: "))]
        elif isinstance(item, (str, os.PathLike)):
            found = read_sweep_specs(item)
        else:
            found = [SweepSpec(item, {})]
        specs += [SweepSpec(s.scene, merge_vary(s.vary, extra), s.zip or zip) for s in found]
    return specs


def expand(vary: dict[str, list], zip: bool = False) -> list[dict[str, Any]]:
    """The cases' values: ``{key: value}`` per case, in order.

    The Cartesian product of the lists (the last key varies fastest), or with ``zip`` their
    i-th items; no varied key gives one case, the base scene.

    Raises
    ------
    InputError
        ``zip`` with lists of different lengths.
    """
    vary = _check_vary(dict(vary), "vary: ")
    keys = list(vary)
    if zip:
        lengths = {len(v) for v in vary.values()}
        if len(lengths) > 1:
            sizes = ", ".join(f"{k} has {len(v)}" for k, v in vary.items())
            raise InputError(f"zip: the varied keys need equally many values ({sizes})")
        combos = list(_zip(*vary.values()))
    else:
        combos = list(itertools.product(*vary.values()))
    return [dict(_zip(keys, combo)) for combo in combos]


# ------------------------------------------------------------------------------------------
# Cases: validated scenes and their hashes
# ------------------------------------------------------------------------------------------


def case_hash(scene) -> str:
    """SHA-256 (hex) of the validated scene and the ancf2d version: the case's identity.

    ``scene.raw`` as canonical JSON (sorted keys, floats exactly), the content of a mesh file
    (so that editing the file is a new case) and ``ancf2d.__version__``.
    """
    from .. import __version__

    digest = hashlib.sha256()
    digest.update(json.dumps({"ancf2d_version": __version__, "scene": scene.raw},
                             sort_keys=True, separators=(",", ":")).encode())
    mesh_file = scene.raw.get("mesh", {}).get("file")
    if mesh_file:
        digest.update(Path(mesh_file).read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class Case:
    """One case: its index, the varied values, the validated scene and its hash; ``base`` names
    its base scene in a sweep of several (``None`` in a sweep of one)."""

    index: int
    values: dict
    scene: Any
    hash: str
    base: str | None = None

    def describe(self) -> str:
        """``KEY=VALUE, ...`` of the varied keys."""
        return ", ".join(f"{k}={value_text(v)}" for k, v in self.values.items()) or \
            "base scene"


def _pair(override):
    from ..scene import parse_override

    if isinstance(override, str):
        key, value = parse_override(override)
        return ".".join(key), value
    return override


def _base(scene, overrides):
    """The validated base scene of a part: a file (with the overrides) or a Scene."""
    from ..scene import load_scene

    if isinstance(scene, (str, os.PathLike)):
        return load_scene(scene, overrides)
    pairs = [_pair(o) for o in overrides]
    return scene.replace(dict(pairs)) if pairs else scene


def _label(spec: SweepSpec, base, number: int) -> str:
    if isinstance(spec.scene, (str, os.PathLike)):
        return str(spec.scene)
    if base.path is not None:
        return str(base.path)
    return base.title or f"scene {number}"


def plan(scene, vary: dict[str, list] | None = None, zip: bool = False,
         overrides=()) -> list[Case]:
    """Validate every case of a sweep before anything runs.

    Parameters
    ----------
    scene : path-like, Scene, SweepSpec, (scene, vary) or list of them
        The base scene(s): a scene file, a validated :class:`~ancf2d.scene.Scene`, a sweep
        file (its parts), or a list of these (several base scenes, see :func:`specs_of`).
    vary : dict
        Dotted key -> list of values, for every base scene.
    zip : bool
        Zip the lists instead of taking their product.
    overrides : iterable
        ``--set``-style overrides applied to every base scene first.

    Returns
    -------
    list of Case
        In order: the parts in turn, each part's cases in :func:`expand` order, indexed from 0
        across the parts; with several parts each case's ``base`` names its base scene.

    Raises
    ------
    InputError
        A base scene or a case is invalid; the message names the case and its values.
    """
    specs = specs_of(scene, vary, zip)
    cases: list[Case] = []
    for number, spec in enumerate(specs):
        cases += _part_cases(spec, number, len(specs) > 1, list(overrides), len(cases))
    return cases


def check_first(specs: list[SweepSpec], overrides=()) -> None:
    """Validate the base scene and the first case of every part (what :func:`plan` would
    raise for them): a quick check before a cluster starts, as a bad key fails there.

    Raises
    ------
    InputError
        As :func:`plan`.
    """
    start = 0
    for number, spec in enumerate(specs):
        _part_cases(spec, number, len(specs) > 1, list(overrides), start, first_only=True)
        start += len(expand(spec.vary, spec.zip))


def _part_cases(spec: SweepSpec, number: int, several: bool, overrides: list, start: int,
                first_only: bool = False) -> list[Case]:
    """The validated cases of one part, indexed from ``start``."""
    values_list = expand(spec.vary, spec.zip)
    base = _base(spec.scene, overrides)
    label = _label(spec, base, number) if several else None
    cases = []
    for index, values in enumerate(values_list[:1] if first_only else values_list, start):
        try:
            case_scene = base.replace(dict(values)) if values else base
        except InputError as error:
            text = ", ".join(f"{k}={value_text(v)}" for k, v in values.items())
            where = f"{label}: {text}" if several else text
            raise InputError(f"case {index} ({where}): {error}") from None
        cases.append(Case(index, values, case_scene, case_hash(case_scene), label))
    return cases


def notes(cases: list[Case]) -> list[str]:
    """What setting the varied keys dropped (:attr:`ancf2d.scene.Scene.notes`), each once."""
    return list(dict.fromkeys(note for case in cases for note in case.scene.notes))


def cost(scene) -> float:
    """A rough relative cost of solving ``scene``: cells x steps (to start big cases first).

    Cells of a built-in mesh (a mesh file counts by its size in bytes / 100), steps: the load
    steps of statics, the time steps of dynamics. Only the order of the estimates matters.
    """
    raw = scene.raw
    mesh = raw.get("mesh", {})
    if "rectangle" in mesh:
        cells = mesh["rectangle"].get("nx", 1) * mesh["rectangle"].get("ny", 1)
    elif "line" in mesh:
        cells = mesh["line"].get("n", 1)
    else:
        try:
            cells = os.path.getsize(mesh.get("file", "")) / 100
        except OSError:
            cells = 1
    analysis = raw.get("analysis", {})
    if analysis.get("type") == "dynamic" and analysis.get("dt"):
        steps = analysis.get("t_end", 0) / analysis["dt"]
    else:
        steps = analysis.get("load_steps", 1)
    return float(max(cells, 1) * max(steps, 1))
