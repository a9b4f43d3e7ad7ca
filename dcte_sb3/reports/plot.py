"""``plan.png``: the grid, obstacles, each robot's path in its own colour, starts, goals and the
collision areas shaded, in the manner of the DCTE paper's Figures 6 to 8."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from dcte_sb3.plans.plan import CollisionArea, Plan  # noqa: E402
from dcte_sb3.world.scenario import ObstacleEvent, Scenario  # noqa: E402


def plot_plan(
    scenario: Scenario,
    plan: Plan | None,
    areas: Sequence[CollisionArea],
    path: Path,
    events: Sequence[ObstacleEvent] = (),
    title: str | None = None,
) -> Path:
    rows, cols = scenario.grid.shape
    figure, axes = plt.subplots(figsize=(max(4.0, cols * 0.45), max(4.0, rows * 0.45)))
    axes.imshow(scenario.grid, cmap="Greys", vmin=0, vmax=1.4, origin="upper")
    for event in events:
        for row, col in event.cells:
            axes.add_patch(Rectangle((col - 0.5, row - 0.5), 1, 1, color="tab:brown", alpha=0.8))
    for area in areas:
        axes.add_patch(
            Rectangle(
                (area.cols[0] - 0.5, area.rows[0] - 0.5),
                area.cols[1] - area.cols[0],
                area.rows[1] - area.rows[0],
                color="gold",
                alpha=0.25,
            )
        )
    colours = plt.get_cmap("tab10")
    for robot, spec in enumerate(scenario.robots):
        colour = colours(robot % 10)
        if plan is not None:
            cells = np.array(plan.paths[robot])
            jitter = (robot - (scenario.n_robots - 1) / 2) * 0.08
            axes.plot(cells[:, 1] + jitter, cells[:, 0] + jitter, "-", color=colour, linewidth=2.2, alpha=0.9)
        axes.plot(spec.start[1], spec.start[0], "o", color=colour, markersize=11, markeredgecolor="black")
        axes.plot(spec.goal[1], spec.goal[0], "*", color=colour, markersize=15, markeredgecolor="black")
        axes.annotate(str(robot + 1), (spec.start[1], spec.start[0]), ha="center", va="center", fontsize=7)
    axes.set_xticks(range(cols))
    axes.set_yticks(range(rows))
    axes.set_xticks(np.arange(-0.5, cols), minor=True)
    axes.set_yticks(np.arange(-0.5, rows), minor=True)
    axes.grid(which="minor", color="lightgrey", linewidth=0.5)
    axes.tick_params(which="both", length=0, labelsize=6)
    axes.set_title(title or scenario.name, fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path
