"""``track.gif``: top-down TinyRenderer frames of the physical run."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from dcte_sb3.tracker.limo import Limo
from dcte_sb3.world.grid import Cell

GIF_SIZE_PX, GIF_FOV_DEG = 320, 40
GIF_COLOURS = [(214, 39, 40), (31, 119, 180), (44, 160, 44), (255, 127, 14), (148, 103, 189), (140, 86, 75)]


class TopDownRenderer:
    """Captures a frame every ``1 / fps`` simulated seconds and writes them to ``path`` on :meth:`save`."""

    def __init__(self, client, rows: int, cols: int, cell_m: float, goals: Sequence[Cell], fps: float, path: Path):
        self._p = client
        self.rows, self.cols, self.cell = rows, cols, cell_m
        self.goals = tuple(goals)
        self.fps = fps
        self.path = path
        self._frames: list = []
        self._next_frame_s = 0.0

    def centre(self, cell: Cell) -> tuple[float, float]:
        return (cell[1] + 0.5) * self.cell, (self.rows - cell[0] - 0.5) * self.cell

    def capture_if_due(self, sim_time_s: float, step: int, robots: Sequence[Limo], remaining) -> None:
        if sim_time_s >= self._next_frame_s:
            self._frames.append(self._render(sim_time_s, step, robots, remaining))
            self._next_frame_s += 1 / self.fps

    def _render(self, sim_time_s: float, step: int, robots: Sequence[Limo], remaining):
        """A top-down TinyRenderer frame; robots are too small to see at map scale, so each gets
        a numbered disc drawn over its true position, with the rest of its plan as a line and a
        ring on its goal."""
        from PIL import Image, ImageDraw

        size = GIF_SIZE_PX
        half_extent = max(self.rows, self.cols) * self.cell / 2 * 1.05
        cx, cy = self.cols * self.cell / 2, self.rows * self.cell / 2
        height = half_extent / math.tan(math.radians(GIF_FOV_DEG / 2))
        view = self._p.computeViewMatrix([cx, cy, height], [cx, cy, 0], [0, 1, 0])
        projection = self._p.computeProjectionMatrixFOV(GIF_FOV_DEG, 1.0, height / 2, height * 2)
        _, _, rgba, _, _ = self._p.getCameraImage(size, size, view, projection, renderer=self._p.ER_TINY_RENDERER)
        image = Image.fromarray(np.asarray(rgba, dtype=np.uint8).reshape(size, size, 4)[:, :, :3])
        draw = ImageDraw.Draw(image)
        scale = size / (2 * half_extent)
        radius = max(4, round(0.3 * self.cell * scale))

        def pixel(x: float, y: float) -> tuple[float, float]:
            return size / 2 + (x - cx) * scale, size / 2 - (y - cy) * scale

        colours = [GIF_COLOURS[r % len(GIF_COLOURS)] for r in range(len(robots))]
        here = [pixel(*robot.pose()[:2]) for robot in robots]
        for colour, (px, py), path, goal in zip(colours, here, remaining, self.goals):
            draw.line([(px, py)] + [pixel(*self.centre(cell)) for cell in path], fill=colour, width=2)
            gx, gy = pixel(*self.centre(goal))
            draw.ellipse([gx - radius, gy - radius, gx + radius, gy + radius], outline=colour, width=2)
        for number, (colour, (px, py)) in enumerate(zip(colours, here), start=1):
            draw.ellipse([px - radius, py - radius, px + radius, py + radius], fill=colour, outline=(0, 0, 0))
            draw.text((px, py), str(number), fill=(255, 255, 255), anchor="mm")
        draw.text((4, 4), f"t = {sim_time_s:5.1f} s, step {step}", fill=(0, 0, 0))
        return image

    def save(self) -> None:
        if not self._frames:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._frames[0].save(
            self.path,
            save_all=True,
            append_images=self._frames[1:],
            duration=round(1000 / (4 * self.fps)),
            loop=0,
        )
