"""What users see: captions, colour maps, subdivision, labels, animation timing, ParaView arrays,
the progress bar and the command line's help pointers (issue 14).

Pictures are small (a few hundred pixels) and trajectories short, to keep the suite cheap.
"""

import json
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pytest
from _scenes import BEAM_SCENE

from ancf2d.cli import main
from ancf2d.output import Subdivision, write_vtk
from ancf2d.output.render import (
    DIVERGING_CMAP,
    SEQUENTIAL_CMAP,
    animation_timing,
    caption_from_results,
    colour_map,
    place_labels,
)
from ancf2d.output.vtk import choose_subdivision
from ancf2d.problem import build_model, problem_from_scene
from ancf2d.progress import ProgressBar
from ancf2d.run import solve_scene
from ancf2d.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "studies" / "scenes" / "small_cantilever.toml"
ELASTICA = ROOT / "studies" / "scenes" / "elastica.toml"
PENDULUM = ROOT / "studies" / "scenes" / "pendulum.toml"


def _run(capfd, *argv):
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:
        status = exc.code
    out, err = capfd.readouterr()
    return status, out, err


def _png_text(path):
    from PIL import Image

    with Image.open(path) as image:
        return dict(image.text)


# ------------------------------------------------------------------------------------------
# captions and colour maps
# ------------------------------------------------------------------------------------------
def test_caption_states_what_ran_after_set(tmp_path, capfd):
    png, results = tmp_path / "c.png", tmp_path / "r.json"
    status, _, err = _run(capfd, "run", SMALL, "--set", "mesh.element='2332'", "--png", png,
                          "--size", "300x160", "-o", results, "--scale", 20)
    assert status == 0, err
    text = _png_text(png)
    data = json.loads(results.read_text())
    # the scene title still says 2432: the caption says what actually ran
    assert text["Title"] == "Small cantilever, 2432, n = 8"
    assert data["element"] == "2332"
    assert text["Description"] == (f"element 2332, {data['mesh']['cells']} cells, "
                                   f"{data['dofs']} DOF; static, load factor 1; "
                                   "displacements x 20")


def test_caption_of_a_dynamic_run():
    results = {"element": "2432", "dofs": 36, "mesh": {"cells": 2}, "analysis": "dynamic",
               "integrator": "rk45", "probes": {"A": {"t": [0.0, 0.5, 1.0]}}, "stats": {}}
    assert caption_from_results(results) == ("element 2432, 2 cells, 36 DOF; dynamic (rk45), "
                                              "t = 0 ... 1 s")


def test_caption_of_buckling_and_of_a_path():
    base = {"element": "1222", "dofs": 20, "mesh": {"cells": 4}, "stats": {}}
    buckling = dict(base, analysis="buckling", buckling={"load_factors": [2.4674, 22.2]})
    assert caption_from_results(buckling).endswith(
        "linear buckling, mode 1, critical load factor 2.4674 (shape scaled to 1/10 of the body)")
    static = dict(base, analysis="static", path={"load_factor": [0.5, 0.75]})
    assert caption_from_results(static).endswith("static, load factor 0.75")


def _bar_colours(image):
    """Colours at the left end, the middle and the right end of the horizontal colour bar."""
    height, width = image.shape[:2]
    row = int(height * (1.0 - 0.03))
    # the bar spans about 0.22 ... 0.77 of the width (VTK keeps room for its end labels)
    return [image[row, int(width * x), :3].astype(int) for x in (0.23, 0.495, 0.76)]


@pytest.mark.parametrize("field", ["Exx", "Sxy", "von_mises"])
def test_signed_fields_use_a_diverging_map_centred_on_zero(tmp_path, capfd, field):
    import imageio.v3 as iio

    png = tmp_path / "f.png"
    status, _, err = _run(capfd, "run", SMALL, "--png", png, "--size", "400x200", "--field",
                          field)
    assert status == 0, err
    signed = field != "von_mises"
    assert colour_map(field) == (DIVERGING_CMAP if signed else SEQUENTIAL_CMAP)
    assert _png_text(png)["Comment"].endswith(colour_map(field))
    left, middle, right = _bar_colours(iio.imread(png))
    if signed:  # coolwarm: blue ... light grey (zero, the bar's middle) ... red
        assert left[2] > left[0] + 60 and right[0] > right[2] + 60
        assert middle.min() > 190 and np.ptp(middle) < 25
    else:  # turbo: dark at zero
        assert left.max() < 120


def test_colour_bar_title_has_no_bars_vtk_drops(tmp_path):
    from ancf2d.output.render import COLOR_FIELDS, _bar_title

    # VTK's text renderer drops '|' (and shifts what follows onto a lower baseline)
    assert all("|" not in _bar_title(name) for name in COLOR_FIELDS)
    assert _bar_title("displacement") == "displacement magnitude, m"


def test_supports_loads_and_length_scale_are_drawn():
    from ancf2d.output.render import Markers, markers_from_scene, render_png

    scene = load_scene(SMALL)
    _, model, u = solve_scene(scene)
    markers = markers_from_scene(scene, model)
    assert [fix for _, fix in markers.supports] == ["clamp"]
    np.testing.assert_allclose(markers.supports[0][0], [[0, 0], [0, 0.05]])  # the left edge
    assert [label for *_, label in markers.forces] == ["0.0125 N", "0.0125 N"]
    # von Mises: the reds of turbo are at the clamp, the arrows at the tip (the right side)
    options = dict(size=(400, 200), field="von_mises", subdivide=2, scale=20.0)
    bare = render_png(None, model, u, **options).astype(int)
    drawn = render_png(None, model, u, markers=markers, **options).astype(int)

    def red(image):  # the arrows' colour, right of the clamp, above the colour bar
        return (np.abs(image[:150, 240:] - (192, 0, 0)).max(axis=-1) < 30).sum()

    def dark(image):
        return (image.max(axis=-1) < 50).sum()

    assert red(bare) == 0 and red(drawn) > 50
    # the hatched clamp (alone: the same framing as the bare picture)
    clamp = render_png(None, model, u, markers=Markers(supports=markers.supports),
                       **options).astype(int)
    assert dark(clamp) > dark(bare) + 20
    # the length scale: a horizontal black bar in the lower left corner, in both
    corner = bare[110:160, :120]
    assert (corner.max(axis=-1) < 60).sum(axis=1).max() > 40
    assert Markers().forces == []


# ------------------------------------------------------------------------------------------
# subdivision
# ------------------------------------------------------------------------------------------
def test_subdivision_follows_the_curvature():
    scene = load_scene(ELASTICA)
    _, model, u = solve_scene(scene)
    # the 2-element elastica at p = 10 kinks at the former default 4
    k = choose_subdivision(model, [u], pixels_per_metre=1000.0)
    assert k >= 12
    turn, _ = Subdivision(model, 4).turning(u)
    assert turn.max() / k <= 0.07 + 1e-12  # at most 4 degrees per sub-cell
    # undeformed: nothing to follow; few pixels per cell: few sub-cells
    assert choose_subdivision(model, [np.zeros_like(u)], pixels_per_metre=100.0) == 1
    assert choose_subdivision(model, [np.zeros_like(u)]) == 4  # files: at least the default


def test_subdivision_of_a_bent_beam(tmp_path):
    scene = tmp_path / "beam.toml"
    scene.write_text(BEAM_SCENE)
    _, model, u = solve_scene(load_scene(scene))
    turn, size = Subdivision(model, 4).turning(u)
    assert turn.shape == size.shape == (4,) and np.all(size >= 0.125) and turn.max() > 0.1
    k = choose_subdivision(model, [u])
    assert k == max(4, int(np.ceil(turn.max() / 0.07)))


# ------------------------------------------------------------------------------------------
# filmstrip labels and animation timing
# ------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pendulum():
    scene = load_scene(PENDULUM, ["analysis.t_end=1.0", "analysis.output_dt=0.05"])
    results, model, trajectory = solve_scene(scene)
    return results, model, trajectory


def test_filmstrip_labels_do_not_overlap_and_sit_on_their_shape(tmp_path, pendulum):
    from ancf2d.output.render import render_filmstrip

    _, model, trajectory = pendulum
    layout = {}
    render_filmstrip(tmp_path / "f.png", model, trajectory, size=(600, 300), subdivide=2,
                     layout=layout)
    boxes, shapes = layout["boxes"], layout["shapes"]
    assert len(boxes) == len(shapes) == 6
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1], (a, b)
        centre = np.array([(a[0] + a[2]) / 2, (a[1] + a[3]) / 2])
        distances = [np.min(np.linalg.norm(s - centre, axis=1)) for s in shapes]
        assert distances[i] < 1e-6 and np.argmin(distances) == i
        assert 0 <= a[0] and a[2] <= 600 and 0 <= a[1] and a[3] <= 300


def test_last_frame_states_the_pace(tmp_path, pendulum):
    from ancf2d.output.render import render_animation

    _, model, trajectory = pendulum  # output_dt = 0.05: every sample at 20 frames/s
    layout = {}
    count = render_animation(tmp_path / "a.gif", model, trajectory, size=(120, 64),
                             subdivide=1, layout=layout)
    assert count == len(trajectory.t) and layout["pace"] == "real time, 20 fps"
    render_animation(tmp_path / "a.gif", model, trajectory, size=(120, 64), subdivide=1,
                     fps=10, layout=layout)
    assert layout["pace"] == "0.5 x real time, 10 fps"


def test_place_labels_avoid_each_other():
    # two shapes on top of each other: the boxes still do not overlap
    line = np.column_stack([np.linspace(0, 200, 50), np.full(50, 50.0)])
    boxes = place_labels([line, line + (0, 2)], [(60, 20), (60, 20)], (0, 0, 300, 100))
    a, b = boxes
    assert a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


@pytest.mark.parametrize("dt, stride, fps", [(0.01, 2, 50.0), (0.05, 1, 20.0),
                                              (0.003, 10, 100 / 3), (0.02, 1, 50.0)])
def test_animation_timing_is_real_time(dt, stride, fps):
    times = np.arange(0, 101) * dt
    indices, rate, speed = animation_timing(times)
    assert indices[:3] == [0, stride, 2 * stride] and indices[-1] == 100
    assert rate == pytest.approx(fps) and speed == 1.0
    assert (1000 / rate) % 10 == pytest.approx(0.0, abs=1e-6) or \
        (1000 / rate) % 10 == pytest.approx(10.0, abs=1e-6)  # whole 10 ms for GIF


def test_gif_plays_in_real_time(tmp_path, capfd):
    from PIL import Image

    gif = tmp_path / "m.gif"
    # output_dt = 0.01 (the scene's): 31 samples, every 2nd at 50 frames/s, plus the last
    status, out, err = _run(capfd, "run", PENDULUM, "--set", "analysis.t_end=0.3", "--gif",
                            gif, "--size", "320x160", "--subdivide", 1)
    assert status == 0, err
    assert "(16 frames)" in out
    corner = []  # where the last frame says "real time, 50 fps"
    with Image.open(gif) as image:
        assert image.n_frames == 16
        durations = []
        for frame in range(image.n_frames):
            image.seek(frame)
            durations.append(image.info["duration"])
            corner.append(np.asarray(image.convert("RGB"), dtype=int)[100:150, :70])
    assert durations == [20] * 16  # 15 intervals of 0.02 s: 0.3 s of motion
    # the last frame says so (above the clock, lower left): only there the corner changes
    assert not np.array_equal(corner[-1], corner[-2])
    status, out, err = _run(capfd, "run", PENDULUM, "--set", "analysis.t_end=0.1", "--gif",
                            gif, "--size", "160x96", "--subdivide", 1, "--fps", 25)
    assert status == 0, err
    with Image.open(gif) as image:
        assert image.n_frames == 11 and image.info["duration"] == 40


# ------------------------------------------------------------------------------------------
# ParaView files
# ------------------------------------------------------------------------------------------
def test_vtk_tensors_and_cell_data(tmp_path):
    scene = load_scene(SMALL, ["load.0.force=[0, -2.0]", "load.1.force=[0, -2.0]"])
    _, model, u = solve_scene(scene)
    path = write_vtk(tmp_path / "v", model, u, name="s", subdivide=2)
    mesh = meshio.read(path)
    n = len(mesh.points)
    fields = Subdivision(model, 2).fields(u)
    nu = model.material.poisson
    for name in ("green_lagrange_strain", "second_piola_kirchhoff", "cauchy_stress"):
        tensor = mesh.point_data[name]
        assert tensor.shape == (n, 6)  # XX, YY, ZZ, XY, YZ, XZ
        np.testing.assert_allclose(tensor[:, [0, 1, 3]], fields[name], rtol=1e-12, atol=1e-14)
        assert not np.any(tensor[:, 4:])
    strain = mesh.point_data["green_lagrange_strain"]
    # plane stress St. Venant-Kirchhoff: Szz = 0 <=> Ezz = -nu/(1-nu) (Exx + Eyy)
    np.testing.assert_allclose(strain[:, 2], -nu / (1 - nu) * (strain[:, 0] + strain[:, 1]))
    assert np.abs(strain[:, 2]).max() > 1e-4
    assert not np.any(mesh.point_data["second_piola_kirchhoff"][:, 2])
    ids = mesh.cell_data["element_id"][0]
    assert ids.shape == (8 * 4,) and list(np.unique(ids)) == list(range(8))
    assert set(mesh.cell_data["element_code"][0]) == {2432}


def test_vtk_static_path_over_the_load_steps(tmp_path):
    from ancf2d.cli import _equilibrium_path

    problem = problem_from_scene(load_scene(ELASTICA, ["analysis.load_steps=4"]))
    result = problem.solve()
    model, u = result.model, result.displacement
    loads, states = _equilibrium_path(problem)
    assert loads == pytest.approx([0.0, 0.25, 0.5, 0.75, 1.0])
    assert not np.any(states[0])
    np.testing.assert_allclose(states[-1], u, rtol=0, atol=1e-15)
    write_vtk(tmp_path / "v", model, u, name="e", subdivide=2, path=(loads, states))
    import xml.etree.ElementTree as ET

    entries = ET.parse(tmp_path / "v" / "e_path.pvd").getroot().findall(".//DataSet")
    assert [float(e.get("timestep")) for e in entries] == pytest.approx(loads)
    last = meshio.read(tmp_path / "v" / entries[-1].get("file"))
    final = meshio.read(tmp_path / "v" / "e.vtu")
    np.testing.assert_allclose(last.points, final.points)


def test_vtk_dynamic_velocity(tmp_path):
    scene = load_scene(PENDULUM, ["analysis.t_end=0.06", "analysis.output_dt=0.002"])
    _, model, trajectory = solve_scene(scene)
    path = write_vtk(tmp_path / "v", model, trajectory, name="p", subdivide=1)
    frames = sorted(Path(path).parent.glob("p_*.vtu"))
    mesh = meshio.read(frames[25])
    velocity = mesh.point_data["velocity"]
    assert velocity.shape == (len(mesh.points), 3)
    # against the central difference of the points over the samples (2 x 0.002 s)
    before, after = meshio.read(frames[24]).points, meshio.read(frames[26]).points
    difference = (after - before) / 0.004
    scale = np.abs(difference).max()
    assert scale > 0.1  # m/s: it moves
    assert np.abs(velocity - difference).max() < 0.01 * scale


def test_beam_face_velocity_is_the_rate_of_the_face_points(tmp_path):
    scene = tmp_path / "beam.toml"
    scene.write_text(BEAM_SCENE)
    model = build_model(load_scene(scene))
    sub = Subdivision(model, 3)
    rng = np.random.default_rng(1)
    u, v = 0.05 * rng.standard_normal(model.n), rng.standard_normal(model.n)
    eps = 1e-6
    rate = (sub.fields(u + eps * v)["displacement"] - sub.fields(u - eps * v)["displacement"]) \
        / (2 * eps)
    np.testing.assert_allclose(sub.velocity(v, u), rate, atol=1e-6 * np.abs(rate).max())


# ------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------
def test_run_errors_point_to_run_help():
    result = subprocess.run([sys.executable, "-m", "ancf2d.cli", "run", str(SMALL), "--bogus"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2
    assert result.stderr.strip().endswith("(see 'ancf2d run --help')"), result.stderr
    result = subprocess.run([sys.executable, "-m", "ancf2d.cli", "frobnicate"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and "(see 'ancf2d --help')" in result.stderr


@pytest.mark.parametrize("flag, value", [("--scale", "0"), ("--fps", "500"), ("--fps", "x")])
def test_bad_scale_and_fps(capfd, flag, value):
    status, _, err = _run(capfd, "run", SMALL, flag, value)
    assert status == 2 and flag in err and "ancf2d run --help" in err


class _Stream:
    def __init__(self):
        self.text = ""

    def write(self, text):
        self.text += text

    def flush(self):
        pass

    def isatty(self):
        return True


def test_progress_bar_fits_40_columns_and_has_an_eta():
    stream = _Stream()
    bar = ProgressBar(12.5, label="t", stream=stream, columns=40, interval=0.0)
    bar._start -= 10.0  # as if 10 s had passed
    for value in (0.0, 2.5, 6.25, 12.5):
        bar(value)
    bar.close()
    updates = stream.text.rstrip("\n").split("\r")[1:]
    assert len(updates) == 4
    assert all(len(line) <= 39 for line in updates), updates
    assert "ETA 10 s" in updates[2]  # half way after 10 s
    assert "[" in updates[1] and "100.0%" in updates[3]
    wide = ProgressBar(12.5, label="t", stream=_Stream(), columns=200)
    assert len(wide.line(5.0, 1.0, 200)) < 80


def test_progress_counter_of_levels():
    stream = _Stream()
    bar = ProgressBar(None, label="advise 2432 8x1:", stream=stream, columns=40, interval=0.0,
                      unit="levels done")
    bar(3)
    assert stream.text.startswith("\radvise 2432 8x1: 3 levels done")
    assert "%" not in stream.text


def test_run_all_runs_the_advise_study():
    spec = __import__("importlib.util").util.spec_from_file_location(
        "run_all", ROOT / "studies" / "run_all.py")
    module = __import__("importlib.util").util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert "advise" in module.STUDIES
    assert all((ROOT / "studies" / f"{name}.py").exists() for name in module.STUDIES)


def test_cli_vtk_static_writes_the_equilibrium_path(tmp_path, capfd):
    import xml.etree.ElementTree as ET

    status, out, err = _run(capfd, "run", ELASTICA, "--set", "analysis.load_steps=3", "--vtk",
                            tmp_path / "v", "--subdivide", 1)
    assert status == 0, err
    assert "elastica_path.pvd (the undeformed state and 3 converged steps)" in out
    entries = ET.parse(tmp_path / "v" / "elastica_path.pvd").getroot().findall(".//DataSet")
    assert [float(e.get("timestep")) for e in entries] == pytest.approx([0, 1 / 3, 2 / 3, 1])
    assert (tmp_path / "v" / "elastica.vtu").exists()


def test_cli_unset(tmp_path, capfd):
    out_json = tmp_path / "r.json"
    status, _, err = _run(capfd, "run", SMALL, "--unset", "title", "--json", "-o", out_json)
    assert status == 0, err
    assert not json.loads(out_json.read_text()).get("title")
    status, _, err = _run(capfd, "run", SMALL, "--unset", "mesh")
    assert status == 2 and "mesh" in err


def test_progress_notes_and_count_bar_fit_40_columns(monkeypatch):
    from ancf2d.progress import CountBar

    stream = _Stream()
    bar = ProgressBar(1.0, label="load factor", stream=stream, columns=40, interval=10.0)
    bar(0.5, note="7 Newton iterations; cut back twice", force=True)
    assert len(stream.text.lstrip("\r")) <= 39 and "50.0%" in stream.text
    monkeypatch.setenv("COLUMNS", "40")
    stream = _Stream()
    count = CountBar(120, label="sweep elastica cases", stream=stream)
    for done in (1, 60, 120):
        count(done, failed=3)
    assert all(len(line) <= 39 for line in stream.text.split("\r")[1:]), stream.text
