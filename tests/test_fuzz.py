"""Property-based fuzzing of ``ancf2d run``: hostile scenes, mesh files and ``--set`` lines.

Every generated input must keep the contract of :mod:`_hostile`: exit 0, 2 or 3, one
``error:`` line on failure, no traceback, strict and finite JSON on success, no partial
output. Inputs start from small valid scenes (so that many of them solve, in well under a
second) and are mutated: leaves replaced by hostile values (huge or negative integers, 5e-324,
1e300, nan, inf, control characters, nesting), keys removed or added under odd names, numbers
scaled by powers of ten (valid but extreme scenes), the text cut or corrupted.

The CLI runs in-process (:func:`_hostile.run_cli`). A run still going after
:data:`TIME_LIMIT` s is interrupted by the harness (SIGINT through the CLI's own handler), which
must then also leave one line and no output. Hypothesis runs derandomized (a fixed seed) with
a small budget; ``pytest --fuzz-long`` runs many more examples and prints the counts.
"""

import copy
import json
import math
import os
import tempfile
from collections import Counter
from pathlib import Path

from _hostile import INTERRUPTED, check_contract, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

TIME_LIMIT = 3.0

#: Outcome counts per test (printed by conftest's terminal summary under --fuzz-long).
COUNTS: dict[str, Counter] = {}

# ------------------------------------------------------------------------ valid bases

_MATERIAL = {"E": 2.0e6, "nu": 0.3, "thickness": 0.01, "density": 1000.0}
_CLAMP = [{"on": "left", "fix": "clamp"}]
_TIP = {"tip": [0.5, 0.025]}

BASES = [
    {"title": "static 2432", "mesh": {"element": "2432", "rectangle": {
        "length": 0.5, "height": 0.05, "nx": 2, "ny": 1}}, "material": dict(_MATERIAL),
     "support": copy.deepcopy(_CLAMP),
     "load": [{"at": [0.5, 0.05], "force": [0.0, -0.0125]}, {"gravity": [0.0, -9.81]}],
     "analysis": {"type": "static", "load_steps": 2}, "probes": dict(_TIP)},
    {"mesh": {"element": "2312", "rectangle": {
        "length": 0.5, "height": 0.05, "nx": 2, "ny": 1}}, "material": dict(_MATERIAL),
     "support": copy.deepcopy(_CLAMP),
     "load": [{"on": "right", "traction": [0.0, -10.0]}],
     "analysis": {"type": "static"}, "probes": dict(_TIP)},
    {"mesh": {"element": "1222", "line": {"length": 1.0, "n": 3, "height": 0.05}},
     "material": dict(_MATERIAL), "support": copy.deepcopy(_CLAMP),
     "load": [{"at": [1.0, 0.0], "force": [0.0, -0.01]}],
     "analysis": {"type": "relaxation", "max_steps": 2000}, "probes": {"end": [1.0, 0.0]}},
    {"mesh": {"element": "2412", "rectangle": {
        "length": 0.5, "height": 0.1, "nx": 2, "ny": 1}}, "material": dict(_MATERIAL),
     "support": [{"at": [0.0, 0.05], "fix": "pin"}], "load": [{"gravity": [0.0, -9.81]}],
     "analysis": {"type": "dynamic", "integrator": "generalized-alpha", "t_end": 0.05,
                  "dt": 0.005, "output_dt": 0.01, "damping": 0.5},
     "probes": {"A": [0.5, 0.05]}},
    {"mesh": {"element": "2432", "rectangle": {
        "length": 0.5, "height": 0.1, "nx": 2, "ny": 1}}, "material": dict(_MATERIAL),
     "support": [{"at": [0.0, 0.05], "fix": "pin"}], "load": [{"gravity": [0.0, -9.81]}],
     "analysis": {"type": "dynamic", "integrator": "central-difference", "t_end": 0.004,
                  "dt": 2e-4, "output_dt": 0.002}, "probes": {"A": [0.5, 0.05]}},
    {"mesh": {"element": "2412", "rectangle": {
        "length": 0.5, "height": 0.1, "nx": 1, "ny": 1}}, "material": dict(_MATERIAL),
     "support": [{"at": [0.0, 0.05], "fix": "pin"}], "load": [{"gravity": [0.0, -9.81]}],
     "analysis": {"type": "dynamic", "integrator": "rk45", "t_end": 0.02, "output_dt": 0.01,
                  "rtol": 1e-4}, "probes": {"A": [0.5, 0.05]}},
]

# ------------------------------------------------------------------------ TOML text


def _toml_key(key):
    return json.dumps(str(key))  # a basic string: TOML's escapes are a superset of these


def toml_value(value):
    """Any of the generated values as TOML inline text (nan and inf included)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {toml_value(v)}" for k, v in value.items()) \
            + " }"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(type(value))


def toml_document(data):
    return "".join(f"{_toml_key(k)} = {toml_value(v)}\n" for k, v in data.items())


# ------------------------------------------------------------------------ strategies

ODD_TEXT = st.text(st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=12) | \
    st.sampled_from(["", "left", "right", "clamp", "pin", "x", "2432", "1222", "static",
                     "dynamic", "relaxation", "rk45", "bad\nkey", "\x00", "²", "٣", "\u2028"])
HUGE_INTS = st.sampled_from([0, -1, 1, 2, 3, 2**31, 2**53 + 1, 2**63, 2**64, 10**19, 10**300,
                             -(2**63)])
ODD_FLOATS = st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e-170, 1e-12, 1e12, 1e150, 1e300,
                              -1e300, float("nan"), float("inf"), float("-inf"), 0.5, -1.0])
SCALAR = st.one_of(HUGE_INTS, st.integers(-10**6, 10**6), ODD_FLOATS,
                   st.floats(allow_nan=True, allow_infinity=True), st.booleans(), ODD_TEXT)


def _nested(depth):
    inner = SCALAR
    for _ in range(depth):
        inner = st.lists(inner, max_size=2) | st.dictionaries(ODD_TEXT, inner, max_size=2)
    return inner


HOSTILE = st.one_of(SCALAR, st.lists(SCALAR, max_size=3), _nested(3),
                    st.integers(18, 40).map(lambda d: _deep(d)))


def _deep(depth):
    value = 1
    for _ in range(depth):
        value = [value]
    return value


def _paths(node, prefix=()):
    """Every (path, value) of a document: tables, arrays and leaves."""
    yield prefix, node
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from _paths(value, (*prefix, index))


def _get(node, path):
    for segment in path:
        node = node[segment]
    return node


@st.composite
def mutated_scene(draw):
    """A base scene with 1-4 mutations; returns (document, description)."""
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    steps = []
    for _ in range(draw(st.integers(1, 4))):
        paths = [p for p, _ in _paths(data) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, last = _get(data, path[:-1]), path[-1]
        op = draw(st.sampled_from(["replace", "replace", "scale", "scale", "delete", "add"]))
        value = _get(data, path)
        if op == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
            power = draw(st.integers(-320, 320))
            if isinstance(value, int):
                parent[last] = value * 10 ** min(max(power, 0), 30)
            else:
                scaled = value * 10.0**power if -308 < power < 308 else value * 1e300
                parent[last] = scaled
        elif op == "delete":
            del parent[last]
        elif op == "add" and isinstance(value, dict):
            value[draw(ODD_TEXT)] = draw(HOSTILE)
        else:
            parent[last] = draw(HOSTILE)
        steps.append(f"{op} {'.'.join(map(str, path))}")
    return data, steps


@st.composite
def corrupted_text(draw):
    """A valid scene's TOML text, cut or with a few characters changed."""
    text = toml_document(copy.deepcopy(draw(st.sampled_from(BASES))))
    for _ in range(draw(st.integers(1, 3))):
        if not text:
            break
        at = draw(st.integers(0, len(text) - 1))
        kind = draw(st.sampled_from(["cut", "insert", "replace"]))
        if kind == "cut":
            text = text[:at]
        elif kind == "insert":
            text = text[:at] + draw(st.text(max_size=4)) + text[at:]
        else:
            text = text[:at] + draw(st.sampled_from("[]{}=\"'.,\n0x-+e#\\")) + text[at + 1:]
    return text


# ------------------------------------------------------------------------ running


def _record(name, status, err):
    counts = COUNTS.setdefault(name, Counter())
    counts["runs"] += 1
    counts[f"exit {status}"] += 1
    if status == 3:
        counts["solver failures"] += 1


def _run_scene_text(name, text, extra=(), mesh_text=None, time_limit=TIME_LIMIT):
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        scene = folder / "scene.toml"
        scene.write_text(text, encoding="utf-8", errors="surrogatepass")
        if mesh_text is not None:
            (folder / "m.msh").write_text(mesh_text)
        out = folder / "out" / "r.json"
        vtk = folder / "out" / "vtk"
        status, stdout, err = run_cli(["run", scene, "--json", "-o", out, "--vtk", vtk, *extra],
                                      time_limit=time_limit)
        if status is None:  # the harness's alarm after the run had ended
            return None
        _record(name, status, err)
        results = check_contract(status, stdout, err, output=out, allow_interrupt=True)
        if status == INTERRUPTED:
            assert "interrupted by SIGINT" in err
        if status == 0:
            assert any(vtk.iterdir())
        else:  # nothing at all: not the files, not the folder the run would have created
            assert not (folder / "out").exists()
        return results


def test_the_bases_solve():
    """The fuzz bases are valid and solve (else the suite would only test rejections).

    First in the file: it also loads the compiled kernels before the time-limited runs.
    """
    for base in BASES:
        results = _run_scene_text("bases", toml_document(base), time_limit=None)
        assert results is not None and results["probes"]


_SETTINGS = dict(deadline=None, database=None, derandomize=True,
                 suppress_health_check=list(HealthCheck))
#: Examples per test: the loaded profile's (20 by default, 400 under --fuzz-long; conftest).
BUDGET = settings.default.max_examples


@settings(max_examples=BUDGET * 3 // 2, **_SETTINGS)
@given(mutated_scene())
def test_mutated_scenes_keep_the_contract(case):
    data, _steps = case
    _run_scene_text("mutated scenes", toml_document(data))


@settings(max_examples=BUDGET * 3 // 4, **_SETTINGS)
@given(corrupted_text())
def test_corrupted_scene_text_keeps_the_contract(text):
    _run_scene_text("corrupted text", text)


ODD_KEY = st.lists(st.one_of(ODD_TEXT, st.sampled_from(
    ["mesh", "load", "0", "1", "9", "support", "analysis", "type", "²", "-1", ""])),
    min_size=1, max_size=5).map(".".join)
SET_VALUE = st.one_of(
    st.integers(1, 6).map(str), st.floats(1e-3, 10.0).map(repr),  # plausible: many solve
    st.sampled_from(['"left"', '"right"', '"pin"', '"x"', '"static"', '"relaxation"',
                     '"dynamic"', '"rk45"', '"buckling"', '"arc-length"', "[0.5, 0.05]",
                     "[0.0, -1.0]", "2432", "2412"]),
    SCALAR.map(toml_value), ODD_TEXT, HOSTILE.map(toml_value))


@st.composite
def set_lines(draw):
    """A base scene and 1-3 ``--set`` lines, mostly on keys the base has (leaves)."""
    base = draw(st.sampled_from(range(len(BASES))))
    leaves = sorted(".".join(map(str, p)) for p, v in _paths(BASES[base])
                    if p and not isinstance(v, (dict, list)))
    lines = []
    for _ in range(draw(st.integers(1, 3))):
        key = draw(st.sampled_from(leaves) | st.sampled_from(leaves) | ODD_KEY)
        lines.append(f"{key}={draw(SET_VALUE)}")
    return base, lines


@settings(max_examples=BUDGET, **_SETTINGS)
@given(set_lines())
def test_set_lines_keep_the_contract(case):
    base, lines = case
    extra = [part for line in lines for part in ("--set", line)]
    _run_scene_text("--set lines", toml_document(BASES[base]), extra)


ODD_NAME = st.text(st.characters(codec="utf-8", exclude_categories=["Cs"],
                                 exclude_characters="/\x00"), max_size=8).filter(
    lambda name: name not in (".", ".."))
ARGS = st.lists(st.one_of(
    st.tuples(st.sampled_from(["--subdivide", "--size", "--field"]), ODD_TEXT),
    st.tuples(st.sampled_from(["--subdivide"]), st.integers(-3, 70).map(str)),
    st.tuples(st.sampled_from(["--vtk", "-o"]), ODD_NAME),
    st.tuples(st.sampled_from(["--bogus", "--json", "--", "-"]), st.just("")),
), max_size=3)


@settings(max_examples=BUDGET // 2, **_SETTINGS)
@given(ARGS, st.sampled_from(range(len(BASES))))
def test_command_line_arguments_keep_the_contract(args, base):
    """Odd option values and names (the run's own -o/--vtk come first and are overridden)."""
    extra = [part for flag, value in args for part in ((flag, value) if value else (flag,))]
    with tempfile.TemporaryDirectory() as folder:
        cwd = os.getcwd()
        os.chdir(folder)  # odd output names are relative: they land here
        try:
            scene = Path(folder) / "scene.toml"
            scene.write_text(toml_document(BASES[base]))
            status, out, err = run_cli(["run", scene, *extra], time_limit=TIME_LIMIT)
        finally:
            os.chdir(cwd)
        if status is None:
            return
        _record("arguments", status, err)
        check_contract(status, out, err, json_out=False, allow_interrupt=True)
        if status != 0:
            assert sorted(p.name for p in Path(folder).iterdir()) == ["scene.toml"]


# ------------------------------------------------------------------------ mesh files

_MESH_BASE = {"mesh": {"element": "2412", "file": "m.msh"}, "material": dict(_MATERIAL),
              "support": [{"at": [0.0, 0.0], "fix": "clamp"}, {"at": [0.0, 1.0], "fix": "pin"}],
              "load": [{"at": [1.0, 1.0], "force": [0.0, -1.0]}],
              "analysis": {"type": "static", "load_steps": 1}}

COORD = st.one_of(st.sampled_from([0.0, 0.5, 1.0]), ODD_FLOATS,
                  st.floats(-2, 3, allow_nan=False))


@st.composite
def mesh_file(draw):
    """A Gmsh 2.2 text: a unit square's grid with coordinates and cells perturbed or cut."""
    n = draw(st.integers(1, 3))
    points = [[i / n, j / n] for j in range(n + 1) for i in range(n + 1)]
    quads = [[j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1,
              (j + 1) * (n + 1) + i] for j in range(n) for i in range(n)]
    for _ in range(draw(st.integers(0, 3))):
        what = draw(st.sampled_from(["coord", "cell", "drop", "dup"]))
        if what == "coord":
            draw(st.sampled_from(points))[draw(st.integers(0, 1))] = draw(COORD)
        elif what == "cell":
            draw(st.sampled_from(quads))[draw(st.integers(0, 3))] = draw(
                st.integers(-2, len(points) + 2))
        elif what == "drop" and len(quads) > 1:
            quads.pop(draw(st.integers(0, len(quads) - 1)))
        elif what == "dup":
            quads.append(list(draw(st.sampled_from(quads))))
    lines = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", str(len(points))]
    lines += [f"{k + 1} {toml_value(float(x))} {toml_value(float(y))} 0"
              for k, (x, y) in enumerate(points)]
    lines += ["$EndNodes", "$Elements", str(len(quads))]
    lines += [f"{k + 1} 3 2 1 1 " + " ".join(str(v + 1) for v in q) for k, q in enumerate(quads)]
    lines += ["$EndElements"]
    if draw(st.booleans()):
        lines = lines[:draw(st.integers(0, len(lines)))]
    return "\n".join(lines) + "\n"


@settings(max_examples=BUDGET, **_SETTINGS)
@given(mesh_file())
def test_mesh_files_keep_the_contract(text):
    _run_scene_text("mesh files", toml_document(_MESH_BASE), mesh_text=text)
