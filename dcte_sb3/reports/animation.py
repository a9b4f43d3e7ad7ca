"""``plan.gif``: the plan over time, one frame per time step, so that waits, passing manoeuvres and
the timing behind each collision area can be seen.

Frames are drawn straight into a palette image (no plotting library, no colour quantisation),
which keeps a run with 64 robots on a 64 x 64 map to a few seconds and a bounded file: the
longest side is at most ``max_side_px`` pixels, and in-between frames are added only while the
animation stays short.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from dcte_sb3.envs.rendering import ROBOT_COLOURS
from dcte_sb3.plans.conflicts import positions_over_time
from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.world.scenario import ObstacleEvent, Scenario

FREE, OBSTACLE, NEW_OBSTACLE, AREA, GRID_LINE, TEXT = range(6)
ROBOT_BASE = 8
N_COLOURS = len(ROBOT_COLOURS)
BASE_COLOURS = [(245, 245, 245), (60, 60, 60), (140, 80, 40), (250, 225, 120), (215, 215, 215), (0, 0, 0)]
#: Frames in all beyond which no in-between frames are drawn.
MAX_SMOOTH_FRAMES = 240


def _palette() -> list[int]:
    colours = BASE_COLOURS + [(0, 0, 0)] * (ROBOT_BASE - len(BASE_COLOURS))
    robots = [tuple(int(c) for c in colour) for colour in ROBOT_COLOURS]
    colours += robots
    colours += [tuple((c + 2 * 255) // 3 for c in colour) for colour in robots]  # their trails
    return [value for colour in colours for value in colour] + [0] * (768 - 3 * len(colours))


def animate_plan(
    scenario: Scenario,
    plan: Plan,
    areas: Sequence[CollisionArea],
    path: Path,
    events: Sequence[ObstacleEvent] = (),
    *,
    max_side_px: int = 480,
    substeps: int = 2,
    frame_ms: int = 250,
) -> Path:
    """Write ``plan`` as an animated GIF to ``path``: at least ``plan.horizon + 1`` frames.

    Robots move cell by cell and leave a trail in a lighter shade of their colour; each carries
    its number while cells are large enough to read it. A collision area is shaded from its
    ``t_start`` to its ``t_end``, and new obstacles appear at their step.
    """
    rows, cols = scenario.grid.shape
    cell = int(np.clip(max_side_px // max(rows, cols), 3, 32))
    horizon = plan.horizon
    if (horizon + 1) * substeps > MAX_SMOOTH_FRAMES:
        substeps = 1
    positions = positions_over_time(plan).astype(float)
    palette = _palette()
    frames = []
    trails = np.zeros((scenario.n_robots, rows, cols), dtype=bool)
    for step in range(horizon * substeps + 1):
        t, fraction = divmod(step, substeps)
        now = positions[t]
        trails[np.arange(scenario.n_robots), now[:, 0].astype(int), now[:, 1].astype(int)] = True
        here = now if fraction == 0 else now + (positions[t + 1] - now) * fraction / substeps
        frames.append(_frame(scenario, areas, events, trails, here, t, cell, palette))
    path = Path(path)
    frames[0].save(
        path,
        save_all=True,
        append_images=frames[1:],
        duration=[frame_ms // substeps] * (len(frames) - 1) + [4 * frame_ms],
        loop=0,
        optimize=False,
    )
    return path


def _frame(
    scenario: Scenario,
    areas: Sequence[CollisionArea],
    events: Sequence[ObstacleEvent],
    trails: np.ndarray,
    positions: np.ndarray,
    t: int,
    cell: int,
    palette: list[int],
) -> Image.Image:
    rows, cols = scenario.grid.shape
    cells = np.full((rows, cols), FREE, dtype=np.uint8)
    for area in areas:
        if area.t_start <= t <= area.t_end:
            cells[area.rows[0] : area.rows[1], area.cols[0] : area.cols[1]] = AREA
    for robot in range(scenario.n_robots):
        cells[trails[robot]] = ROBOT_BASE + N_COLOURS + robot % N_COLOURS
    cells[scenario.grid] = OBSTACLE
    for event in events:
        if event.t <= t:
            for row, col in event.cells:
                cells[row, col] = NEW_OBSTACLE
    pixels = cells.repeat(cell, axis=0).repeat(cell, axis=1)
    if cell >= 8:
        pixels[::cell, :] = np.where(pixels[::cell, :] == FREE, GRID_LINE, pixels[::cell, :])
        pixels[:, ::cell] = np.where(pixels[:, ::cell] == FREE, GRID_LINE, pixels[:, ::cell])
    image = Image.fromarray(pixels, mode="P")
    image.putpalette(palette)
    draw = ImageDraw.Draw(image)
    margin = max(1, cell // 8)
    for robot, spec in enumerate(scenario.robots):
        colour = ROBOT_BASE + robot % N_COLOURS
        goal_row, goal_col = spec.goal
        draw.rectangle(
            [
                goal_col * cell + margin,
                goal_row * cell + margin,
                (goal_col + 1) * cell - margin - 1,
                (goal_row + 1) * cell - margin - 1,
            ],
            outline=colour,
            width=max(1, cell // 10),
        )
    for robot, (row, col) in enumerate(positions):
        colour = ROBOT_BASE + robot % N_COLOURS
        left, top = col * cell + margin, row * cell + margin
        draw.ellipse([left, top, left + cell - 2 * margin - 1, top + cell - 2 * margin - 1], fill=colour, outline=TEXT)
        if cell >= 14:
            draw.text((left + cell / 2 - margin, top + cell / 2 - margin), str(robot + 1), fill=TEXT, anchor="mm")
    draw.text((2, 1), f"t={t}", fill=TEXT)
    return image
