import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gymnasium_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import dcte_sb3  # noqa: F401  (registers the env ids)
from dcte_sb3.envs import (
    JointActionGridEnv,
    SingleRobotGridEnv,
    SpaceTimeReservations,
    encode_joint_action,
    path_footprint,
    scenario_env,
)
from dcte_sb3.search.joint_states import fewest_steps_to_success

UP, DOWN, LEFT, RIGHT, STOP = range(5)


def joint(*actions):
    return encode_joint_action(actions)


def single(grid=None, start=(0, 0), goal=(0, 3), **options):
    grid = np.zeros((3, 4), dtype=bool) if grid is None else grid
    env = SingleRobotGridEnv(grid, start, goal, **options)
    env.reset(seed=0)
    return env


# --- spaces and checkers ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("observation", "time_feature"),
    [(o, t) for o in ("onehot", "relative", "window") for t in (False, True)] + [("cell", False)],
)
def test_envs_pass_gymnasium_and_sb3_checkers(paper3, observation, time_feature):
    options = {"observation": observation, "time_feature": time_feature, "reward_shaping": True}
    for env in (scenario_env(paper3, "single", 1, **options), scenario_env(paper3, "joint", [0, 2], **options)):
        gymnasium_check_env(env, skip_render_check=False)
        sb3_check_env(env, warn=True)


def test_registered_ids_make_the_envs(paper3):
    env = gym.make("dcte/SingleRobotGrid-v0", grid=paper3.grid, start=(0, 4), goal=(9, 4))
    assert isinstance(env.unwrapped, SingleRobotGridEnv) and env.action_space.n == 4
    env = gym.make("dcte/JointActionGrid-v0", grid=paper3.grid, starts=paper3.starts, goals=paper3.goals)
    assert isinstance(env.unwrapped, JointActionGridEnv) and env.action_space.n == 125


def test_observation_shapes(paper3):
    cells = paper3.grid.size
    assert scenario_env(paper3, "single", 0).observation_space.shape == (cells,)
    assert scenario_env(paper3, "joint").observation_space.shape == (3 * cells,)
    assert scenario_env(paper3, "joint", observation="relative").observation_space.shape == (6,)
    window = scenario_env(paper3, "joint", [0, 1], observation="window", observation_kwargs={"radius": 1})
    assert window.observation_space.shape == (2 * (3 * 9 + 2),)
    assert scenario_env(paper3, "single", 0, time_feature=True).observation_space.shape == (cells + 1,)


def test_relative_observation_is_goal_minus_position():
    env = single(observation="relative")
    obs, *_ = env.step(DOWN)
    np.testing.assert_allclose(obs, [(0 - 1) / 2, (3 - 0) / 3])


def test_onehot_marks_the_cell():
    env = single()
    obs, *_ = env.step(RIGHT)
    assert obs.sum() == 1 and obs[0 * 4 + 1] == 1


def test_window_sees_walls_robots_and_reservations():
    grid = np.zeros((3, 3), dtype=bool)
    grid[0, 1] = True
    reservations = SpaceTimeReservations.from_cells([(1, (1, 1))], grid.shape)
    env = JointActionGridEnv(
        grid,
        [(0, 0), (2, 0)],
        [(2, 2), (0, 2)],
        observation="window",
        observation_kwargs={"radius": 1},
        reservations=reservations,
    )
    obs, _ = env.reset(seed=0)
    window = obs[: 3 * 9].reshape(3, 3, 3)
    walls, robots, reserved = window
    # robot 1 at (0, 0): the row above and the column left are off the map; (0, 1) is an obstacle
    np.testing.assert_array_equal(walls, [[1, 1, 1], [1, 0, 1], [1, 0, 0]])
    assert robots.sum() == 0  # robot 2 at (2, 0) is outside robot 1's radius-1 window
    assert reserved[2, 2] == 1 and reserved.sum() == 1  # (1, 1) is reserved at step 1


def test_each_robots_window_shows_the_others_in_it_and_not_itself():
    holder = np.full((3, 5, 5), -1)
    holder[1, 0, 4] = 0  # reserved at step 1 only: what a step from t = 0 sees
    env = JointActionGridEnv(
        np.zeros((5, 5), dtype=bool),
        [(2, 2), (0, 0), (4, 3)],
        [(0, 4), (4, 0), (1, 1)],
        observation="window",
        reservations=SpaceTimeReservations(holder),
    )
    obs, _ = env.reset(seed=0)
    per_robot = obs.reshape(3, 3 * 25 + 2)[:, :-2].reshape(3, 3, 5, 5)
    # robot 1's window is the whole map: the others at (0, 0) and (4, 3), (0, 4) reserved
    walls, robots, reserved = per_robot[0]
    assert walls.sum() == 0 and reserved[0, 4] == 1 and reserved.sum() == 1
    assert sorted(zip(*np.nonzero(robots))) == [(0, 0), (4, 3)]
    # robot 2 at the corner: two rows and columns of map edge; robot 1 at its window's far corner
    walls, robots, reserved = per_robot[1]
    assert walls[:2].all() and walls[:, :2].all() and walls[2:, 2:].sum() == 0
    assert list(zip(*np.nonzero(robots))) == [(4, 4)] and reserved.sum() == 0
    # robot 3 sees robot 1 two rows up and one column left, and nothing reserved
    walls, robots, reserved = per_robot[2]
    assert list(zip(*np.nonzero(robots))) == [(0, 1)] and walls[3:].all() and walls[:, 4].all()


# --- rewards ---------------------------------------------------------------------------------
def test_free_move_is_zero_and_goal_is_plus_one():
    env = single()
    rewards = []
    for _ in range(3):
        _, reward, terminated, truncated, info = env.step(RIGHT)
        rewards.append(reward)
    assert rewards == [0.0, 0.0, 1.0]
    assert terminated and not truncated and info["is_success"]


@pytest.mark.parametrize(("start", "action"), [((0, 0), UP), ((0, 0), LEFT), ((2, 3), DOWN), ((2, 3), RIGHT)])
def test_map_edge_is_a_collision(start, action):
    env = single(start=start, goal=(1, 1))
    _, reward, terminated, _, info = env.step(action)
    assert reward == -1.0 and terminated and info["collided"].tolist() == [True]
    assert env.positions.tolist() == [list(start)]


def test_obstacle_is_a_collision_and_need_not_terminate():
    grid = np.zeros((3, 4), dtype=bool)
    grid[0, 1] = True
    env = single(grid, terminate_on_collision=False)
    _, reward, terminated, _, _ = env.step(RIGHT)
    assert reward == -1.0 and not terminated
    assert env.positions.tolist() == [[0, 0]]


def test_returning_to_start_is_minus_one():
    env = single()
    env.step(RIGHT)
    _, reward, terminated, _, _ = env.step(LEFT)
    assert reward == -1.0 and not terminated


def test_truncation_at_step_limit():
    env = single(max_episode_steps=3)
    results = [env.step(DOWN if i % 2 == 0 else UP) for i in range(3)]
    assert [r[3] for r in results] == [False, False, True]
    assert not any(r[2] for r in results)


def test_default_step_limit_scales_with_distance():
    assert single().max_episode_steps == 2 * 3 + 10


def test_exploring_starts_draw_free_cells_no_farther_from_the_goal_and_never_the_goal():
    grid = np.zeros((3, 4), dtype=bool)
    grid[1, 1:] = True
    grid[2, 2] = True  # (2, 3) is walled in: it cannot reach the goal
    # from (0, 2) the goal (2, 0) is 4 steps away; (0, 3) is 5
    env = SingleRobotGridEnv(grid, (0, 2), (2, 0), exploring_starts=1.0, observation="cell")
    reachable = {(0, 0), (0, 1), (0, 2), (1, 0), (2, 1)}
    drawn = set()
    for seed in range(100):
        observation, info = env.reset(seed=seed)
        drawn.add(tuple(env.starts[0]))
        row, col = env.starts[0]
        assert tuple(info["positions"][0]) == (row, col) and int(np.asarray(observation).ravel()[0]) == row * 4 + col
    assert drawn == reachable
    env.reset(seed=7)
    first = tuple(env.starts[0])
    env.reset(seed=7)
    assert tuple(env.starts[0]) == first  # the env's own generator draws them
    half = SingleRobotGridEnv(grid, (0, 2), (2, 0), exploring_starts=0.5)
    starts = []
    for seed in range(40):
        half.reset(seed=seed)
        starts.append(tuple(half.starts[0]))
    assert 5 < starts.count((0, 2)) < 35 and len(set(starts)) > 1
    assert {tuple(single().reset(seed=seed)[1]["positions"][0]) for seed in range(5)} == {(0, 0)}
    gymnasium_check_env(SingleRobotGridEnv(grid, (0, 0), (2, 0), exploring_starts=0.9))


@pytest.mark.parametrize("value", [-0.1, 1.5, True])
def test_exploring_starts_must_be_a_probability(value):
    with pytest.raises(ValueError, match="exploring_starts must be a probability in"):
        single(exploring_starts=value)


def test_exploring_starts_refuse_space_time_reservations():
    reservations = SpaceTimeReservations.from_paths([[(2, 2)]], (3, 4))
    with pytest.raises(ValueError, match="exploring_starts cannot be used with space-time reservations"):
        single(exploring_starts=0.5, reservations=reservations)


def test_reward_values_are_configurable():
    env = single(goal_reward=10.0, move_reward=-0.1)
    assert env.step(RIGHT)[1] == pytest.approx(-0.1)


# --- robot-robot collisions in the joint env -------------------------------------------------
def make_joint(starts, goals, shape=(3, 4), **options):
    env = JointActionGridEnv(np.zeros(shape, dtype=bool), starts, goals, **options)
    env.reset(seed=0)
    return env


def test_vertex_conflict():
    env = make_joint([(0, 0), (0, 2)], [(2, 0), (2, 2)])
    _, reward, terminated, _, info = env.step(joint(RIGHT, LEFT))  # both into (0, 1)
    assert reward == -2.0 and terminated
    assert info["collided"].tolist() == [True, True]
    assert env.positions.tolist() == [[0, 0], [0, 2]]


def test_swap_conflict():
    env = make_joint([(0, 0), (0, 1)], [(0, 3), (2, 0)])
    _, reward, terminated, _, info = env.step(joint(RIGHT, LEFT))
    assert reward == -2.0 and terminated and info["collided"].all()


def test_following_is_not_a_conflict():
    env = make_joint([(0, 0), (0, 1)], [(2, 3), (0, 3)])
    _, reward, terminated, _, info = env.step(joint(RIGHT, RIGHT))
    assert reward == 0.0 and not terminated and not info["collided"].any()


def test_undone_moves_cascade_without_termination():
    # robot 1 moves into robot 2's cell; robot 2 is blocked by the edge and stays; robot 3
    # moves into robot 1's old cell, so undoing robot 1 must also undo robot 3.
    env = make_joint([(0, 1), (0, 2), (1, 1)], [(2, 0), (2, 2), (2, 3)], terminate_on_collision=False)
    _, reward, terminated, _, info = env.step(joint(RIGHT, UP, UP))
    assert not terminated
    assert info["collided"].tolist() == [True, True, True]
    assert reward == -3.0
    assert env.positions.tolist() == [[0, 1], [0, 2], [1, 1]]


def test_robot_at_goal_stays_and_blocks():
    env = make_joint([(0, 0), (1, 2)], [(0, 1), (0, 3)])
    _, reward, terminated, _, info = env.step(joint(RIGHT, STOP))
    assert reward == 1.0 and env.at_goal.tolist() == [True, False]
    _, reward, *_ = env.step(joint(DOWN, STOP))  # robot 1 is parked: its move is ignored
    assert env.positions.tolist()[0] == [0, 1] and reward == 0.0
    _, reward, terminated, _, info = env.step(joint(STOP, LEFT))
    _, reward, terminated, _, info = env.step(joint(STOP, UP))  # robot 2 into the parked robot 1
    assert reward == -2.0 and terminated


def test_without_parking_a_robot_steps_off_its_goal_to_let_another_pass():
    # a one-cell-wide corridor with a niche at (0, 1): robot 1 sits on its goal (1, 1) in robot
    # 2's way; it steps into the niche, robot 2 passes, robot 1 comes back
    grid = np.array([[1, 0, 1, 1], [0, 0, 0, 0]], dtype=bool)
    env = JointActionGridEnv(grid, [(1, 1), (1, 0)], [(1, 1), (1, 3)], park_at_goal=False)
    env.reset(seed=0)
    assert env.at_goal.tolist() == [True, False]
    _, reward, terminated, *_ = env.step(joint(UP, STOP))
    assert reward == -1.0 and env.at_goal.tolist() == [False, False] and not terminated  # gave back its +1
    env.step(joint(STOP, RIGHT))
    env.step(joint(STOP, RIGHT))
    _, reward, terminated, _, info = env.step(joint(DOWN, RIGHT))
    assert reward == 2.0 and terminated and info["is_success"]
    assert env.positions.tolist() == [[1, 1], [1, 3]]
    # parked (the default), robot 1 cannot move, and robot 2 can never pass
    parked = JointActionGridEnv(grid, [(1, 1), (1, 0)], [(1, 1), (1, 3)])
    parked.reset(seed=0)
    parked.step(joint(UP, STOP))
    assert parked.positions.tolist()[0] == [1, 1]


def test_leaving_and_coming_back_to_the_goal_pays_nothing():
    env = JointActionGridEnv(np.zeros((2, 3), dtype=bool), [(0, 0), (1, 0)], [(0, 1), (1, 2)], park_at_goal=False)
    env.reset(seed=0)
    rewards = [env.step(joint(move, STOP))[1] for move in (RIGHT, RIGHT, LEFT, RIGHT, LEFT)]
    assert rewards == [1.0, -1.0, 1.0, -1.0, 1.0] and sum(rewards) == 1.0  # the goal's +1, once


def test_a_robot_given_a_leave_goal_reward_pays_it_each_time_it_steps_off_its_goal():
    grid = np.array([[1, 0, 1, 1], [0, 0, 0, 0]], dtype=bool)
    env = JointActionGridEnv(
        grid, [(1, 1), (1, 0)], [(1, 1), (1, 3)], park_at_goal=False, leave_goal_rewards=[-1.0, -5.0]
    )
    env.reset(seed=0)
    assert env.step(joint(UP, STOP))[1] == -2.0  # its goal's +1 back, and the -1 for leaving
    assert env.step(joint(DOWN, STOP))[1] == 1.0
    assert env.step(joint(UP, RIGHT))[1] == -2.0  # robot 2 has no goal to leave yet
    with pytest.raises(ValueError, match=r"leave_goal_rewards must give one reward per robot \(2\), got \[-1.0\]"):
        JointActionGridEnv(grid, [(1, 1), (1, 0)], [(1, 1), (1, 3)], park_at_goal=False, leave_goal_rewards=[-1.0])


def test_cell_observation_is_onehot_as_the_network_sees_it(paper3):
    import torch as th
    from stable_baselines3.common.preprocessing import preprocess_obs

    for make in (
        lambda o: scenario_env(paper3, "single", 1, observation=o),
        lambda o: scenario_env(paper3, "joint", [0, 2], observation=o),
    ):
        cell, onehot = make("cell"), make("onehot")
        observations = [cell.reset(seed=0)[0]], [onehot.reset(seed=0)[0]]
        for action in (1, 1, 3, 0):
            observations[0].append(cell.step(action)[0])
            observations[1].append(onehot.step(action)[0])
        seen = preprocess_obs(th.as_tensor(np.array(observations[0])), cell.observation_space)
        np.testing.assert_array_equal(seen.numpy(), np.array(observations[1]))
    assert scenario_env(paper3, "single", 0, observation="cell").observation_space == gym.spaces.Discrete(100)
    with pytest.raises(ValueError, match="no time feature"):
        scenario_env(paper3, "single", 0, observation="cell", time_feature=True)


def test_episode_ends_when_all_robots_arrive():
    env = make_joint([(0, 0), (2, 3)], [(0, 1), (2, 2)])
    _, reward, terminated, _, info = env.step(joint(RIGHT, LEFT))
    assert reward == 2.0 and terminated and info["is_success"]


def test_joint_return_to_start_counts_per_robot():
    env = make_joint([(0, 0), (2, 0)], [(0, 3), (2, 3)])
    env.step(joint(RIGHT, RIGHT))
    _, reward, *_ = env.step(joint(LEFT, LEFT))
    assert reward == -2.0


# --- reserved cells --------------------------------------------------------------------------
def test_static_reserved_cells_are_obstacles():
    env = single(static_reserved=[(0, 1)])
    _, reward, terminated, *_ = env.step(RIGHT)
    assert reward == -1.0 and terminated
    mask = np.zeros((3, 4), dtype=bool)
    mask[1, 0] = True
    env = single(static_reserved=mask)
    assert env.step(DOWN)[1] == -1.0


def test_space_time_reservation_blocks_only_its_step():
    reservations = SpaceTimeReservations.from_cells([(1, (0, 1))], (3, 4))
    env = single(reservations=reservations, terminate_on_collision=False)
    assert env.step(RIGHT)[1] == -1.0  # (0, 1) is taken at step 1
    assert env.step(RIGHT)[1] == 0.0  # at step 2 it is free again


def test_reservations_from_paths_block_swaps_and_parked_robots():
    confirmed = [[(0, 2), (0, 1), (0, 0)]]  # a confirmed robot going left along row 0
    reservations = SpaceTimeReservations.from_paths(confirmed, (3, 4))
    env = single(start=(0, 1), goal=(2, 3), reservations=reservations, terminate_on_collision=False)
    assert env.step(RIGHT)[1] == -1.0  # (0,1)->(0,2) while it goes (0,2)->(0,1): swap
    env = single(start=(1, 0), goal=(2, 3), reservations=reservations, start_time=5)
    _, reward, terminated, *_ = env.step(UP)  # it waits at (0, 0) forever after arriving
    assert reward == -1.0 and terminated


@pytest.mark.parametrize("terminate_on_hit", [False, True])
def test_a_reservation_that_runs_into_the_robot_ends_the_episode_only_if_asked(terminate_on_hit):
    confirmed = [[(0, 3), (0, 2), (0, 1)]]  # a confirmed robot going left along row 0, to (0, 1) at t = 2
    reservations = SpaceTimeReservations.from_paths(confirmed, (3, 4))
    options = {"reservations": reservations, "terminate_on_collision": False, "terminate_on_hit": terminate_on_hit}
    grid = np.zeros((3, 4), dtype=bool)
    env = JointActionGridEnv(grid, [(0, 1)], [(2, 3)], **options)
    env.reset(seed=0)
    assert env.step(STOP)[1:3] == (0.0, False)
    _, reward, terminated, _, info = env.step(STOP)  # it arrives in the robot's cell
    assert reward == -1.0 and info["collided"].tolist() == [True] and terminated == terminate_on_hit
    # a move into a cell it takes is undone, and that is all: the robot waits where it was
    blocked = JointActionGridEnv(grid, [(1, 1)], [(2, 3)], **options)
    blocked.reset(seed=0)
    blocked.step(STOP)
    _, reward, terminated, _, info = blocked.step(UP)
    assert reward == -1.0 and not terminated and blocked.positions.tolist() == [[1, 1]]


def test_start_time_aligns_with_reservations():
    reservations = SpaceTimeReservations.from_cells([(6, (0, 1))], (3, 4))
    assert single(reservations=reservations, start_time=5).step(RIGHT)[1] == -1.0
    assert single(reservations=reservations, start_time=0).step(RIGHT)[1] == 0.0


def test_a_final_goal_counts_only_once_no_reservation_crosses_it_again():
    # A corridor of three cells; a confirmed robot passes over the goal (0, 2) at step 3 only.
    grid = np.zeros((1, 3), dtype=bool)
    reservations = SpaceTimeReservations.from_cells([(3, (0, 2))], (1, 3))
    passing = JointActionGridEnv(grid, [(0, 0)], [(0, 2)], reservations=reservations)
    final = JointActionGridEnv(grid, [(0, 0)], [(0, 2)], reservations=reservations, final_goals=[True])
    assert passing.goal_from.tolist() == [0] and final.goal_from.tolist() == [4]
    # the episode must last until the goal is free for good, and then reach it
    assert final.max_episode_steps == passing.max_episode_steps + 4
    for env in (passing, final):
        env.reset(seed=0)
        env.step(RIGHT)
        _, reward, terminated, _, info = env.step(RIGHT)
        assert terminated is (env is passing) and info["is_success"] is (env is passing)
        assert reward == (1.0 if env is passing else 0.0)  # standing on it before then is no arrival
    assert fewest_steps_to_success(passing) == 2 and fewest_steps_to_success(final) == 4
    # it steps aside for the robot passing, and back: the goal reward once, at step 4
    rewards = [final.step(action)[1] for action in (LEFT, RIGHT)]
    assert rewards == [0.0, 1.0] and final.at_goal.all() and final.t == 4


def test_a_final_goal_reserved_for_good_is_refused():
    grid = np.zeros((1, 3), dtype=bool)
    parked = SpaceTimeReservations.from_paths([[(0, 1), (0, 2)]], (1, 3))
    with pytest.raises(ValueError, match=r"robot 1 goal \[0, 2\] is reserved for good"):
        JointActionGridEnv(grid, [(0, 0)], [(0, 2)], reservations=parked, final_goals=[True])
    with pytest.raises(ValueError, match="final_goals must give one flag per robot"):
        JointActionGridEnv(grid, [(0, 0)], [(0, 2)], reservations=parked, final_goals=[True, False])


def test_a_goal_held_to_a_step_counts_once_no_reservation_crosses_it_by_then():
    # A robot starting on its window exit (0, 1), held there to step 3: a confirmed robot passes
    # it at step 2, and again at step 5, after the hold. Counted from the start, the env is
    # solved at its reset; held, the robot must step aside for the pass at 2 and come back.
    grid = np.zeros((1, 3), dtype=bool)
    reservations = SpaceTimeReservations.from_cells([(2, (0, 1)), (5, (0, 1))], (1, 3))
    open_exit = JointActionGridEnv(grid, [(0, 1)], [(0, 1)], reservations=reservations)
    held = JointActionGridEnv(grid, [(0, 1)], [(0, 1)], reservations=reservations, goals_held_to=[3])
    assert open_exit.goal_from.tolist() == [0] and held.goal_from.tolist() == [3]
    assert open_exit.reset(seed=0)[1]["is_success"] and not held.reset(seed=0)[1]["is_success"]
    assert fewest_steps_to_success(held) == 3
    rewards = [held.step(action)[1] for action in (LEFT, STOP, RIGHT)]
    assert rewards == [0.0, 0.0, 1.0] and held.at_goal.all() and held.t == 3
    # held to a step past the reservations' horizon: the last pass counts, as for a final goal
    assert JointActionGridEnv(grid, [(0, 0)], [(0, 1)], reservations=reservations, goals_held_to=[99]).goal_from[0] == 6
    with pytest.raises(ValueError, match="goals_held_to must give one step per robot"):
        JointActionGridEnv(grid, [(0, 0)], [(0, 1)], reservations=reservations, goals_held_to=[1, 2])


def test_from_paths_rejects_conflicting_confirmed_paths_unless_told():
    paths = [[(0, 0), (0, 1)], [(0, 2), (0, 1)]]
    with pytest.raises(ValueError, match="both hold cell"):
        SpaceTimeReservations.from_paths(paths, (3, 4))
    kept = SpaceTimeReservations.from_paths(paths, (3, 4), overlap="keep_first")
    assert kept.holder[1, 0, 1] == 0 and kept.holder[0, 0, 2] == 1


def test_path_footprint_with_margin():
    mask = path_footprint([[(1, 1), (1, 2)]], (3, 4), margin=1)
    assert mask.sum() == 2 + 6
    assert mask[0, 1] and mask[1, 3] and not mask[0, 0]


# --- potential-based shaping -----------------------------------------------------------------
def test_exact_shaping_telescopes(paper3):
    """With shaping_gamma = gamma the discounted shaping sum is gamma**T * Phi(s_T) - Phi(s_0)."""
    gamma = 0.9
    env = scenario_env(paper3, "single", 0, reward_shaping=True, shaping_gamma=gamma)
    plain = scenario_env(paper3, "single", 0)
    env.reset(seed=0)
    plain.reset(seed=0)
    rng = np.random.default_rng(1)
    shaped_return = plain_return = 0.0
    discount = 1.0
    for _ in range(200):
        action = int(rng.integers(4))
        _, shaped, terminated, truncated, _ = env.step(action)
        _, unshaped, *_ = plain.step(action)
        shaped_return += discount * shaped
        plain_return += discount * unshaped
        discount *= gamma
        if terminated or truncated:
            break
    assert terminated  # a random walk on paper3 collides long before the step limit
    final_distance = env._distances[0][tuple(env.positions[0])]
    assert final_distance > 0  # it crashed: the crash keeps its cell's potential
    expected = discount * -final_distance - (-9)  # robot 1 starts 9 steps from its goal
    assert shaped_return - plain_return == pytest.approx(expected)


def test_progress_shaping_is_plus_minus_one_per_step(paper3):
    env = scenario_env(paper3, "single", 0, reward_shaping=True)
    env.reset(seed=0)
    assert env.step(DOWN)[1] == 1.0  # one step closer, free move
    env.reset(seed=0)
    assert env.step(RIGHT)[1] == -1.0  # one step farther
    env.reset(seed=0)
    _, reward, terminated, *_ = env.step(UP)  # off the map: -1, and no shaping gain
    assert reward == -1.0 and terminated


def test_shaping_in_the_joint_env_sums_over_robots(paper3):
    env = scenario_env(paper3, "joint", [0, 2], reward_shaping=True)
    env.reset(seed=0)
    # robot 1 down (closer), robot 3 up from (4, 0) (farther): +1 - 1
    assert env.step(joint(DOWN, UP))[1] == 0.0
    env.reset(seed=0)
    assert env.step(joint(DOWN, RIGHT))[1] == 2.0


# --- constructor errors ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"start": (5, 0)}, "robot 1 start .* out of bounds"),
        ({"goal": (1, 1)}, "robot 1 goal .* obstacle"),
        ({"observation": "pixels"}, "unknown observation 'pixels'"),
        ({"max_episode_steps": 0}, "max_episode_steps must be positive"),
        ({"render_mode": "human"}, "render_mode must be one of"),
        ({"static_reserved": [(9, 9)]}, "out of bounds"),
        ({"shaping_gamma": 0.0}, "shaping_gamma"),
    ],
)
def test_constructor_errors(kwargs, message):
    grid = np.zeros((3, 4), dtype=bool)
    grid[1, 1] = True
    arguments = {"start": (0, 0), "goal": (2, 3)} | kwargs
    with pytest.raises(ValueError, match=message):
        SingleRobotGridEnv(grid, **arguments)


def test_unreachable_goal_is_refused():
    grid = np.zeros((3, 3), dtype=bool)
    grid[:, 1] = True
    with pytest.raises(ValueError, match="unreachable"):
        SingleRobotGridEnv(grid, (0, 0), (0, 2))
    with pytest.raises(ValueError, match="share a start"):
        JointActionGridEnv(np.zeros((3, 3), dtype=bool), [(0, 0), (0, 0)], [(2, 2), (2, 1)])


def test_invalid_action_is_refused():
    with pytest.raises(ValueError, match="not in Discrete"):
        single().step(4)


def test_render_modes(paper3):
    text = scenario_env(paper3, "joint", render_mode="ansi")
    text.reset(seed=0)
    frame = text.render()
    assert frame.splitlines()[0] == "....1....." and "t=0" in frame
    image = scenario_env(paper3, "joint", render_mode="rgb_array")
    image.reset(seed=0)
    assert image.render().shape == (120, 120, 3)


def test_scenario_env_builds_every_kind_for_a_robot_subset(paper3):
    assert scenario_env(paper3, "single", 2).goals.tolist() == [list(paper3.robots[2].goal)]
    assert scenario_env(paper3, "joint", [0, 2]).action_space == gym.spaces.Discrete(25)
    parallel = scenario_env(paper3, "parallel", (1, 2), observation="cell")
    assert parallel.possible_agents == ["robot_1", "robot_2"]
    assert parallel.core.starts.tolist() == [list(paper3.robots[1].start), list(paper3.robots[2].start)]
    with pytest.raises(ValueError, match="unknown env kind 'pettingzoo'; choose one of single, joint, parallel"):
        scenario_env(paper3, "pettingzoo")
    with pytest.raises(ValueError, match="a single-robot env takes one robot, got 3"):
        scenario_env(paper3, "single")
    with pytest.raises(IndexError, match="has robots 0..2, not 3"):
        scenario_env(paper3, "joint", [0, 3])


def test_the_world_layer_does_not_import_the_envs():
    import ast
    from pathlib import Path

    for source in Path(dcte_sb3.__file__).parent.joinpath("world").rglob("*.py"):
        for node in ast.walk(ast.parse(source.read_text())):
            if isinstance(node, ast.ImportFrom | ast.Import):
                names = [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                assert not any(name.startswith("dcte_sb3.envs") for name in names), source
