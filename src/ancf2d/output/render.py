"""Off-screen pictures of solved states with pyvista: PNG, filmstrip PNG, GIF/MP4 animation.

The three renderers, their layout (title, caption and colour bar; the filmstrip's labels; the
animation's timing and frame texts) and their files. Every picture shows the deformed body in
the x-y plane, coloured by a field with a colour bar and its unit, the element outlines in the
deformed state, the undeformed outline in grey, a title and below it a caption of what ran
(:func:`caption_from_results`), a length scale in metres, and the supports and loads
(:class:`~.markers.Markers`, :func:`~.markers.markers_from_scene`). What they are drawn with
is in :mod:`ancf2d.output.picture` (colours, view, texts) and :mod:`ancf2d.output.markers`
(supports and loads); the names a caller needs of them are re-exported here.

* :func:`render_png`: one state.
* :func:`render_filmstrip`: several instants of a trajectory superimposed in one picture
  (like the paper's Figs. 5 and 7), one colour scale for all, each labelled with its time in
  a box on its own shape, the boxes apart (:func:`place_labels`).
* :func:`render_animation`: a trajectory in real time (:func:`animation_timing`), fixed view
  and colour scale, the time written on each frame; ``.gif`` (Pillow) or ``.mp4`` (needs
  imageio-ffmpeg).

pyvista and imageio are imported on first use. Files are written atomically, through the one
writer (:func:`ancf2d.io.atomic.write_with`: a temporary file in the same folder, then a
rename; staged inside an open :class:`~ancf2d.io.atomic.Outputs` set).
"""

import importlib.util
from pathlib import Path

import numpy as np

from ..errors import ArgumentError, quote
from .markers import Markers, _add_markers, _fitted_view, markers_from_scene
from .picture import (
    _BOTTOM,
    _TOP,
    COLOR_FIELDS,
    DIVERGING_CMAP,
    SEQUENTIAL_CMAP,
    SIGNED_FIELDS,
    _add_length_scale,
    _add_state,
    _add_text,
    _bar_title,
    _bounds,
    _deformed,
    _edges,
    _fit_camera,
    _font,
    _limits,
    _outline,
    _plotter,
    _pyvista,
    _scalar,
    _screenshot,
    _subdivision,
    _view,
    colour_map,
)

__all__ = [
    "ANIMATION_SUFFIXES",
    "COLOR_FIELDS",
    "DEFAULT_ANIMATION_SIZE",
    "DEFAULT_SIZE",
    "DIVERGING_CMAP",
    "MAX_FPS",
    "Markers",
    "PICTURE_SUFFIXES",
    "SEQUENTIAL_CMAP",
    "SIGNED_FIELDS",
    "animation_timing",
    "caption_from_results",
    "check_picture_path",
    "colour_map",
    "filmstrip_indices",
    "markers_from_scene",
    "mp4_available",
    "parse_size",
    "place_labels",
    "render_animation",
    "render_filmstrip",
    "render_png",
]

#: Default picture size, pixels (width, height).
DEFAULT_SIZE = (1200, 600)

#: Default animation size, pixels.
DEFAULT_ANIMATION_SIZE = (800, 400)

PICTURE_SUFFIXES = (".png",)
ANIMATION_SUFFIXES = (".gif", ".mp4")

#: Fastest animation: GIF players show frames of less than 20 ms at 100 ms.
MAX_FPS = 50.0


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


def _write_png(path, image, text=None):
    """Write ``image`` as a PNG; ``text`` {key: value} goes into its tEXt chunks (e.g. Title,
    Description: readable with ``PIL.Image.open(path).text``)."""
    from PIL import Image, PngImagePlugin

    from ..io.atomic import write_with

    info = PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        if value:
            info.add_text(key, str(value))
    write_with(path, lambda temporary: Image.fromarray(image).save(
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

    from ..io.atomic import write_with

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

    write_with(path, write)
    return count

