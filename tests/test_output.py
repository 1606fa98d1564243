"""Files and pictures: subdivided fields, .vtu/.pvd for ParaView, PNG/GIF rendered off-screen.

The field tests check the strain and stress formulas on exact homogeneous deformations and
rigid rotations, and the 2nd Piola-Kirchhoff stress against the kernel's own law. The file and
picture tests run the command line in-process on small scenes; the rendering ones need no X
server (VTK's EGL window with Mesa's software renderer, see ``.ci/run``).
"""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import meshio
import numpy as np
import pytest
from _scenes import BEAM_SCENE

from ancf2d.cli import _COLOR_FIELDS, main
from ancf2d.errors import ArgumentError
from ancf2d.laws import PlaneStressStVenantKirchhoff
from ancf2d.output import FIELDS, Subdivision, write_vtk
from ancf2d.output.render import COLOR_FIELDS, filmstrip_indices
from ancf2d.problem import build_model
from ancf2d.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "studies" / "scenes" / "small_cantilever.toml"
PENDULUM = ROOT / "studies" / "scenes" / "pendulum.toml"
SHORT = "analysis.t_end=0.05"  # 6 output samples of the pendulum (output_dt = 0.01)
CODES = ("2312", "2412", "2332", "2432")



def _model(code=None, path=SMALL, overrides=()):
    sets = list(overrides) + ([f"mesh.element='{code}'"] if code else [])
    return build_model(load_scene(path, sets))


def _beam_model(tmp_path, n=4):
    path = tmp_path / "beam.toml"
    path.write_text(BEAM_SCENE)
    return build_model(load_scene(path, [f"mesh.line.n={n}"]))


def _homogeneous(model, gradient):
    """Coordinate displacement of r = F X (positions F X, slopes the columns of F)."""
    e0 = model.reference.reshape(-1, 2)
    return (e0 @ (np.asarray(gradient) - np.eye(2)).T).ravel()


def _run(capfd, *argv):
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:
        status = exc.code
    out, err = capfd.readouterr()
    return status, out, err


def _files(folder):
    return sorted(p.relative_to(folder).as_posix() for p in Path(folder).rglob("*"))


# ------------------------------------------------------------------------------------------
# 1. the subdivision and its fields
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("code", CODES)
@pytest.mark.parametrize("k", [1, 3])
def test_point_and_cell_counts(code, k):
    model = _model(code)
    sub = Subdivision(model, k)
    cells = model.mesh.t.shape[1]
    per_cell = (k + 1) * (k + 2) // 2 if code in ("2312", "2332") else (k + 1) ** 2
    assert sub.n_points == cells * per_cell
    assert sub.cells.shape == (cells * k * k, 3 if code in ("2312", "2332") else 4)
    assert sub.cell_type == ("triangle" if code in ("2312", "2332") else "quad")
    # the sub-cells tile the undeformed body: their areas add up to L x H
    xy = sub.reference[sub.cells]
    x, y = xy[..., 0], xy[..., 1]
    area = 0.5 * np.sum(x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y, axis=1)
    assert np.all(area > 0)
    assert area.sum() == pytest.approx(0.5 * 0.05, rel=1e-12)


def test_beam_is_a_strip_of_the_section_height(tmp_path):
    model = _beam_model(tmp_path)
    sub = Subdivision(model, 5)
    assert sub.n_points == 4 * 2 * 6
    assert sub.cells.shape == (4 * 5, 4)
    assert set(np.round(sub.reference[:, 1], 12)) == {-0.025, 0.025}


@pytest.mark.parametrize("code", CODES)
def test_homogeneous_deformation_gives_exact_strain_and_stress(code):
    model = _model(code)
    F = np.array([[1.2, 0.3], [-0.1, 0.9]])
    data = Subdivision(model, 2).fields(_homogeneous(model, F))
    X = data["reference_coordinates"][:, :2]
    np.testing.assert_allclose(data["displacement"][:, :2], X @ (F - np.eye(2)).T, atol=1e-12)
    assert np.all(data["displacement"][:, 2] == 0)
    E = 0.5 * (F.T @ F - np.eye(2))
    np.testing.assert_allclose(data["green_lagrange_strain"],
                               np.tile([E[0, 0], E[1, 1], E[0, 1]], (len(X), 1)), atol=1e-12)
    young, nu = model.material.young, model.material.poisson
    c = young / (1 - nu**2)
    S = np.array([[c * (E[0, 0] + nu * E[1, 1]), c * (1 - nu) * E[0, 1]],
                  [c * (1 - nu) * E[0, 1], c * (E[1, 1] + nu * E[0, 0])]])
    np.testing.assert_allclose(data["second_piola_kirchhoff"],
                               np.tile([S[0, 0], S[1, 1], S[0, 1]], (len(X), 1)), rtol=1e-10)
    sigma = F @ S @ F.T / np.linalg.det(F)
    np.testing.assert_allclose(data["cauchy_stress"],
                               np.tile([sigma[0, 0], sigma[1, 1], sigma[0, 1]], (len(X), 1)),
                               rtol=1e-10)
    sx, sy, sxy = sigma[0, 0], sigma[1, 1], sigma[0, 1]
    np.testing.assert_allclose(data["von_mises"], np.sqrt(sx**2 - sx * sy + sy**2 + 3 * sxy**2),
                               rtol=1e-10)


def test_second_piola_kirchhoff_matches_the_kernel_law():
    """∂W/∂g_i = Σ_j S_ij g_j for the law the kernel integrates, at a curved state."""
    model = _model("2432")
    rng = np.random.default_rng(7)
    u = 1e-3 * rng.standard_normal(model.n) + _homogeneous(model, [[1.1, 0.2], [0.1, 0.95]])
    sub = Subdivision(model, 2)
    data = sub.fields(u)
    # h at the same points, from the basis the subdivision uses
    ux, uy = sub._interpolate(u)
    h = np.stack([np.stack([ux.grad[0], uy.grad[0]], -1), np.stack([ux.grad[1], uy.grad[1]], -1)],
                 -2).reshape(-1, 2, 2)
    law = PlaneStressStVenantKirchhoff(model.material.young, model.material.poisson)
    sxx, syy, sxy = data["second_piola_kirchhoff"].T
    S = np.stack([np.stack([sxx, sxy], -1), np.stack([sxy, syy], -1)], -2)
    np.testing.assert_allclose(S @ (np.eye(2) + h), law.first(h), rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("code", [*CODES, "1222"])
def test_rigid_rotation_has_no_strain(code, tmp_path):
    model = _beam_model(tmp_path) if code == "1222" else _model(code)
    angle = 1.0
    R = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    data = Subdivision(model, 3).fields(_homogeneous(model, R))
    X = data["reference_coordinates"][:, :2]
    np.testing.assert_allclose(data["displacement"][:, :2], X @ (R - np.eye(2)).T, atol=1e-12)
    for name in ("green_lagrange_strain", "second_piola_kirchhoff", "cauchy_stress"):
        assert np.abs(data[name]).max() < 1e-6 * (1 if name == "green_lagrange_strain" else 1e6)


def test_beam_fibre_strain_from_bending(tmp_path):
    """A beam bent to a circular arc of curvature κ: fibre stretch 1 - y κ."""
    model = _beam_model(tmp_path, n=16)
    kappa = 2.0  # 1/m, arc r(x) = (sin κx, 1 - cos κx)/κ, r' = (cos κx, sin κx)
    e = model.reference.reshape(-1, 2).copy()
    x = model.mesh.p[0]
    dofs = model.basis.nodal_dofs
    e[dofs[0]] = np.column_stack([np.sin(kappa * x), 1 - np.cos(kappa * x)]) / kappa
    e[dofs[1]] = np.column_stack([np.cos(kappa * x), np.sin(kappa * x)])
    data = Subdivision(model, 8).fields((e - model.reference.reshape(-1, 2)).ravel())
    y = data["reference_coordinates"][:, 1]
    stretch = 1 - y * kappa
    # the Hermite interpolation of the arc (1/16 rad per element) is good to ~1e-4 in κ
    np.testing.assert_allclose(data["green_lagrange_strain"][:, 0], 0.5 * (stretch**2 - 1),
                               rtol=1e-3)
    np.testing.assert_allclose(data["von_mises"], 2.0e6 * np.abs(stretch - 1), rtol=1e-3)
    np.testing.assert_allclose(data["second_piola_kirchhoff"][:, 0],
                               2.0e6 * (stretch - 1) / stretch, rtol=1e-3)


def test_subdivide_must_be_positive():
    with pytest.raises(ArgumentError, match="subdivide"):
        Subdivision(_model("2432"), 0)


# ------------------------------------------------------------------------------------------
# 2. .vtu / .pvd files
# ------------------------------------------------------------------------------------------
def test_write_vtk_static_and_series(tmp_path):
    model = _model("2332")
    u = _homogeneous(model, [[1.01, 0.0], [0.0, 1.0]])
    path = write_vtk(tmp_path / "out", model, u, name="s", subdivide=2)
    assert path == tmp_path / "out" / "s.vtu"
    mesh = meshio.read(path)
    assert set(FIELDS) <= set(mesh.point_data)
    assert len(mesh.points) == model.mesh.t.shape[1] * 6
    np.testing.assert_allclose(mesh.points, mesh.point_data["reference_coordinates"]
                               + mesh.point_data["displacement"])
    trajectory = SimpleNamespace(t=[0.0, 0.5, 1.0], displacement=[0 * u, u / 2, u])
    path = write_vtk(tmp_path / "out", model, trajectory, name="d", subdivide=1)
    frames = [d.get("file") for d in ET.parse(path).getroot().iter("DataSet")]
    times = [float(d.get("timestep")) for d in ET.parse(path).getroot().iter("DataSet")]
    assert frames == ["d_0000.vtu", "d_0001.vtu", "d_0002.vtu"] and times == [0.0, 0.5, 1.0]
    assert _files(tmp_path) == ["out", "out/d.pvd", *[f"out/{f}" for f in frames], "out/s.vtu"]
    last = meshio.read(tmp_path / "out" / frames[-1])
    assert last.point_data["displacement"][:, 0].max() == pytest.approx(0.01 * 0.5)


def test_write_vtk_leaves_nothing_after_a_failure(tmp_path, monkeypatch):
    model = _model("2412")
    calls = []

    def failing_write(path, *args, **kwargs):
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk full")
        Path(path).write_text("x")

    monkeypatch.setattr(meshio, "write", failing_write)
    trajectory = SimpleNamespace(t=[0.0, 1.0], displacement=[np.zeros(model.n)] * 2)
    with pytest.raises(OSError, match="disk full"):
        write_vtk(tmp_path / "out", model, trajectory)
    assert _files(tmp_path) == []


def test_cli_vtk_static(tmp_path, capfd):
    status, out, err = _run(capfd, "run", SMALL, "--vtk", tmp_path / "vtk", "--subdivide", 3)
    assert status == 0, err
    path = tmp_path / "vtk" / "small_cantilever.vtu"
    assert f"vtk: {path}" in out
    mesh = meshio.read(path)
    assert len(mesh.points) == 8 * 16 and mesh.cells[0].data.shape == (8 * 9, 4)
    uy = mesh.point_data["displacement"][:, 1]
    assert uy.min() == pytest.approx(-0.00499, abs=1e-4)  # the tip deflection (Table 1)
    assert mesh.point_data["von_mises"].max() == pytest.approx(2800, rel=0.1)  # 6 P L / (b h²)


def test_cli_vtk_dynamic_lists_every_sample(tmp_path, capfd):
    status, out, err = _run(capfd, "run", PENDULUM, "--set", SHORT, "--vtk", tmp_path,
                            "--json", "--subdivide", 2)
    assert status == 0, err
    results = json.loads(out)
    pvd = ET.parse(tmp_path / "pendulum.pvd").getroot()
    entries = [(float(d.get("timestep")), d.get("file")) for d in pvd.iter("DataSet")]
    assert [t for t, _ in entries] == pytest.approx(results["energy"]["t"])
    assert len(entries) == 6
    for _, name in entries:
        assert len(meshio.read(tmp_path / name).points) == 2 * 9
    # the pinned point (0, h/2) stays put in the last frame
    last = meshio.read(tmp_path / entries[-1][1])
    at_pin = np.all(np.isclose(last.point_data["reference_coordinates"][:, :2], [0.0, 0.05]),
                    axis=1)
    assert at_pin.any()
    assert np.abs(last.point_data["displacement"][at_pin]).max() < 1e-9


# ------------------------------------------------------------------------------------------
# 3. bad output arguments: exit 2 before solving, one line, nothing written
# ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, message", [
    (["--png", "{tmp}/a.jpg"], "--png {tmp}/a.jpg: unknown file type '.jpg'"),
    (["--png", "{tmp}/file.txt/a.png"], "--png {tmp}/file.txt/a.png: "),
    (["--gif", "{tmp}/a.gif"], "--gif needs a dynamic analysis"),
    (["--vtk", "{tmp}/file.txt"], "--vtk {tmp}/file.txt: exists and is not a folder"),
    (["--png", "{tmp}/a.png", "--size", "12x10000"], "size '12x10000'"),
    (["--png", "{tmp}/a.png", "--size", "wide"], "size 'wide'"),
    (["--subdivide", "0", "--vtk", "{tmp}/v"], "--subdivide"),
])
def test_bad_output_arguments(tmp_path, capfd, args, message):
    (tmp_path / "file.txt").write_text("not a folder")
    args = [a.format(tmp=tmp_path) for a in args]
    status, out, err = _run(capfd, "run", SMALL, *args)
    assert status == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    assert message.format(tmp=tmp_path) in err
    assert out == ""
    assert _files(tmp_path) == ["file.txt"]


def test_gif_to_unknown_type(tmp_path, capfd):
    status, _, err = _run(capfd, "run", PENDULUM, "--set", SHORT, "--gif", tmp_path / "a.avi")
    assert status == 2 and "unknown file type '.avi'" in err
    assert _files(tmp_path) == []


def test_mp4_without_a_writer_is_bad_input(tmp_path, capfd, monkeypatch):
    from ancf2d.output import render

    monkeypatch.setattr(render, "mp4_available", lambda: False)
    status, _, err = _run(capfd, "run", PENDULUM, "--set", SHORT, "--gif", tmp_path / "a.mp4")
    assert status == 2 and "writing .mp4 needs imageio-ffmpeg" in err
    assert _files(tmp_path) == []


def test_colour_fields_agree():
    assert tuple(COLOR_FIELDS) == _COLOR_FIELDS


def test_filmstrip_indices():
    assert filmstrip_indices(101, 6) == [0, 20, 40, 60, 80, 100]
    assert filmstrip_indices(3, 6) == [0, 1, 2]
    assert filmstrip_indices(5, 1) == [4]


def test_no_output_flags_import_no_renderer():
    """``ancf2d run`` of a built-in mesh without picture flags imports nothing it does not use:
    no renderer, mesh reader, plotting, advice or sweep modules."""
    unused = ("pyvista", "imageio", "meshio", "matplotlib", "gmsh", "ancf2d.advise",
              "ancf2d.sweeps", "dask")
    code = ("import sys; from ancf2d.cli import main; "
            f"status = main(['run', {str(SMALL)!r}, '--json']); "
            f"print(status, *[m in sys.modules for m in {unused!r}], file=sys.stderr)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert result.stderr.split() == ["0"] + ["False"] * len(unused), result.stderr


# ------------------------------------------------------------------------------------------
# 4. pictures, off-screen
# ------------------------------------------------------------------------------------------
def _read_image(path):
    import imageio.v3 as iio

    return iio.imread(path)


def _check_picture(image, width, height):
    assert image.shape[:2] == (height, width)
    rgb = image[..., :3].astype(float)
    assert rgb.std() > 20.0  # not blank
    coloured = np.ptp(rgb, axis=-1) > 60  # saturated pixels: the coloured body
    assert coloured.mean() > 0.01


def test_png_static(tmp_path, capfd):
    path = tmp_path / "cantilever.png"
    status, out, err = _run(capfd, "run", SMALL, "--png", path, "--size", "320x200")
    assert status == 0 and err == "", err
    assert f"png: {path}" in out
    _check_picture(_read_image(path), 320, 200)
    assert _files(tmp_path) == ["cantilever.png"]


def test_png_beam_coloured_by_displacement(tmp_path, capfd):
    scene = tmp_path / "beam.toml"
    scene.write_text(BEAM_SCENE)
    path = tmp_path / "beam.png"
    status, _, err = _run(capfd, "run", scene, "--png", path, "--size", "300x240",
                          "--field", "displacement", "--subdivide", 2)
    assert status == 0 and err == "", err
    _check_picture(_read_image(path), 300, 240)


def test_png_filmstrip_and_gif_of_a_dynamic_run(tmp_path, capfd):
    png, gif = tmp_path / "film.png", tmp_path / "motion.gif"
    status, out, err = _run(capfd, "run", PENDULUM, "--set", "analysis.t_end=0.3", "--set",
                            "analysis.output_dt=0.05", "--png", png, "--gif", gif,
                            "--size", "320x200", "--subdivide", 2)
    assert status == 0 and err == "", err
    assert "animation:" in out and "(7 frames)" in out
    _check_picture(_read_image(png), 320, 200)
    import imageio.v3 as iio

    frames = iio.imread(gif, index=None)
    assert frames.shape[:3] == (7, 200, 320)
    assert not np.array_equal(frames[0], frames[-1])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["film.png", "motion.gif"]


def test_mp4(tmp_path, capfd):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    path = tmp_path / "motion.mp4"
    status, _, err = _run(capfd, "run", PENDULUM, "--set", SHORT, "--gif", path,
                          "--size", "160x96", "--subdivide", 1, "--fps", 10)
    assert status == 0, err
    reader = imageio.get_reader(path)
    try:
        assert reader.count_frames() == 6  # --fps: every sample
        assert reader.get_data(0).shape[:2] == (96, 160)
    finally:
        reader.close()
