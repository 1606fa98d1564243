"""Scene files: read, override and validate the TOML input of ``ancf2d run``.

A scene file is the public contract of the command line
``ancf2d run SCENE.toml [--json] [--set KEY=VALUE ...]``. This package reads it, applies the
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

Modules
-------
One concept each, imports pointing down the list:

* :mod:`~ancf2d.scene.validate`: value types, ranges, and the key paths and values of messages;
* :mod:`~ancf2d.scene.spec`: the schema language (``Key``, ``Table``, ...) and its validator;
* :mod:`~ancf2d.scene.schema`: the scene file's keys (:data:`SCHEMA`, :data:`ANALYSIS_TYPES`);
* :mod:`~ancf2d.scene.parse`: TOML text to data, with bounded nesting;
* :mod:`~ancf2d.scene.overrides`: ``--set`` / ``--unset`` and variant switching;
* :mod:`~ancf2d.scene.document`: :class:`Scene`, :func:`validate_scene`, :func:`load_scene`.
"""

from __future__ import annotations

from .document import Scene, load_scene, validate_scene
from .overrides import apply_override, parse_override
from .overrides import set_key as set_key
from .overrides import unset_key as unset_key
from .parse import tomllib as tomllib
from .schema import ANALYSIS_TYPES, BEAM_ELEMENT, ELEMENTS, SCHEMA
from .spec import Key, MapOf, Section, Table, TableArray, Tagged, Variants
from .validate import Range, Type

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
