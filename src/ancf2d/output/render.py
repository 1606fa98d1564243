"""Off-screen pictures of solved states with pyvista: PNG, filmstrip PNG, GIF/MP4 animation.

One concept (a picture of a solved scene: its view, caption, colour map, supports and loads,
labels, frames); over 600 lines for the layout rules each picture needs.

Every picture shows the deformed body (subdivided cells, see :class:`~.vtk.Subdivision`; by
default as fine as the curvature and the cells' size in pixels ask,
:func:`~.vtk.choose_subdivision`) in the x-y plane, coloured by a field with a colour bar and
its unit (turbo from zero for magnitudes, a diverging map symmetric about zero for signed
fields), the element outlines in the deformed state, the undeformed outline in grey, a title
and below it a caption of what ran (:func:`caption_from_results`), a length scale in metres,
and the supports and loads (:class:`Markers`, :func:`markers_from_scene`).

* :func:`render_png`: one state.
* :func:`render_filmstrip`: several instants of a trajectory superimposed in one picture
  (like the paper's Figs. 5 and 7), one colour scale for all, each labelled with its time in
  a box on its own shape, the boxes apart (:func:`place_labels`).
* :func:`render_animation`: a trajectory in real time (:func:`animation_timing`), fixed view
  and colour scale, the time written on each frame; ``.gif`` (Pillow) or ``.mp4`` (needs
  imageio-ffmpeg).

Rendering needs no X server: without ``DISPLAY`` (or ``WAYLAND_DISPLAY``) the VTK window is
asked to be an EGL one (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, unless already set),
which VTK's PyPI wheels (>= 9.4) drive through Mesa's software renderer (Debian packages
``libegl1 libegl-mesa0 libgl1-mesa-dri``). pyvista and imageio are imported on first use.

Files are written atomically (a temporary file in the same folder, then a rename).
"""

import importlib.util
import os
from dataclasses import dataclass
from dataclasses import field as dc_field
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, quote
from .vtk import Subdivision, choose_subdivision

#: Default picture size, pixels (width, height).
DEFAULT_SIZE = (1200, 600)

#: Default animation size, pixels.
DEFAULT_ANIMATION_SIZE = (800, 400)

#: Fields a picture can be coloured by: name -> (label, unit, array, component or None).
COLOR_FIELDS = {
    "von_mises": ("von Mises stress (Cauchy)", "Pa", "von_mises", None),
    "displacement": ("displacement magnitude", "m", "displacement", "norm"),
    "Sxx": ("2nd Piola-Kirchhoff Sxx", "Pa", "second_piola_kirchhoff", 0),
    "Syy": ("2nd Piola-Kirchhoff Syy", "Pa", "second_piola_kirchhoff", 1),
    "Sxy": ("2nd Piola-Kirchhoff Sxy", "Pa", "second_piola_kirchhoff", 2),
    "Exx": ("Green-Lagrange strain Exx", "1", "green_lagrange_strain", 0),
    "Eyy": ("Green-Lagrange strain Eyy", "1", "green_lagrange_strain", 1),
    "Exy": ("Green-Lagrange strain Exy", "1", "green_lagrange_strain", 2),
}

#: Fields that change sign: drawn with a diverging map centred on zero.
SIGNED_FIELDS = ("Sxx", "Syy", "Sxy", "Exx", "Eyy", "Exy")

PICTURE_SUFFIXES = (".png",)
ANIMATION_SUFFIXES = (".gif", ".mp4")

#: Colour maps: magnitudes (von Mises, displacement) and signed fields (white at zero).
SEQUENTIAL_CMAP, DIVERGING_CMAP = "turbo", "coolwarm"
#: Colours of the supports and the loads.
SUPPORT_COLOR, LOAD_COLOR = "#202020", "#c00000"
#: Fastest animation: GIF players show frames of less than 20 ms at 100 ms.
MAX_FPS = 50.0
_TOP, _BOTTOM, _SIDE = 0.17, 0.20, 0.04  # margins (fractions of the window) for title and bar


def colour_map(field):
    """The colour map of ``field``: diverging for signed fields, else sequential."""
    return DIVERGING_CMAP if field in SIGNED_FIELDS else SEQUENTIAL_CMAP


def mp4_available():
    """Whether an mp4 writer (imageio-ffmpeg) is installed."""
    return importlib.util.find_spec("imageio_ffmpeg") is not None


def check_picture_path(path, suffixes=PICTURE_SUFFIXES):
    """Raise :class:`~ancf2d.errors.ArgumentError` (``path = a.jpg: unknown file type ...``)
    unless ``path`` has one of ``suffixes`` and can be written."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise ArgumentError("path", quote(path), f"unknown file type {suffix or '(none)'!r} "
                                                 f"(use {' or '.join(suffixes)})")
    if suffix == ".mp4" and not mp4_available():
        raise ArgumentError("path", quote(path), "writing .mp4 needs imageio-ffmpeg "
                                                 "(pip install imageio-ffmpeg), or use .gif")
    from ..io.atomic import check_file_target

    check_file_target(path)


def parse_size(text):
    """``"WxH"`` -> (W, H) in pixels, 16 ... 8192 each; else an
    :class:`~ancf2d.errors.ArgumentError` (``text = '3x3': ...``)."""
    try:
        width, height = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ArgumentError("text", repr(text), "expected WIDTHxHEIGHT in pixels, "
                                                "e.g. 1200x600") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise ArgumentError("text", repr(text), "width and height must lie in 16 ... 8192 "
                                                "pixels")
    return width, height


def _pyvista():
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista

    pyvista.OFF_SCREEN = True
    return pyvista


def _scalar(data, field):
    if field not in COLOR_FIELDS:
        raise ArgumentError("field", repr(field),
                            f"unknown (choose one of {', '.join(COLOR_FIELDS)})")
    _, _, array, component = COLOR_FIELDS[field]
    values = data[array]
    if component == "norm":
        return np.linalg.norm(values, axis=1)
    if component is None:
        return values
    return values[:, component]


def _bar_title(field):
    label, unit, _, _ = COLOR_FIELDS[field]
    return f"{label}, {unit}" if unit != "1" else label


def _grid(pv, sub, points):
    nverts = sub.cells.shape[1]
    cells = np.hstack([np.full((len(sub.cells), 1), nverts), sub.cells]).ravel()
    kind = pv.CellType.QUAD if sub.cell_type == "quad" else pv.CellType.TRIANGLE
    return pv.UnstructuredGrid(cells, np.full(len(sub.cells), kind, dtype=np.uint8),
                               np.asarray(points, float))


def _edges(grid):
    return grid.extract_feature_edges(boundary_edges=True, feature_edges=False,
                                      manifold_edges=False, non_manifold_edges=False)


def _outline(pv, sub):
    """The undeformed body's outer boundary (points merged across elements)."""
    size = float(np.ptp(sub.reference, axis=0).max()) or 1.0
    keys = np.round(sub.reference / (1e-9 * size)).astype(np.int64)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    points = np.zeros((len(unique), 3))
    points[inverse.ravel(), :2] = sub.reference
    nverts = sub.cells.shape[1]
    cells = np.hstack([np.full((len(sub.cells), 1), nverts), inverse.ravel()[sub.cells]])
    kind = pv.CellType.QUAD if sub.cell_type == "quad" else pv.CellType.TRIANGLE
    merged = pv.UnstructuredGrid(cells.ravel(), np.full(len(sub.cells), kind, dtype=np.uint8),
                                 points)
    return _edges(merged)


def _limits(values, field=None):
    """Colour range: from 0 for magnitudes, symmetric about 0 for signed fields."""
    lo, hi = float(np.min(values)), float(np.max(values))
    if field in SIGNED_FIELDS:
        top = max(abs(lo), abs(hi)) or 1.0
        return -top, top
    if lo >= 0.0:
        lo = 0.0
    if hi <= lo:
        hi = lo + (abs(lo) or 1.0)
    return lo, hi


class View:
    """A parallel x-y view: world (m) to pixel coordinates (from the lower left corner)."""

    def __init__(self, centre, scale, size):
        self.centre, self.scale, self.size = np.asarray(centre, float), float(scale), size

    @property
    def pixels_per_metre(self):
        return self.size[1] / (2.0 * self.scale)

    def to_pixels(self, points):
        points = np.atleast_2d(np.asarray(points, float))[:, :2]
        return (points - self.centre) * self.pixels_per_metre + 0.5 * np.asarray(self.size)

    def to_world(self, pixels):
        pixels = np.atleast_2d(np.asarray(pixels, float))
        return (pixels - 0.5 * np.asarray(self.size)) / self.pixels_per_metre + self.centre


def _view(bounds, size):
    """The view that fits ``bounds`` (xmin, xmax, ymin, ymax) leaving room for the texts."""
    width, height = size
    aspect = width / height
    xmin, xmax, ymin, ymax = bounds
    extent = max(xmax - xmin, ymax - ymin, 1e-12)
    dx, dy = max(xmax - xmin, 1e-3 * extent), max(ymax - ymin, 1e-3 * extent)
    band_y = 1.0 - _TOP - _BOTTOM
    band_x = 1.0 - 2 * _SIDE
    scale = 1.08 * max(dy / (2 * band_y), dx / (2 * band_x * aspect))
    centre_x = 0.5 * (xmin + xmax)
    # the band's centre sits (_BOTTOM - _TOP)/2 of the window above the window's centre
    centre_y = 0.5 * (ymin + ymax) - (_BOTTOM - _TOP) * scale
    return View((centre_x, centre_y), scale, size)


def _fit_camera(plotter, view):
    cx, cy = view.centre
    extent = 20.0 * view.scale
    plotter.enable_parallel_projection()
    camera = plotter.camera
    camera.focal_point = (cx, cy, 0.0)
    camera.position = (cx, cy, extent)
    camera.up = (0.0, 1.0, 0.0)
    camera.parallel_scale = view.scale
    plotter.renderer.ResetCameraClippingRange()


def _plotter(pv, size):
    plotter = pv.Plotter(off_screen=True, window_size=list(size))
    plotter.set_background("white")
    return plotter


def _font(size, points):
    """A font size (points) for a picture ``size``, from the one of a 1200 x 600 picture."""
    return max(5, int(points * min(size[0] / 1200.0, size[1] / 600.0) ** 0.5))


def _add_state(plotter, pv, sub, points, values, field, clim, edges=True):
    grid = _grid(pv, sub, points)
    grid.point_data[field] = values
    actor = plotter.add_mesh(grid, scalars=field, cmap=colour_map(field), clim=clim,
                             show_scalar_bar=False, lighting=False)
    if edges:
        plotter.add_mesh(_edges(grid), color="black", line_width=1.0, lighting=False)
    return grid, actor


def _add_text(plotter, text, pixel, points, justify="center", vertical="bottom", box=False,
              fit=None):
    """A text at ``pixel``; with ``fit`` (pixels) its font shrinks until it is no wider."""
    actor = plotter.add_text(text, position=(float(pixel[0]), float(pixel[1])), font_size=points,
                             color="black")
    actor.prop.justification_horizontal = justify
    actor.prop.justification_vertical = vertical
    while fit is not None and points > 4:
        extent = np.zeros(4)
        actor.GetBoundingBox(plotter.renderer, extent)
        if extent[1] - extent[0] <= fit:
            break
        points -= 1
        actor.prop.font_size = points
    if box:
        actor.prop.background_color = "white"
        actor.prop.background_opacity = 0.85
        actor.prop.frame = True
        actor.prop.frame_color = "grey"
    return actor


def _add_decorations(plotter, pv, sub, field, title, mapper, size, caption=None):
    plotter.add_mesh(_outline(pv, sub), color="grey", line_width=2.0, lighting=False,
                     opacity=0.8)
    width, height = size
    # the bar's own title collides with its labels in a horizontal bar: the label goes above
    plotter.add_scalar_bar(title=" ", mapper=mapper, vertical=False, position_x=0.22,
                           position_y=0.01, width=0.56, height=0.11, color="black", fmt="%.3g",
                           n_labels=5, label_font_size=_font(size, 14), title_font_size=1,
                           unconstrained_font_size=True)
    _add_text(plotter, _bar_title(field), (0.5 * width, 0.115 * height), _font(size, 11))
    if title:
        _add_text(plotter, title, (0.5 * width, height - 6), _font(size, 14), vertical="top",
                  fit=0.98 * width)
    if caption:
        _add_text(plotter, caption, (0.5 * width, height * (1.0 - 0.085) - 6),
                  _font(size, 10), vertical="top", fit=0.98 * width)


def _nice_length(length):
    """The largest of 1, 2, 5 x 10^n not above ``length``."""
    power = 10.0 ** np.floor(np.log10(length))
    return max(f * power for f in (1.0, 2.0, 5.0) if f * power <= length * (1 + 1e-12))


def _add_length_scale(plotter, pv, view):
    """A bar of a round length, in metres, in the lower left corner of the drawing."""
    width, height = view.size
    length = _nice_length(0.18 * width / view.pixels_per_metre)
    start = view.to_world((0.03 * width, (_BOTTOM + 0.03) * height))[0]
    end = start + (length, 0.0)
    tick = 0.012 * height / view.pixels_per_metre
    for a, b in ((start, end), (start - (0, tick), start + (0, tick)),
                 (end - (0, tick), end + (0, tick))):
        plotter.add_mesh(pv.Line((*a, 0.01), (*b, 0.01)), color="black", line_width=2.0,
                         lighting=False)
    label = f"{length:g} m"
    pixel = view.to_pixels(0.5 * (start + end))[0]
    _add_text(plotter, label, (pixel[0], pixel[1] + 0.012 * height + 2), _font(view.size, 10))
    return length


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


def caption_from_results(results, scale=1.0, time=None):
    """What ran, in one line, from a results dictionary (the results JSON).

    ``element 2332, 8 cells, 108 DOF; static, load factor 1`` (dynamic: ``dynamic
    (generalized-alpha), t = 0 ... 1 s``; relaxation: its pseudo-time steps), and the
    displacement magnification when it is not 1.
    """
    head = (f"element {results['element']}, {results['mesh']['cells']} cells, "
            f"{results['dofs']} DOF; ")
    analysis = results["analysis"]
    if analysis == "dynamic":
        times = time if time is not None else _result_times(results)
        span = f"t = {min(times):.4g} ... {max(times):.4g} s" if len(times) else ""
        text = head + f"dynamic ({results.get('integrator', '?')}), {span}"
    elif analysis == "buckling":
        factors = results.get("buckling", {}).get("load_factors") or []
        critical = f", critical load factor {factors[0]:.6g}" if factors else ""
        text = head + f"linear buckling, mode 1{critical} (shape scaled to 1/10 of the body)"
    elif analysis == "relaxation":
        text = head + (f"dynamic relaxation, {results['stats'].get('pseudo_time_steps', '?')} "
                       "pseudo-time steps, full load")
    else:
        path = (results.get("path") or {}).get("load_factor") or [1.0]
        text = head + f"static, load factor {path[-1]:.4g}"
    if scale != 1.0:
        text += f"; displacements x {scale:g}"
    return text


def _result_times(results):
    for probe in results.get("probes", {}).values():
        return probe.get("t", [])
    energy = results.get("energy") or {}
    return energy.get("t", [])


def _bounds(sub, point_sets):
    stacked = np.vstack([sub.reference, *[p[:, :2] for p in point_sets]])
    return (stacked[:, 0].min(), stacked[:, 0].max(), stacked[:, 1].min(), stacked[:, 1].max())


def _screenshot(plotter):
    plotter.render()
    image = plotter.screenshot(return_img=True)
    return np.ascontiguousarray(image[:, :, :3])


def _subdivision(model, subdivide, displacements, size, scale):
    """The :class:`Subdivision` to draw with: ``subdivide``, or chosen from the shapes."""
    if subdivide is None:
        probe = Subdivision(model, 4)
        points = [_deformed(probe, u, scale)[0] for u in displacements]
        view = _view(_bounds(probe, points), size)
        subdivide = choose_subdivision(model, displacements, view.pixels_per_metre, scale)
    return Subdivision(model, subdivide)


def _write_atomic(path, write):
    """Call ``write(temporary_path)`` and rename the result onto ``path`` (see io.atomic)."""
    from ..io.atomic import write_with

    path = Path(path)
    return write_with(path, write, suffix=path.suffix)


def _write_png(path, image, text=None):
    """Write ``image`` as a PNG; ``text`` {key: value} goes into its tEXt chunks (e.g. Title,
    Description: readable with ``PIL.Image.open(path).text``)."""
    from PIL import Image, PngImagePlugin

    info = PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        if value:
            info.add_text(key, str(value))
    _write_atomic(path, lambda temporary: Image.fromarray(image).save(
        temporary, format="PNG", pnginfo=info, optimize=True))


def _png_text(title, caption, field):
    return {"Title": title, "Description": caption, "Software": "ancf2d",
            "Comment": f"field {field}, colour map {colour_map(field)}"}


def render_png(path, model, displacement, field="von_mises", size=DEFAULT_SIZE, title=None,
               subdivide=None, scale=1.0, caption=None, markers=None):
    """A picture of one deformed state, coloured by ``field``; returns the image (H, W, 3).

    Below the title the ``caption`` (what ran: :func:`caption_from_results`); a length scale
    in metres in the lower left corner; the supports and the loads of ``markers`` (see
    :func:`markers_from_scene`). The title and the caption are also the PNG's ``Title`` and
    ``Description`` text.

    Parameters
    ----------
    path : path or None
        ``.png`` file to write (atomically); ``None`` only returns the image.
    model : ancf2d.model.Model
    displacement : ndarray
        Coordinate displacement u.
    field : str
        One of :data:`COLOR_FIELDS` (default von Mises of the Cauchy stress, Pa). Signed fields
        (:data:`SIGNED_FIELDS`) use a diverging map centred on zero.
    size : (int, int)
        Width and height in pixels.
    title, caption : str, optional
    subdivide : int or None
        Sub-cells per element edge; ``None``: from the curvature and the cells' size in pixels
        (:func:`~ancf2d.output.vtk.choose_subdivision`).
    scale : float
        Displacement magnification for the picture (1 = true scale).
    markers : Markers, optional
    """
    pv = _pyvista()
    sub = _subdivision(model, subdivide, [displacement], size, scale)
    points, data = _deformed(sub, displacement, scale)
    values = _scalar(data, field)
    clim = _limits(values, field)
    plotter = _plotter(pv, size)
    try:
        _, actor = _add_state(plotter, pv, sub, points, values, field, clim)
        _add_decorations(plotter, pv, sub, field, title, actor.mapper, size, caption)
        view = _fitted_view(sub, [points], size, model, markers, displacement, scale)
        _add_length_scale(plotter, pv, view)
        _add_markers(plotter, pv, model, markers, displacement, scale, view)
        _fit_camera(plotter, view)
        image = _screenshot(plotter)
    finally:
        plotter.close()
    if path is not None:
        _write_png(path, image, _png_text(title, caption, field))
    return image


def _deformed(sub, displacement, scale):
    data = sub.fields(displacement)
    points = data["reference_coordinates"] + scale * data["displacement"]
    return points, data


def filmstrip_indices(count, instants=6):
    """Indices of ``instants`` samples spread evenly over ``count`` (first and last included)."""
    if count <= 0:
        return []
    instants = max(1, min(int(instants), count))
    if instants == 1:
        return [count - 1]
    return sorted({round(i * (count - 1) / (instants - 1)) for i in range(instants)})


def _time_format(times):
    """``t -> "t = 0.25 s"`` with the fewest decimals (<= 9) that tell the samples apart."""
    times = np.asarray(times, float)
    decimals = 9
    for digits in range(10):
        if np.allclose(np.round(times, digits), times, rtol=0.0, atol=1e-9):
            decimals = digits
            break
    return lambda t: f"t = {t:.{decimals}f} s"


def place_labels(shapes, sizes, area, gap=3.0, candidates=400):
    """Label boxes, one per shape, each centred on a point of its own shape, none overlapping.

    Greedy, shape by shape: among (a subset of) the shape's points, the centre whose box lies
    in ``area``, overlaps no box placed before, and covers the fewest points of the other
    shapes, then lies farthest from them.

    Parameters
    ----------
    shapes : list of ndarray (n_i, 2)
        Pixel positions of each shape's points.
    sizes : list of (width, height)
        Each label's box, pixels.
    area : (xmin, ymin, xmax, ymax)
        Where boxes may go, pixels.

    Returns
    -------
    list of (xmin, ymin, xmax, ymax)
        One box per shape.
    """
    boxes = []
    others_of = []
    for index in range(len(shapes)):
        rest = [p for j, p in enumerate(shapes) if j != index]
        rest = np.vstack(rest) if rest else np.zeros((0, 2))
        others_of.append(rest[::max(1, len(rest) // 4000)])  # fine meshes: a sample
    for index, (points, (w, h)) in enumerate(zip(shapes, sizes, strict=True)):
        step = max(1, len(points) // candidates)
        centres = points[::step]
        others = others_of[index]
        best, best_key = None, None
        for cx, cy in centres:
            box = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            outside = (box[0] < area[0]) + (box[1] < area[1]) + (box[2] > area[2]) + \
                (box[3] > area[3])
            hits = sum(_overlap(box, other, gap) for other in boxes)
            if len(others):
                inside = np.count_nonzero((others[:, 0] > box[0] - gap) &
                                          (others[:, 0] < box[2] + gap) &
                                          (others[:, 1] > box[1] - gap) &
                                          (others[:, 1] < box[3] + gap))
                distance = float(np.min(np.hypot(others[:, 0] - cx, others[:, 1] - cy)))
            else:
                inside, distance = 0, 0.0
            key = (hits, outside, inside, -distance)
            if best_key is None or key < best_key:
                best, best_key = box, key
        boxes.append(best)
    return boxes


def _overlap(a, b, gap=0.0):
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def render_filmstrip(path, model, trajectory, field="von_mises", size=DEFAULT_SIZE, title=None,
                     subdivide=None, instants=6, scale=1.0, caption=None, markers=None,
                     layout=None):
    """Several instants of a trajectory superimposed in one picture; returns the image.

    ``instants`` samples spread evenly from the first to the last (see
    :func:`filmstrip_indices`), one colour scale over all of them, each labelled with its time
    in a box centred on a point of its own shape, the boxes not overlapping one another and
    covering as little as they can of the other shapes (:func:`place_labels`). ``layout``, a
    dict, receives the label ``boxes`` (pixels from the lower left, one per instant), their
    ``labels`` and each instant's ``shapes`` (pixel positions of its points). Other parameters
    as :func:`render_png`.
    """
    pv = _pyvista()
    indices = filmstrip_indices(len(trajectory.displacement), instants)
    shown = [trajectory.displacement[i] for i in indices]
    sub = _subdivision(model, subdivide, shown, size, scale)
    label = _time_format(trajectory.t)
    states = [_deformed(sub, u, scale) for u in shown]
    values = [_scalar(data, field) for _, data in states]
    clim = _limits(np.concatenate(values), field) if values else (0.0, 1.0)
    texts = [label(trajectory.t[i]) for i in indices]
    plotter = _plotter(pv, size)
    try:
        actor = None
        for (points, _), scalar in zip(states, values, strict=True):
            _, actor = _add_state(plotter, pv, sub, points, scalar, field, clim)
        _add_decorations(plotter, pv, sub, field, title,
                         actor.mapper if actor is not None else None, size, caption)
        view = _fitted_view(sub, [p for p, _ in states], size, model, markers,
                            shown[-1] if shown else None, scale)
        _add_length_scale(plotter, pv, view)
        if states:
            _add_markers(plotter, pv, model, markers, shown[-1], scale, view)
        _fit_camera(plotter, view)
        actors = [_add_text(plotter, text, (0, 0), _font(size, 11), vertical="center",
                            box=True) for text in texts]
        plotter.render()
        sizes = []
        for text_actor in actors:
            box = np.zeros(4)
            text_actor.GetBoundingBox(plotter.renderer, box)
            sizes.append((box[1] - box[0] + 4.0, box[3] - box[2] + 4.0))
        shapes = [view.to_pixels(points) for points, _ in states]
        width, height = size
        boxes = place_labels(shapes, sizes, (2.0, _BOTTOM * height, width - 2.0,
                                             (1.0 - _TOP) * height))
        for text_actor, box in zip(actors, boxes, strict=True):
            text_actor.position = (0.5 * (box[0] + box[2]), 0.5 * (box[1] + box[3]))
        if layout is not None:
            layout.update(boxes=boxes, labels=texts, shapes=shapes)
        image = _screenshot(plotter)
    finally:
        plotter.close()
    if path is not None:
        _write_png(path, image, _png_text(title, caption, field))
    return image


def animation_timing(times, fps=None, max_fps=MAX_FPS):
    """Which samples an animation shows, at how many frames per second, how fast.

    Real time by default: every sample at 1 / (output interval) frames per second, or, where
    that is faster than ``max_fps``, every s-th sample (the first s whose frame lasts a whole
    number of 10 ms, as GIF delays do, within 2 %). With ``fps``: every sample at ``fps``.
    The last sample is always shown.

    Returns
    -------
    (list of int, float, float)
        Sample indices, frames per second, and the speed relative to real time.
    """
    times = np.asarray(times, float)
    count = len(times)
    steps = np.diff(times)
    interval = float(np.median(steps)) if len(steps) else 0.0
    if fps is not None or interval <= 0.0:
        fps = float(fps) if fps is not None else 10.0
        stride = 1
        speed = fps * interval if interval > 0.0 else 1.0
    else:
        least = int(np.ceil(1.0 / (max_fps * interval) - 1e-9))
        stride = max(least, 1)
        for candidate in range(max(least, 1), max(least, 1) + 100):
            delay = 100.0 * candidate * interval  # centiseconds
            if abs(delay - round(delay)) <= 0.02 * delay:
                stride = candidate
                break
        fps, speed = 1.0 / (stride * interval), 1.0
    indices = list(range(0, count, stride))
    if count and indices[-1] != count - 1:
        indices.append(count - 1)
    return indices, fps, speed


def render_animation(path, model, trajectory, field="von_mises", size=DEFAULT_ANIMATION_SIZE,
                     title=None, subdivide=None, scale=1.0, fps=None, caption=None,
                     markers=None, layout=None):
    """An animation of a trajectory; returns the frame count.

    ``.gif`` through Pillow, ``.mp4`` through imageio-ffmpeg. Real time by default (see
    :func:`animation_timing`: samples are skipped where one per frame would exceed 50 frames
    per second); ``fps`` shows every sample at that rate. The last frame says how fast it
    played (``real time, 50 fps``). The view and the colour scale are fixed over the run
    (fitted to all frames); each frame shows its time and number, so no two frames are equal
    (a GIF writer would merge equal ones). ``layout``, a dict, receives the sample
    ``indices`` shown, ``fps``, ``speed`` (relative to real time) and the ``pace`` text of
    the last frame. Other parameters as :func:`render_png`.
    """
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise ArgumentError("path", quote(path),
                            f"unknown animation type {suffix!r} (use .gif or .mp4)")
    pv = _pyvista()
    times = list(trajectory.t)
    if len(trajectory.displacement) == 0:
        raise ArgumentError("trajectory", None, "it has no samples")
    indices, fps, speed = animation_timing(times, fps)
    count = len(indices)
    shown = [trajectory.displacement[i] for i in indices]
    sub = _subdivision(model, subdivide, shown, size, scale)
    label = _time_format(times)
    # one pass for the bounds and the colour scale, then the frames
    bounds = np.array([np.inf, -np.inf, np.inf, -np.inf])
    lo, hi = np.inf, -np.inf
    for u in shown:
        points, data = _deformed(sub, u, scale)
        box = _bounds(sub, [points])
        bounds = np.array([min(bounds[0], box[0]), max(bounds[1], box[1]),
                           min(bounds[2], box[2]), max(bounds[3], box[3])])
        values = _scalar(data, field)
        lo, hi = min(lo, float(values.min())), max(hi, float(values.max()))
    clim = _limits(np.array([lo, hi]), field)
    pace = ("real time" if abs(speed - 1.0) < 1e-9 else f"{speed:.3g} x real time")
    pace = f"{pace}, {fps:.3g} fps"
    if layout is not None:
        layout.update(indices=indices, fps=fps, speed=speed, pace=pace)
    width, height = size

    def write(temporary):
        if suffix == ".gif":
            writer = imageio.get_writer(temporary, format="GIF", mode="I",
                                        duration=1000.0 / fps, loop=0)
        else:
            writer = imageio.get_writer(temporary, format="FFMPEG", mode="I", fps=fps,
                                        macro_block_size=2)
        plotter = _plotter(pv, size)
        try:
            points, data = _deformed(sub, shown[0], scale)
            grid, actor = _add_state(plotter, pv, sub, points, _scalar(data, field), field,
                                     clim, edges=False)
            edges = _edges(grid)
            plotter.add_mesh(edges, color="black", line_width=1.0, lighting=False)
            _add_decorations(plotter, pv, sub, field, title, actor.mapper, size, caption)
            view = _view(tuple(bounds), size)
            _add_length_scale(plotter, pv, view)
            if markers is not None:  # the supports and gravity: the point loads move
                _add_markers(plotter, pv, model, Markers(markers.supports, [], markers.gravity),
                             shown[0], scale, view)
            clock = _add_text(plotter, " ", (0.01 * width, 0.02 * height), _font(size, 12),
                              justify="left")
            counter = _add_text(plotter, " ", (0.99 * width, 0.02 * height), _font(size, 9),
                                justify="right")
            speed_text = _add_text(plotter, " ", (0.01 * width, 0.09 * height), _font(size, 9),
                                   justify="left")
            _fit_camera(plotter, view)
            for frame, (index, u) in enumerate(zip(indices, shown, strict=True)):
                points, data = _deformed(sub, u, scale)
                grid.points = points
                grid.point_data[field] = _scalar(data, field)
                edges.copy_from(_edges(grid))
                clock.SetInput(label(times[index]))
                counter.SetInput(f"frame {frame + 1}/{count}")
                speed_text.SetInput(pace if frame == count - 1 else " ")  # the last frame
                writer.append_data(_screenshot(plotter))
        finally:
            plotter.close()
            writer.close()

    _write_atomic(path, write)
    return count
