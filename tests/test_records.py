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


def test_the_status_enum_and_the_field_tuple_made_at_first_use_are_the_module_s():
    """``Status`` and ``Field`` are made where first asked for (their classes cost a fresh
    process's set-up): the same enum values as the plain codes, a named tuple that pickles."""
    from ancf2d import result
    from ancf2d.solvers import status

    assert [(s.name, int(s)) for s in status.Status] == [
        ("CONVERGED", status.CONVERGED), ("NOT_CONVERGED", status.NOT_CONVERGED),
        ("SINGULAR", status.SINGULAR), ("NON_FINITE", status.NON_FINITE),
        ("RUNNING", status.RUNNING)]
    assert status.Status is status.Status and status.Status.__module__ == status.__name__
    with pytest.raises(AttributeError):
        status.Nothing  # noqa: B018
    field = result.Field(1.0, 2.0, 3.0)
    assert field._fields == ("reference", "position", "displacement")
    assert pickle.loads(pickle.dumps(field)) == field and result.Field is result._field_class()
    with pytest.raises(AttributeError):
        result.Nothing  # noqa: B018
