"""Stage 3 on a fixed dense window: a pair that must pass each other in a corridor, with another
robot's reservations in the window (benchmarks/stage3_windows.py runs it over seeds and variants)."""

import functools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.logger import configure
from stage3_cases import (
    AROUND_THE_WALL,
    DOWN,
    EAST,
    GRID,
    LANE_EAST,
    PARKED,
    RESTING,
    SIDING,
    UP,
    agent,
    corridor,
    joint,
    learns_nothing,
    replan_area,
    resting_and_passing,
)

from dcte_sb3 import PERDQN
from dcte_sb3.envs import JointActionGridEnv
from dcte_sb3.envs.codec import decode_joint_action
from dcte_sb3.envs.grid_world import RETURN_TO_START_REWARD
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import CollisionArea, Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.rl import callbacks
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.rl.callbacks import GreedyRollout
from dcte_sb3.rl.training import TrainingResult
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.joint_rules import is_valid_joint_plan
from dcte_sb3.search.joint_states import SearchLimitReached, lowest_sum_of_costs, shortest_solution
from dcte_sb3.stages.replan import (
    collision_area,
    replan_jointly,
    rested_on_goal,
    search,
    training,
    window_env,
    without_needless_waits,
)
from dcte_sb3.stages.replan.settings import JointReplanSettings
from dcte_sb3.world import load_scenario
from dcte_sb3.world.grid import STOP


def test_the_case_is_a_dense_window_with_reservations():
    problem, plan = corridor()
    conflicts = detect_conflicts(plan)
    assert [(c.kind, c.robots, c.t) for c in conflicts] == [("vertex", (0, 1), 3)]
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2)
    assert area.contains((1, 5)) and area.t_start <= 2 <= area.t_end  # robot 3 crosses inside it


@pytest.mark.slow
def test_the_tuned_joint_learner_moves_the_parked_robot_aside_within_a_small_budget():
    problem, plan = corridor()
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), RunContext(agent=agent(), seed=0))
    assert replan.segments is not None, replan.report.details["attempts"]
    attempt = replan.report.details["attempts"][0]
    # the search's, before training: robot 2's 4 steps, robot 1 back on its goal at step 3, and
    # the step it has rested there before the window (from t = 0 to t = 1)
    assert attempt["rested"] == [1, 0]
    assert (attempt["fewest_steps"], attempt["lowest_cost"]) == (4, 8) and attempt["cost"] >= 8
    assert replan.report.env_steps <= 2 * 15000
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments)
    assert detect_conflicts(spliced) == []  # robot 3 included
    assert (0, 3) in spliced.paths[0] and spliced.paths[0][-1] == (1, 3)  # aside into the siding, and back


def window_of(problem, plan, **joint_env):
    area = collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)
    _, options = joint_agent(agent(**joint_env))
    return window_env(problem, plan, area, options)


def test_exhaustive_search_finds_the_joint_plan_and_none_for_a_robot_parked_for_good():
    """The preset before froze parked robots: then no joint plan exists here at all."""
    problem, plan = corridor()
    solution = shortest_solution(window_of(problem, plan))
    # four steps: robot 1 up into the siding as robot 2 comes, and down once it has passed
    assert solution is not None and len(solution) == 4
    assert [decode_joint_action(action, 2)[0] for action in solution] == [UP, STOP, DOWN, STOP]
    assert shortest_solution(window_of(problem, plan, park_at_goal=True)) is None


@pytest.mark.parametrize("seeds_per_area", [1, 2])
def test_stage3_trains_on_no_area_the_search_proves_to_hold_no_joint_plan(seeds_per_area):
    problem, plan = corridor()
    context = RunContext(agent=agent(park_at_goal=True), seed=0)
    conflicts = detect_conflicts(plan)
    replan = replan_jointly(
        problem, plan, (0, 1), conflicts, context, max_areas=4, seeds_per_area=seeds_per_area, alone_attempts=0
    )
    attempts = replan.report.details["attempts"]
    assert replan.segments is None and replan.report.env_steps == 0
    # each area once, however many seeds a trained area gets: the search would say the same
    assert len(attempts) == 4 and all(a["fewest_steps"] is None and "not trained" in a["result"] for a in attempts)
    assert [a["t"] for a in attempts] == [[1, 5], [0, 6], [0, 7], [0, 8]]  # every one larger
    assert all(a["lowest_cost"] is None for a in attempts)
    assert replan.report.details["planner"] == "joint_per_dqn+search"


@pytest.mark.parametrize("max_areas, trainings", [(1, 0), (3, 1)], ids=["one area", "three areas"])
def test_an_area_without_a_joint_plan_is_no_attempt(max_areas, trainings):
    """At margin 0 the corridor's window has no joint env (both robots start on the conflict
    cell); at margin 1 it has a 2-step plan. One attempt goes to the first area that can train."""
    problem, plan = corridor()
    models = []
    context = RunContext(trainer=learns_nothing(models), agent=agent(), seed=0)
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        context,
        margin=0,
        max_attempts=1,
        max_areas=max_areas,
        alone_attempts=0,
    )
    attempts = replan.report.details["attempts"]
    assert replan.segments is None
    assert "no joint env" in attempts[0]["result"]
    assert len(models) == trainings and len(attempts) == 1 + trainings
    if trainings:
        assert attempts[1]["t"] == [2, 4] and attempts[1]["fewest_steps"] == 2  # margin 1
        assert attempts[1]["result"] == "no collision-free joint plan learned"
        assert "retry_model" not in attempts[1]  # the first training, though the second area


@pytest.mark.parametrize("setting", ["max_attempts", "max_areas", "seeds_per_area"])
def test_stage3_refuses_fewer_than_one_attempt_area_or_seed(setting):
    with pytest.raises(ValueError, match=f"{setting} must be at least 1, got 0"):
        JointReplanSettings(**{setting: 0, "alone_attempts": 0})


def test_a_group_is_not_held_to_the_paths_of_robots_it_conflicts_with():
    """The warehouse's stage-1 paths (seed 0): the cluster 1, 3, 5, 7, 8 is replanned a pair at a
    time, 7 and 8 first. Robot 1, heading for robot 8 along row 4, crosses robot 8's local goal
    just after the window ends. Held to robot 1's path as if it were confirmed, the window has no
    joint plan at all (and the learner failed three attempts on it); robot 1 is not confirmed, as
    it conflicts with robot 8, and without it the window has a 5-step joint plan."""
    from dcte_sb3.stages.replan import conflict_partners

    paths = json.loads((Path(__file__).parent / "data" / "warehouse_stage1_paths.json").read_text())
    plan = Plan.from_lists(paths)
    problem = PlanningProblem.from_scenario(load_scenario("warehouse"))
    conflicts = detect_conflicts(plan)
    group = (6, 7)
    assert conflict_partners(group, conflicts) == (0, 2, 4)
    area = collision_area(problem, plan, group, conflicts, margin=2)
    _, options = joint_agent(agent())
    assert shortest_solution(window_env(problem, plan, area, options)) is None
    solution = shortest_solution(window_env(problem, plan, area, options, unconfirmed=(0, 2, 4)))
    assert solution is not None and len(solution) == 5


def with_partner(partner):
    """The corridor with robot 3 on ``partner`` instead."""
    plan = Plan((PARKED, EAST, partner))
    problem = PlanningProblem(GRID, (PARKED[0], EAST[0], partner[0]), (PARKED[-1], EAST[-1], partner[-1]))
    return problem, plan


# Robot 3 comes down from above (1, 5) at t = 3, steps east, and swaps with robot 2 on its way
# back at t = 6, after the pair's window: the pair's plans that keep clear of it in the window
# take no more joint steps than those that do not.
PARTNER_PASSING = ((0, 5), (0, 5), (0, 5), (1, 5), (1, 6), (1, 6), (1, 5), (0, 5))
# Robot 3 crosses later, through (1, 5) at t = 5, where robot 2 then is: keeping clear of it
# takes a joint step more (5 against 4).
PARTNER_LATE = ((0, 5),) * 5 + ((1, 5), (2, 5))


def stop_before_training(monkeypatch):
    """``train_on_grid`` replaced: what it was given, and an error that ends the replanning."""
    seen = {}

    def no_training(make_env, make_model, **kwargs):
        seen["env"] = make_env()
        seen.update(kwargs)
        raise RuntimeError("stop here")

    monkeypatch.setattr(training, "train_on_grid", no_training)
    return seen


@pytest.mark.parametrize(
    "partner, replanned, confirm, held",
    [
        (PARTNER_PASSING, (), True, True),
        (PARTNER_PASSING, (2,), True, False),
        (PARTNER_PASSING, None, True, False),
        (PARTNER_PASSING, (), False, False),
        (PARTNER_LATE, (), True, False),
    ],
    ids=["idle", "replanned-elsewhere", "not-known", "switched-off", "idle-but-a-longer-plan"],
)
def test_a_group_is_held_to_the_path_of_a_partner_no_other_group_replans(
    monkeypatch, partner, replanned, confirm, held
):
    problem, plan = with_partner(partner)
    conflicts = detect_conflicts(plan)
    assert [c.robots for c in conflicts] == [(0, 1), (1, 2)]  # robot 3 is robot 2's partner only
    seen = stop_before_training(monkeypatch)
    context = RunContext(agent=agent(), seed=0)
    with pytest.raises(RuntimeError, match="stop here"):
        replan_jointly(problem, plan, (0, 1), conflicts, context, replanned=replanned, confirm_idle_partners=confirm)
    reservations = seen["env"].reservations
    assert (reservations is not None and bool((reservations.holder >= 0).any())) == held
    solution = shortest_solution(seen["env"])
    assert solution is not None and len(solution) == 4


def test_a_partner_that_leaves_no_joint_plan_is_left_out_though_no_other_group_replans_it(monkeypatch):
    """The warehouse pair of the test above with every partner idle: held to their paths its
    first area has no joint plan, so they are left out there, as before."""
    from dcte_sb3.world import load_scenario

    paths = json.loads((Path(__file__).parent / "data" / "warehouse_stage1_paths.json").read_text())
    plan = Plan.from_lists(paths)
    problem = PlanningProblem.from_scenario(load_scenario("warehouse"))
    seen = stop_before_training(monkeypatch)
    with pytest.raises(RuntimeError, match="stop here"):
        replan_jointly(
            problem,
            plan,
            (6, 7),
            detect_conflicts(plan),
            RunContext(agent=agent(), seed=0),
            replanned=(),
            confirm_idle_partners=True,
        )
    assert seen["tb_log_name"].endswith("attempt1")  # trained on the first area, not a larger one
    solution = shortest_solution(seen["env"])
    assert solution is not None and len(solution) == 5


# Two robots enter a one-cell corridor from above and below at t = 1 and run it east in step, to
# goals one cell apart: a vertex conflict at every step from 1 to 13.
LANE_ROWS = [".@@@@@@@@@@@@@", "..............", ".@@@@@@@@@@@@@"]
LANE = np.array([[cell == "@" for cell in row] for row in LANE_ROWS])


def in_step():
    plan = Plan((((0, 0),) + tuple((1, col) for col in range(14)), ((2, 0),) + tuple((1, col) for col in range(13))))
    problem = PlanningProblem(LANE, ((0, 0), (2, 0)), ((1, 13), (1, 12)))
    return problem, plan


def test_a_window_over_robots_in_step_is_cut_and_the_later_robot_ends_behind():
    problem, plan = in_step()
    conflicts = detect_conflicts(plan)
    assert [c.t for c in conflicts] == list(range(1, 14))
    whole = collision_area(problem, plan, (0, 1), conflicts, margin=2)
    assert (whole.t_start, whole.t_end, whole.ends) == (0, 15, ())
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2, max_conflict_steps=4)
    # conflicts 1..5, two steps either side; at t = 7 both robots are on (1, 6)
    assert (area.t_start, area.t_end) == (0, 7)
    assert area.ends == (7, 6) and area.robot_ends == (7, 6)
    assert area.cols[1] <= 9
    with pytest.raises(ValueError, match="one step in t_start..t_end"):
        CollisionArea(area.robots, area.rows, area.cols, area.t_start, area.t_end, area.conflict_cells, ends=(7, 8))
    _, options = joint_agent(agent())
    solution = shortest_solution(window_env(problem, plan, area, options))
    assert solution is not None and len(solution) == 7  # robot 2 waits one step and follows


@pytest.mark.slow
def test_the_joint_learner_puts_robots_in_step_one_behind_the_other():
    problem, plan = in_step()
    conflicts = detect_conflicts(plan)
    replan = replan_jointly(problem, plan, (0, 1), conflicts, RunContext(agent=agent(), seed=0))
    assert replan.segments is not None, replan.report.details["attempts"]
    assert replan.report.env_steps <= 15000
    solved = replan.report.details["attempts"][-1]
    assert 0 < solved["first_success_step"] <= solved["env_steps"]  # recorded for stage3_attempts.py
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    assert detect_conflicts(spliced) == []  # the whole route, not only the window
    assert [path[-1] for path in spliced.paths] == [(1, 13), (1, 12)]


def open_pair():
    """Two robots on the top and bottom rows of an open 3 x 3 grid, each two cells to its goal."""
    env = JointActionGridEnv(np.zeros((3, 3), dtype=bool), [(0, 0), (2, 0)], [(0, 2), (2, 2)], park_at_goal=False)
    # robot 1 waits two steps; robot 2 steps up and back (a loop) before it goes
    robot1 = [(0, 0), (0, 0), (0, 0), (0, 1), (0, 2)]
    robot2 = [(2, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
    return env, GreedyRollout(positions=[list(step) for step in zip(robot1, robot2)], success=True, collided=False)


def test_waits_and_loops_a_plan_does_not_need_are_dropped():
    env, rollout = open_pair()
    assert is_valid_joint_plan(env, rollout.positions) and rollout.cost == 8
    refined = without_needless_waits(env, rollout)
    assert is_valid_joint_plan(env, refined.positions)
    assert refined.cost == lowest_sum_of_costs(env) == 4
    assert refined.path(0) == [(0, 0), (0, 1), (0, 2)] and refined.path(1) == [(2, 0), (2, 1), (2, 2)]


def test_a_detour_the_plan_needs_is_kept():
    """The corridor's shortest joint plan: robot 1's step up into the siding and back is a loop,
    and dropping it would put it in robot 2's way."""
    problem, plan = corridor()
    env = window_of(problem, plan)
    solution = shortest_solution(env)
    env.reset(seed=0)
    positions = [[tuple(map(int, cell)) for cell in env.positions]]
    for action in solution:
        env.step(action)
        positions.append([tuple(map(int, cell)) for cell in env.positions])
    rollout = GreedyRollout(positions=positions, success=True, collided=False)
    refined = without_needless_waits(env, rollout)
    assert refined.positions == rollout.positions and refined.cost == 7
    row, col = env.goals[0]
    assert (row - 1, col) in refined.path(0)  # the siding above its goal


def test_a_training_stops_once_its_refined_plan_is_as_cheap_as_any(monkeypatch):
    env, rollout = open_pair()
    model = PERDQN("MlpPolicy", env, learning_starts=10**6)
    model.set_logger(configure(None, []))
    monkeypatch.setattr(callbacks, "greedy_rollout", lambda model, env: rollout)
    stops = {}
    for refine in (None, functools.partial(without_needless_waits, env)):
        callback = callbacks.GreedyPathCallback(env, check_freq=1, patience=2, lowest_cost=4, refine=refine)
        callback.init_callback(model)
        callback.num_timesteps = 1
        stops[refine is not None] = not callback._on_step()
        assert callback.best.cost == (4 if refine else 8)
    assert stops == {False: False, True: True}  # only the refined plan reaches the lowest cost


# stage 3 without the joint search: every part that needs it off (conf/pipeline/dcte_unassisted.yaml)
WITHOUT_SEARCH = dict(
    search_areas=False,
    alone_attempts=0,
    reroute_around_rest=False,
    unconfirm_blocker=False,
    initial_exploration_per_step=None,
    patience_above_lowest=None,
)


@pytest.mark.parametrize("search_areas, patience", [(True, 4), (False, 2)])
def test_a_training_whose_area_has_a_known_lowest_cost_gets_the_longer_patience(search_areas, patience):
    problem, plan = corridor()
    seen = {}

    def no_training(make_env, make_model, **kwargs):
        seen.update(kwargs)
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        settings = {} if search_areas else WITHOUT_SEARCH
        replan_jointly(
            problem,
            plan,
            (0, 1),
            detect_conflicts(plan),
            RunContext(trainer=no_training, agent=agent(), seed=0),
            **settings,
        )
    assert seen["patience"] == patience  # the agent's is 2
    assert seen["lowest_cost"] == (8 if search_areas else 4)  # the search's, or the shortest paths'


def test_a_negative_patience_above_the_lowest_cost_is_refused():
    with pytest.raises(ValueError, match="patience_above_lowest must be at least 0 or null, got -1"):
        JointReplanSettings(patience_above_lowest=-1)


def test_a_negative_number_of_steps_above_which_a_blocker_is_sought_is_refused():
    with pytest.raises(ValueError, match="blocker_above_steps must be at least 0 or null, got -2"):
        JointReplanSettings(blocker_above_steps=-2)


@pytest.mark.parametrize("count", [True, -1])
def test_stage3_refuses_a_number_of_more_partners_that_is_no_count(count):
    with pytest.raises(ValueError, match=f"reroute_more_partners must be a number of robots .*, got {count}"):
        JointReplanSettings(reroute_more_partners=count)


@pytest.mark.parametrize("steps", [0, -3, True])
def test_stage3_refuses_steps_per_partner_below_one(steps):
    with pytest.raises(ValueError, match=f"reroute_steps_per_partner must be .* at least 1 or null, got {steps}"):
        JointReplanSettings(reroute_steps_per_partner=steps)


def test_a_reward_for_stepping_off_a_rested_goal_is_refused():
    with pytest.raises(ValueError, match="rested_leave_reward must be at most 0, got 0.5"):
        JointReplanSettings(rested_leave_reward=0.5)


def test_a_reward_for_stepping_back_onto_the_window_start_is_refused():
    with pytest.raises(ValueError, match="rested_return_reward must be at most 0 or null, got 1"):
        JointReplanSettings(rested_return_reward=1)


def test_an_area_too_large_to_search_is_trained_on_with_the_shortest_paths_bound(monkeypatch):
    problem, plan = corridor()
    seen = {}

    def too_large(env, deadline=None):
        raise SearchLimitReached("more than 200000 joint states 9 steps in")

    def no_training(make_env, make_model, **kwargs):
        seen.update(kwargs)
        raise RuntimeError("stop here")

    monkeypatch.setattr(search, "fewest_steps_to_success", too_large)
    with pytest.raises(RuntimeError, match="stop here"):
        replan_jointly(
            problem, plan, (0, 1), detect_conflicts(plan), RunContext(trainer=no_training, agent=agent(), seed=0)
        )
    assert seen["lowest_cost"] == 4 and seen["patience"] == 2  # the shortest paths' bound, the agent's patience


def test_a_robot_resting_on_its_goal_costs_its_rest_when_it_steps_aside():
    problem, plan = resting_and_passing()
    area = collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)
    assert (area.t_start, area.t_end) == (9, 13)
    assert rested_on_goal(plan, area) == (8, 0)  # robot 1 since t = 1; robot 2 is not there yet
    _, options = joint_agent(agent())
    env = window_env(problem, plan, area, options)
    aside, around = joint(SIDING, LANE_EAST), joint(RESTING[-1:], AROUND_THE_WALL)
    assert is_valid_joint_plan(env, aside.positions) and is_valid_joint_plan(env, around.positions)
    assert (aside.cost, around.cost) == (7, 8)
    rested = replace(aside, rested=(8, 0)), replace(around, rested=(8, 0))
    assert (rested[0].cost, rested[1].cost) == (15, 8)  # robot 1's arrival at t = 12 counts
    assert lowest_sum_of_costs(env) == 7 and lowest_sum_of_costs(env, rested=(8, 0)) == 8


def test_stage3_judges_an_area_with_a_resting_robot_by_the_whole_plan(monkeypatch):
    """What the training of the area gets: the lowest cost with the rest, and a judge that
    prefers robot 2's loop to robot 1 stepping aside; without the rest the siding would win."""
    problem, plan = resting_and_passing()
    seen = {}

    def judged_training(make_env, make_model, **kwargs):
        seen.update(kwargs)
        env = make_env()
        model = PERDQN("MlpPolicy", env, learning_starts=10**6)
        model.set_logger(configure(None, []))
        callback = callbacks.GreedyPathCallback(env, check_freq=1, patience=2, lowest_cost=kwargs["lowest_cost"])
        callback.refine = kwargs["refine"]
        plans = iter([joint(SIDING, LANE_EAST), joint(RESTING[-1:], AROUND_THE_WALL)])
        monkeypatch.setattr(callbacks, "greedy_rollout", lambda model, env: next(plans))
        callback.init_callback(model)
        for step in (1, 2):
            callback.num_timesteps = step
            seen[f"goes on after check {step}"] = callback._on_step()
        return TrainingResult(model, callback.best, 2, 1, 0.0)

    replan = replan_jointly(
        problem, plan, (0, 1), detect_conflicts(plan), RunContext(trainer=judged_training, agent=agent(), seed=0)
    )
    attempt = replan.report.details["attempts"][0]
    assert (attempt["rested"], attempt["lowest_cost"], attempt["cost"]) == ([8, 0], 8, 8)
    # the siding is judged dearer than the loop, and the loop as cheap as any: training stops
    assert seen["lowest_cost"] == 8 and seen["goes on after check 1"] and not seen["goes on after check 2"]
    assert replan.segments[0] == (RESTING[-1],) * len(replan.segments[0])  # robot 1 never moves
    assert list(replan.segments[1]) == AROUND_THE_WALL


@pytest.mark.slow
def test_the_joint_learner_takes_the_passing_robot_around_the_robot_resting_on_its_goal():
    """Seeds 0 to 5 took the loop (cost 8) 4 times and the siding (15) twice, with the default
    rested_return_reward and with the paper's -1 alike (benchmarks/notes/2026-12-24-experiment-log.md); seed 1 is one of
    the four either way."""
    problem, plan = resting_and_passing()
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), RunContext(agent=agent(), seed=1))
    assert replan.segments is not None, replan.report.details["attempts"]
    attempt = replan.report.details["attempts"][-1]
    assert attempt["cost"] == attempt["lowest_cost"] == 8, attempt
    assert set(replan.segments[0]) == {RESTING[-1]}  # robot 1 never leaves its goal


@pytest.mark.parametrize(
    "case, stays, rewards",
    [(resting_and_passing, True, [-3.0, 0.0]), (corridor, False, None)],
    ids=["a loop around the resting robot", "a one-cell corridor"],
)
def test_stepping_off_a_rested_goal_is_held_against_the_learner_only_where_no_plan_needs_it(
    monkeypatch, case, stays, rewards
):
    """Around the wall, robot 2's loop is the cheapest plan and robot 1 stepping off its goal is
    penalised; in the corridor robot 1 must step into the siding, and is not."""
    problem, plan = case()
    seen = {}

    def no_training(make_env, make_model, **kwargs):
        seen["env"] = make_env()
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        replan_jointly(
            problem, plan, (0, 1), detect_conflicts(plan), RunContext(trainer=no_training, agent=agent(), seed=0)
        )
    rewards_given = seen["env"].leave_goal_rewards
    assert (None if rewards_given is None else rewards_given.tolist()) == rewards
    # held to its goal, the resting robot leaves the others to give way: no return penalty for them
    assert seen["env"].return_to_start_reward == (0.0 if stays else RETURN_TO_START_REWARD)
    record = {}
    search.search_area(window_of(problem, plan), record, 0, rested_on_goal(plan, replan_area(problem, plan)))
    assert record["resting_robots_stay"] is stays
