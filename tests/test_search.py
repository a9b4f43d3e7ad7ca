"""The numpy joint-state searches and plan checks against stepping the env itself."""

import numpy as np
import pytest

from dcte_sb3.deadline import Deadline, TimeLimitReached
from dcte_sb3.envs import JointActionGridEnv, SingleRobotGridEnv, SpaceTimeReservations
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.search.joint_rules import colliding_steps, is_valid_joint_plan, safe_actions
from dcte_sb3.search.joint_states import (
    SearchLimitReached,
    fewest_steps_to_success,
    lowest_cost_plan,
    lowest_sum_of_costs,
    shortest_solution,
)
from dcte_sb3.world.grid import MOVES


def random_env(
    rng: np.random.Generator, n_robots: int, first_on_goal: bool = False, held_goals: bool = False
) -> JointActionGridEnv | None:
    """A small random window: obstacles, often reservations, random options (robot 1 starting
    on its goal if ``first_on_goal``; with ``held_goals``, sometimes goals held to a step). The
    reference search steps the env once per state and joint action, so three robots get tiny
    windows."""
    rows, cols = (int(n) for n in rng.integers(2, 5 if n_robots < 3 else 4, size=2))
    grid = rng.random((rows, cols)) < 0.2
    free = np.argwhere(~grid)
    if len(free) < 2 * n_robots:
        return None
    pick = rng.choice(len(free), 2 * n_robots, replace=False)
    reservations = None
    if rng.random() < 0.6:
        holder = np.full((int(rng.integers(1, 6)), rows, cols), -1)
        for robot in range(int(rng.integers(1, 3))):
            # a confirmed robot's walk: it may trade cells with a robot of the env
            row, col = free[rng.integers(len(free))]
            for t in range(len(holder)):
                holder[t, row, col] = robot
                step = MOVES[rng.integers(len(MOVES))]
                if 0 <= row + step[0] < rows and 0 <= col + step[1] < cols and not grid[row + step[0], col + step[1]]:
                    row, col = row + step[0], col + step[1]
        reservations = SpaceTimeReservations(holder)
    goals = [tuple(free[i]) for i in pick[n_robots:]]
    if first_on_goal:
        goals[0] = tuple(free[pick[0]])
    try:
        return JointActionGridEnv(
            grid,
            [tuple(free[i]) for i in pick[:n_robots]],
            goals,
            reservations=reservations,
            park_at_goal=bool(rng.random() < 0.5),
            start_time=int(rng.integers(0, 3)),
            max_episode_steps=int(rng.integers(1, 10 if n_robots < 3 else 5)),
            # goals that count only once the reservations have left them for good
            final_goals=[bool(flag) for flag in rng.random(n_robots) < 0.3],
            # or only up to a step (a window's exit, held to the window's end)
            goals_held_to=[int(t) for t in rng.integers(0, 8, n_robots)] if held_goals and rng.random() < 0.4 else None,
        )
    except ValueError:  # a goal walled off from its start, or reserved for good
        return None


def test_the_layered_search_agrees_with_stepping_the_env_on_random_windows():
    rng = np.random.default_rng(0)
    cases = [random_env(rng, n_robots, held_goals=True) for n_robots in [1] * 40 + [2] * 60 + [3] * 20]
    envs = [env for env in cases if env is not None]
    outcomes = []
    for env in envs:
        solution = shortest_solution(env)
        expected = None if solution is None else len(solution)
        assert fewest_steps_to_success(env) == expected
        outcomes.append(expected)
    # the cases hold plans of several lengths and windows with none
    assert outcomes.count(None) >= 10 and len({n for n in outcomes if n is not None}) >= 4
    # and goals that count only after a reservation has passed them
    assert sum((env.goal_from > env.start_time).any() for env in envs) >= 3


def lowest_cost_by_stepping(env, rested=()) -> int | None:
    """Every collision-free episode of ``env``, by stepping it: the lowest sum of each robot's
    arrival on its goal for good (how a greedy rollout's cost is counted) at success, plus
    ``rested[i]`` for a robot i whose arrival is not at the start."""

    def cost(arrivals):
        return sum(arrivals) + sum(rested[i] for i, arrival in enumerate(arrivals) if rested and arrival > 0)

    env.reset(seed=0)
    if env.at_goal.all():
        return 0
    on_goal = (env.positions == env.goals).all(axis=1)
    start = (env.positions.tobytes(), env.at_goal.tobytes(), 0, tuple(0 if g else None for g in on_goal))
    seen, frontier, best = {start}, [start], None
    while frontier:
        positions, at_goal, steps, arrivals = frontier.pop()
        if steps >= env.max_episode_steps:
            continue
        for action in range(int(env.action_space.n)):
            env._restore(np.frombuffer(positions, dtype=np.int64), np.frombuffer(at_goal, dtype=bool), steps)
            _, _, _, _, info = env.step(action)
            if np.any(info["collided"]):
                continue
            on_goal = (env.positions == env.goals).all(axis=1)
            reached = tuple(
                (arrival if arrival is not None else steps + 1) if now else None
                for arrival, now in zip(arrivals, on_goal)
            )
            if info["is_success"]:
                best = cost(reached) if best is None else min(best, cost(reached))
                continue
            state = (env.positions.tobytes(), env.at_goal.tobytes(), steps + 1, reached)
            if state not in seen:
                seen.add(state)
                frontier.append(state)
    return best


def test_the_lowest_sum_of_costs_agrees_with_every_episode_stepped_on_random_windows():
    rng = np.random.default_rng(1)
    # the reference tells episodes apart by their robots' arrival steps too: pairs, short episodes
    cases = [random_env(rng, n_robots) for n_robots in [1] * 20 + [2] * 80]
    envs = [env for env in cases if env is not None and env.max_episode_steps <= 4]
    below_makespan_bound = 0
    for env in envs:
        expected = lowest_cost_by_stepping(env)
        assert lowest_sum_of_costs(env) == expected
        if expected is not None:
            below_makespan_bound += expected < env.n_robots * fewest_steps_to_success(env)
    # some windows' cheapest plan lets one robot finish early: not just the makespan times robots
    assert below_makespan_bound >= 3


def test_the_lowest_sum_of_costs_counts_a_robot_that_leaves_its_goal_with_its_rest_before():
    rng = np.random.default_rng(2)
    cases = [random_env(rng, 2, first_on_goal=True) for _ in range(240)]
    envs = [env for env in cases if env is not None and env.max_episode_steps <= 4]
    changed = 0
    for env in envs:
        rested = (5, 0)
        expected = lowest_cost_by_stepping(env, rested)
        assert lowest_sum_of_costs(env, rested=rested) == expected
        changed += expected is not None and expected != lowest_cost_by_stepping(env)
    # in some windows the cheapest plan moves robot 1 off its goal: there the rest counts
    assert len(envs) >= 20 and changed >= 3


def played(env, actions) -> tuple[list, bool]:
    """The positions of an episode of ``actions`` (cut at its end) and whether it succeeded
    without a collision."""
    env.reset(seed=0)
    positions, clean = [env.positions], True
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        positions.append(env.positions)
        clean &= not info["collided"].any()
        if terminated or truncated:
            return positions, clean and info["is_success"]
    return positions, False


def test_the_plan_check_accepts_exactly_the_episodes_that_succeed_without_collision():
    rng = np.random.default_rng(2)
    verdicts = []
    for env in (random_env(rng, n_robots) for n_robots in [1] * 30 + [2] * 60):
        if env is None:
            continue
        solution = shortest_solution(env)
        tries = [rng.integers(0, env.action_space.n, size=env.max_episode_steps) for _ in range(3)]
        for actions in tries + ([solution] if solution else []):
            positions, succeeded = played(env, actions)
            assert is_valid_joint_plan(env, positions) == succeeded
            verdicts.append(succeeded)
            if succeeded:
                jumped = [cells.copy() for cells in positions]
                jumped[1][0] = jumped[0][0] + (0, 2)  # two cells in one step
                assert not is_valid_joint_plan(env, jumped)
                assert not is_valid_joint_plan(env, positions[:-1])  # stops short of the goals
    assert verdicts.count(True) >= 15 and verdicts.count(False) >= 15


def test_the_step_check_flags_exactly_the_steps_the_env_reports_as_collisions():
    """Random walks that avoid walls, so robots meet each other and the reservations; each step
    is replayed in the env from the walk's own state, as if nothing had collided before it."""
    rng = np.random.default_rng(3)
    flagged = []
    for env in (random_env(rng, n_robots) for n_robots in [1] * 20 + [2] * 50 + [3] * 20):
        if env is None:
            continue
        env.reset(seed=0)
        moves = MOVES[[tuple(env.robot_moves(a)) for a in range(env.action_space.n)]]
        walk = [env.starts.copy()]
        expected = []
        for t in range(env.max_episode_steps):
            cells = walk[-1]
            inside = [a for a in range(env.action_space.n) if not env._walls[tuple((cells + moves[a] + 1).T)].any()]
            action = int(rng.choice(inside)) if inside and rng.random() < 0.9 else int(rng.integers(env.action_space.n))
            env._restore(cells, (cells == env.goals).all(axis=1), t)
            _, _, _, _, info = env.step(action)
            planned = cells + moves[action]  # a robot parked on its goal would not move
            expected.append(bool(info["collided"].any() or (env.positions != planned).any()))
            walk.append(planned)
            if env._walls[tuple((planned + 1).T)].any():
                break  # off the grid or on a wall: the walk ends there
        assert colliding_steps(env, walk).tolist() == expected
        flagged += expected
    assert sum(flagged) >= 30 and len(flagged) - sum(flagged) >= 30


def test_a_swap_in_a_dead_end_has_no_plan_however_long_the_episode():
    # Two robots in a one-cell corridor must trade places: impossible at any horizon. The search
    # stops when the reachable set stops growing, not after the episode's million steps.
    env = JointActionGridEnv(np.zeros((1, 3), dtype=bool), [(0, 0), (0, 2)], [(0, 2), (0, 0)], max_episode_steps=10**6)
    assert fewest_steps_to_success(env) is None


def test_a_robot_that_must_wait_for_a_reservation_to_pass():
    # Robot at (0, 0) to (0, 2); a confirmed robot holds (0, 1) at steps 1 to 3, then leaves.
    grid = np.zeros((1, 3), dtype=bool)
    holder = np.full((5, 1, 3), -1)
    holder[1:4, 0, 1] = 0
    reservations = SpaceTimeReservations(holder)
    assert fewest_steps_to_success(SingleRobotGridEnv(grid, (0, 0), (0, 2))) == 2
    assert fewest_steps_to_success(JointActionGridEnv(grid, [(0, 0)], [(0, 2)], reservations=reservations)) == 5
    # the single-robot env has no stop action, and each of its moves at t = 0 collides
    assert fewest_steps_to_success(SingleRobotGridEnv(grid, (0, 0), (0, 2), reservations=reservations)) is None


def test_a_search_past_its_state_limit_decides_nothing():
    env = JointActionGridEnv(np.zeros((6, 6), dtype=bool), [(0, 0), (5, 5)], [(5, 5), (0, 0)])
    assert fewest_steps_to_success(env) == 10
    with pytest.raises(SearchLimitReached, match="more than 20 joint states"):
        fewest_steps_to_success(env, max_states=20)


@pytest.mark.parametrize("search", [fewest_steps_to_success, lowest_sum_of_costs])
def test_a_search_keeps_to_the_runs_deadline_between_its_steps(search, deadline_after_checks):
    # two robots trading corners: ten layers of joint states, each a chunk the deadline is checked before
    env = JointActionGridEnv(np.zeros((6, 6), dtype=bool), [(0, 0), (5, 5)], [(5, 5), (0, 0)])
    unlimited = deadline_after_checks(10_000)
    expected = search(env, deadline=unlimited)
    assert expected == (10 if search is fewest_steps_to_success else 20)
    assert unlimited.checked >= 10
    cut = deadline_after_checks(3)
    with pytest.raises(TimeLimitReached, match="reached in an exhaustive search"):
        search(env, deadline=cut)
    assert cut.checked == 4
    assert search(env, deadline=Deadline.after(600)) == expected


def test_the_safe_actions_are_those_that_step_the_env_without_a_collision():
    rng = np.random.default_rng(3)
    envs = [env for env in (random_env(rng, n) for n in [2] * 60 + [3] * 20) if env is not None]
    checked = refused = 0
    for env in envs:
        env.reset(seed=0)
        safe = safe_actions(env)
        for _ in range(4):  # a few states along a random walk of the env
            allowed = safe()
            state = (env.positions, env.at_goal, env.t - env.start_time)
            for action in range(int(env.action_space.n)):
                env._restore(*state)
                _, _, _, _, info = env.step(action)
                assert allowed[action] == (not np.any(info["collided"])), (action, state)
                checked += 1
                refused += not allowed[action]
            env._restore(*state)
            _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
            if terminated or truncated:
                break
    assert checked > 1000 and refused > 100


def test_the_lowest_cost_plan_is_valid_and_costs_the_lowest_sum_of_costs():
    rng = np.random.default_rng(5)
    envs = [env for env in (random_env(rng, n) for n in [1] * 20 + [2] * 60 + [3] * 20) if env is not None]
    planned = 0
    for env in envs:
        plan = lowest_cost_plan(env)
        lowest = lowest_sum_of_costs(env)
        assert (plan is None) == (lowest is None)
        if plan is None:
            continue
        obs, info = env.reset(seed=0)
        positions = [info["positions"]]
        for action in plan:
            _, _, _, _, info = env.step(action)
            positions.append(info["positions"])
        rollout = GreedyRollout([[tuple(map(int, cell)) for cell in step] for step in positions], True, False)
        assert is_valid_joint_plan(env, positions) and rollout.cost == lowest
        planned += len(plan) > 0
    assert planned >= 20
