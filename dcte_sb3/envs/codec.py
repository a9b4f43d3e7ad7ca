"""The joint-action codec of the DCTE paper (its Algorithm 1).

A joint action of n robots with ``n_actions`` each is one integer: robot k (1-based) is the
base-``n_actions`` digit k-1, ``index = sum_k a_k * n_actions**(k-1)``. Robot n is the most
significant digit, which Algorithm 1 peels off first when it decodes.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

DEFAULT_N_ACTIONS = 5


def _check_base(n_actions: int) -> None:
    if n_actions < 1:
        raise ValueError(f"n_actions must be at least 1, got {n_actions}")


def encode_joint_action(actions: Sequence[int], n_actions: int = DEFAULT_N_ACTIONS) -> int:
    """Encode one action per robot (robot 1 first) as a joint-action index."""
    _check_base(n_actions)
    if len(actions) == 0:
        raise ValueError("a joint action needs at least one robot")
    index = 0
    for k, action in enumerate(actions):
        if not 0 <= int(action) < n_actions:
            raise ValueError(f"robot {k + 1} action {action} is outside 0..{n_actions - 1}")
        index += int(action) * n_actions**k
    return index


def decode_joint_action(index: int, n_robots: int, n_actions: int = DEFAULT_N_ACTIONS) -> tuple[int, ...]:
    """Decode a joint-action index into one action per robot (robot 1 first), as Algorithm 1 does."""
    _check_base(n_actions)
    if n_robots < 1:
        raise ValueError(f"n_robots must be at least 1, got {n_robots}")
    index = int(index)
    if not 0 <= index < n_actions**n_robots:
        raise ValueError(f"joint action {index} is outside 0..{n_actions**n_robots - 1} for {n_robots} robots")
    actions = [0] * n_robots
    for k in range(n_robots, 0, -1):
        place = n_actions ** (k - 1)
        actions[k - 1], index = divmod(index, place)
    return tuple(actions)


def encode_joint_actions(actions: np.ndarray, n_actions: int = DEFAULT_N_ACTIONS) -> np.ndarray:
    """Vectorised :func:`encode_joint_action`: ``actions[..., k]`` is robot k+1's action."""
    _check_base(n_actions)
    array = np.asarray(actions, dtype=np.int64)
    if array.ndim == 0 or array.shape[-1] == 0:
        raise ValueError("actions must have a last axis of one entry per robot")
    if array.size and (array.min() < 0 or array.max() >= n_actions):
        raise ValueError(f"actions must lie in 0..{n_actions - 1}")
    places = n_actions ** np.arange(array.shape[-1], dtype=np.int64)
    return array @ places


def decode_joint_actions(indices: np.ndarray, n_robots: int, n_actions: int = DEFAULT_N_ACTIONS) -> np.ndarray:
    """Vectorised :func:`decode_joint_action`: returns shape ``indices.shape + (n_robots,)``."""
    _check_base(n_actions)
    if n_robots < 1:
        raise ValueError(f"n_robots must be at least 1, got {n_robots}")
    array = np.asarray(indices, dtype=np.int64)
    if array.size and (array.min() < 0 or array.max() >= n_actions**n_robots):
        raise ValueError(f"joint actions must lie in 0..{n_actions**n_robots - 1} for {n_robots} robots")
    places = n_actions ** np.arange(n_robots, dtype=np.int64)
    return (array[..., None] // places) % n_actions
