"""The resolver's training windows: generated maps, the canvas input, windows with a teacher."""

import numpy as np
import pytest

from dcte_sb3.envs import JointActionGridEnv, SpaceTimeReservations
from dcte_sb3.pretrain.windows import WindowFamilies, windows
from dcte_sb3.search.astar import shortest_path
from dcte_sb3.search.joint_states import fewest_steps_plan, fewest_steps_to_success, shortest_solution
from dcte_sb3.world.generated import maze_map, random_map, room_map
from dcte_sb3.world.grid import distance_map
from dcte_sb3.world.random_grid import largest_free_area


@pytest.mark.parametrize(
    "make", [lambda rng: room_map(20, 4, rng), lambda rng: maze_map(21, 2, rng), lambda rng: maze_map(16, 1, rng)]
)
def test_room_and_maze_maps_are_one_connected_free_area_and_repeat_for_a_seed(make):
    grid = make(np.random.default_rng(3))
    assert 0.1 < grid.mean() < 0.6
    assert largest_free_area(grid).sum() == (~grid).sum()
    assert np.array_equal(grid, make(np.random.default_rng(3)))
    assert not np.array_equal(grid, make(np.random.default_rng(4)))


def test_a_perfect_maze_has_one_way_between_any_two_cells():
    grid = maze_map(15, 1, np.random.default_rng(0))
    free = ~grid
    # a tree over the free cells: as many 4-neighbour links as cells, less one
    links = (free[1:, :] & free[:-1, :]).sum() + (free[:, 1:] & free[:, :-1]).sum()
    assert links == free.sum() - 1


def test_generated_maps_refuse_sizes_they_cannot_draw():
    with pytest.raises(ValueError, match="room_map needs"):
        room_map(4, 4, np.random.default_rng(0))
    with pytest.raises(ValueError, match="maze_map needs"):
        maze_map(3, 2, np.random.default_rng(0))
    with pytest.raises(ValueError, match="random_map needs"):
        random_map(10, 1.0, np.random.default_rng(0))


def test_a_shortest_path_with_ties_broken_at_random_is_as_short_as_the_distance():
    grid = random_map(16, 0.2, np.random.default_rng(1))
    cells = np.argwhere(largest_free_area(grid))
    start, goal = tuple(cells[0]), tuple(cells[-1])
    path = shortest_path(grid, start, goal, np.random.default_rng(0))
    assert len(path) - 1 == distance_map(grid, goal)[start]
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 and not grid[b] for a, b in zip(path, path[1:]))


def test_the_canvas_puts_the_window_in_the_middle_with_its_robots_goals_and_reservations():
    grid = np.zeros((3, 5), dtype=bool)
    grid[0, 0] = True
    reservations = SpaceTimeReservations.from_paths([[(2, 4), (2, 3), (2, 2)]], (3, 5))
    env = JointActionGridEnv(grid, [(1, 0), (1, 4)], [(1, 4), (1, 0)], observation="canvas", reservations=reservations)
    obs, _ = env.reset()
    assert obs.shape == env.observation_space.shape == (8 * 11 * 11 + 2,)
    channels = obs[:-2].reshape(8, 11, 11)
    offset = np.array([4, 3])  # (11 - 3) // 2, (11 - 5) // 2
    assert channels[0].sum() == 121 - 15 + 1 and channels[0][tuple(offset)] == 1.0
    for ahead, cell in enumerate([(2, 4), (2, 3), (2, 2)]):
        assert np.argwhere(channels[1 + ahead]).tolist() == [list(np.add(cell, offset))]
    assert np.argwhere(channels[4]).tolist() == [list(offset + (1, 0))]  # robot 1
    assert np.argwhere(channels[6]).tolist() == [list(offset + (1, 4))]  # robot 1's goal
    assert obs[-2] == 0.0 and obs[-1] == pytest.approx(env.max_episode_steps / 32)
    with pytest.raises(ValueError, match="holds maps up to 11 x 11 cells, got 3 x 12"):
        JointActionGridEnv(np.zeros((3, 12), dtype=bool), [(0, 0)], [(0, 11)], observation="canvas")


def test_windows_fit_the_canvas_their_teacher_solves_them_and_a_seed_repeats_them():
    families = WindowFamilies(sizes=(16,), robots=(10, 16))
    first = [window for _, window in zip(range(6), windows(0, families))]
    again = [window for _, window in zip(range(6), windows(0, families))]
    assert [w.teacher for w in first] == [w.teacher for w in again]
    for window in first:
        assert max(window.grid.shape) <= 11 and len(window.starts) == 2
        env = window.env()
        env.reset(seed=0)
        for action in window.teacher:
            _, _, _, _, info = env.step(action)
            assert not info["collided"].any()
        assert info["is_success"]


def test_the_search_from_a_later_state_finds_the_rest_of_the_way():
    window = next(windows(0, WindowFamilies(sizes=(16,), robots=(10, 16))))
    env = window.env()
    env.reset(seed=0)
    env.step(window.teacher[0])
    rest = fewest_steps_plan(window.env(), start=env.positions, elapsed=1)
    assert rest is not None and len(rest) == len(window.teacher) - 1


def test_the_layered_search_s_plan_is_as_short_as_the_env_stepping_search_s():
    for window in [w for _, w in zip(range(3), windows(5, WindowFamilies(sizes=(16,), robots=(10, 16))))]:
        plan = fewest_steps_plan(window.env())
        assert len(plan) == fewest_steps_to_success(window.env()) == len(shortest_solution(window.env()))
        env = window.env()
        env.reset(seed=0)
        for action in plan:
            _, _, _, _, info = env.step(action)
            assert not info["collided"].any()
        assert info["is_success"]
