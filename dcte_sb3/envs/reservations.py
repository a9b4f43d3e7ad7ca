"""Cells already taken by confirmed paths: the two forms the DCTE replanning stage uses.

* static cells: the paper turns a confirmed path, plus a safety margin around it, into obstacles
  (:func:`path_footprint` builds that mask; the envs take it as ``static_reserved``);
* space-time reservations: cell c is taken at step t (:class:`SpaceTimeReservations`), which also
  lets an env refuse a swap with a confirmed robot.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from dcte_sb3.world.grid import Cell, dilate

FREE = -1


@dataclass(frozen=True, eq=False)
class SpaceTimeReservations:
    """``holder[t, row, col]`` is the id of what holds that cell at step t, or ``-1``.

    Steps past the last layer look up the last layer: built from paths, that is where confirmed
    robots wait on their goals forever (the MAPF convention); built from cells, it is empty.
    """

    holder: np.ndarray

    def __post_init__(self) -> None:
        if self.holder.ndim != 3 or self.holder.shape[0] == 0:
            raise ValueError(f"holder must have shape (steps, rows, cols), got {self.holder.shape}")
        self.holder.flags.writeable = False

    @property
    def shape(self) -> tuple[int, int]:
        return self.holder.shape[1], self.holder.shape[2]

    @property
    def horizon(self) -> int:
        """Number of stored steps; later steps repeat the last one."""
        return self.holder.shape[0]

    @classmethod
    def from_paths(
        cls, paths: Sequence[Sequence[Cell]], shape: tuple[int, int], overlap: str = "raise"
    ) -> SpaceTimeReservations:
        """Reserve each path's cell at each step; path i is holder i; robots stay at their ends.

        :param overlap: what to do when two paths hold one cell at one step: ``raise`` a
            ``ValueError`` (confirmed paths never do), or ``keep_first`` (the earlier path holds
            it), for paths that are not all conflict-free yet.
        """
        if overlap not in ("raise", "keep_first"):
            raise ValueError(f"overlap must be 'raise' or 'keep_first', got {overlap!r}")
        if not paths or any(len(path) == 0 for path in paths):
            raise ValueError("from_paths needs at least one non-empty path")
        horizon = max(len(path) for path in paths)
        holder = np.full((horizon, *shape), FREE, dtype=np.int64)
        for index, path in enumerate(paths):
            cells = np.asarray(path, dtype=np.int64).reshape(-1, 2)
            padded = np.concatenate([cells, np.repeat(cells[-1:], horizon - len(cells), axis=0)])
            steps = np.arange(horizon)
            taken = holder[steps, padded[:, 0], padded[:, 1]]
            clash = taken != FREE
            if clash.any() and overlap == "raise":
                t = int(np.argmax(clash))
                raise ValueError(
                    f"confirmed paths {int(taken[t])} and {index} both hold cell {padded[t].tolist()} at step {t}"
                )
            free = ~clash
            holder[steps[free], padded[free, 0], padded[free, 1]] = index
        return cls(holder)

    @classmethod
    def from_cells(cls, reserved: Iterable[tuple[int, Cell]], shape: tuple[int, int]) -> SpaceTimeReservations:
        """Reserve single ``(t, (row, col))`` entries, each only at its own step.

        Entries get distinct holder ids, so a swap is never inferred between two of them.
        """
        entries = [(int(t), (int(cell[0]), int(cell[1]))) for t, cell in reserved]
        if any(t < 0 for t, _ in entries):
            raise ValueError("reservation steps must be non-negative")
        horizon = max((t for t, _ in entries), default=-1) + 2
        holder = np.full((horizon, *shape), FREE, dtype=np.int64)
        for index, (t, (row, col)) in enumerate(entries):
            holder[t, row, col] = index
        return cls(holder)

    def holders(self, t: int | np.ndarray, cells: np.ndarray) -> np.ndarray:
        """Holder id at step ``t`` of each cell, given by its flat index ``row * cols + col``
        (``t`` may be an array of steps that broadcasts against ``cells``)."""
        return self.holder.reshape(self.horizon, -1)[np.minimum(t, self.horizon - 1), cells]

    def conflicts(self, t: int | np.ndarray, old: np.ndarray, new: np.ndarray) -> np.ndarray:
        """Which robots moving ``old[i] -> new[i]`` (flat cell indices, as :meth:`holders`)
        during step ``t -> t+1`` hit a reservation.

        A vertex conflict is entering a cell held at ``t+1``; a swap conflict is trading cells
        with a holder that moves ``new[i] -> old[i]`` in the same step.
        """
        arriving = self.holders(t + 1, new)
        leaving_target = self.holders(t, new)
        swap = (old != new) & (leaving_target != FREE) & (leaving_target == self.holders(t + 1, old))
        return (arriving != FREE) | swap

    def layer(self, t: int) -> np.ndarray:
        """Bool mask of the cells held at step ``t``."""
        return self.holder[min(t, self.horizon - 1)] != FREE


def path_footprint(paths: Iterable[Sequence[Cell]], shape: tuple[int, int], margin: int = 0) -> np.ndarray:
    """Bool mask of every cell on the given paths, grown by ``margin`` cells (4-connected)."""
    if margin < 0:
        raise ValueError(f"margin must be non-negative, got {margin}")
    mask = np.zeros(shape, dtype=bool)
    for path in paths:
        cells = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        mask[cells[:, 0], cells[:, 1]] = True
    for _ in range(margin):
        mask = dilate(mask)
    return mask
