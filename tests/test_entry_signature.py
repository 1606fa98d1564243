"""The signature of call arguments (ancf2d._entries.signature), made without numba, that keys
the stored entries: equal signatures must mean equal numba types, or a stored entry would
misread its arguments."""

import itertools
from collections import namedtuple

import numba
import numpy as np
import pytest
from _scenes import BEAM_SCENE

from ancf2d import load_scene, problem_from_scene
from ancf2d._entries import signature

_Pair = namedtuple("_Pair", "a b")


class _Subclass(np.ndarray):
    pass


def _unaligned():
    raw = np.zeros(8 * 5 + 1, np.uint8)
    return np.frombuffer(raw.data, np.float64, count=5, offset=1)


def _readonly():
    x = np.arange(4.0)
    x.setflags(write=False)
    return x


def _values():
    matrix = np.arange(12.0).reshape(3, 4)
    return [
        np.zeros(3), np.ones(7), np.zeros(3, np.float32), np.zeros(3, np.int64),
        np.zeros(3, np.int32), np.zeros(3, bool), np.zeros(3, complex), np.zeros(3, ">f8"),
        np.zeros(()), matrix, np.asfortranarray(matrix), matrix[:, ::2], matrix[:, 1],
        matrix.T, np.zeros((2, 3, 4)), np.zeros((1, 5)), np.zeros((5, 1)), _readonly(),
        _unaligned(), True, False, 0, -3, 2**62, 1.5, 2j, None, np.float64(1.0),
        np.float32(1.0), np.int64(1), np.int32(1), np.bool_(True), (1, 2), (1, 2.0),
        (np.zeros(2), 1), (), _Pair(np.zeros(2), 1.0), _Pair(np.zeros(2), np.zeros(3)),
        _Pair(1, 2), (np.zeros(2), np.zeros(3)),
    ]


def test_equal_signatures_mean_equal_numba_types():
    values = _values()
    signatures = [signature((value,)) for value in values]
    assert all(s is not None for s in signatures)
    for (a, sa), (b, sb) in itertools.combinations(zip(values, signatures, strict=True), 2):
        if sa == sb:
            assert numba.typeof(a) == numba.typeof(b), (a, b)
    # and arrays of one type but other shapes and values share theirs
    assert signatures[0] == signatures[1]


def test_types_signatures_do_not_merge():
    """Arguments numba types differently have different signatures (the converse of the
    above, spelled out for the cases that matter to compiled code)."""
    matrix = np.arange(6.0).reshape(2, 3)
    distinct = [matrix, np.asfortranarray(matrix), matrix[:, ::2], _readonly(), np.zeros(3),
                np.zeros(3, np.int32), 1, 1.0, True, np.float32(1.0)]
    assert len({signature((v,)) for v in distinct}) == len(distinct)
    assert len({numba.typeof(v) for v in distinct}) == len(distinct)


@pytest.mark.parametrize("value", [
    [1.0, 2.0], {"a": 1}, "text", 2**64, np.zeros(2, dtype=[("x", float)]),
    np.zeros(2, object), np.zeros(2, "datetime64[s]"), np.zeros(3).view(_Subclass),
    np.zeros(3).view(np.recarray),
], ids=lambda value: type(value).__name__)
def test_arguments_it_does_not_know_have_none(value):
    """Then the caller types them through numba and no stored entry is used."""
    assert signature((1.0, value)) is None


def test_the_solvers_records_of_two_models_of_one_kind_share_a_signature(tmp_path):
    kernels = []
    for n in (3, 8):
        path = tmp_path / f"beam{n}.toml"
        path.write_text(BEAM_SCENE.replace("n = 4", f"n = {n}"))
        kernels.append(problem_from_scene(load_scene(path)).model.kernel)
    records = [kernel.element_arrays() for kernel in kernels]
    assert signature(records[:1]) == signature(records[1:])
    assert numba.typeof(records[0]) == numba.typeof(records[1])
    single = records[0]._replace(weights=records[0].weights.astype(np.float32))
    assert signature((single,)) != signature(records[:1])
    assert numba.typeof(single) != numba.typeof(records[0])
