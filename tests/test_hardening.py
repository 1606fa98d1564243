"""Hostile input, faults and odd environments (issue 15): each case once, deterministically.

Every case was a traceback, a hang, a partial output or a leaked library warning before;
each asserts the contract of :mod:`_hostile` (exit 0/2/3, one ``error:`` line, no traceback,
no partial output). The fuzz suite (``test_fuzz.py``) keeps the contract over generated
input. Subprocesses are used only where the real process matters (signals from outside,
pipes, /dev/full, a full tmpfs).
"""

import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _hostile import check_contract, our_temporaries, run_cli

from ancf2d import limits
from ancf2d.errors import ArgumentError, InputError, one_line, quote
from ancf2d.io.atomic import Outputs, check_file_target, check_folder_target, remove_stale

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "meshes"

SMALL = """\
[mesh]
element = "2432"
rectangle = { length = 0.5, height = 0.05, nx = 2, ny = 1 }
[material]
E = 2.0e6
nu = 0.3
thickness = 0.01
density = 1000
[[support]]
on = "left"
fix = "clamp"
[[load]]
at = [0.5, 0.05]
force = [0.0, -0.0125]
[analysis]
load_steps = 1
[probes]
tip = [0.5, 0.025]
"""

DYNAMIC = SMALL.replace("[analysis]\nload_steps = 1\n",
                        '[analysis]\ntype = "dynamic"\nt_end = 0.05\ndt = 0.005\n'
                        "output_dt = 0.01\n")
RELAXATION = SMALL.replace("[analysis]\nload_steps = 1\n", '[analysis]\ntype = "relaxation"\n')


def _lines(err):
    """stderr's lines without the compiled code's one-time notices (``ancf2d: ...``)."""
    return [line for line in err.splitlines() if not line.startswith("ancf2d: ")]


def _scene(tmp_path, text=SMALL, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _error(argv, *needles, output=None):
    status, out, err = run_cli(argv)
    check_contract(status, out, err, output=output)
    assert status == 2, err
    for needle in needles:
        assert needle in err, err
    return err


# ------------------------------------------------------------------------ bounded counts


@pytest.mark.parametrize("override, needle", [
    ("mesh.rectangle.nx=9223372036854775808", "mesh.rectangle.nx"),
    ("mesh.rectangle.nx=10000000000000000000", "at most 1,000,000"),
    ("mesh.rectangle.ny=1000000", "more than the 1,000,000 allowed"),
    ("analysis.max_iterations=9223372036854775808", "analysis.max_iterations"),
    ("analysis.load_steps=9223372036854775808", "analysis.load_steps"),
])
def test_huge_counts_are_refused_before_work(tmp_path, monkeypatch, override, needle):
    monkeypatch.setattr("ancf2d.problem.problem_from_scene",
                        lambda *a, **k: pytest.fail("a model was built"))
    _error(["run", _scene(tmp_path), "--set", override], needle)


@pytest.mark.parametrize("override, needle", [
    ("analysis.t_end=1e300", "t_end / dt"),
    ("analysis.dt=5e-324", "analysis.dt"),
    ("analysis.output_dt=1e-12", "output samples"),
])
def test_transient_step_and_sample_counts_are_bounded(tmp_path, override, needle):
    _error(["run", _scene(tmp_path, DYNAMIC), "--set", override], needle)


@pytest.mark.parametrize("override, needle", [
    ("analysis.period=1e-300", "analysis.period"),
    ("analysis.period=1e300", "analysis.period"),
    ("analysis.steps_per_period=1000000000", "analysis.steps_per_period"),
    ("analysis.max_steps=9223372036854775808", "analysis.max_steps"),
])
def test_relaxation_bounds(tmp_path, override, needle):
    _error(["run", _scene(tmp_path, RELAXATION), "--set", override], needle)


def test_integer_literal_beyond_python_limit(tmp_path):
    path = _scene(tmp_path, SMALL.replace("nx = 2", "nx = " + "1" * 100_000))
    _error(["run", path], "4300 digits")
    _error(["run", _scene(tmp_path), "--set", "mesh.rectangle.nx=" + "9" * 100_000], "4300")


def test_deep_nesting_in_file_and_override(tmp_path):
    deep = "[" * 500 + "]" * 500
    _error(["run", _scene(tmp_path, SMALL + f"extra = {deep}\n")], "nested")
    _error(["run", _scene(tmp_path, SMALL + "x = " + "{a = " * 500 + "1" + "}" * 500 + "\n")],
           "nested")
    _error(["run", _scene(tmp_path), "--set", f"mesh.rectangle.nx={deep}"], "nested")
    _error(["run", _scene(tmp_path), "--set", "a." * 400 + "b=1"], "segments")
    # nested within the limit but still wrong: an ordinary schema message
    _error(["run", _scene(tmp_path), "--set", "mesh.rectangle.nx=[[[1]]]"], "mesh.rectangle.nx")


def test_memory_estimate_says_what_a_run_would_need(tmp_path, monkeypatch):
    monkeypatch.setattr(limits, "available_memory", lambda: 1e4)
    err = _error(["run", _scene(tmp_path)], "would need about", "available", "mesh.rectangle")
    assert "MiB available" in err


def test_memory_estimate_covers_meshes_read_from_files(tmp_path, monkeypatch):
    mesh = Path(__file__).resolve().parents[1] / "meshes" / "cantilever_quads_8x1.msh"
    args = ["run", _scene(tmp_path), "--set", f"mesh.file='{mesh}'"]
    code, out, err = run_cli(args)
    assert code == 0, err  # fits
    monkeypatch.setattr(limits, "available_memory", lambda: 1e4)
    err = _error(args, "would need about", "available", "mesh.file", "8 cells")
    monkeypatch.setattr(limits, "MAX_CELLS", 7)
    monkeypatch.setattr(limits, "available_memory", lambda: None)
    _error(args, "mesh.file", "8 cells, more than the 7 allowed")


def test_dense_elimination_is_estimated_before_the_qr(monkeypatch):
    import scipy.sparse as sp

    from ancf2d.constraints import eliminate

    # 49 rows coupling 50 coordinates in a chain: one block eliminated by a dense QR
    C = sp.diags([np.ones(49), -np.ones(49)], [0, 1], shape=(49, 60), format="csr")
    eliminate(C, np.zeros(49), 60)  # fits
    monkeypatch.setattr(limits, "available_memory", lambda: 1000.0)
    with pytest.raises(ArgumentError, match="dense QR.*would need about"):
        eliminate(C, np.zeros(49), 60)
    eliminate(sp.identity(50, format="csr"), np.zeros(50), 60)  # selections: nothing dense


def test_available_memory_is_positive_or_unknown():
    available = limits.available_memory()
    assert available is None or available > 0


# ------------------------------------------------------------------------ scene paths


def test_scene_path_must_be_a_regular_file(tmp_path):
    _error(["run", "/dev/zero"], "/dev/zero", "not a regular file")
    _error(["run", tmp_path], "a folder")
    big = tmp_path / "big.toml"
    with open(big, "wb") as stream:
        stream.truncate(limits.MAX_SCENE_BYTES + 1)
    _error(["run", big], "bytes")


def test_scene_fifo_does_not_block(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    # in a subprocess: a regression would block on open() forever; this one is killed
    proc = subprocess.run([sys.executable, "-m", "ancf2d.cli", "run", str(fifo)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "not a regular file" in proc.stderr
    assert len(_lines(proc.stderr)) == 1


def test_mesh_file_device_is_refused(tmp_path):
    _error(["run", _scene(tmp_path, SMALL.replace(
        "rectangle = { length = 0.5, height = 0.05, nx = 2, ny = 1 }", 'file = "/dev/zero"'))],
        "not a regular file")


# ------------------------------------------------------------------------ messages


def test_quote_and_one_line():
    assert quote("tip") == "tip"
    assert quote("bad\nkey") == "bad\\nkey"
    assert quote("a\x00b\u2028c") == "a\\x00b\\u2028c"
    assert quote("é²") == "é²"  # printable stays as it is
    assert "\n" not in one_line("x\ny\rz")


@pytest.mark.parametrize("addition, needle", [
    ('[probes]\n"bad\\nkey" = [0.1, 0.01]\n', "bad\\nkey"),
    ('"unknown\\nkey" = 1\n', "unknown\\nkey"),
    ('[mesh2]\n"x\\u0007" = 1\n', "mesh2"),
])
def test_names_with_control_characters_stay_on_one_line(tmp_path, addition, needle):
    text = SMALL.replace("[probes]\ntip = [0.5, 0.025]\n", "") + addition
    _error(["run", _scene(tmp_path, text)], needle)


def test_odd_arguments_stay_on_one_line(tmp_path):
    _error(["run", _scene(tmp_path), "--bogus\nflag"], "--bogus\\nflag")
    _error(["run", _scene(tmp_path), "--subdivide", "x\ny"], "x\\ny")


def test_file_name_with_newline(tmp_path):
    _error(["run", tmp_path / "no\nsuch.toml"], "no\\nsuch.toml")


@pytest.mark.parametrize("override", [
    "load.².force=[0, 1]", "support.٣.fix=pin", "load.0x1.force=[0,1]",
    "load.99999999999999999999999.force=[0, 1]", "probes.²=[0.1, 0.01]",
    "mesh.rectangle.nx=\x00", "mesh.rect\nangle.nx=3", "analysis.type=[]",
    "load.0={force = [1, 2]}", "mesh.rectangle={}",
])
def test_odd_set_lines(tmp_path, override):
    _error(["run", _scene(tmp_path), "--set", override])


# ------------------------------------------------------------------------ mesh files


def _gmsh22(points, quads):
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(points))]
    lines += [f"{i + 1} {x!r} {y!r} 0" for i, (x, y) in enumerate(points)]
    lines += ["$EndNodes", "$Elements", str(len(quads))]
    lines += [f"{i + 1} 3 2 1 1 " + " ".join(str(v + 1) for v in q) for i, q in enumerate(quads)]
    lines += ["$EndElements"]
    return "\n".join(lines) + "\n"


POINTS = [(0.0, 0.0), (0.25, 0.0), (0.5, 0.0), (0.0, 0.05), (0.25, 0.05), (0.5, 0.05)]
QUADS = [(0, 1, 4, 3), (1, 2, 5, 4)]


def _mesh_scene(tmp_path, text):
    (tmp_path / "m.msh").write_text(text)
    return _scene(tmp_path, SMALL.replace(
        "rectangle = { length = 0.5, height = 0.05, nx = 2, ny = 1 }", 'file = "m.msh"').replace(
        'on = "left"', "at = [0.0, 0.0]"))  # a file without named groups


def test_valid_gmsh22_runs(tmp_path):
    status, out, err = run_cli(["run", _mesh_scene(tmp_path, _gmsh22(POINTS, QUADS)), "--json"])
    check_contract(status, out, err)
    assert status == 0


@pytest.mark.parametrize("value, needle", [
    (float("nan"), "not finite"), (float("inf"), "not finite"), (1e300, "exceeds")])
def test_non_finite_or_huge_mesh_coordinates(tmp_path, value, needle):
    points = list(POINTS)
    points[4] = (value, 0.05)
    err = _error(["run", _mesh_scene(tmp_path, _gmsh22(points, QUADS))], "point", needle)
    assert "RuntimeWarning" not in err


def test_truncated_mesh_file_is_an_error(tmp_path):
    text = _gmsh22(POINTS, QUADS).replace("$EndElements\n", "")
    _error(["run", _mesh_scene(tmp_path, text)], "truncated")
    lines = _gmsh22(POINTS, QUADS).splitlines()
    for cut in (len(lines) - 2, len(lines) - 5, 6):  # inside the cells, inside the nodes
        _error(["run", _mesh_scene(tmp_path, "\n".join(lines[:cut]) + "\n")], "m.msh")


# ------------------------------------------------------------------------ output paths


@pytest.mark.parametrize("flags, needle", [
    (["-o", "{d}/adir"], "is a folder"),
    (["-o", "{d}/afile/r.json"], "is not a folder"),
    (["-o", ""], "empty file name"),
    (["--vtk", ""], "empty file name"),
    (["--png", ""], "empty file name"),
    (["--vtk", "{d}/afile"], "not a folder"),
    (["--png", "{d}/adir"], "--png"),
    (["--png", "{d}/afile/x.png"], "is not a folder"),
    (["--vtk", "{d}/same", "-o", "{d}/./same"], "name the same path"),  # found by the fuzz
])
def test_output_paths_are_checked_before_the_solve(tmp_path, flags, needle, monkeypatch):
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")

    def no_solve(*args, **kwargs):
        raise AssertionError("solved before checking the outputs")

    monkeypatch.setattr("ancf2d.problem.problem_from_scene", no_solve)
    argv = ["run", _scene(tmp_path)] + [f.format(d=tmp_path) for f in flags]
    _error(argv, needle)


def test_advise_outputs_are_checked_before_the_runs(tmp_path, monkeypatch):
    (tmp_path / "adir").mkdir()

    def no_advise(*args, **kwargs):
        raise AssertionError("advised before checking the outputs")

    monkeypatch.setattr("ancf2d.advise.search.advise", no_advise)
    scene = _scene(tmp_path)
    _error(["advise", scene, "--tol", "0.01", "--write", tmp_path / "adir"], "--write")
    _error(["advise", scene, "--tol", "0.01", "--write", ""], "--write")
    _error(["advise", scene, "--tol", "0.01", "--chart", tmp_path / "adir"], "--chart")


def test_unwritable_folder_is_found_before_the_solve(tmp_path, monkeypatch, mounts):
    if os.geteuid() == 0:  # root writes anywhere: a read-only folder needs a read-only mount
        target = _mount_tmpfs(tmp_path / "rofs", "ro,size=64k")
        mounts.append(target)
    else:
        target = tmp_path / "ro"
        target.mkdir()
        target.chmod(0o555)
    monkeypatch.setattr("ancf2d.problem.problem_from_scene",
                        lambda *a, **k: pytest.fail("solved"))
    _error(["run", _scene(tmp_path), "-o", target / "r.json"], "cannot write in")
    _error(["run", _scene(tmp_path), "--vtk", target], "cannot write in")
    _error(["run", _scene(tmp_path), "--vtk", target / "new"], "cannot write in")


def _mount_tmpfs(folder, options):
    folder.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("needs root to mount a tmpfs")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                          capture_output=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {proc.stderr.decode().strip()}")
    return folder


@pytest.fixture
def mounts():
    mounted = []
    yield mounted
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def test_all_outputs_or_none(tmp_path, monkeypatch):
    """-o is staged with --vtk: a failing VTK write leaves neither (it left r.json before)."""
    import ancf2d.output.vtk as vtk

    def full_disk(path, *args, **kwargs):
        Path(path).write_bytes(b"partial")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(vtk, "write_vtu", full_disk)
    out = tmp_path / "new" / "deeper"
    err = _error(["run", _scene(tmp_path), "-o", out / "r.json", "--vtk", out / "vtk"],
                 "--vtk", "No space left", output=out / "r.json")
    assert "r.json" not in err
    assert not (tmp_path / "new").exists()  # folders the run created are removed too
    assert not our_temporaries(tmp_path)


def test_outputs_commit_together_and_discard_together(tmp_path):
    with Outputs():
        from ancf2d.io.atomic import atomic_folder, write_text_atomic

        write_text_atomic(tmp_path / "a.json", "{}")
        with atomic_folder(tmp_path / "f") as folder:
            (folder / "x.vtu").write_text("x")
        assert not (tmp_path / "a.json").exists() and not (tmp_path / "f").exists()
    assert (tmp_path / "a.json").read_text() == "{}"
    assert (tmp_path / "f" / "x.vtu").read_text() == "x"
    with pytest.raises(RuntimeError), Outputs():
        write_text_atomic(tmp_path / "a.json", "new")
        write_text_atomic(tmp_path / "b.json", "new")
        raise RuntimeError
    assert (tmp_path / "a.json").read_text() == "{}" and not (tmp_path / "b.json").exists()
    assert not our_temporaries(tmp_path)


def test_folder_created_meanwhile_by_another_run(tmp_path):
    """A concurrent run creates the --vtk folder between our staging and our commit."""
    outputs = Outputs()
    staged = outputs.folder(tmp_path / "vtk")
    (staged / "ours.vtu").write_text("ours")
    (tmp_path / "vtk").mkdir()
    (tmp_path / "vtk" / "theirs.vtu").write_text("theirs")
    outputs.commit()
    assert sorted(p.name for p in (tmp_path / "vtk").iterdir()) == ["ours.vtu", "theirs.vtu"]
    assert not our_temporaries(tmp_path)


def test_a_commit_that_cannot_rename_is_one_input_error(tmp_path):
    outputs = Outputs()
    outputs.file(tmp_path / "r.json").write_text("{}")
    (tmp_path / "r.json").mkdir()  # something else took the name meanwhile
    (tmp_path / "r.json" / "x").write_text("x")
    with pytest.raises(InputError, match="r.json: cannot write"):
        outputs.commit()
    assert not our_temporaries(tmp_path)


def test_stale_temporaries_of_dead_runs_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    out = tmp_path / "out"
    out.mkdir()
    stale_dir = tmp_path / f".out.ancf2d-{dead}-0123abcd.tmp"
    stale_dir.mkdir()
    (stale_dir / "half.vtu").write_text("half")
    stale_file = tmp_path / f".r.json.ancf2d-{dead}-89abcdef.tmp"
    stale_file.write_text("{")
    live = tmp_path / f".x.png.ancf2d-{os.getppid()}-deadbeef.tmp.png"  # a live process's
    live.write_text("busy")
    status, out_text, err = run_cli(["run", _scene(tmp_path), "-o", tmp_path / "r.json",
                                     "--vtk", out, "--json"])
    check_contract(status, out_text, err)
    assert not stale_dir.exists() and not stale_file.exists()
    assert live.exists()
    assert remove_stale(tmp_path) == []


def test_check_targets_directly(tmp_path):
    assert check_file_target(tmp_path / "new" / "r.json") == tmp_path / "new" / "r.json"
    assert not (tmp_path / "new").exists()  # checking creates nothing
    check_folder_target(tmp_path / "vtk")
    with pytest.raises(ArgumentError, match="empty"):
        check_folder_target("  ")


# ------------------------------------------------------------------------ results, warnings


def test_non_finite_results_are_a_solver_failure(tmp_path, monkeypatch):
    from ancf2d.result import Result

    original = Result.to_json

    def poisoned(self):
        data = original(self)
        data["stats"]["wall_time_s"] = float("nan")
        return data

    monkeypatch.setattr(Result, "to_json", poisoned)
    status, out, err = run_cli(["run", _scene(tmp_path), "--json", "-o", tmp_path / "r.json"])
    check_contract(status, out, err, output=tmp_path / "r.json")
    assert status == 3 and "non-finite" in err


def test_library_warnings_are_kept_off_stderr(tmp_path, monkeypatch):
    import warnings

    import ancf2d.problem as problem

    original = problem.problem_from_scene

    def noisy(*args, **kwargs):
        with np.errstate(over="warn"):
            np.float64(1e308) * 10
        warnings.warn("rtol is too small", UserWarning, stacklevel=1)
        return original(*args, **kwargs)

    monkeypatch.setattr(problem, "problem_from_scene", noisy)
    status, out, err = run_cli(["run", _scene(tmp_path), "--json"])
    check_contract(status, out, err)
    assert status == 0
    assert len(_lines(err)) == 1
    assert _lines(err)[0].startswith("warning: RuntimeWarning: overflow")
    assert "(and 1 more)" in err

    def noisy_fail(*args, **kwargs):
        warnings.warn("rtol is too small", UserWarning, stacklevel=1)
        raise InputError("load.0.at: outside")

    monkeypatch.setattr(problem, "problem_from_scene", noisy_fail)
    status, out, err = run_cli(["run", _scene(tmp_path), "--json"])
    check_contract(status, out, err)
    assert status == 2 and "rtol" not in err


# ------------------------------------------------------------------------ signals, pipes, disks


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_the_solve(tmp_path, monkeypatch, signum, status):
    import ancf2d.problem as problem

    original = problem.problem_from_scene

    def interrupted(scene, progress=None):
        built = original(scene, progress=progress)

        def solve():
            progress(0.02)
            os.kill(os.getpid(), signum)
            time.sleep(5)  # the handler interrupts this
            pytest.fail("not interrupted")

        built.solve = solve
        return built

    monkeypatch.setattr(problem, "problem_from_scene", interrupted)
    out = tmp_path / "r.json"
    code, out_text, err = run_cli(["run", _scene(tmp_path, DYNAMIC), "-o", out,
                                   "--vtk", tmp_path / "vtk"])
    assert code == status
    assert len(_lines(err)) == 1 and signal.Signals(signum).name in err
    assert "while solving dynamic (at t = 0.02 s of 0.05 s)" in err
    assert not out.exists() and not (tmp_path / "vtk").exists()


def test_interrupted_statics_say_the_load_factor(tmp_path, monkeypatch):
    import ancf2d.solvers.static as static

    original = static.StaticProblem._newton
    calls = []

    def newton(self, *args):
        calls.append(1)
        if len(calls) == 3:  # two load steps converged, the third interrupted
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        return original(self, *args)

    monkeypatch.setattr(static.StaticProblem, "_newton", newton)
    code, out, err = run_cli(["run", _scene(tmp_path), "--set", "analysis.load_steps=4"])
    assert code == 130
    assert "while solving static (last converged load factor 0.5)" in err, err


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_the_vtk_writing(tmp_path, monkeypatch, signum, status):
    import ancf2d.output.vtk as vtk

    original = vtk.write_vtu
    calls = []

    def slow_writer(path, *args, **kwargs):
        calls.append(path)
        original(path, *args, **kwargs)
        if len(calls) == 2:  # mid-write: two frames on disk, the others not
            os.kill(os.getpid(), signum)
            time.sleep(5)

    monkeypatch.setattr(vtk, "write_vtu", slow_writer)
    out = tmp_path / "r.json"
    code, out_text, err = run_cli(["run", _scene(tmp_path, DYNAMIC), "-o", out,
                                   "--vtk", tmp_path / "vtk"])
    assert code == status, err
    assert len(_lines(err)) == 1 and "while writing --vtk" in err
    assert not out.exists() and not (tmp_path / "vtk").exists()
    assert not our_temporaries(tmp_path)


def _subprocess(*args, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "ancf2d.cli", *map(str, args)],
                            stderr=subprocess.PIPE, text=True, **kwargs)


def test_sigterm_from_outside_mid_run(tmp_path):
    """A real SIGTERM from another process during a long dynamic run: one line, 143."""
    scene = _scene(tmp_path, DYNAMIC.replace("t_end = 0.05", "t_end = 1000.0").replace(
        "output_dt = 0.01", "output_dt = 1.0"))
    proc = _subprocess("run", scene, "-o", tmp_path / "r.json", "--vtk", tmp_path / "vtk",
                       stdout=subprocess.DEVNULL)
    time.sleep(3.0)  # imports and the first steps
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert len(_lines(err)) == 1, err
    assert _lines(err)[0].startswith("error: interrupted by SIGTERM"), err
    assert not (tmp_path / "r.json").exists() and not (tmp_path / "vtk").exists()
    assert not our_temporaries(tmp_path)


def test_closed_stdout_is_a_quiet_exit(tmp_path):
    read, write = os.pipe()
    os.close(read)  # the reader is gone before anything is written (like `| head -c 0`)
    proc = _subprocess("run", _scene(tmp_path), "--json", stdout=write)
    os.close(write)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 141 and _lines(err) == [], err


def test_stdout_on_a_full_device(tmp_path):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        proc = _subprocess("run", _scene(tmp_path), "--json", stdout=full)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2, err
    assert len(_lines(err)) == 1 and "standard output" in err and "No space left" in err


@pytest.mark.parametrize("flag, target", [("--vtk", "vtk"), ("--gif", "a.gif")])
def test_full_disk(tmp_path, mounts, fuzz_long, flag, target):
    """A tiny tmpfs: the VTK series and the GIF fail on ENOSPC with one line, nothing left.

    The GIF case (pyvista off-screen, ~10 s) runs under ``--fuzz-long`` only.
    """
    if flag == "--gif" and not fuzz_long:
        pytest.skip("slow (pictures): run with --fuzz-long")
    tiny = _mount_tmpfs(tmp_path / "tiny", "size=64k")
    mounts.append(tiny)
    scene = _scene(tmp_path, DYNAMIC.replace("t_end = 0.05", "t_end = 0.5"))
    target = tiny / target
    # 64 KiB hold the results (19 KB) but not the VTK series nor a 320 x 160 GIF (170 KB)
    proc = _subprocess("run", scene, "-o", tiny / "r.json", flag, target, "--size", "320x160",
                       stdout=subprocess.DEVNULL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 2, err
    assert len(_lines(err)) == 1 and flag in err and "No space left" in err, err
    assert "Exception ignored" not in err
    assert list(tiny.iterdir()) == []


def test_advise_writes_scene_and_chart_together_or_neither(tmp_path, monkeypatch):
    """A chart that fails to write (a full disk) leaves no --write scene either."""
    import ancf2d.advise.report as report_module
    import ancf2d.advise.search as search

    class Advisor:  # what run_advise reads of a finished search
        best = object()

        def report(self):
            return {"probe": "tip", "tol": 0.01, "chosen": {"estimated_error": 1e-3,
                                                           "wall_time_s": 0.1}}

        def chosen_scene(self):
            return {"title": "chosen"}

    def failing_chart(report, path):
        def write(temporary):
            Path(temporary).write_bytes(b"\x89PNG half")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        report_module._write_atomic(path, write)

    monkeypatch.setattr(search, "advise", lambda *a, **k: Advisor())
    monkeypatch.setattr(report_module, "plot_chart", failing_chart)
    out = tmp_path / "chosen.toml"
    err = _error(["advise", _scene(tmp_path), "--tol", "0.01", "--json", "--write", out],
                 "--chart", "No space left")
    assert not out.exists() and not out.with_suffix(".png").exists()
    assert not our_temporaries(tmp_path)
    assert "chosen.toml" not in err
