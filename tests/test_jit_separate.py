"""Separate compiled functions (``njit(separate=True)`` of :mod:`ancf2d._jit`): generated once,
called by their symbol from compiled callers, loaded before a cached caller, and a cached caller
compiled again once such a callee's source has changed."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import ancf2d
from ancf2d import _jit

SRC = str(Path(ancf2d.__file__).parent.parent)

MODULES = {
    # a separate callee; its return type is what the test changes
    "sep_inner.py": """
        from ancf2d._jit import njit

        @njit(cache=True, separate=True)
        def inner(x):
            return x + 1.0
    """,
    # a function linked as numba links (its library is loaded from the cache by a caller
    # compiled in a later process: it must still carry the requirement of ``inner``)
    "sep_middle.py": """
        from ancf2d._jit import njit
        from sep_inner import inner

        @njit(cache=True)
        def middle(x):
            return 3.0 * inner(x)
    """,
    "sep_outer.py": """
        from ancf2d._jit import njit
        from sep_inner import inner
        from sep_middle import middle

        @njit(cache=True)
        def outer(x):
            return inner(x) * 2

        @njit(cache=True)
        def through_middle(x):
            return middle(x) + 1.0
    """,
}

REPORT = """
import json, sys
import sep_inner, sep_middle, sep_outer
name = sys.argv[1]
function = getattr(sep_middle if name == "middle" else sep_outer, name)
value = function(1.0)
out = {"value": value, "type": type(value).__name__,
       "hits": sum(function.stats.cache_hits.values()),
       "misses": sum(function.stats.cache_misses.values())}
if name == "outer":
    library = function.overloads[function.signatures[0]].library
    defined = [f.name for f in library._final_module.functions if not f.is_declaration]
    inner_name = sep_inner.inner.overloads[sep_inner.inner.signatures[0]].fndesc.mangled_name
    out["inner_compiled_into_outer"] = inner_name in defined
print(json.dumps(out))
"""


@pytest.fixture
def modules(tmp_path):
    for name, text in MODULES.items():
        (tmp_path / name).write_text(textwrap.dedent(text))
    env = {key: value for key, value in os.environ.items() if not key.startswith("NUMBA_")}
    env.update(PYTHONPATH=os.pathsep.join([str(tmp_path), SRC]), PYTHONDONTWRITEBYTECODE="1")

    def run(name):
        done = subprocess.run([sys.executable, "-c", REPORT, name], env=env, cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    return tmp_path, run


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_a_separate_callee_is_called_not_compiled_in_and_loaded_first(modules):
    _, run = modules
    first = run("outer")
    assert first == {"value": 4.0, "type": "float", "hits": 0, "misses": 1,
                     "inner_compiled_into_outer": False}
    # a fresh process loads outer from the cache, inner before it (else its symbol would be
    # unresolved when the object code is loaded: LLVM would abort the process)
    again = run("outer")
    assert again["value"] == 4.0 and (again["hits"], again["misses"]) == (1, 0)


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_a_caller_is_compiled_again_when_a_separate_callees_source_changed(modules):
    folder, run = modules
    assert run("outer")["value"] == 4.0
    assert run("through_middle")["value"] == 7.0
    # the callee now returns an integer: a caller loaded as cached would call it with the old
    # return type (a float read where an integer is returned)
    source = folder / "sep_inner.py"
    source.write_text(source.read_text().replace("x + 1.0", "int(x) + 2"))
    changed = run("outer")
    assert (changed["value"], changed["type"]) == (6, "int")
    assert (changed["hits"], changed["misses"]) == (0, 1)
    # through a linked function of another file: its requirement is inherited
    assert run("through_middle") == {"value": 10.0, "type": "float", "hits": 0, "misses": 1}
    assert run("outer")["hits"] == 1  # and cached again


@pytest.mark.skipif(not _jit.CACHE, reason="needs numba's cache")
def test_a_linked_callee_loaded_from_the_cache_keeps_its_requirements(modules):
    _, run = modules
    assert run("middle") == {"value": 6.0, "type": "float", "hits": 0, "misses": 1}
    # compiled against middle as loaded from the cache (numba keeps no requirements on a
    # loaded library), then loaded itself: inner must be loaded before it
    assert run("through_middle")["misses"] == 1
    assert run("through_middle") == {"value": 7.0, "type": "float", "hits": 1, "misses": 0}
