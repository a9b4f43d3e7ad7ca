"""A sum tree over a fixed number of non-negative priorities, vectorised with numpy.

Leaves hold the priorities; every inner node holds the sum of its two children, so the root is
the total and a prefix-sum search walks one path from the root. Batches are handled level by
level (one numpy operation per tree level), never with a Python loop per sample.
"""

from __future__ import annotations

import numpy as np


class SumTree:
    """:param capacity: number of leaves (priorities), all zero at first."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        self._first_leaf = 1 << max(self.capacity - 1, 0).bit_length()
        self._depth = self._first_leaf.bit_length() - 1
        # Node 1 is the root, node i has children 2i and 2i+1; index 0 is unused.
        self._nodes = np.zeros(2 * self._first_leaf, dtype=np.float64)

    @property
    def total(self) -> float:
        return float(self._nodes[1])

    @property
    def priorities(self) -> np.ndarray:
        """Read-only view of the leaf priorities."""
        view = self._nodes[self._first_leaf : self._first_leaf + self.capacity]
        view.flags.writeable = False
        return view

    def get(self, indices: np.ndarray) -> np.ndarray:
        return self._nodes[self._first_leaf + self._check_indices(indices)]

    def update(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """Set ``priorities`` at leaf ``indices``; for repeated indices the last value wins."""
        indices = self._check_indices(indices)
        priorities = np.broadcast_to(np.asarray(priorities, dtype=np.float64), indices.shape)
        if not np.isfinite(priorities).all() or (priorities < 0).any():
            raise ValueError("priorities must be finite and non-negative")
        # Keep the last occurrence of each index, so the write below is well defined.
        reversed_unique, position = np.unique(indices[::-1], return_index=True)
        last = len(indices) - 1 - position
        nodes = reversed_unique + self._first_leaf
        self._nodes[nodes] = priorities[last]
        # Recompute parents from their children instead of adding deltas: no drift builds up.
        for _ in range(self._depth):
            nodes = np.unique(nodes >> 1)
            self._nodes[nodes] = self._nodes[2 * nodes] + self._nodes[2 * nodes + 1]

    def find(self, values: np.ndarray) -> np.ndarray:
        """Leaf index whose prefix-sum interval ``[sum before, sum before + priority)`` holds each value.

        Values are clipped into ``[0, total)``; leaves of zero priority are never returned while
        the total is positive.
        """
        if self.total <= 0.0:
            raise ValueError("cannot search a sum tree whose total is zero")
        values = np.clip(np.asarray(values, dtype=np.float64), 0.0, np.nextafter(self.total, 0.0))
        nodes = np.ones(values.shape, dtype=np.int64)
        for _ in range(self._depth):
            left = 2 * nodes
            left_sum = self._nodes[left]
            go_right = values >= left_sum
            values = values - left_sum * go_right
            nodes = left + go_right
        leaves = nodes - self._first_leaf
        # Rounding can leave a value a hair past the last positive leaf; step back onto it.
        stray = (leaves >= self.capacity) | (self._nodes[nodes] <= 0.0)
        if stray.any():
            positive = np.flatnonzero(self.priorities > 0.0)
            below = np.searchsorted(positive, leaves[stray], side="right") - 1
            leaves[stray] = positive[below.clip(min=0)]
        return leaves

    def _check_indices(self, indices: np.ndarray) -> np.ndarray:
        indices = np.asarray(indices, dtype=np.int64).ravel()
        if indices.size and (indices.min() < 0 or indices.max() >= self.capacity):
            raise IndexError(f"sum tree indices must lie in 0..{self.capacity - 1}")
        return indices
