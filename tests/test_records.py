"""The solvers' counters (solvers.status.Record): compared by value, shown by their fields."""

import pickle

import pytest

from ancf2d.solvers.static import StaticStats


def test_counters_compare_by_value_show_their_fields_and_pickle():
    a, b = StaticStats(), StaticStats()
    assert a == b
    b.newton_iterations = 3
    assert a != b
    assert "newton_iterations=3" in repr(b) and repr(b).startswith("StaticStats(")
    assert pickle.loads(pickle.dumps(b)) == b
    with pytest.raises(TypeError):
        hash(a)  # mutable: unhashable, as a dataclass compared by value
    assert (a == object()) is False
