import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcte_sb3.rl import SumTree

priorities = st.floats(0.0, 100.0, allow_nan=False, allow_infinity=False)


@st.composite
def tree_operations(draw):
    capacity = draw(st.integers(1, 40))
    updates = draw(
        st.lists(
            st.tuples(
                st.lists(st.integers(0, capacity - 1), min_size=1, max_size=8),
                st.lists(priorities, min_size=8, max_size=8),
            ),
            min_size=1,
            max_size=12,
        )
    )
    return capacity, updates


@settings(max_examples=200, deadline=None)
@given(tree_operations(), st.lists(st.floats(0.0, 1.0, exclude_max=True), min_size=1, max_size=20))
def test_sum_tree_matches_brute_force(operations, fractions):
    capacity, updates = operations
    tree = SumTree(capacity)
    reference = np.zeros(capacity)
    for indices, values in updates:
        values = values[: len(indices)]
        tree.update(np.array(indices), np.array(values))
        for index, value in zip(indices, values):  # last write wins, as documented
            reference[index] = value
        np.testing.assert_allclose(tree.priorities, reference)
        assert tree.total == pytest.approx(reference.sum(), rel=1e-12, abs=1e-12)
    if reference.sum() == 0:
        with pytest.raises(ValueError):
            tree.find(np.array([0.0]))
        return
    values = np.array(fractions) * reference.sum()
    found, found_priorities = tree.find(values)
    np.testing.assert_array_equal(found_priorities, reference[found])
    cumulative = np.cumsum(reference)
    expected = np.searchsorted(cumulative, values, side="right")
    # Within rounding of the prefix sums the found leaf is the brute-force one, and never empty.
    # Rounding is relative to the sums, so the tolerance is a tiny fraction of the total: a
    # fixed rtol would let a search skip whole leaves whose priority is small beside the total.
    assert (reference[found] > 0).all()
    tolerance = 1e-9 * reference.sum()
    bounds = np.concatenate([[0.0], cumulative])
    close = (np.abs(values - cumulative[np.clip(expected, 0, capacity - 1)]) <= tolerance) | (
        np.abs(values - bounds[np.clip(expected, 0, capacity)]) <= tolerance
    )
    assert ((found == expected) | close).all()


def test_find_never_returns_zero_priority_leaves():
    tree = SumTree(5)
    tree.update(np.array([1, 3]), np.array([2.0, 1.0]))
    values = np.linspace(0.0, tree.total, 1001)  # includes both ends
    found, _ = tree.find(values)
    assert set(found.tolist()) == {1, 3}


def test_non_power_of_two_capacity_and_int64_indices():
    tree = SumTree(3_000_001)
    index = np.array([3_000_000], dtype=np.int64)
    tree.update(index, np.array([5.0]))
    assert tree.total == 5.0
    found, priorities = tree.find(np.array([4.9]))
    assert found.tolist() == [3_000_000] and found.dtype == np.int64 and priorities.tolist() == [5.0]


@pytest.mark.parametrize(
    ("indices", "values", "error"),
    [([5], [1.0], IndexError), ([-1], [1.0], IndexError), ([0], [-1.0], ValueError), ([0], [np.nan], ValueError)],
)
def test_bad_updates(indices, values, error):
    with pytest.raises(error):
        SumTree(5).update(np.array(indices), np.array(values))
