"""plan.gif: a frame per time step, areas and new obstacles at their time, a bounded file."""

import numpy as np
from PIL import Image

from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.reports.animation import AREA, BASE_COLOURS, NEW_OBSTACLE, animate_plan
from dcte_sb3.search.astar import shortest_path
from dcte_sb3.world import load_scenario
from dcte_sb3.world.scenario import ObstacleEvent


def frames(path):
    with Image.open(path) as animation:
        images = []
        for index in range(animation.n_frames):
            animation.seek(index)
            images.append(np.array(animation.convert("RGB")))
        return images


def test_areas_are_shaded_while_open_and_new_obstacles_appear_at_their_step(tmp_path):
    scenario = load_scenario("paper3")
    plan = Plan(tuple(shortest_path(scenario.grid, r.start, r.goal) for r in scenario.robots))
    area = CollisionArea(robots=(0, 2), rows=(3, 6), cols=(3, 6), t_start=2, t_end=5, conflict_cells=((4, 4),))
    event = ObstacleEvent(t=6, cells=((0, 0),))
    path = animate_plan(scenario, plan, [area], tmp_path / "plan.gif", [event], substeps=1)
    images = frames(path)
    assert len(images) == plan.horizon + 1
    cell = images[0].shape[0] // scenario.grid.shape[0]
    corner_pixel = (3 * cell + cell // 2, 5 * cell + cell // 2)  # (row 3, col 5): in the area, off every path
    shaded = [t for t, image in enumerate(images) if tuple(image[corner_pixel]) == BASE_COLOURS[AREA]]
    assert shaded == [2, 3, 4, 5]
    blocked = [t for t, image in enumerate(images) if tuple(image[cell // 2, cell // 2]) == BASE_COLOURS[NEW_OBSTACLE]]
    assert blocked == list(range(6, plan.horizon + 1))


def test_in_between_frames_and_a_bounded_file_for_64_robots_on_64x64(tmp_path):
    scenario = load_scenario("paper3")
    plan = Plan(tuple(shortest_path(scenario.grid, r.start, r.goal) for r in scenario.robots))
    assert len(frames(animate_plan(scenario, plan, [], tmp_path / "smooth.gif", substeps=2))) == 2 * plan.horizon + 1

    scenario = load_scenario("movingai/room-64-64-8-even-1.scen", num_robots=64)
    plan = Plan(tuple(shortest_path(scenario.grid, r.start, r.goal) for r in scenario.robots))
    path = animate_plan(scenario, plan, [], tmp_path / "plan.gif")
    with Image.open(path) as animation:
        assert animation.n_frames >= plan.horizon + 1
        assert max(animation.size) <= 480
    assert path.stat().st_size < 4_000_000
