"""Stored entries (ancf2d._entries): the same results as numba's loader, nothing through
numba's loader where they are valid, and never a stale, damaged or unlinkable one."""

import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

from ancf2d import _entries, _fastload, _jit

pytestmark = pytest.mark.skipif(not (_jit.CACHE and _entries.enabled()),
                                reason="stored entries need numba's cache and fast loading")

_SOLVE = """
import json, sys
from numba.core.dispatcher import Dispatcher
from ancf2d import _entries, problem_from_scene
from ancf2d.warmup import scenes

through_numba = set()
original = Dispatcher.compile


def compile(self, sig):
    if self.py_func.__module__.startswith("ancf2d"):
        through_numba.add(self.py_func.__name__)
    return original(self, sig)


Dispatcher.compile = compile
from ancf2d import _jit
typed = []
original_types = _jit._argument_types
_jit._argument_types = lambda args: typed.append(1) or original_types(args)
scene = scenes()[int(sys.argv[1])]  # 0 statics, 1 relaxation, 2 generalized-alpha dynamics
result = problem_from_scene(scene).solve()
state = result.trajectory.displacement[-1] if result.is_transient else result.displacement
out = {"state": [float(x).hex() for x in state]}
out["numba"] = sorted(through_numba)
from numba.core.typing.typeof import typeof_impl
from ancf2d import _fastload
out["records typed at once"] = all(cls in typeof_impl.registry
                                   for cls in _fastload._record_classes())
out["stored"] = sorted(key[1] for key in _entries._loaded)
out["typed through numba"] = len(typed)
from numba.core.registry import cpu_target
out["target context made"] = "_toplevel_target_context" in vars(cpu_target)
out["dispatchers made"] = sorted(
    f"{name}.{key}" for name, module in list(sys.modules.items()) if name.startswith("ancf2d")
    for key, value in vars(module).items()
    if isinstance(value, _jit._Deferred) and value._made is not None)
print(json.dumps(out))
"""


def _stored_files():
    folder = _jit._cache_path()
    return [os.path.join(folder, name) for name in os.listdir(folder)
            if name.startswith("ancf2d-entry-")]


def _solve(index, **env):
    run = subprocess.run([sys.executable, "-c", _SOLVE, str(index)], capture_output=True,
                         text=True,
                         timeout=600, env={**os.environ, **env})
    assert run.returncode == 0, run.stderr
    assert run.stderr == ""
    return json.loads(run.stdout)


@pytest.mark.parametrize(("index", "entries"), [
    (0, {"static_newton"}),
    (1, None),
    (2, {"advance"}),
], ids=["static", "relaxation", "generalized-alpha"])
def test_stored_entries_give_numbas_results(index, entries):
    """The same bits as numba's loader; statics and generalized-alpha then load not one
    function through numba's loader, type no arguments through numba (their entries are
    found by the arguments' signature), make no dispatcher and no numba target context
    (relaxation's stop test and force calls still go through numba's dispatchers)."""
    numba_own = _solve(index, ANCF2D_NUMBA_ENTRIES="0")
    _solve(index)  # stores what the first run of this source still lacks
    stored = _solve(index)
    assert stored["state"] == numba_own["state"]
    assert numba_own["records typed at once"]  # no MRO composition at their first typing
    assert numba_own["stored"] == []
    for path in _stored_files():  # each library once (a separate function lists itself)
        stored_file = _fastload.read_stored(path)
        if stored_file is None:  # one of an earlier version's format
            continue
        record = pickle.loads(stored_file[0])
        if _entries._fresh(record["modules"]):  # (not one of an earlier source's)
            assert len(set(record["objects"])) == len(record["objects"]), path
    if entries is not None:
        assert numba_own["numba"]
        assert stored["numba"] == []
        assert stored["typed through numba"] == 0
        assert not stored["target context made"]  # nor numba's code generator
        assert stored["dispatchers made"] == []
        assert numba_own["dispatchers made"]
        assert set(stored["stored"]) == entries


@_jit.njit(cache=True)
def _scaled_sum(x, factor):
    return factor * np.sum(np.sqrt(x))


def _fresh_load(signature):
    """As a fresh process loads it (the stored code added again)."""
    _entries._loaded.clear()
    _entries._added.clear()
    return _entries.load(_scaled_sum, signature)


def test_an_entry_is_stored_loaded_and_refused_when_stale_or_damaged():
    x = np.arange(5.0)
    expected = _scaled_sum(x, 2.0)
    entry = _jit.load_compiled(_scaled_sum, x, 2.0)  # numba's, or a stored one already
    types = tuple(_jit.numba.typeof(v) for v in (x, 2.0))
    signature = _entries.signature((x, 2.0))
    _entries.store(_scaled_sum, types, signature)
    path = _entries._path(_scaled_sum.py_func, signature)
    assert os.path.exists(path)
    linked = _fresh_load(signature)
    assert linked is not None and linked is not entry
    assert linked(x, 2.0) == entry(x, 2.0) == expected
    record = pickle.loads(_fastload.read_stored(path)[0])
    assert any(p == os.path.abspath(__file__) or p == __file__ for p, *_ in record["modules"])

    stale = dict(record, modules=[(p, size + 1, mtime) for p, size, mtime in record["modules"]])
    _fastload.write_stored(path, pickle.dumps(stale), b"")
    assert _fresh_load(signature) is None
    elsewhere = dict(record, target=("another", "cpu", ""))  # compiled for another CPU
    _fastload.write_stored(path, pickle.dumps(elsewhere), b"")
    assert _fresh_load(signature) is None

    _entries.store(_scaled_sum, types, signature)
    with open(path, "r+b") as f:  # one byte of the object code changed: its checksum fails
        f.seek(-100, os.SEEK_END)
        byte = f.read(1)
        f.seek(-100, os.SEEK_END)
        f.write(bytes([byte[0] ^ 0xFF]))
    assert _fresh_load(signature) is None

    os.remove(path)
    assert _fresh_load(signature) is None
    _entries.store(_scaled_sum, types, signature)  # as it was
    assert _fresh_load(signature)(x, 2.0) == expected


def _object_calling(symbol):
    from llvmlite import binding as ll

    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    module = ll.parse_assembly(f"""
        declare i64 @{symbol}()
        define i64 @ancf2d_probe_caller() {{
            %r = call i64 @{symbol}()
            ret i64 %r
        }}""")
    machine = ll.Target.from_default_triple().create_target_machine(reloc="static",
                                                                    codemodel="jitdefault")
    return machine.emit_object(module)


def test_an_entry_referring_to_a_missing_symbol_is_not_linked():
    """MCJIT aborts the process on an unresolved symbol: such code must never reach it."""
    missing = _object_calling("ancf2d_no_such_symbol")
    assert _fastload.elf_symbols(missing) == ({"ancf2d_probe_caller"},
                                              {"ancf2d_no_such_symbol"})
    assert _entries._engine() is not None
    assert _entries._external_symbols([missing]) == ["ancf2d_no_such_symbol"]
    assert not _entries._resolvable(_entries._external_symbols([missing]))
    calling_runtime = _object_calling("NRT_MemInfo_alloc")  # numba's runtime module
    assert _entries._resolvable(_entries._external_symbols([calling_runtime]))
    assert not _entries._add_code({"objects": [missing],
                                   "external": ["ancf2d_no_such_symbol"]})


@pytest.mark.parametrize("variable", ["ANCF2D_NUMBA_ENTRIES=0", "NUMBA_NRT_STATS=1"])
def test_switched_off_by_the_environment(variable):
    name, value = variable.split("=")
    code = "from ancf2d import _entries; print(_entries.enabled())"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, name: value})
    assert run.stdout.strip() == "False", run.stderr


def test_an_environment_of_another_layout_is_not_used():
    """Linked code reads its constants from its environment by position: an environment of
    the same name that another layout made first is used only where one list of constants
    begins the other."""
    name = "ancf2d_test_environment"
    first = _entries._environment(name, "numpy", [np.dtype(float)])
    assert list(first.consts) == [np.dtype(float)]
    longer = [np.dtype(float), np.dtype(np.int32)]
    assert _entries._environment(name, "numpy", longer) is first
    assert list(first.consts) == longer
    assert _entries._environment(name, "numpy", [np.dtype(float)]) is first
    assert _entries._environment(name, "numpy", [np.dtype(np.int64)]) is None
    assert list(first.consts) == longer


def test_the_host_target_is_numbas():
    """The magic tuple and target machine options found without numba's target context are
    those of numba's code generator (the stored entries and runtime module are keyed by them,
    and linked with them)."""
    from numba.core.registry import cpu_target

    codegen = cpu_target.target_context.codegen()
    options = {"opt": _jit.numba.config.OPT}
    codegen._customize_tm_options(options)
    assert _fastload.host_target() == (codegen.magic_tuple(), options)
