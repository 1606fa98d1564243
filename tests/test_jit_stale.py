"""A cached compiled function whose callee in another module has changed is compiled again
(:func:`ancf2d._jit._reject_stale`): numba checks only the function's own file, and would keep
the old callee's code inlined in it."""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

import ancf2d
from ancf2d import _jit

SRC = str(Path(ancf2d.__file__).parent.parent)

MODULES = {
    "stale_inner.py": """
        from ancf2d._jit import njit

        @njit(cache=True)
        def inner(x):
            return x + 1.0
    """,
    "stale_outer.py": """
        from ancf2d._jit import njit
        from stale_inner import inner

        @njit(cache=True)
        def outer(x):
            return 2.0 * inner(x)
    """,
}

REPORT = """
import json
import stale_outer
value = stale_outer.outer(1.0)
print(json.dumps({"value": value, "hits": sum(stale_outer.outer.stats.cache_hits.values())}))
"""


def _runner(folder, modules, script, **variables):
    """A function running ``script`` (with its arguments) in a fresh process that imports the
    ``modules`` written into ``folder``; it returns the JSON the script prints."""
    for name, text in modules.items():
        (folder / name).write_text(textwrap.dedent(text))
    env = {key: value for key, value in os.environ.items() if not key.startswith("NUMBA_")}
    env.update(PYTHONPATH=os.pathsep.join([str(folder), SRC]), PYTHONDONTWRITEBYTECODE="1",
               **variables)

    def run(*args):
        done = subprocess.run([sys.executable, "-c", script, *map(str, args)], env=env,
                              cwd=folder, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    return run


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_a_cached_caller_of_an_edited_callee_is_compiled_again(tmp_path):
    run = _runner(tmp_path, MODULES, REPORT)
    assert run() == {"value": 4.0, "hits": 0}
    assert run() == {"value": 4.0, "hits": 1}  # from the cache
    time.sleep(0.01)  # a modification time after the cached code's
    inner = tmp_path / "stale_inner.py"
    inner.write_text(inner.read_text().replace("x + 1.0", "x + 2.0"))
    assert run() == {"value": 6.0, "hits": 0}  # numba alone: 4.0, the old inner inlined
    assert run() == {"value": 6.0, "hits": 1}  # and cached again


def test_a_compilation_freezes_the_collector_meanwhile_and_unfreezes_it_after():
    import gc

    import numpy as np

    seen = []
    gc.callbacks.append(lambda phase, info: seen.append(gc.get_freeze_count()))
    try:
        before = gc.get_freeze_count()

        @_jit.njit
        def compiled_here(x):
            return np.sum(x * x)

        assert compiled_here(np.arange(3.0)) == 5.0
        gc.collect()
    finally:
        gc.callbacks.pop()
    assert gc.get_freeze_count() == before  # nothing left frozen by it
    assert any(count > before for count in seen)  # collections during the compilation


SEPARATE = {
    "again_inner.py": """
        from ancf2d._jit import njit

        @njit(cache=True, separate=True)
        def inner(x):
            return x + 1.0
    """,
    "again_outer.py": """
        from ancf2d._jit import njit
        from again_inner import inner

        @njit(cache=True)
        def outer(x):
            return 2.0 * inner(x)
    """,
}

SHIFTED = """
import json, sys
from ancf2d._jit import njit
for k in range(int(sys.argv[1])):  # uncached compilations first: other symbols' numbers
    njit(lambda x: x + 1)(k)
import again_outer
value = again_outer.outer(1.0)
print(json.dumps({"value": value, "hits": sum(again_outer.outer.stats.cache_hits.values())}))
"""


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
@pytest.mark.parametrize("entries", ["1", "0"], ids=["stored entries", "numba's loader"])
def test_a_cached_caller_of_a_separate_callee_compiled_again_is_compiled_again(tmp_path,
                                                                                entries):
    """A separate callee compiled again from the same source (its cache lost or found stale)
    gets symbols numbered in the process that compiles it: a cached caller that linked it
    would abort the process ("LLVM ERROR: Symbol not found") or read one environment for
    another; it is compiled again instead."""
    run = _runner(tmp_path, SEPARATE, SHIFTED, ANCF2D_NUMBA_ENTRIES=entries)
    assert run(0) == {"value": 4.0, "hits": 0}
    assert run(0)["value"] == 4.0  # from the cache
    for path in (tmp_path / "__pycache__").glob("again_inner.*.nb[ic]"):
        path.unlink()  # the callee's cache lost: compiled again, its symbols numbered anew
    assert run(5) == {"value": 4.0, "hits": 0}
    assert run(0)["value"] == 4.0


def test_the_packages_code_is_not_stale_for_a_newer_module_outside_it(tmp_path, monkeypatch):
    """The package's compiled code calls no compiled function of another module (a test's, a
    user's): such a module edited after the package's code was cached makes code outside the
    package stale, not the package's."""
    newer = tmp_path / "user_module.py"
    newer.write_text("x = 1\n")
    monkeypatch.setitem(_jit._COMPILED_MODULES, "user_module", str(newer))
    monkeypatch.setattr(_jit, "_NEWEST", {})
    edited = newer.stat().st_mtime_ns
    assert _jit._newest_compiled_source(within_package=False) == edited
    assert _jit._newest_compiled_source(within_package=True) < edited
