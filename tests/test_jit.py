"""numba's cache location fallback, the first-run notice and ``ancf2d warmup``
(:mod:`ancf2d._jit`, :mod:`ancf2d.warmup`)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import ancf2d
from ancf2d import _jit

PACKAGE = Path(ancf2d.__file__).parent


def _unwritable_copy(tmp_path):
    """A copy of the package whose __pycache__ folders cannot be created (a file is in the
    way: permissions would not stop root), and a HOME and cache home that are files too."""
    copy = tmp_path / "site" / "ancf2d"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nbi",
                                                                 "*.nbc"))
    for folder in [copy, *[p for p in copy.rglob("*") if p.is_dir()]]:
        (folder / "__pycache__").write_text("not a folder\n")
    blocked = tmp_path / "blocked"
    blocked.write_text("not a folder\n")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {key: value for key, value in os.environ.items()
           if not key.startswith("NUMBA_") and key not in ("PYTHONPATH",)}
    env.update(HOME=str(blocked), XDG_CACHE_HOME=str(blocked), TMPDIR=str(temporary),
               PYTHONPATH=str(copy.parent), PYTHONDONTWRITEBYTECODE="1")
    return copy, temporary, env


def test_read_only_package_and_home_cache_in_a_private_temporary_folder(tmp_path):
    copy, temporary, env = _unwritable_copy(tmp_path)
    code = ("import numpy as np, ancf2d, numba\n"
            "from ancf2d.solvers.convergence import vector_norm\n"
            "print(ancf2d.__file__)\n"
            "print(numba.config.CACHE_DIR)\n"
            "print(vector_norm(np.array([3.0, 4.0])))\n")
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=300)
    # numba alone raises "cannot cache function ...: no locator available" on the import
    assert run.returncode == 0, run.stderr
    file, cache_dir, norm = run.stdout.split("\n")[:3]
    assert Path(file).parent == copy
    assert float(norm) == 5.0
    assert Path(cache_dir).parent == temporary
    assert any(Path(cache_dir).rglob("*.nbi"))  # the compiled function was cached there
    notes = [line for line in run.stderr.splitlines() if line.startswith("ancf2d:")]
    assert len(notes) == 1 and cache_dir in notes[0]


def test_no_writable_folder_at_all_runs_uncached(monkeypatch, capsys):
    monkeypatch.setattr(_jit.numba.config, "CACHE_DIR", "")
    monkeypatch.setattr(_jit, "_cache_locatable", lambda: False)
    monkeypatch.setattr(_jit, "_private_cache_dir", lambda: None)
    assert _jit._configure_cache() is False
    assert "running uncached" in capsys.readouterr().err
    monkeypatch.setattr(_jit, "CACHE", False)

    @_jit.njit(cache=True)
    def twice(x):
        return 2.0 * x

    assert twice(1.5) == 3.0
    assert twice._cache.__class__.__name__ == "NullCache"


def test_writable_cache_says_nothing(monkeypatch, capsys):
    monkeypatch.setattr(_jit.numba.config, "CACHE_DIR", "")
    assert _jit._configure_cache() is True
    assert capsys.readouterr().err == ""


def test_notice_once_while_compiling_and_never_for_cached_code(monkeypatch, capsys):
    from numba import njit

    monkeypatch.setattr(_jit._notice, "shown", False)
    monkeypatch.setattr(_jit._notice, "enabled", False)
    njit(lambda x: x + 1)(1)  # compiling without the notice switched on: silent
    assert capsys.readouterr().err == ""
    _jit.announce_compilation()
    from ancf2d.solvers.convergence import vector_norm

    vector_norm(np.ones(2))  # cached (or compiled already in this process): no compilation
    assert capsys.readouterr().err == ""
    njit(lambda x: x + 2)(1)
    njit(lambda x: x + 3)(1)
    err = capsys.readouterr().err
    assert err.count("compiling the solver, first run only") == 1
    assert err.endswith("\n") and err.count("\n") == 1


@pytest.mark.parametrize("analysis", ["static", "relaxation", "dynamic"])
def test_prepared_solvers_do_not_load_code_in_the_solve(analysis, monkeypatch):
    """Loading (or compiling) the compiled loops belongs to the set-up: the solve dispatches to
    code that is already there."""
    from ancf2d import problem_from_scene
    from ancf2d.warmup import scenes

    scene = next(s for s in scenes() if s.analysis.type == analysis)
    problem = problem_from_scene(scene)
    loaded = []
    from numba.core.dispatcher import Dispatcher

    original = Dispatcher.compile
    monkeypatch.setattr(Dispatcher, "compile",
                        lambda self, sig: loaded.append(self.py_func.__name__)
                        or original(self, sig))
    result = problem.solve()
    assert loaded == []
    assert result.stats["setup_s"] > 0 and result.stats["wall_time_s"] > 0


def test_warmup_command():
    run = subprocess.run([sys.executable, "-m", "ancf2d", "warmup"], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["static", "relaxation", "dynamic",
                                                   "dynamic", "static", "static"]
    assert "arc-length" in lines[4] and "sparse storage" in lines[5]
    assert "error" not in run.stderr


_AFTER_WARMUP = """
import json
from numba.core import event
from numba.core.dispatcher import LiftedCode
from ancf2d import problem_from_scene
from ancf2d.scene import Scene
from ancf2d.warmup import warmup

warmup()
compiled = []


class Listener(event.Listener):
    def on_start(self, ev):  # object-mode blocks compile in every process: not counted
        if not isinstance(ev.data["dispatcher"], LiftedCode):
            compiled.append(ev.data["dispatcher"].py_func.__qualname__)

    def on_end(self, ev):
        pass


event.register("numba:compile", Listener())
beam = {"element": "1222", "line": {"length": 1.0, "n": 4, "height": 0.1}}
plate = {"element": "2432", "rectangle": {"length": 1.0, "height": 0.1, "nx": 4, "ny": 1}}
large = {"element": "2432", "rectangle": {"length": 1.0, "height": 0.5, "nx": 40, "ny": 20}}
common = {"material": {"E": 1e6, "nu": 0.3, "thickness": 0.1, "density": 1000.0},
          "support": [{"on": "left", "fix": "clamp"}],
          "load": [{"at": [1.0, 0.0], "force": [0.0, -1.0]}]}
cases = [
    (plate, {"type": "static", "load_steps": 2}),
    (dict(plate, element="2332"), {"type": "static", "load_steps": 1}),
    (beam, {"type": "static", "control": "auto", "line_search": True}),
    (beam, {"type": "static", "control": "arc-length", "load_steps": 3}),
    (beam, {"type": "buckling"}),
    (large, {"type": "static", "load_steps": 1}),  # CSR storage, CHOLMOD where installed
    (plate, {"type": "relaxation"}),
    (plate, {"type": "dynamic", "integrator": "generalized-alpha", "t_end": 2e-3, "dt": 1e-3}),
    (plate, {"type": "dynamic", "integrator": "central-difference", "t_end": 2e-6,
             "dt": 1e-6}),
]
for mesh, analysis in cases:
    problem_from_scene(Scene.from_dict({**common, "mesh": mesh, "analysis": analysis})).solve()
print(json.dumps(compiled))
"""


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_warmup_compiles_what_every_kind_of_scene_uses(tmp_path):
    """After ``ancf2d warmup`` (into an empty cache), no kind of scene compiles anything: each
    analysis and control, both integrators, both elements' laws, band and CSR storage."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", _AFTER_WARMUP], capture_output=True, text=True,
                         timeout=900, env=env)
    assert run.returncode == 0, run.stderr
    import json

    assert json.loads(run.stdout.splitlines()[-1]) == []


class _Recorder:
    def __init__(self):
        self.calls = []

    def __call__(self, value, note=None, force=False):
        self.calls.append((value, note, force))


@pytest.mark.parametrize("analysis", ["static", "relaxation"])
def test_progress_of_statics_and_relaxation_goes_to_one(analysis):
    from ancf2d import problem_from_scene
    from ancf2d.warmup import scenes

    scene = next(s for s in scenes() if s.analysis.type == analysis)
    if analysis == "static":
        scene = scene.replace("analysis.load_steps", 4)
    recorder = _Recorder()
    problem_from_scene(scene, progress=recorder).solve()
    values = [value for value, _, _ in recorder.calls]
    assert values[-1] == 1.0 and recorder.calls[-1][2]  # the end is always drawn
    assert all(0.0 <= a <= b <= 1.0 for a, b in zip(values, values[1:], strict=False))
    if analysis == "static":
        assert values[:4] == pytest.approx([0.0, 0.25, 0.5, 0.75])
        assert "Newton at load factor 0.25" in recorder.calls[0][1]
        assert "Newton iterations" in recorder.calls[-1][1]
    else:
        assert len(values) >= 2 and "residual" in recorder.calls[-1][1]


def test_progress_bar_draws_notes_on_a_terminal():
    import io

    from ancf2d.progress import ProgressBar

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    stream = Terminal()
    bar = ProgressBar(1.0, label="load factor", stream=stream)
    bar(0.5, "3 Newton iterations", force=True)
    bar.close()
    text = stream.getvalue()
    assert "load factor [" in text and " 50.0%" in text and "3 Newton iterations" in text
    silent = io.StringIO()  # not a terminal: nothing
    ProgressBar(1.0, stream=silent)(0.5, "x", force=True)
    assert silent.getvalue() == ""


# -- loading cached code cheaply (ancf2d._fastload) ------------------------------------------
_SOLVE_AND_REPORT = """
import json, sys
import numpy as np
from ancf2d import _fastload
if sys.argv[1] == "untested-numba":
    _fastload.TESTED = set()
from ancf2d import problem_from_scene
from ancf2d.warmup import scenes
out = {}
for scene in scenes()[:3]:  # statics, relaxation, generalized-alpha dynamics
    result = problem_from_scene(scene).solve()
    state = result.trajectory.displacement[-1] if result.is_transient else result.displacement
    out[scene.analysis.type] = [float(x).hex() for x in state]
out["installed"] = _fastload.installed()
out["runtime"] = _fastload.runtime_source
if sys.argv[1] == "then-compile":
    from ancf2d._jit import njit
    from ancf2d.solvers.convergence import vector_norm

    @njit
    def scaled(x):  # calls loaded code (links its bitcode) and allocates (links the runtime)
        return vector_norm(2.0 * x) + np.empty(3).size

    out["compiled"] = scaled(np.array([3.0, 4.0]))
    out["pending"] = len(_fastload._pending)
    import numba.np.arrayobj
    env = [e for e in __import__("numba").core.environment.Environment._memo.values()
           if e.globals.get("__name__") == "numba.np.arrayobj"]
    out["completed"] = bool(env) and all("ol_np_empty" in e.globals for e in env)
print(json.dumps(out))
"""


def _solve_in_fresh_process(variant, **env):
    run = subprocess.run([sys.executable, "-c", _SOLVE_AND_REPORT, variant], capture_output=True,
                         text=True, timeout=600, env={**os.environ, **env})
    assert run.returncode == 0, run.stderr
    import json

    return json.loads(run.stdout)


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_fast_loading_gives_numbas_results_and_falls_back():
    from ancf2d import _fastload

    numba_own = _solve_in_fresh_process("plain", ANCF2D_NUMBA_FULL_LOAD="1")
    untested = _solve_in_fresh_process("untested-numba")
    fast = _solve_in_fresh_process("plain")
    again = _solve_in_fresh_process("plain")
    assert not numba_own["installed"] and numba_own["runtime"] is None
    assert not untested["installed"] and untested["runtime"] is None
    assert fast["installed"] == again["installed"] == _fastload.enabled()
    if _fastload.enabled():
        assert again["runtime"] == "stored"  # the helpers compiled once, then loaded
    for analysis in ("static", "relaxation", "dynamic"):
        assert fast[analysis] == numba_own[analysis] == untested[analysis] == again[analysis]


_LOADED_ENTRIES = """
import json, sys
from numba.core.dispatcher import Dispatcher
from ancf2d import problem_from_scene
from ancf2d.warmup import scenes

scene = scenes()[int(sys.argv[1])]
loaded = set()
original = Dispatcher.compile


def compile(self, sig):  # loading from the cache: the entries called or loaded from Python
    name, module = self.py_func.__name__, self.py_func.__module__
    if module.startswith(("ancf2d.solvers", "ancf2d.kernel", "ancf2d.linalg",
                          "ancf2d.sparse_call")):
        loaded.add(name)
    return original(self, sig)


Dispatcher.compile = compile
problem_from_scene(scene).solve()
print(json.dumps(sorted(loaded)))
"""


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
@pytest.mark.parametrize(("index", "entries"), [
    (0, {"static_newton", "newton", "assemble", "element_loop"}),
    (2, {"advance", "assemble", "element_loop"}),
], ids=["static", "generalized-alpha"])
def test_a_fresh_process_loads_only_the_solvers_entries(index, entries):
    """Each compiled entry a process loads costs 1-5 ms of start-up (its own copy of the call
    tree's object code): statics loads the Newton core (which also scales the residual by
    the load's norm and counts the answer's inertia and smallest det F), generalized-α the
    step loop alone (it sets the initial acceleration itself, and measures the samples'
    strain energy and det F); both the element loop, compiled ``separate`` (``assemble``:
    its code is in no caller's, so that it is not compiled again into each on a first run;
    the Newton iterations likewise for statics' entry; and ``element_loop``, whose two copies
    are likewise not compiled again into ``assemble``); the model's sparsity patterns load
    none (NumPy and scipy.sparse, :mod:`ancf2d.patterns`). (Through numba's loader: stored
    entries, tests/test_entries.py, link the same entries.)"""
    from ancf2d.warmup import scenes

    assert scenes()[index].analysis.type == ("static", "relaxation", "dynamic")[index]
    for _ in range(2):  # the first compiles what the cache lacks or holds stale (as a fresh
        # process sees it: not this one, which has the tests' compiled modules too)
        run = subprocess.run([sys.executable, "-c", _LOADED_ENTRIES, str(index)],
                             capture_output=True, text=True, timeout=600,
                             env={**os.environ, "ANCF2D_NUMBA_ENTRIES": "0"})
        assert run.returncode == 0, run.stderr
    import json

    assert set(json.loads(run.stdout)) == entries


_CSR_SCENE = """
import json, sys
from ancf2d import Scene, problem_from_scene, sparse_backends
from numba.core import entrypoints, registry
from numba.core.imputils import builtin_registry

problem = problem_from_scene(Scene.from_dict(json.loads(sys.argv[1])))
problem.solve()
print(json.dumps({"storage": problem.solver._pattern.kind, "backend": sparse_backends.backend(),
                  "extensions": entrypoints._already_initialized,
                  "lowering": builtin_registry in registry.cpu_target.target_context._registries}))
"""


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
@pytest.mark.parametrize("solver", ["superlu", "cholmod"])
def test_a_csr_scene_from_the_cache_does_not_start_numbas_compiler(solver):
    """The compiled code factorises and solves csr storage through a C callback
    (:func:`ancf2d.sparse_call.call_sparse`), not object-mode blocks, which numba compiles at their
    first call in every process: a fresh process that solves a csr scene from the cache neither
    loads numba's extensions nor fills its lowering registries (~0.3 s and ~50 MB)."""
    import json

    from _scenes import QUAD_CANTILEVER

    from ancf2d import Scene, problem_from_scene, sparse_backends

    problem_from_scene(Scene.from_dict(QUAD_CANTILEVER)).solve()  # fills the cache
    run = subprocess.run([sys.executable, "-c", _CSR_SCENE, json.dumps(QUAD_CANTILEVER)],
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "ANCF2D_SPARSE_SOLVER": solver})
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    installed = any(sparse_backends._installed(name) for name in sparse_backends.PROVIDERS)
    assert out["backend"] == ("cholmod" if solver == "cholmod" and installed else "superlu")
    assert out["storage"] == "csr"
    assert not out["extensions"] and not out["lowering"]


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_compiling_after_fast_loading():
    """New code compiled in a process that loaded the solver fast links against the loaded
    functions (their bitcode parsed then) and the stored runtime, and the environments left
    without their module's globals get them."""
    out = _solve_in_fresh_process("then-compile")
    assert out["compiled"] == 13.0
    assert out["pending"] == 0 and out["completed"]


def test_elf_symbols_cover_what_numba_lists():
    from ancf2d import _fastload

    if not _fastload.enabled():
        pytest.skip("fast loading does not apply to this numba")
    from llvmlite import binding as ll

    from ancf2d.solvers.convergence import vector_norm

    vector_norm(np.ones(3))
    cache = vector_norm._cache
    key = cache._index_key(vector_norm.signatures[0], vector_norm.targetctx.codegen())
    data = cache._cache_file.load(key)
    if data is None:
        pytest.skip("vector_norm is not in numba's cache")
    _, kind, (object_code, bitcode) = data[0]
    module = ll.parse_bitcode(bitcode)
    listed = {g.name for group in (module.functions, module.global_variables) for g in group
              if not g.is_declaration}
    found = _fastload.elf_defined_symbols(object_code)
    if found is None:
        pytest.skip("the object code is not ELF")
    assert kind == "object" and listed and listed <= found
    assert _fastload.elf_defined_symbols(b"MZ" + bytes(100)) is None


def test_stored_runtime_file_round_trip_and_damage(tmp_path):
    from ancf2d import _fastload

    path = str(tmp_path / "nrt.bin")
    _fastload.write_stored(path, b"object", b"bitcode")
    assert _fastload.read_stored(path) == (b"object", b"bitcode")
    blob = Path(path).read_bytes()
    Path(path).write_bytes(blob[:-3])  # truncated
    assert _fastload.read_stored(path) is None
    Path(path).write_bytes(blob[:-1] + b"X")  # damaged
    assert _fastload.read_stored(path) is None
    Path(path).write_bytes(blob[:20])
    assert _fastload.read_stored(path) is None
    Path(path).write_bytes(b"something else entirely")
    assert _fastload.read_stored(path) is None
    assert _fastload.read_stored(str(tmp_path / "missing.bin")) is None
    _fastload.write_stored(str(tmp_path / "no" / "folder.bin"), b"x", b"y")  # silently skipped


def test_kept_magic_tuple_is_numbas_for_the_configured_cpu(monkeypatch):
    """The codegen's magic tuple (part of every cache key) kept per codegen: numba's own
    value, computed again when the configured CPU name changes."""
    import numba
    from numba.core import codegen

    from ancf2d import _fastload

    calls = []

    def original(self):
        calls.append(numba.config.CPU_NAME)
        return ("triple", numba.config.CPU_NAME or "host", "features")

    kept = _fastload._kept_magic_tuple(original)
    instance = codegen.JITCPUCodegen.__new__(codegen.JITCPUCodegen)
    monkeypatch.setattr(numba.config, "CPU_NAME", None)
    assert kept(instance) == kept(instance) == ("triple", "host", "features")
    monkeypatch.setattr(numba.config, "CPU_NAME", "generic")
    assert kept(instance) == ("triple", "generic", "features")
    assert calls == [None, "generic"]
    if _fastload.enabled():
        from numba.core.registry import cpu_target

        _fastload.install()
        target = cpu_target.target_context.codegen()
        monkeypatch.setattr(numba.config, "CPU_NAME", None)
        assert target.magic_tuple() == (target._llvm_module.triple,
                                        target._get_host_cpu_name(), target._tm_features)


_YAML_PROBE = """
import json, os, sys
import ancf2d._jit  # what every compiled module of ancf2d imports first
import numba
config = numba.core.config
out = {"yaml_at_import": "yaml" in sys.modules, "at_import": config.DEVELOPER_MODE}
if len(sys.argv) > 1:  # a config file written after the import, read at the next reload
    with open(".numba_config.yaml", "w") as f:
        f.write("developer_mode: 1\\n")
    config.reload_config()
out.update(later=config.DEVELOPER_MODE, have_yaml=config._HAVE_YAML)
print(json.dumps(out))
"""


@pytest.mark.parametrize("when", ["none", "before", "after"])
def test_numba_imported_without_yaml_reads_its_config_file_as_numba_does(tmp_path, when):
    """PyYAML stays out of the import where the folder has no .numba_config.yaml; a config
    file there at import, or written later (read before numba's next compilation), is read
    as numba reads it."""
    pytest.importorskip("yaml")
    if when == "before":
        (tmp_path / ".numba_config.yaml").write_text("developer_mode: 1\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DEVELOPER_MODE"}
    run = subprocess.run([sys.executable, "-c", _YAML_PROBE] + (["x"] if when == "after" else []),
                         capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env)
    assert run.returncode == 0, run.stderr
    import json

    out = json.loads(run.stdout)
    assert out["yaml_at_import"] == (when == "before")
    assert out["have_yaml"]
    assert out["at_import"] == (when == "before")
    assert out["later"] == (when != "none")


def test_record_classes_typed_by_numbas_tuple_handler():
    """The records registered in numba's typeof with the handler its dispatch finds for them
    (the tuple handler), so that the same types come out; a class with another base is left
    alone."""
    from typing import NamedTuple

    import numba
    from numba.core.typing.typeof import typeof_impl

    from ancf2d import _fastload
    from ancf2d.compiled.abi import ElementArrays, NewtonSettings

    class Plain(NamedTuple):
        x: float

    class Derived(Plain):
        pass

    expected = typeof_impl.dispatch(Plain)  # numba's own choice, found by the class's MRO
    assert expected is typeof_impl.registry[tuple]
    assert _fastload.register_records([Plain, Derived]) == [Plain]
    assert typeof_impl.registry[Plain] is expected
    assert _fastload.register_records([Plain]) == []  # once
    classes = _fastload._record_classes()
    assert ElementArrays in classes and NewtonSettings in classes
    _fastload.register_records(classes)
    a = np.zeros(3)
    record = ElementArrays(a, a, a, 1, a, a, a, a, a)
    typed = numba.typeof(record)
    assert isinstance(typed, numba.types.NamedTuple) and typed.instance_class is ElementArrays
    assert typed == typeof_impl.registry[tuple](record, None)


def test_lock_events_muted_only_while_loading_and_only_for_numbas_timers():
    """numba's LLVM-lock events stop while ancf2d's code loads, unless something other than
    numba's own timers listens to them; the callbacks are restored afterwards."""
    from llvmlite.binding import ffi
    from numba.core import event

    from ancf2d import _fastload

    if not _fastload.install():
        pytest.skip("fast loading does not apply to this numba")
    lock = ffi.lib._lock
    before = list(lock._cblist)
    assert any(pair[0].__module__ == "numba.core.base" for pair in before)
    with event.install_timer("numba:llvm_lock", lambda duration: None):
        with _fastload.loading():
            assert not any(pair[0].__module__ == "numba.core.base" for pair in lock._cblist)
            with _fastload.loading():  # nested: unchanged
                assert len(lock._cblist) == len(before) - 1
        assert lock._cblist == before

    class Watcher(event.Listener):
        def on_start(self, event):
            pass

        def on_end(self, event):
            pass

    with event.install_listener("numba:llvm_lock", Watcher()):
        with _fastload.loading():
            assert lock._cblist == before
    assert lock._cblist == before


_FIRST_DISPATCHER = """
import json
from ancf2d._numba_import import numba
from llvmlite.binding import ffi
from numba.core import event
from numba.core.registry import cpu_target

sent = []
start = event.start_event


def counting(kind, data=None):
    sent.append(kind)
    return start(kind, data)


event.start_event = counting
before = list(ffi.lib._lock._cblist)
fresh = "_toplevel_target_context" not in vars(cpu_target)
from ancf2d import _jit


@_jit.njit
def twice(x):
    return 2.0 * x


deferred = "_toplevel_target_context" not in vars(cpu_target)  # no dispatcher made yet
twice.targetoptions  # noqa: B018 - the dispatcher made, nothing compiled
made = "_toplevel_target_context" in vars(cpu_target)
events = sent.count("numba:llvm_lock")
print(json.dumps({"fresh": fresh and deferred, "made": made, "events": events,
                  "restored": ffi.lib._lock._cblist == before, "value": twice(1.5)}))
"""


@pytest.mark.parametrize("full", [False, True], ids=["fast", "numba"])
def test_the_first_dispatcher_makes_numbas_target_context_without_lock_events(full):
    """The process's first dispatcher (made at its first use, not at ``njit``) creates numba's
    target context (some 300 LLVM calls): numba sends an LLVM-lock event at each
    (``ANCF2D_NUMBA_FULL_LOAD=1``), ancf2d's fast loading none, nothing being compiled or
    timed then; the lock's callbacks are restored."""
    from ancf2d import _fastload

    env = dict(os.environ)
    env.pop("ANCF2D_NUMBA_FULL_LOAD", None)
    if full:
        env["ANCF2D_NUMBA_FULL_LOAD"] = "1"
    run = subprocess.run([sys.executable, "-c", _FIRST_DISPATCHER], env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    import json

    out = json.loads(run.stdout)
    assert out["fresh"] and out["made"] and out["restored"] and out["value"] == 3.0
    if full or not _fastload.enabled():
        assert out["events"] > 100
    else:
        assert out["events"] == 0


def test_a_cache_folder_is_checked_once_while_locating(tmp_path, monkeypatch):
    """numba checks a function's cache folder by writing a file there, for every function;
    while ancf2d's caches are set up, a folder that passed is not checked again (the same
    folder found as numba's), one that failed is (numba's OSError each time), and outside
    that numba checks as always."""
    import importlib.util
    import tempfile

    from numba.core import caching

    from ancf2d import _fastload

    if not _fastload.enabled():
        pytest.skip("fast loading does not apply to this numba")
    source = tmp_path / "module_a.py"
    source.write_text("def f():\n    return 1\n")
    spec = importlib.util.spec_from_file_location("module_a", source)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    written = []
    temporary_file = tempfile.TemporaryFile

    def counting(*args, **kwargs):
        written.append(kwargs.get("dir"))
        return temporary_file(*args, **kwargs)

    monkeypatch.setattr(tempfile, "TemporaryFile", counting)
    folder = str(tmp_path / "__pycache__")
    expected = caching.FunctionCache(module.f).cache_path  # numba's own
    assert written == [folder] and expected == folder
    with _fastload.locating():
        assert caching.FunctionCache(module.f).cache_path == expected
        assert caching.FunctionCache(module.f).cache_path == expected
    assert written == [folder] * 2
    caching.FunctionCache(module.f)
    assert written == [folder] * 3

    blocked = tmp_path / "blocked"
    blocked.mkdir()
    (blocked / "__pycache__").write_text("a file in the way\n")
    locator = caching.InTreeCacheLocator(module.f, str(blocked / "module_a.py"))
    with _fastload.locating():
        for _ in range(2):
            with pytest.raises(OSError):
                locator.ensure_cache_path()
        (blocked / "__pycache__").unlink()
        locator.ensure_cache_path()
        locator.ensure_cache_path()
    assert written.count(str(blocked / "__pycache__")) == 1


def test_a_dispatchers_signature_is_found_once():
    """numba finds a function's signature for its dispatcher and again for its compiler;
    where fast loading applies the second is the first (equal to numba's own), and outside
    ``njit`` numba's ``pysignature`` answers as always."""
    import inspect

    from numba.core import utils

    from ancf2d import _fastload

    def scaled(x, factor=2.0):
        return factor * x

    dispatcher = _jit.njit(scaled)
    assert dispatcher.py_func is scaled and dispatcher(1.5) == 3.0
    assert dispatcher._compiler.pysig == inspect.signature(scaled)
    assert (dispatcher._compiler.pysig is utils.pysignature(scaled)) is False
    if _fastload.enabled():
        assert _fastload._install_signature()
        with _fastload.decorating():
            assert utils.pysignature(scaled) is utils.pysignature(scaled)
        assert utils.pysignature(scaled) is not utils.pysignature(scaled)
