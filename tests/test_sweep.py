"""``ancf2d sweep`` and :func:`ancf2d.sweep` on dask.distributed, all on 127.0.0.1.

The numbers of a sweep must be those of ``ancf2d run --json`` of each case, bit for bit; a
sweep killed (client or worker) must lose at most the cases in flight and finish identically
when rerun; bad cases must stop it before any case runs. Several base scenes are one sweep
on one cluster. Cases are small (0.1 s each) so that the
whole file takes a few tens of seconds on two cores.
"""

import contextlib
import csv
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ancf2d import sweeps
from ancf2d.cli import main

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "studies" / "scenes" / "small_cantilever.toml"
ELASTICA = ROOT / "studies" / "scenes" / "elastica.toml"
FAST = ["--vary", "mesh.rectangle.nx=1,2,4,8", "--vary", 'mesh.element="2432","2332"']
#: The elastica at p = 10 (10 load steps, ~60 Newton iterations): about 0.1 ... 0.3 s a case.
SLOW = ["--vary", "mesh.rectangle.nx=2,4,8,16", "--vary", 'mesh.element="2432","2332"']
TIMING = ("wall_time_s", "solver_time_s", "setup_s")
TIMEOUT = 60


def _cases(vary):
    """The (key, value) overrides of every case of ``--vary`` arguments, in sweep order."""
    pairs = dict(sweeps.parse_vary(text) for text in vary[1::2])
    return [list(values.items()) for values in sweeps.expand(pairs)]


def _run_json(scene, overrides):
    """What ``ancf2d run --json`` prints for a case, parsed."""
    args = ["run", str(scene), "--json"]
    for key, value in overrides:
        args += ["--set", f"{key}={json.dumps(value)}"]
    with contextlib.redirect_stdout(io.StringIO()) as stdout:
        assert main(args) == 0
    return json.loads(stdout.getvalue())


def _without_times(results):
    return {**results, "stats": {k: v for k, v in results["stats"].items()
                                 if k not in TIMING}}


def _case_files(out):
    """The case files in ``out`` (not the temporaries of a write in flight, ``.NAME...``)."""
    return {p.name: p for p in Path(out).glob("*.json") if not p.name.startswith(".")}


def _read_csv(path):
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def _records(table):
    """The rows of a sweep's table (a DataFrame's missing values, NaN, as None)."""
    if isinstance(table, list):
        return table
    return [{k: None if v != v else v for k, v in row.items()}
            for row in table.to_dict("records")]


def _untimed(rows):
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


@pytest.fixture(scope="module")
def reference_runs():
    """``ancf2d run --json`` of every fast and slow case (in-process)."""
    return {"fast": [_run_json(SMALL, c) for c in _cases(FAST)],
            "slow": [_run_json(ELASTICA, c) for c in _cases(SLOW)]}


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two worker processes, one thread each, on 127.0.0.1."""
    cluster = sweeps.local_cluster(workers=2)
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def _no_cluster(*args, **kwargs):
    raise AssertionError("a cluster was started")


def _check_against(rows, files, reference):
    """Every ok row and case file carries exactly the numbers of ``ancf2d run --json``."""
    assert len(rows) == len(reference)
    for row, expected in zip(rows, reference, strict=True):
        assert row["status"] == "ok", row["message"]
        stored = json.loads(files[f"{row['hash']}.json"].read_text())
        assert stored.pop("sweep")["hash"] == row["hash"]
        assert _without_times(stored) == _without_times(expected)
        for name, probe in expected["probes"].items():
            ux, uy = probe["displacement"]
            assert float(row[f"{name}.ux"]) == ux and float(row[f"{name}.uy"]) == uy
        assert int(row["newton_iterations"]) == expected["stats"]["newton_iterations"]


def test_local_cluster_sweep_equals_run_of_each_case(tmp_path, capsys, client, reference_runs):
    # the command line on the module's 2-worker LocalCluster (its own LocalCluster is the
    # resume test's)
    out = tmp_path / "out"
    assert main(["sweep", str(SMALL), *FAST, "--scheduler", client.scheduler.address,
                 "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    table = json.loads(captured.out)
    assert [r["case"] for r in table] == list(range(8))
    assert [(r["mesh.rectangle.nx"], r["mesh.element"]) for r in table] == \
        [(nx, e) for nx in (1, 2, 4, 8) for e in ("2432", "2332")]
    files = _case_files(out)
    assert len(files) == 8 and (out / "sweep.csv").exists()
    _check_against(table, files, reference_runs["fast"])
    # the CSV holds the same numbers, to the last digit
    _check_against(_read_csv(out / "sweep.csv"), files, reference_runs["fast"])
    assert captured.err == ""  # no bar when stderr is not a terminal


def test_python_sweep_returns_table_and_results(tmp_path, client, reference_runs):
    vary = dict(sweeps.parse_vary(text) for text in FAST[1::2])
    table, results = sweeps.sweep(SMALL, vary, client=client, out=tmp_path)
    rows = table if isinstance(table, list) else table.to_dict("records")
    _check_against(rows, _case_files(tmp_path), reference_runs["fast"])
    assert [_without_times(r) for r in results] == \
        [_without_times(r) for r in reference_runs["fast"]]


def test_python_sweep_can_return_result_objects(tmp_path, client, reference_runs):
    from ancf2d import Result

    vary = dict(sweeps.parse_vary(text) for text in FAST[1::2])
    _, first = sweeps.sweep(SMALL, vary, client=client, out=tmp_path)  # fills out
    _, objects = sweeps.sweep(SMALL, vary, client=client, out=tmp_path, results="objects")
    assert all(isinstance(r, Result) for r in objects)
    assert [_without_times(r.to_json()) for r in objects] == \
        [_without_times(r) for r in reference_runs["fast"]]
    tip = objects[0].probes["tip"]
    np.testing.assert_array_equal(objects[0].field(tip.reference).displacement[0],
                                  tip.displacement)
    with pytest.raises(ValueError, match="results"):
        sweeps.sweep(SMALL, vary, client=client, results="frames")


def test_the_table_is_a_dataframe_with_pandas_and_rows_without(monkeypatch):
    pandas = pytest.importorskip("pandas")
    rows = [{"case": 0, "status": "ok", "tip.uy": -0.004987428022583396},
            {"case": 1, "status": "solver-failure", "tip.uy": None}]
    frame = sweeps.as_table(rows)
    assert isinstance(frame, pandas.DataFrame) and list(frame["case"]) == [0, 1]
    assert frame.to_dict("records")[0] == rows[0]
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if it were not installed
    assert sweeps.as_table(rows) is rows


def test_resume_after_killing_the_client(tmp_path, capsys, monkeypatch, reference_runs):
    out = tmp_path / "out"
    arguments = ["sweep", str(ELASTICA), *SLOW, "--workers", "1", "--out", str(out)]
    command = [sys.executable, "-m", "ancf2d.cli", *arguments]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               start_new_session=True)
    deadline = time.monotonic() + TIMEOUT
    while len(_case_files(out)) < 2 and time.monotonic() < deadline \
            and process.poll() is None:
        time.sleep(0.005)
    os.killpg(process.pid, signal.SIGKILL)  # the client and its cluster, at once
    process.wait()
    before = {name: (p.stat().st_ino, p.stat().st_mtime_ns) for name, p in
              _case_files(out).items()}
    assert 2 <= len(before) < 8, "the sweep was not killed in the middle"
    assert not (out / "sweep.csv").exists()
    done = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} of 8 cases taken from" in done.stderr
    files = _case_files(out)
    assert len(files) == 8
    for name, stamp in before.items():  # untouched: only the missing cases ran
        assert (files[name].stat().st_ino, files[name].stat().st_mtime_ns) == stamp
    rows = _read_csv(out / "sweep.csv")
    _check_against(rows, files, reference_runs["slow"])
    # a third run takes everything from disk, starts no cluster, writes the same table
    monkeypatch.setattr(sweeps.engine, "local_cluster", _no_cluster)
    assert main(arguments) == 0
    assert "8 of 8 cases taken" in capsys.readouterr().err
    assert _read_csv(out / "sweep.csv") == rows


def test_a_worker_killed_mid_case_loses_nothing(tmp_path, client, reference_runs):
    vary = dict(sweeps.parse_vary(text) for text in SLOW[1::2])
    pids = client.run(os.getpid)
    outcome = {}

    def work():
        outcome["table"], outcome["results"] = sweeps.sweep(ELASTICA, vary, client=client,
                                                            out=tmp_path)

    thread = threading.Thread(target=work)
    thread.start()
    deadline = time.monotonic() + TIMEOUT
    victim = None
    while victim is None and time.monotonic() < deadline:
        busy = [w for w, tasks in client.processing().items()
                if any(str(t).startswith("ancf2d-case-") for t in tasks)]
        if busy and len(_case_files(tmp_path)) >= 1:
            victim = busy[0]
        time.sleep(0.005)
    assert victim is not None
    os.kill(pids[victim], signal.SIGKILL)
    thread.join(TIMEOUT)
    assert not thread.is_alive()
    assert pids[victim] not in client.run(os.getpid).values()  # it really died
    table = outcome["table"]
    rows = table if isinstance(table, list) else table.to_dict("records")
    _check_against(rows, _case_files(tmp_path), reference_runs["slow"])


def _scheduler_address(file, deadline):
    """The address in dask's scheduler file, once the scheduler has written all of it (the
    file exists before its contents do)."""
    while time.monotonic() < deadline:
        try:
            return json.loads(file.read_text())["address"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.05)
    raise AssertionError(f"no scheduler address in {file} before the deadline")


def test_existing_scheduler_and_a_solver_failure_row(tmp_path, capsys, reference_runs):
    file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    scheduler = subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(file)],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        address = _scheduler_address(file, time.monotonic() + TIMEOUT)
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen([*dask, "worker", address, "--nthreads", "1", "--host",
                                   "127.0.0.1", "--no-dashboard", "--no-nanny"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # case 0 is the first fast case; case 1 diverges (one Newton iteration per step);
        # case 2 validates but its probe lies outside the body (found when it is built)
        status = main(["sweep", str(SMALL), "--scheduler", address, "--json", "--zip",
                       "--vary", "mesh.rectangle.nx=1,1,1",
                       "--vary", "analysis.max_iterations=25,1,25",
                       "--vary", "probes.tip=[0.5, 0.025],[0.5, 0.025],[0.9, 0.025]",
                       "--set", "load.0.force=[0, -0.0125]"])
        captured = capsys.readouterr()
        assert status == 3
        assert captured.err.strip().splitlines()[-1] == \
            "error: 1 failed in the solver and 1 failed on their input of 3 cases (see the " \
            "table's message column)"
        ok, failed, bad = json.loads(captured.out)
        assert ok["status"] == "ok" and ok["message"] == ""
        assert ok["tip.ux"] == reference_runs["fast"][0]["probes"]["tip"]["displacement"][0]
        assert ok["tip.uy"] == reference_runs["fast"][0]["probes"]["tip"]["displacement"][1]
        assert failed["status"] == "solver-failure"
        assert failed["message"].startswith("Newton failed")
        assert failed["tip.ux"] is None and failed["newton_iterations"] is None
        assert bad["status"] == "input-error"
        assert bad["message"] == "probes.tip = [0.9, 0.025]: the point lies outside the body"
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                process.wait(TIMEOUT)


@pytest.mark.parametrize("vary, message", [
    (["--vary", "mesh.rectangle.nz=1,2"],
     "error: case 0 (mesh.rectangle.nz=1): unknown key 'mesh.rectangle.nz'; mesh.rectangle "
     "takes length, height, nx, ny"),
    (["--vary", "mesh.rectangle.nx=4,0"], "error: case 1 (mesh.rectangle.nx=0): "
                                          "mesh.rectangle.nx = 0: must be >= 1"),
    (["--zip", "--vary", "mesh.rectangle.nx=1,2", "--vary", "mesh.element=2432"],
     "error: zip: the varied keys need equally many values (mesh.rectangle.nx has 2, "
     "mesh.element has 1)"),
    (["--vary", "mesh.rectangle.nx"], "error: --vary 'mesh.rectangle.nx': expected "
                                      "KEY=V1,V2,... with a dotted KEY, e.g. "
                                      "mesh.rectangle.nx=1,2,4"),
])
def test_bad_cases_exit_2_before_any_work(tmp_path, capsys, monkeypatch, vary, message):
    # the local cluster may start while the cases are checked (here it cannot: no cluster
    # is made); no case may be sent out, nothing written
    monkeypatch.setattr(sweeps.engine, "local_cluster", _no_cluster)
    monkeypatch.setattr(sweeps.engine, "execute", _no_cluster)
    out = tmp_path / "out"
    assert main(["sweep", str(SMALL), *vary, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.splitlines() == [message]
    assert not out.exists()


def test_dashboard_needs_bokeh(tmp_path, capsys, monkeypatch):
    import importlib.util

    if importlib.util.find_spec("bokeh") is not None:
        pytest.skip("bokeh is installed")
    monkeypatch.setattr(sweeps.engine, "local_cluster", _no_cluster)
    assert main(["sweep", str(SMALL), "--dashboard"]) == 2
    assert capsys.readouterr().err == "error: --dashboard needs bokeh (pip install 'bokeh>=3.1')\n"


def test_parse_vary():
    assert sweeps.parse_vary("mesh.rectangle.nx=1,2,4") == ("mesh.rectangle.nx", [1, 2, 4])
    assert sweeps.parse_vary('mesh.element="2432","2332"') == ("mesh.element",
                                                               ["2432", "2332"])
    assert sweeps.parse_vary("load.0.force=[0,-1],[0, -2.5]") == ("load.0.force",
                                                                 [[0, -1], [0, -2.5]])
    assert sweeps.parse_vary(" support.0.fix = clamp, pin") == ("support.0.fix",
                                                               ["clamp", "pin"])


def test_expand_product_and_zip():
    vary = {"a": [1, 2], "b": ["x", "y", "z"]}
    assert sweeps.expand(vary) == [{"a": a, "b": b} for a in (1, 2) for b in "xyz"]
    assert sweeps.expand({"a": [1, 2], "b": [3, 4]}, zip=True) == [{"a": 1, "b": 3},
                                                                   {"a": 2, "b": 4}]
    assert sweeps.expand({}) == [{}]


def test_sweep_file(tmp_path):
    (tmp_path / "scene.toml").write_text(SMALL.read_text())
    file = tmp_path / "sweep.toml"
    file.write_text('scene = "scene.toml"\nzip = true\n[vary]\n'
                    'mesh.rectangle.nx = [1, 2]\n"mesh.element" = ["2432", "2332"]\n')
    spec = sweeps.read_sweep_spec(file)
    assert spec.scene == tmp_path / "scene.toml" and spec.zip
    assert spec.vary == {"mesh.rectangle.nx": [1, 2], "mesh.element": ["2432", "2332"]}
    cases = sweeps.plan(spec.scene, spec.vary, spec.zip)
    assert [c.values for c in cases] == [{"mesh.rectangle.nx": 1, "mesh.element": "2432"},
                                         {"mesh.rectangle.nx": 2, "mesh.element": "2332"}]
    assert sweeps.read_sweep_spec(SMALL) == sweeps.SweepSpec(SMALL, {}, False)
    file.write_text('scene = "scene.toml"\nvary = { "mesh.rectangle.nx" = 2 }\n')
    with pytest.raises(sweeps.InputError, match=r"vary\.mesh\.rectangle\.nx: expected a "
                                                r"non-empty list"):
        sweeps.read_sweep_spec(file)
    file.write_text('scene = "scene.toml"\nzips = true\n')
    with pytest.raises(sweeps.InputError, match="unknown key 'zips'"):
        sweeps.read_sweep_spec(file)


def test_case_hash_is_the_validated_scene_and_version(monkeypatch):
    one, same, other = sweeps.plan(SMALL, {"mesh.rectangle.nx": [4, 4, 5]})
    assert one.hash == same.hash != other.hash
    # an integer and a float that validate to the same scene are the same case
    (as_float,) = sweeps.plan(SMALL, {"material.E": [2.0e6]})
    (as_int,) = sweeps.plan(SMALL, {"material.E": [2000000]})
    assert as_float.hash == as_int.hash
    import ancf2d

    monkeypatch.setattr(ancf2d, "__version__", "0.0.0-test")
    assert sweeps.case_hash(one.scene) != one.hash


def test_advise_on_workers_takes_the_serial_decisions(client):
    import numpy as np

    from ancf2d import load_scene
    from ancf2d.advise import advise

    scene = load_scene(SMALL)
    serial = advise(scene, 1e-2, elements=["2432", "1222"])
    with distributed.get_task_stream(client) as stream:
        parallel = advise(scene, 1e-2, elements=["2432", "1222"], client=client)
    on_workers = [t for t in stream.data if str(t["key"]).startswith("measure_run-")]
    assert len(on_workers) >= len(parallel.cache)  # every run of the search went out
    # the same family; its level may differ where two levels cost the same time to noise
    # (1222 n = 2 and n = 4 here: both 1e-4 s)
    chosen = parallel.report()["chosen"]
    assert chosen["element"] == serial.report()["chosen"]["element"]
    assert chosen["estimated_error"] <= 1e-2
    common = set(serial.cache) & set(parallel.cache)
    assert len(common) >= 4
    for key in common:  # a run on a worker gives the very numbers of a run here
        assert np.array_equal(serial.cache[key].value, parallel.cache[key].value)


def test_plan_of_a_scene_object_is_that_of_its_file():
    from ancf2d import load_scene

    vary = {"mesh.rectangle.nx": [2, 3]}
    from_file = sweeps.plan(SMALL, vary, overrides=["analysis.load_steps=2"])
    from_scene = sweeps.plan(load_scene(SMALL), vary, overrides=["analysis.load_steps=2"])
    assert [c.hash for c in from_file] == [c.hash for c in from_scene]
    assert from_file[1].scene.mesh.rectangle.nx == 3
    assert from_file[1].scene.analysis.load_steps == 2


def test_count_bar():
    from ancf2d.progress import CountBar

    stream = io.StringIO()
    bar = CountBar(8, label="cases", enabled=True, stream=stream)
    bar(2, 0)  # taken from disk: the rate starts here
    time.sleep(0.01)
    bar(4, 1)
    bar.close()
    lines = stream.getvalue().split("\r")
    assert "2/8" in lines[1] and "failed" not in lines[1]
    assert "4/8, 1 failed, ETA" in lines[2] and stream.getvalue().endswith("\n")
    quiet = io.StringIO()  # not a terminal: silent by default
    CountBar(8, stream=quiet)(3, 0)
    assert quiet.getvalue() == ""


# ------------------------------------------------------------------------------------------
# Several base scenes in one sweep
# ------------------------------------------------------------------------------------------

BEAM = ROOT / "studies" / "scenes" / "load_deflection_1222.toml"
PARTS = [("small.toml", {"material.E": [2.0e6, 3.0e6], "mesh.rectangle.nx": [1, 2]}),
         ("beam.toml", {"material.E": [2.0e6, 3.0e6], "mesh.line.n": [2, 4]})]


def _two_scenes(folder):
    """Copies of the small 2432 cantilever and the 1222 beam in ``folder``, and a sweep file
    of both as ``[[sweep]]`` parts: each varies its own mesh key, both ``material.E`` (the
    file's top-level list); returns (sweep file, reference runs of the 8 cases in order)."""
    (folder / "small.toml").write_text(SMALL.read_text())
    (folder / "beam.toml").write_text(BEAM.read_text())
    file = folder / "sweep.toml"
    file.write_text('[vary]\n"material.E" = [2.0e6, 3.0e6]\n'
                    '[[sweep]]\nscene = "small.toml"\n[sweep.vary]\n"mesh.rectangle.nx" = [1, 2]\n'
                    '[[sweep]]\nscene = "beam.toml"\nvary = { "mesh.line.n" = [2, 4] }\n')
    reference = [_run_json(folder / name, list(values.items()))
                 for name, vary in PARTS for values in sweeps.expand(vary)]
    return file, reference


def test_several_base_scenes_are_one_sweep_on_one_cluster(tmp_path, capsys, monkeypatch):
    file, reference = _two_scenes(tmp_path)
    started, real = [], sweeps.engine.local_cluster
    monkeypatch.setattr(sweeps.engine, "local_cluster",
                        lambda *a, **k: started.append(a) or real(*a, **k))
    out = tmp_path / "out"
    assert main(["sweep", str(file), "--workers", "1", "--out", str(out), "--json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert len(started) == 1  # one cluster for both base scenes
    assert [r["case"] for r in table] == list(range(8))
    assert [r["scene"] for r in table] == [str(tmp_path / "small.toml")] * 4 + \
        [str(tmp_path / "beam.toml")] * 4
    assert [(r["material.E"], r["mesh.rectangle.nx"], r["mesh.line.n"]) for r in table] == \
        [(e, nx, None) for e in (2.0e6, 3.0e6) for nx in (1, 2)] + \
        [(e, None, n) for e in (2.0e6, 3.0e6) for n in (2, 4)]
    files = _case_files(out)
    _check_against(table, files, reference)
    rows = _read_csv(out / "sweep.csv")
    _check_against(rows, files, reference)
    assert rows[0]["mesh.line.n"] == "" and rows[4]["mesh.rectangle.nx"] == ""


def test_several_files_and_the_python_list_give_the_same_table(tmp_path, capsys, client):
    file, reference = _two_scenes(tmp_path)
    from_file = _records(sweeps.sweep(file, client=client)[0])
    # the same parts as two sweep files of one part each, on the command line
    for name, vary in PARTS:
        lines = [f'scene = "{name}"', "[vary]"] + [f'"{k}" = {json.dumps(v)}'
                                                   for k, v in vary.items()]
        (tmp_path / f"part-{name}").write_text("\n".join(lines) + "\n")
    assert main(["sweep", *(str(tmp_path / f"part-{name}") for name, _ in PARTS),
                 "--scheduler", client.scheduler.address, "--json"]) == 0
    from_files = json.loads(capsys.readouterr().out)
    # and as a list of (scene, vary) pairs from Python
    from_list = _records(sweeps.sweep([(tmp_path / name, vary) for name, vary in PARTS],
                                      client=client)[0])
    for rows in (from_file, from_files, from_list):
        assert [r["status"] for r in rows] == ["ok"] * 8
        assert [r["tip.uy"] for r in rows] == \
            [expected["probes"]["tip"]["displacement"][1] for expected in reference]
    assert _untimed(from_files) == _untimed(from_file) == _untimed(from_list)


def test_sweep_files_of_several_scenes(tmp_path):
    file = tmp_path / "sweep.toml"
    file.write_text('scene = ["a.toml", "b.toml"]\nzip = true\n[vary]\n'
                    '"mesh.rectangle.nx" = [1, 2]\n"material.E" = [1.0, 2.0]\n')
    specs = sweeps.read_sweep_specs(file)
    assert specs == [sweeps.SweepSpec(tmp_path / name, {"mesh.rectangle.nx": [1, 2],
                                                        "material.E": [1.0, 2.0]}, True)
                     for name in ("a.toml", "b.toml")]
    with pytest.raises(sweeps.InputError, match="names 2 base scenes"):
        sweeps.read_sweep_spec(file)
    # parts: the top-level list of a key is replaced by a part's, which then varies fastest
    file.write_text('zip = true\n[vary]\n"material.E" = [1.0, 2.0]\n"mesh.rectangle.nx" = [1, 2]\n'
                    '[[sweep]]\nscene = "a.toml"\n'
                    '[[sweep]]\nscene = "b.toml"\nzip = false\n'
                    '[sweep.vary]\n"material.E" = [3.0]\n')
    a, b = sweeps.read_sweep_specs(file)
    assert a == sweeps.SweepSpec(tmp_path / "a.toml", {"material.E": [1.0, 2.0],
                                                       "mesh.rectangle.nx": [1, 2]}, True)
    assert b == sweeps.SweepSpec(tmp_path / "b.toml", {"mesh.rectangle.nx": [1, 2],
                                                       "material.E": [3.0]}, False)
    for text, message in [
        ('scene = "a.toml"\n[[sweep]]\nscene = "b.toml"\n', "either scene = ... or"),
        ('[[sweep]]\nvary = { "material.E" = [1.0] }\n', r"sweep\.0\.scene: missing"),
        ('[[sweep]]\nscene = "a.toml"\n[[sweep]]\nscene = "b.toml"\nzips = 1\n',
         "unknown key sweep.1.zips"),
        ('scene = []\n', r"scene = \[\]: expected a file name or a non-empty list"),
        ('scene = ["a.toml", 2]\n', "expected a file name or a non-empty list"),
        ('sweep = 3\n', r"sweep: expected \[\[sweep\]\] tables"),
        ('vary = 3\n[[sweep]]\nscene = "a.toml"\n', "vary: expected a table"),
    ]:
        file.write_text(text)
        with pytest.raises(sweeps.InputError, match=message):
            sweeps.read_sweep_specs(file)


def test_a_bad_case_of_a_second_scene_names_its_scene(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweeps.engine, "local_cluster", _no_cluster)
    monkeypatch.setattr(sweeps.engine, "execute", _no_cluster)
    (tmp_path / "beam.toml").write_text(BEAM.read_text())
    status = main(["sweep", str(SMALL), str(tmp_path / "beam.toml"),
                   "--vary", "mesh.rectangle.nx=1,2", "--out", str(tmp_path / "out")])
    assert status == 2
    # the beam's line mesh becomes a rectangle without a length
    assert capsys.readouterr().err.splitlines() == [
        f"error: case 2 ({tmp_path / 'beam.toml'}: mesh.rectangle.nx=1): "
        f"mesh.rectangle.length: required key is missing"]
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------
# The engine
# ------------------------------------------------------------------------------------------


def test_cases_go_out_biggest_first(client, monkeypatch):
    # dask runs the tasks of one map in their order (its internal priorities)
    mapped, map_ = [], client.map
    monkeypatch.setattr(client, "map", lambda *a, **k: mapped.append(k["key"]) or map_(*a, **k))
    vary = {"mesh.rectangle.nx": [1, 16, 2, 8], "analysis.load_steps": [1, 3]}
    table = _records(sweeps.sweep(SMALL, vary, client=client)[0])
    assert [r["status"] for r in table] == ["ok"] * 8
    by_cost = sorted(table, key=lambda r: -r["mesh.rectangle.nx"] * r["analysis.load_steps"])
    assert mapped == [[f"ancf2d-case-{r['hash']}" for r in by_cost]]
    assert sweeps.cases.cost(sweeps.plan(ELASTICA, {"mesh.rectangle.nx": [6]})[0].scene) == \
        6 * 1 * 10  # nx ny load steps


def test_own_cluster_workers(client):
    # the module's cluster is sweeps.local_cluster's: glibc's default trimming (the nanny's
    # MALLOC_TRIM_THRESHOLD_=65536 left out: an inherited value would stay), the quick exit,
    # the scheduler's HTTP routes on a free port of 127.0.0.1
    inherited = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    assert set(client.run(os.environ.get, "MALLOC_TRIM_THRESHOLD_").values()) == {inherited}
    assert all(client.run(lambda dask_worker: "ancf2d-quick-exit" in dask_worker.plugins)
               .values())
    http = client.cluster.scheduler.http_server
    assert http.address == "127.0.0.1" and http.port != 8787


def test_the_cluster_started_ahead(monkeypatch, tmp_path):
    def fails(*args, **kwargs):
        raise RuntimeError("no workers here")

    monkeypatch.setattr(sweeps.engine, "local_cluster", fails)
    start = sweeps.engine.LocalStart(1)
    with pytest.raises(RuntimeError, match="no workers here"):  # raised where it is used
        start.client()
    start.close()  # nothing to close, no error
    specs = sweeps.cases.specs_of(SMALL, {"mesh.rectangle.nx": [2, 4]})
    assert sweeps.api.begin(specs, client=object()) is None  # a client of the caller's
    for name in ("a.json", "b.json"):  # as many case files as cases: maybe nothing to run
        (tmp_path / name).write_text("{}")
    assert sweeps.api.begin(specs, out=tmp_path) is None
    with pytest.raises(sweeps.InputError, match="zip: the varied keys"):
        sweeps.api.begin(sweeps.cases.specs_of(SMALL, {"a": [1], "b": [1, 2]}, zip=True))


def test_case_files_do_not_scan_the_folder_each(tmp_path):
    from ancf2d.io.atomic import MARK

    stale = tmp_path / f".x.json.{MARK}-999999999-0123abcd.tmp"  # of a process that is gone
    stale.write_text("half")
    assert sweeps.check_out_dir(tmp_path) == tmp_path and not stale.exists()  # tidied once
    stale.write_text("half")
    (case,) = sweeps.plan(SMALL, {})
    outcome = {"status": "ok", "message": "", "wall_time_s": 0.5, "results": {"dofs": 1}}
    sweeps.store.write_case(tmp_path, case, outcome)
    assert stale.exists()  # not at every case file
    assert sweeps.store.load_done(tmp_path, case) == outcome


def test_the_client_checks_cases_without_scikit_fem():
    # the client only validates and hashes: the element registry loads without scikit-fem
    code = ("import sys; from ancf2d import sweeps; "
            f"cases = sweeps.plan({str(SMALL)!r}, {{'mesh.element': ['2432', '2332', '2312']}}); "
            "assert len(cases) == 3; "
            "print(sorted(m for m in ('skfem', 'scipy', 'numba') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"
