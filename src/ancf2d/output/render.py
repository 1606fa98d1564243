"""Off-screen pictures of solved states with pyvista: PNG, filmstrip PNG, GIF/MP4 animation.

Every picture shows the deformed body (subdivided cells, see :class:`~.vtk.Subdivision`) in
the x-y plane, coloured by a field with a scalar bar and its unit, the element outlines in the
deformed state, the undeformed outline in grey, and a title.

* :func:`render_png`: one state.
* :func:`render_filmstrip`: several instants of a trajectory superimposed in one picture
  (like the paper's Figs. 5 and 7), one colour scale for all, each labelled with its time.
* :func:`render_animation`: one frame per output sample of a trajectory, fixed view and colour
  scale, the time written on each frame; ``.gif`` (Pillow) or ``.mp4`` (needs imageio-ffmpeg).

Rendering needs no X server: without ``DISPLAY`` (or ``WAYLAND_DISPLAY``) the VTK window is
asked to be an EGL one (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, unless already set),
which VTK's PyPI wheels (>= 9.4) drive through Mesa's software renderer (Debian packages
``libegl1 libegl-mesa0 libgl1-mesa-dri``). pyvista and imageio are imported on first use.

Files are written atomically (a temporary file in the same folder, then a rename).
"""

import importlib.util
import os
from pathlib import Path

import numpy as np

from ..errors import InputError
from .vtk import Subdivision

#: Default picture size, pixels (width, height).
DEFAULT_SIZE = (1200, 600)

#: Default animation size, pixels.
DEFAULT_ANIMATION_SIZE = (800, 400)

#: Fields a picture can be coloured by: name -> (label, unit, array, component or None).
COLOR_FIELDS = {
    "von_mises": ("von Mises stress (Cauchy)", "Pa", "von_mises", None),
    "displacement": ("displacement |u|", "m", "displacement", "norm"),
    "Sxx": ("2nd Piola-Kirchhoff Sxx", "Pa", "second_piola_kirchhoff", 0),
    "Syy": ("2nd Piola-Kirchhoff Syy", "Pa", "second_piola_kirchhoff", 1),
    "Sxy": ("2nd Piola-Kirchhoff Sxy", "Pa", "second_piola_kirchhoff", 2),
    "Exx": ("Green-Lagrange strain Exx", "1", "green_lagrange_strain", 0),
    "Eyy": ("Green-Lagrange strain Eyy", "1", "green_lagrange_strain", 1),
    "Exy": ("Green-Lagrange strain Exy", "1", "green_lagrange_strain", 2),
}

PICTURE_SUFFIXES = (".png",)
ANIMATION_SUFFIXES = (".gif", ".mp4")

_CMAP = "turbo"
_TOP, _BOTTOM, _SIDE = 0.12, 0.20, 0.04  # margins (fractions of the window) for title and bar


def mp4_available():
    """Whether an mp4 writer (imageio-ffmpeg) is installed."""
    return importlib.util.find_spec("imageio_ffmpeg") is not None


def check_picture_path(path, suffixes=PICTURE_SUFFIXES, key="--png"):
    """Raise :class:`InputError` unless ``path`` has a known suffix and can be written."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in suffixes:
        raise InputError(f"{key} {path}: unknown file type {suffix or '(none)'!r} "
                         f"(use {' or '.join(suffixes)})")
    if suffix == ".mp4" and not mp4_available():
        raise InputError(f"{key} {path}: writing .mp4 needs imageio-ffmpeg "
                         "(pip install imageio-ffmpeg), or use .gif")
    from ..io.atomic import check_file_target

    check_file_target(path, key)


def parse_size(text):
    """``"WxH"`` -> (W, H) in pixels, 16 ... 8192 each."""
    try:
        width, height = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise InputError(f"size {text!r}: expected WIDTHxHEIGHT in pixels, e.g. 1200x600") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise InputError(f"size {text!r}: width and height must lie in 16 ... 8192 pixels")
    return width, height


def _pyvista():
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista

    pyvista.OFF_SCREEN = True
    return pyvista


def _scalar(data, field):
    if field not in COLOR_FIELDS:
        raise InputError(f"field {field!r}: unknown (choose one of {', '.join(COLOR_FIELDS)})")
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


def _limits(values):
    lo, hi = float(np.min(values)), float(np.max(values))
    if lo >= 0.0:
        lo = 0.0
    if hi <= lo:
        hi = lo + (abs(lo) or 1.0)
    return lo, hi


def _fit_camera(plotter, bounds, size):
    """Parallel x-y view of ``bounds`` (xmin, xmax, ymin, ymax), leaving room for text."""
    width, height = size
    aspect = width / height
    xmin, xmax, ymin, ymax = bounds
    extent = max(xmax - xmin, ymax - ymin, 1e-12)
    dx, dy = max(xmax - xmin, 1e-3 * extent), max(ymax - ymin, 1e-3 * extent)
    band_y = 1.0 - _TOP - _BOTTOM
    band_x = 1.0 - 2 * _SIDE
    scale = 1.04 * max(dy / (2 * band_y), dx / (2 * band_x * aspect))
    centre_x = 0.5 * (xmin + xmax)
    # the band's centre sits (_BOTTOM - _TOP)/2 of the window above the window's centre
    centre_y = 0.5 * (ymin + ymax) - (_BOTTOM - _TOP) * scale
    plotter.enable_parallel_projection()
    camera = plotter.camera
    camera.focal_point = (centre_x, centre_y, 0.0)
    camera.position = (centre_x, centre_y, 10.0 * extent)
    camera.up = (0.0, 1.0, 0.0)
    camera.parallel_scale = scale
    plotter.renderer.ResetCameraClippingRange()


def _plotter(pv, size):
    plotter = pv.Plotter(off_screen=True, window_size=list(size))
    plotter.set_background("white")
    return plotter


def _add_state(plotter, pv, sub, points, values, field, clim, edges=True):
    grid = _grid(pv, sub, points)
    grid.point_data[field] = values
    actor = plotter.add_mesh(grid, scalars=field, cmap=_CMAP, clim=clim, show_scalar_bar=False,
                             lighting=False)
    if edges:
        plotter.add_mesh(_edges(grid), color="black", line_width=1.0, lighting=False)
    return grid, actor


def _add_decorations(plotter, pv, sub, field, clim, title, mapper):
    plotter.add_mesh(_outline(pv, sub), color="grey", line_width=2.0, lighting=False,
                     opacity=0.8)
    # the bar's own title collides with its labels in a horizontal bar: the label goes above
    plotter.add_scalar_bar(title=" ", mapper=mapper, vertical=False, position_x=0.22,
                           position_y=0.01, width=0.56, height=0.11, color="black", fmt="%.3g",
                           n_labels=5, label_font_size=14, title_font_size=1,
                           unconstrained_font_size=True)
    caption = plotter.add_text(_bar_title(field), position=(0.5, 0.11), viewport=True,
                               font_size=11, color="black")
    caption.prop.justification_horizontal = "center"
    if title:
        plotter.add_text(title, position="upper_edge", font_size=14, color="black")


def _bounds(sub, point_sets):
    stacked = np.vstack([sub.reference, *[p[:, :2] for p in point_sets]])
    return (stacked[:, 0].min(), stacked[:, 0].max(), stacked[:, 1].min(), stacked[:, 1].max())


def _screenshot(plotter):
    plotter.render()
    image = plotter.screenshot(return_img=True)
    return np.ascontiguousarray(image[:, :, :3])


def _write_atomic(path, write):
    """Call ``write(temporary_path)`` and rename the result onto ``path`` (see io.atomic)."""
    from ..io.atomic import write_with

    path = Path(path)
    return write_with(path, write, suffix=path.suffix)


def _write_png(path, image):
    import imageio.v3 as iio

    _write_atomic(path, lambda temporary: iio.imwrite(temporary, image, extension=".png"))


def render_png(path, model, displacement, field="von_mises", size=DEFAULT_SIZE, title=None,
               subdivide=4, scale=1.0):
    """A picture of one deformed state, coloured by ``field``; returns the image (H, W, 3).

    Parameters
    ----------
    path : path or None
        ``.png`` file to write (atomically); ``None`` only returns the image.
    model : ancf2d.model.Model
    displacement : ndarray
        Coordinate displacement u.
    field : str
        One of :data:`COLOR_FIELDS` (default von Mises of the Cauchy stress, Pa).
    size : (int, int)
        Width and height in pixels.
    title : str, optional
    subdivide : int
        Sub-cells per element edge.
    scale : float
        Displacement magnification for the picture (1 = true scale).
    """
    pv = _pyvista()
    sub = Subdivision(model, subdivide)
    points, data = _deformed(sub, displacement, scale)
    values = _scalar(data, field)
    clim = _limits(values)
    plotter = _plotter(pv, size)
    try:
        _, actor = _add_state(plotter, pv, sub, points, values, field, clim)
        _add_decorations(plotter, pv, sub, field, clim, title, actor.mapper)
        _fit_camera(plotter, _bounds(sub, [points]), size)
        image = _screenshot(plotter)
    finally:
        plotter.close()
    if path is not None:
        _write_png(path, image)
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


def render_filmstrip(path, model, trajectory, field="von_mises", size=DEFAULT_SIZE, title=None,
                     subdivide=4, instants=6, scale=1.0):
    """Several instants of a trajectory superimposed in one picture; returns the image.

    ``instants`` samples spread evenly from the first to the last (see
    :func:`filmstrip_indices`), one colour scale over all of them, each labelled with its time
    at its centroid. Other parameters as :func:`render_png`.
    """
    pv = _pyvista()
    sub = Subdivision(model, subdivide)
    indices = filmstrip_indices(len(trajectory.displacement), instants)
    label = _time_format(trajectory.t)
    states = [_deformed(sub, trajectory.displacement[i], scale) for i in indices]
    values = [_scalar(data, field) for _, data in states]
    clim = _limits(np.concatenate(values)) if values else (0.0, 1.0)
    plotter = _plotter(pv, size)
    try:
        actor = None
        for (points, _), scalar in zip(states, values, strict=True):
            _, actor = _add_state(plotter, pv, sub, points, scalar, field, clim)
        centres = np.array([points.mean(axis=0) for points, _ in states])
        _add_decorations(plotter, pv, sub, field, clim, title,
                         actor.mapper if actor is not None else None)
        if len(indices):
            plotter.add_point_labels(centres + (0.0, 0.0, 1e-3), [label(trajectory.t[i])
                                                                 for i in indices],
                                     font_size=14, text_color="black", shape_color="white",
                                     shape_opacity=0.7, show_points=False, always_visible=True)
        _fit_camera(plotter, _bounds(sub, [p for p, _ in states]), size)
        image = _screenshot(plotter)
    finally:
        plotter.close()
    if path is not None:
        _write_png(path, image)
    return image


def render_animation(path, model, trajectory, field="von_mises", size=DEFAULT_ANIMATION_SIZE,
                     title=None, subdivide=4, scale=1.0, fps=None):
    """An animation with one frame per output sample of a trajectory; returns the frame count.

    ``.gif`` through Pillow, ``.mp4`` through imageio-ffmpeg. The view and the colour scale are
    fixed over the run (fitted to all frames); each frame shows its time and number, so no two
    frames are equal (a GIF writer would merge equal ones). ``fps`` defaults to real time,
    1 / output interval, within 1 ... 50 frames per second. Other parameters as
    :func:`render_png`.
    """
    import imageio.v2 as imageio

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise InputError(f"{path}: unknown animation type {suffix!r} (use .gif or .mp4)")
    pv = _pyvista()
    sub = Subdivision(model, subdivide)
    times = list(trajectory.t)
    count = len(trajectory.displacement)
    if count == 0:
        raise InputError(f"{path}: the trajectory has no samples")
    label = _time_format(times)
    if fps is None:
        steps = np.diff(np.asarray(times, float))
        interval = float(np.median(steps)) if len(steps) else 0.1
        fps = 1.0 / interval if interval > 0 else 10.0
    fps = float(min(50.0, max(1.0, fps)))
    # one pass for the bounds and the colour scale, then the frames
    bounds = np.array([np.inf, -np.inf, np.inf, -np.inf])
    lo, hi = np.inf, -np.inf
    for u in trajectory.displacement:
        points, data = _deformed(sub, u, scale)
        box = _bounds(sub, [points])
        bounds = np.array([min(bounds[0], box[0]), max(bounds[1], box[1]),
                           min(bounds[2], box[2]), max(bounds[3], box[3])])
        values = _scalar(data, field)
        lo, hi = min(lo, float(values.min())), max(hi, float(values.max()))
    clim = _limits(np.array([lo, hi]))

    def write(temporary):
        if suffix == ".gif":
            writer = imageio.get_writer(temporary, format="GIF", mode="I",
                                        duration=1000.0 / fps, loop=0)
        else:
            writer = imageio.get_writer(temporary, format="FFMPEG", mode="I", fps=fps,
                                        macro_block_size=2)
        plotter = _plotter(pv, size)
        try:
            points, data = _deformed(sub, trajectory.displacement[0], scale)
            grid, actor = _add_state(plotter, pv, sub, points, _scalar(data, field), field,
                                     clim, edges=False)
            edges = _edges(grid)
            plotter.add_mesh(edges, color="black", line_width=1.0, lighting=False)
            _add_decorations(plotter, pv, sub, field, clim, title, actor.mapper)
            clock = plotter.add_text(" ", position=(0.01, 0.02), viewport=True, font_size=12,
                                     color="black")
            counter = plotter.add_text(" ", position=(0.99, 0.02), viewport=True, font_size=9,
                                       color="black")
            counter.prop.justification_horizontal = "right"
            _fit_camera(plotter, tuple(bounds), size)
            for index, u in enumerate(trajectory.displacement):
                points, data = _deformed(sub, u, scale)
                grid.points = points
                grid.point_data[field] = _scalar(data, field)
                edges.copy_from(_edges(grid))
                clock.SetInput(label(times[index]))
                counter.SetInput(f"frame {index + 1}/{count}")
                writer.append_data(_screenshot(plotter))
        finally:
            plotter.close()
            writer.close()

    _write_atomic(path, write)
    return count
