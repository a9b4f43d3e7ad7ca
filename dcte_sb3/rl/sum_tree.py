"""A sum tree over a fixed number of non-negative priorities, vectorised with numpy.

The tree is two levels deep and wide: leaves in groups of ``GROUP`` under one node per group
holding the group's sum, and the root holding the total. A prefix-sum search takes the running
sums of the group nodes (one ``cumsum``), picks each value's group with one ``searchsorted`` and
its leaf with one ``cumsum`` over the chosen groups: a handful of numpy calls per batch, where a
deeper tree costs several per level. The running sums make the search grow with capacity /
GROUP, which SB3-sized buffers afford (``python benchmarks/per_overhead.py --part sumtree``:
about 25 us per batch of 32 on 20,000 leaves, 85 us on a million, on the project's machine).
"""

from __future__ import annotations

import numpy as np

GROUP = 64


class SumTree:
    """:param capacity: number of leaves (priorities), all zero at first."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        groups = -(-self.capacity // GROUP)
        self._leaves = np.zeros(groups * GROUP, dtype=np.float64)
        self._grouped = self._leaves.reshape(groups, GROUP)
        self._group_sums = np.zeros(groups, dtype=np.float64)
        self._total = 0.0

    @property
    def total(self) -> float:
        return self._total

    @property
    def priorities(self) -> np.ndarray:
        """Read-only view of the leaf priorities."""
        view = self._leaves[: self.capacity]
        view.flags.writeable = False
        return view

    def update(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """Set ``priorities`` at leaf ``indices``; for repeated indices the last value wins."""
        indices = self._check_indices(indices)
        priorities = np.broadcast_to(np.asarray(priorities, dtype=np.float64), indices.shape)
        if not np.isfinite(priorities).all() or (priorities < 0).any():
            raise ValueError("priorities must be finite and non-negative")
        self.write_last(indices, priorities)

    def write_last(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """:meth:`write` for int64 indices that may repeat with different priorities: the last
        of each index wins (numpy's repeated-index assignment leaves the winner undefined)."""
        unique, position = np.unique(indices[::-1], return_index=True)
        self.write(unique, priorities[len(indices) - 1 - position])

    def write(self, indices: np.ndarray, priorities: np.ndarray) -> None:
        """:meth:`update` without its checks, for callers whose indices are valid int64 and
        whose repeated indices carry equal priorities (a batch that sampled one transition twice)."""
        self._leaves[indices] = priorities
        groups = indices // GROUP
        # Sums are recomputed from the leaves rather than adjusted by deltas: no drift builds up.
        self._group_sums[groups] = self._grouped[groups].sum(axis=1)
        self._total = float(self._group_sums.sum())

    def find(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Leaf index whose prefix-sum interval ``[sum before, sum before + priority)`` holds each
        value, and that leaf's priority.

        Values are clipped into ``[0, total)``; leaves of zero priority are never returned while
        the total is positive.
        """
        if self._total <= 0.0:
            raise ValueError("cannot search a sum tree whose total is zero")
        values = np.clip(np.asarray(values, dtype=np.float64), 0.0, np.nextafter(self._total, 0.0)).ravel()
        bounds = np.cumsum(self._group_sums)
        groups = np.minimum(np.searchsorted(bounds, values, side="right"), len(bounds) - 1)
        values -= bounds[groups] - self._group_sums[groups]
        cumulative = self._grouped[groups].cumsum(axis=1)
        child = np.minimum((cumulative <= values[:, None]).sum(axis=1), GROUP - 1)
        leaves = groups * GROUP + child
        # Rounding can leave a value a hair past the last positive leaf; step back onto it.
        stray = self._leaves[leaves] <= 0.0
        if stray.any():
            positive = np.flatnonzero(self._leaves > 0.0)
            below = np.searchsorted(positive, leaves[stray], side="right") - 1
            leaves[stray] = positive[below.clip(min=0)]
        return leaves, self._leaves[leaves]

    def _check_indices(self, indices: np.ndarray) -> np.ndarray:
        indices = np.asarray(indices, dtype=np.int64).ravel()
        if indices.size and (indices.min() < 0 or indices.max() >= self.capacity):
            raise IndexError(f"sum tree indices must lie in 0..{self.capacity - 1}")
        return indices
