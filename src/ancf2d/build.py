"""From a validated scene to a model, its supports and its loads.

This is the one place where scene keys meet the mechanics, so errors that need the mesh (an
element that does not fit its cells, an unknown boundary name, a point outside the body, a
structure that is not held) are raised here, naming the scene key.
"""

import numpy as np

from .constraints import Constraints, boundary_rows, check_restrained, eliminate, point_rows
from .elements import get_element
from .errors import InputError
from .mesh import cell_kind, create_line, create_rectangle, load_mesh
from .model import Material, Model

_CELL_NAMES = {"quad": "quadrilateral", "tri": "triangle", "line": "line"}


def build_mesh(scene):
    """The undeformed mesh of a scene (structured strip, line, or file)."""
    mesh_section = scene.mesh
    family = get_element(mesh_section.element)
    if mesh_section.rectangle is not None:
        r = mesh_section.rectangle
        return create_rectangle(r.length, r.height, r.nx, r.ny,
                                cells="quad" if family.cell == "quad" else "tri")
    if mesh_section.line is not None:
        return create_line(mesh_section.line.length, mesh_section.line.n)
    return load_mesh(mesh_section.file)


def build_model(scene) -> Model:
    """The :class:`~ancf2d.model.Model` of a scene."""
    family = get_element(scene.mesh.element)
    mesh = build_mesh(scene)
    kind = cell_kind(mesh)
    if kind != family.cell:
        where = f"the mesh file {scene.mesh.file}" if scene.mesh.file else "the mesh"
        raise InputError(f"mesh.element = {family.code!r}: needs {_CELL_NAMES[family.cell]} "
                         f"cells, but {where} has {_CELL_NAMES[kind]} cells")
    m = scene.material
    material = Material(m.E, m.nu, m.thickness, m.density)
    height = None
    if family.kind == "beam":
        if scene.mesh.line is None:
            raise InputError("mesh.line.height: a 1222 beam read from a file needs its section "
                             "height; use mesh.line")
        height = scene.mesh.line.height
    return Model(mesh, family, material, section_height=height)


def build_constraints(model, scene) -> Constraints:
    """The supports of a scene as constraint rows C (holding the undeformed state)."""
    constraints = Constraints(model.n)
    for index, support in enumerate(scene.supports):
        key = f"support.{index}"
        if support.on is not None:
            rows = boundary_rows(model, support.on, support.fix, key=f"{key}.on")
            constraints.add(rows, f"{key}: {support.fix} on {support.on}")
        else:
            rows = point_rows(model, support.at, support.fix, key=f"{key}.at")
            constraints.add(rows, f"{key}: {support.fix} at {list(support.at)}")
    return constraints


def build_external_force(model, scene):
    """The dead external load vector Q_e of a scene, N."""
    force = np.zeros(model.n)
    for index, load in enumerate(scene.loads):
        key = f"load.{index}"
        if load.kind == "force":
            force += model.point_force(load.at, load.force, key=f"{key}.at")
        elif load.kind == "traction":
            model.boundary_facets(load.on, key=f"{key}.on")
            force += model.traction_force(load.on, load.traction)
        elif load.kind == "gravity":
            force += model.gravity_force(load.gravity)
    return force


def build_probes(model, scene):
    """Probe names and material points; checks that every probe lies in the body."""
    names = list(scene.probes)
    points = np.array([scene.probes[name] for name in names], float).reshape(-1, 2)
    for name, point in zip(names, points, strict=True):
        model.locate([point], key=f"probes.{name}")
    return names, points


def build_static(scene):
    """Model, elimination of the supports, external force and probes of a static scene.

    Raises InputError when the supports leave a rigid motion free.
    """
    model = build_model(scene)
    constraints = build_constraints(model, scene)
    check_restrained(model, constraints.matrix)
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    force = build_external_force(model, scene)
    probes = build_probes(model, scene)
    return model, elimination, force, probes


def build_dynamic(scene):
    """Model, elimination, gravity and other dead loads, and probes of a dynamic scene.

    Unlike statics, a mechanism is allowed (the ellipsograph has one rigid degree of freedom).
    """
    model = build_model(scene)
    constraints = build_constraints(model, scene)
    elimination = eliminate(constraints.matrix, np.zeros(len(constraints)), model.n)
    gravity = np.zeros(model.n)
    other = np.zeros(model.n)
    for index, load in enumerate(scene.loads):
        if load.kind == "gravity":
            gravity += model.gravity_force(load.gravity)
        elif load.kind == "force":
            other += model.point_force(load.at, load.force, key=f"load.{index}.at")
        else:
            model.boundary_facets(load.on, key=f"load.{index}.on")
            other += model.traction_force(load.on, load.traction)
    return model, constraints, elimination, gravity, other, build_probes(model, scene)
