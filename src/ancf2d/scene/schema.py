"""The scene file's schema: every key of every section, as data.

One concept: what a scene file may contain. The sections (:data:`MESH`, :data:`MATERIAL`,
:data:`SUPPORT`, :data:`LOAD`, the analysis types :data:`ANALYSIS_TYPES`) are written in the
schema language of :mod:`ancf2d.scene.spec`; :data:`SCHEMA` is the whole file. The rules
that involve several keys (the mesh shape, the density a load or an analysis needs, the work
the counts imply) are the plain functions in the tables' ``checks``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ancf2d import limits
from ancf2d.errors import InputError

from .spec import Key, MapOf, Table, TableArray, Tagged, Variants
from .validate import BOOL, CODE, FILE, FLOAT, INT, STR, TEXT, VEC2, Range, _fmt, _join

#: Element codes accepted by ``mesh.element``.
ELEMENTS = ("2312", "2412", "2332", "2432", "1222")
#: The planar ANCF beam: the only element meshed with ``mesh.line``, never with a rectangle.
BEAM_ELEMENT = "1222"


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
