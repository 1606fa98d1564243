"""The drawing primitives of a picture of a solved state: colours, view, plotter, texts.

What every picture (:mod:`ancf2d.output.render`) is drawn with: the fields a picture can be
coloured by (:data:`COLOR_FIELDS`) and their colour maps (turbo from zero for magnitudes, a
diverging map symmetric about zero for signed fields), the deformed body on subdivided cells
(:class:`~.vtk.Subdivision`; by default as fine as the curvature and the cells' size in pixels
ask, :func:`~.vtk.choose_subdivision`), a parallel x-y :class:`View` that leaves room for the
title and the colour bar, texts that fit, the undeformed outline and a length scale in metres.

Rendering needs no X server: without ``DISPLAY`` (or ``WAYLAND_DISPLAY``) the VTK window is
asked to be an EGL one (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, unless already set),
which VTK's PyPI wheels (>= 9.4) drive through Mesa's software renderer (Debian packages
``libegl1 libegl-mesa0 libgl1-mesa-dri``). pyvista is imported on first use.
"""

import os

import numpy as np

from ..errors import ArgumentError
from .vtk import Subdivision, choose_subdivision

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

#: Colour maps: magnitudes (von Mises, displacement) and signed fields (white at zero).
SEQUENTIAL_CMAP, DIVERGING_CMAP = "turbo", "coolwarm"
_TOP, _BOTTOM, _SIDE = 0.17, 0.20, 0.04  # margins (fractions of the window) for title and bar


def colour_map(field):
    """The colour map of ``field``: diverging for signed fields, else sequential."""
    return DIVERGING_CMAP if field in SIGNED_FIELDS else SEQUENTIAL_CMAP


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


def _bounds(sub, point_sets):
    stacked = np.vstack([sub.reference, *[p[:, :2] for p in point_sets]])
    return (stacked[:, 0].min(), stacked[:, 0].max(), stacked[:, 1].min(), stacked[:, 1].max())


def _screenshot(plotter):
    plotter.render()
    image = plotter.screenshot(return_img=True)
    return np.ascontiguousarray(image[:, :, :3])


def _deformed(sub, displacement, scale):
    data = sub.fields(displacement)
    points = data["reference_coordinates"] + scale * data["displacement"]
    return points, data


def _subdivision(model, subdivide, displacements, size, scale):
    """The :class:`Subdivision` to draw with: ``subdivide``, or chosen from the shapes."""
    if subdivide is None:
        probe = Subdivision(model, 4)
        points = [_deformed(probe, u, scale)[0] for u in displacements]
        view = _view(_bounds(probe, points), size)
        subdivide = choose_subdivision(model, displacements, view.pixels_per_metre, scale)
    return Subdivision(model, subdivide)

