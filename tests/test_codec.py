import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dcte_sb3.envs.codec import (
    decode_joint_action,
    decode_joint_actions,
    encode_joint_action,
    encode_joint_actions,
)


@st.composite
def joint_actions(draw):
    n = draw(st.integers(1, 6))
    return draw(st.lists(st.integers(0, 4), min_size=n, max_size=n))


@given(joint_actions())
def test_decode_inverts_encode(actions):
    index = encode_joint_action(actions)
    assert 0 <= index < 5 ** len(actions)
    assert decode_joint_action(index, len(actions)) == tuple(actions)


@given(st.integers(1, 6).flatmap(lambda n: st.tuples(st.just(n), st.integers(0, 5**n - 1))))
def test_encode_inverts_decode(case):
    n, index = case
    assert encode_joint_action(decode_joint_action(index, n)) == index


def test_robot_k_is_digit_k_minus_1():
    # robot 1 is the least significant digit, robot n the most significant (peeled first).
    assert encode_joint_action([1, 0, 0]) == 1
    assert encode_joint_action([0, 1, 0]) == 5
    assert encode_joint_action([0, 0, 1]) == 25
    assert encode_joint_action([4, 3, 2]) == 4 + 3 * 5 + 2 * 25
    assert decode_joint_action(124, 3) == (4, 4, 4)


def test_array_versions_match_scalar():
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 5, size=(200, 4))
    indices = encode_joint_actions(actions)
    assert indices.tolist() == [encode_joint_action(a) for a in actions.tolist()]
    np.testing.assert_array_equal(decode_joint_actions(indices, 4), actions)
    assert decode_joint_actions(np.arange(625).reshape(25, 25), 4).shape == (25, 25, 4)


@pytest.mark.parametrize(
    "call",
    [
        lambda: encode_joint_action([5]),
        lambda: encode_joint_action([-1, 0]),
        lambda: encode_joint_action([]),
        lambda: decode_joint_action(125, 3),
        lambda: decode_joint_action(-1, 3),
        lambda: decode_joint_action(0, 0),
        lambda: encode_joint_actions(np.array([[0, 5]])),
        lambda: decode_joint_actions(np.array([25]), 2),
        lambda: decode_joint_actions(np.array([-1]), 2),
    ],
)
def test_out_of_range_raises_value_error(call):
    with pytest.raises(ValueError):
        call()
