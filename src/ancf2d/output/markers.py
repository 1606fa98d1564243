"""What holds and what loads the body, drawn on a picture: supports and loads.

:class:`Markers` (from a scene: :func:`markers_from_scene`) hold the supports (a triangle
under a point, on a rail where it slides in x or y; a hatched line along a boundary) and the
loads (red arrows ending at the point they act on, labelled with their size; gravity in a
corner), drawn in the deformed state at a size in pixels; the view is widened to take the
arrows and their labels in.
"""

from dataclasses import dataclass
from dataclasses import field as dc_field

import numpy as np

from .picture import _TOP, _add_text, _bounds, _font, _view

#: Colours of the supports and the loads.
SUPPORT_COLOR, LOAD_COLOR = "#202020", "#c00000"


@dataclass
class Markers:
    """What holds and what loads the body, for drawing: reference positions, m; forces, N.

    ``supports``: (points (m, 2), fix) per support; ``forces``: (point (2,), force (2,), label)
    per arrow; ``gravity``: the acceleration (2,), m/s², or None.
    """

    supports: list = dc_field(default_factory=list)
    forces: list = dc_field(default_factory=list)
    gravity: object = None


def markers_from_scene(scene, model):
    """The supports and loads of a validated scene as :class:`Markers`."""
    markers = Markers()
    half = 0.5 * model.section_height if model.is_beam else 0.0

    def boundary_points(name):
        nodes = model.boundary_nodes(name)
        points = np.asarray(model.mesh.p, float)[:, nodes].T
        if points.shape[1] == 1:  # a line mesh
            points = np.column_stack([points[:, 0], np.zeros(len(points))])
        if len(points) > 1:  # ordered along the boundary
            direction = np.linalg.svd(points - points.mean(axis=0))[2][0]
            points = points[np.argsort(points @ direction)]
        return points

    for support in scene.supports:
        if support.on is not None:
            points = boundary_points(support.on)
            if model.is_beam and len(points) == 1:  # the end section of the strip
                points = np.array([points[0] + (0.0, -half), points[0] + (0.0, half)])
        else:
            points = np.atleast_2d(np.asarray(support.at, float))
        markers.supports.append((points, support.fix))
    for load in scene.loads:
        if load.kind == "force":
            force = np.asarray(load.force, float)
            markers.forces.append((np.asarray(load.at, float), force,
                                   f"{np.linalg.norm(force):.3g} N"))
        elif load.kind == "traction":
            traction = np.asarray(load.traction, float)
            label = f"{np.linalg.norm(traction):.3g} Pa"
            for index, point in enumerate(boundary_points(load.on)):
                markers.forces.append((point, traction, label if index == 0 else ""))
        elif load.kind == "gravity":
            markers.gravity = np.asarray(load.gravity, float)
    return markers


def _deformed_points(model, points, displacement, scale):
    return points + scale * model.displacements(displacement, points)


def _arrow(plotter, pv, start, direction, length, colour):
    """An arrow of ``length`` (m) from ``start`` along ``direction``; returns its tip."""
    direction = np.asarray(direction, float) / np.linalg.norm(direction)
    start = np.asarray(start, float)
    plotter.add_mesh(pv.Arrow(start=(*start, 0.02), direction=(*direction, 0.0), tip_length=0.3,
                              tip_radius=0.09, shaft_radius=0.025, scale=length),
                     color=colour, lighting=False)
    return start + length * direction


def _add_markers(plotter, pv, model, markers, displacement, scale, view):
    """Supports (dark), point loads and tractions (red arrows ending at the point), gravity."""
    if markers is None:
        return
    height = view.size[1]
    world = 1.0 / view.pixels_per_metre  # metres per pixel
    points_size = _font(view.size, 10)
    for points, fix in markers.supports:
        where = _deformed_points(model, points, displacement, scale)
        if len(where) == 1:
            _add_point_support(plotter, pv, where[0], fix, 0.03 * height * world)
        else:
            _add_hatched_line(plotter, pv, where, sub_centre(model), 0.02 * height * world)
    length = 0.12 * height * world
    labels = [label for _, _, label in markers.forces]
    shown = set()
    for point, force, label in markers.forces:
        if not np.any(force):
            continue
        start = _deformed_points(model, point[None, :], displacement, scale)[0]
        tip = _arrow(plotter, pv, start, force, length, LOAD_COLOR)
        if label and label not in shown:  # equal loads: labelled once
            shown.add(label)
            text = label + (" each" if labels.count(label) > 1 else "")
            pixel = view.to_pixels(tip)[0]
            down = force[1] < 0
            _add_text(plotter, text, (pixel[0], pixel[1] + (-4 if down else 4)), points_size,
                      vertical="top" if down else "bottom")
    if markers.gravity is not None and np.any(markers.gravity):
        width = view.size[0]
        start = view.to_world((0.96 * width, (1.0 - _TOP - 0.04) * height))[0]
        _arrow(plotter, pv, start, markers.gravity, 0.1 * height * world, LOAD_COLOR)
        pixel = view.to_pixels(start)[0]
        _add_text(plotter, f"g = {np.linalg.norm(markers.gravity):.3g} m/s²",
                  (pixel[0] - 8, pixel[1] - 0.05 * height), points_size, justify="right",
                  vertical="center")


def _marker_extent(model, markers, displacement, scale, view):
    """World points the arrows and their labels reach (to fit the view around them)."""
    if markers is None:
        return np.zeros((0, 2))
    world = 1.0 / view.pixels_per_metre
    length, label = 0.12 * view.size[1] * world, 30.0 * world
    reach = []
    for point, force, _ in markers.forces:
        if np.any(force):
            start = _deformed_points(model, point[None, :], displacement, scale)[0]
            tip = start + length * np.asarray(force, float) / np.linalg.norm(force)
            reach += [tip, tip + (0.0, label if force[1] >= 0 else -label)]
    return np.array(reach).reshape(-1, 2)


def _fitted_view(sub, point_sets, size, model, markers, displacement, scale):
    """The view of the shapes, widened to take the arrows of ``markers`` in."""
    bounds = _bounds(sub, point_sets)
    view = _view(bounds, size)
    for _ in range(2):
        extra = _marker_extent(model, markers, displacement, scale, view)
        if not len(extra):
            break
        view = _view((min(bounds[0], extra[:, 0].min()), max(bounds[1], extra[:, 0].max()),
                      min(bounds[2], extra[:, 1].min()), max(bounds[3], extra[:, 1].max())),
                     size)
    return view


def _add_point_support(plotter, pv, point, fix, side):
    """A triangle under the point (a pin, or a clamp); a roller for "x" or "y": the triangle
    turned against the held direction, a line along the free one under its base."""
    # the triangle points from its base towards the point along ``down`` (reversed)
    down = np.array([1.0, 0.0]) if fix == "x" else np.array([0.0, -1.0])
    across = np.array([-down[1], down[0]])
    base = point + 1.6 * side * down
    corners = [point, base - side * across, base + side * across]
    plotter.add_mesh(pv.PolyData(np.array([(*c, 0.02) for c in corners]), faces=[3, 0, 1, 2]),
                     color=SUPPORT_COLOR, lighting=False)
    if fix in ("x", "y"):
        rail = base + 0.45 * side * down
        plotter.add_mesh(pv.Line((*(rail - 1.5 * side * across), 0.02),
                                 (*(rail + 1.5 * side * across), 0.02)),
                         color=SUPPORT_COLOR, line_width=2.0, lighting=False)


def sub_centre(model):
    """Centroid of the undeformed nodes, m."""
    p = np.asarray(model.mesh.p, float)
    return np.array([p[0].mean(), p[1].mean() if len(p) > 1 else 0.0])


def _add_hatched_line(plotter, pv, points, inside, tick):
    """A support along ``points``: a thick line, hatched on the side away from ``inside``."""
    z = np.full((len(points), 1), 0.02)
    plotter.add_mesh(pv.lines_from_points(np.hstack([points, z])), color=SUPPORT_COLOR,
                     line_width=4.0, lighting=False)
    along = points[-1] - points[0]
    length = float(np.linalg.norm(along))
    if length == 0.0:
        return
    along /= length
    normal = np.array([-along[1], along[0]])
    if normal @ (inside - points.mean(axis=0)) > 0:
        normal = -normal
    count = max(3, int(length / (0.7 * tick)) + 1)
    segments = []
    for s in np.linspace(0.0, length, count):
        base = points[0] + s * along
        segments += [(*base, 0.02), (*(base + tick * (normal - 0.6 * along)), 0.02)]
    plotter.add_mesh(pv.line_segments_from_points(np.array(segments)), color=SUPPORT_COLOR,
                     line_width=1.5, lighting=False)

