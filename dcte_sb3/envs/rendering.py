"""How a grid env draws itself: ``ansi`` text and ``rgb_array`` images (Gymnasium's render modes)."""

from __future__ import annotations

import numpy as np

from dcte_sb3.envs.reservations import SpaceTimeReservations

CELL_PIXELS = 12
ROBOT_COLOURS = np.array(
    [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ],
    dtype=np.uint8,
)


def render_text(
    grid: np.ndarray,
    blocked: np.ndarray,
    reservations: SpaceTimeReservations | None,
    goals: np.ndarray,
    positions: np.ndarray,
    t: int,
) -> str:
    """The grid as text: ``@`` obstacle, ``x`` static reserved, ``r`` reserved at ``t``, ``*``
    goal, a digit per robot."""
    chars = np.where(grid, "@", ".").astype("<U1")
    chars[blocked & ~grid] = "x"
    if reservations is not None:
        chars[reservations.layer(t) & ~blocked] = "r"
    chars[goals[:, 0], goals[:, 1]] = "*"
    for robot, position in enumerate(positions):
        chars[tuple(position)] = str((robot + 1) % 10)
    return "\n".join("".join(row) for row in chars) + f"\nt={t}\n"


def render_image(grid: np.ndarray, blocked: np.ndarray, goals: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """The grid as an RGB image, ``CELL_PIXELS`` per cell: each robot and, paler, its goal in its colour."""
    image = np.where(grid[..., None], np.uint8(40), np.uint8(245)).repeat(3, axis=2).astype(np.uint8)
    image[blocked & ~grid] = (200, 200, 200)
    colours = ROBOT_COLOURS[np.arange(len(positions)) % len(ROBOT_COLOURS)]
    image[goals[:, 0], goals[:, 1]] = (colours.astype(np.int64) + 255) // 2
    image[positions[:, 0], positions[:, 1]] = colours
    return image.repeat(CELL_PIXELS, axis=0).repeat(CELL_PIXELS, axis=1)
