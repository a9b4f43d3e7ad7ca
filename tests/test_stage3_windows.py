"""Stage 3 on a fixed dense window: a pair that must pass each other in a corridor, with another
robot's reservations in the window (benchmarks/stage3_windows.py runs it over seeds and variants)."""

import functools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.logger import configure

from dcte_sb3 import PERDQN
from dcte_sb3.config import load_group_config
from dcte_sb3.deadline import TimeLimitReached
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
from dcte_sb3.search.joint_states import (
    SearchLimitReached,
    fewest_steps_to_success,
    is_valid_joint_plan,
    lowest_sum_of_costs,
    shortest_solution,
)
from dcte_sb3.stages.replan import (
    collision_area,
    loop,
    replan_jointly,
    rested_on_goal,
    search,
    training,
    window_env,
    without_needless_waits,
)
from dcte_sb3.stages.replan.area import segment_cost, window_extra
from dcte_sb3.stages.replan.parts import reroute
from dcte_sb3.stages.replan.settings import JointReplanSettings
from dcte_sb3.world import load_scenario
from dcte_sb3.world.grid import STOP

# A one-cell corridor with a siding above (1, 3). Robot 1 sits on its goal (1, 3), right under
# the siding; robot 2 runs the corridor west to east through it; robot 3's confirmed path drops
# through (1, 5) at t = 2 and 3. Robot 1 must step into the siding and back while robot 2
# passes and keeps clear of robot 3.
ROWS = ["@@@.@.@", ".......", "@@@@@.@"]
UP, DOWN = 0, 1
GRID = np.array([[cell == "@" for cell in row] for row in ROWS])
PARKED = ((1, 3),)
EAST = tuple((1, col) for col in range(7))
CROSSING = ((0, 5), (0, 5), (1, 5), (2, 5))


def corridor():
    plan = Plan((PARKED, EAST, CROSSING))
    problem = PlanningProblem(GRID, (PARKED[0], EAST[0], CROSSING[0]), (PARKED[-1], EAST[-1], CROSSING[-1]))
    return problem, plan


def agent(**joint_env):
    preset = load_group_config("agent", "tuned")
    preset.joint_timesteps = 15000
    for key, value in joint_env.items():
        preset.joint_env[key] = value
    return preset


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


def learns_nothing(models=None, envs=None):
    """A ``train_on_grid`` that learns no plan, appending each training's model to ``models``
    and its env to ``envs``."""

    def training(make_env, make_model, **kwargs):
        env = make_env()
        if models is not None:
            models.append(make_model(env=env))
        if envs is not None:
            envs.append(env)
        return TrainingResult(None, None, 100, None, 0.0)

    return training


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


# A lane (row 1) with a siding above (0, 2) and, below, a loop around a wall. Robot 1 arrived on
# its goal (1, 2) at t = 1 and rests there; robot 2 waits at (1, 0) until t = 9 (as a spliced
# plan can) and then runs the lane east through robot 1's goal at t = 11. Inside the window
# robot 1 stepping into the siding and back (arrival 3, robot 2 in 4: 7) is cheaper than robot 2
# taking the loop (8); in the whole plan it is not, since robot 1 then arrives at t = 12, not 1.
LOOP_ROWS = ["@@.@@", ".....", ".@@@.", "....."]
LOOP = np.array([[cell == "@" for cell in row] for row in LOOP_ROWS])
RESTING = ((0, 2), (1, 2))
PASSING = ((1, 0),) * 10 + ((1, 1), (1, 2), (1, 3), (1, 4))
SIDING = [(1, 2), (0, 2), (0, 2), (1, 2), (1, 2)]
LANE_EAST = [(1, 0), (1, 1), (1, 2), (1, 3), (1, 4)]
AROUND_THE_WALL = [(1, 0), (2, 0), (3, 0), (3, 1), (3, 2), (3, 3), (3, 4), (2, 4), (1, 4)]


def resting_and_passing():
    plan = Plan((RESTING, PASSING))
    problem = PlanningProblem(LOOP, (RESTING[0], PASSING[0]), (RESTING[-1], PASSING[-1]))
    return problem, plan


def joint(*paths):
    horizon = max(len(path) for path in paths)
    padded = [list(path) + [path[-1]] * (horizon - len(path)) for path in paths]
    return GreedyRollout(positions=[list(step) for step in zip(*padded)], success=True, collided=False)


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


@pytest.mark.parametrize(
    "case, per_step, initial",
    [(corridor, None, 1.0), (corridor, 0.1, 0.4), (corridor, 0.5, 1.0), (resting_and_passing, 0.1, 1.0)],
    ids=["the agent's", "0.1 per step of 4", "at most the agent's", "a detour around a resting robot"],
)
def test_an_attempt_explores_from_a_rate_set_by_its_areas_shortest_plan(case, per_step, initial):
    problem, plan = case()
    seen = {}

    def build_only(make_env, make_model, **kwargs):
        seen["model"] = make_model(env=make_env())
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        replan_jointly(
            problem,
            plan,
            (0, 1),
            detect_conflicts(plan),
            RunContext(trainer=build_only, agent=agent(), seed=0),
            initial_exploration_per_step=per_step,
        )
    assert seen["model"].exploration_initial_eps == pytest.approx(initial)


def replan_area(problem, plan):
    return collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)


def test_after_an_attempt_with_the_leave_reward_learns_nothing_the_next_goes_without():
    problem, plan = resting_and_passing()
    given, returns = [], []

    def learns_nothing(make_env, make_model, **kwargs):
        env = make_env()
        given.append(None if env.leave_goal_rewards is None else env.leave_goal_rewards.tolist())
        returns.append(env.return_to_start_reward)
        return TrainingResult(None, None, 100, None, 0.0)

    context = RunContext(trainer=learns_nothing, agent=agent(), seed=0)
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), context, alone_attempts=0)
    assert replan.segments is None
    assert given == [[-3.0, 0.0], None, None]  # a plan that steps off is better than none
    assert returns == [0.0, RETURN_TO_START_REWARD, RETURN_TO_START_REWARD]
    assert [a.get("leave_goal_rewards") for a in replan.report.details["attempts"]] == [[-3.0, 0.0], None, None]


@pytest.mark.parametrize(
    "agent_section, stage_retry_model, retried",
    [
        ({"gradient_steps": 16}, None, {"gradient_steps": 16}),
        ({}, {"gradient_steps": 12}, {"gradient_steps": 12}),
        ({"gradient_steps": 16}, {"gradient_steps": 12}, {"gradient_steps": 12}),
        ({"gradient_steps": 16, "batch_size": 64}, None, {"gradient_steps": 16}),
    ],
    ids=["the agent's section", "the stage's retry_model", "the stage's over the agent's", "the stage's model over it"],
)
def test_the_attempts_after_a_training_that_learned_nothing_use_the_retry_model(
    monkeypatch, agent_section, stage_retry_model, retried
):
    problem, plan = corridor()
    models = []
    preset = agent()
    preset.joint_retry_model = agent_section
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        RunContext(trainer=learns_nothing(models), agent=preset, seed=0),
        model={"batch_size": 16},
        retry_model=stage_retry_model,
        alone_attempts=0,
    )
    assert replan.segments is None
    # over the stage's own model arguments, from the attempt after the first failed training
    first = int(preset.joint_model.gradient_steps)
    steps = retried["gradient_steps"]
    assert [(model.gradient_steps, model.batch_size) for model in models] == [(first, 16), (steps, 16), (steps, 16)]
    assert [a.get("retry_model") for a in replan.report.details["attempts"]] == [None, retried, retried]


def test_without_a_retry_model_every_attempt_trains_the_same_model():
    problem, plan = corridor()
    models = []
    preset = agent()
    preset.joint_retry_model = {}
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        RunContext(trainer=learns_nothing(models), agent=preset, seed=0),
        alone_attempts=0,
    )
    assert [model.gradient_steps for model in models] == [int(preset.joint_model.gradient_steps)] * 3
    assert all("retry_model" not in a for a in replan.report.details["attempts"])


@pytest.mark.parametrize("retry_model", [{"gradient_steps": 16}, {}], ids=["with the retry model", "alone"])
def test_the_joint_attempts_after_a_training_that_learned_nothing_take_the_retry_env(retry_model):
    problem, plan = corridor()
    envs = []
    preset = agent()
    preset.joint_retry_model = retry_model
    preset.joint_retry_env = {"terminate_on_hit": True}
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        RunContext(trainer=learns_nothing(envs=envs), agent=preset, seed=0),
        alone_attempts=1,
    )
    assert replan.segments is None
    attempts = replan.report.details["attempts"]
    # three joint attempts, then a robot alone: the alone env is the area's own
    assert [env.terminate_on_hit for env in envs] == [False, True, True, False]
    assert [a.get("retry_env") for a in attempts] == [
        None,
        {"terminate_on_hit": True},
        {"terminate_on_hit": True},
        None,
    ]
    assert "alone" in attempts[3]


def test_a_retry_model_that_is_not_a_mapping_is_refused():
    with pytest.raises(ValueError, match="retry_model must be a mapping"):
        JointReplanSettings(retry_model=16)


@pytest.mark.parametrize(
    "max_attempts, alone_attempts, robots", [(3, 1, [2, 2, 2, 1]), (3, 0, [2, 2, 2]), (0, 2, [1, 1])]
)
def test_once_the_joint_trainings_are_spent_the_robot_with_a_plan_alone_replans_alone(
    monkeypatch, max_attempts, alone_attempts, robots
):
    """In the corridor, robot 2 alone has no plan past robot 1 resting on its goal; robot 1 alone
    does, with robot 2 held to its path: into the siding and back once robot 2 has passed."""
    problem, plan = corridor()
    envs = []
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        RunContext(trainer=learns_nothing(envs=envs), agent=agent(), seed=0),
        max_attempts=max_attempts,
        alone_attempts=alone_attempts,
        seeds_per_area=1,
    )
    attempts = replan.report.details["attempts"]
    assert replan.segments is None and [env.n_robots for env in envs] == robots
    # the robots alone go over the areas again from the first, which grow as the joint ones did
    # (after each training, with one seed per area)
    alone = [attempt for attempt in attempts if "alone" in attempt]
    assert [a["t"] for a in alone] == [[1, 5], [0, 6]][:alone_attempts]
    for env, attempt in zip(envs, attempts):
        if env.n_robots == 1:
            t_start, row, col = attempt["t"][0], attempt["rows"][0], attempt["cols"][0]
            # it steps off the goal it rested on since t = 0, so its cost holds that rest
            assert attempt["alone"]["robot"] == 1
            assert attempt["alone"]["lowest_cost"] == attempt["alone"]["fewest_steps"] + t_start
            # robot 2 passes its goal (1, 3) at step 3: the goal counts from the step after on
            assert env.goal_from.tolist() == [3 - t_start + 1] and env.goals.tolist() == [[1 - row, 3 - col]]


def test_an_area_where_no_robot_has_a_plan_alone_is_no_attempt():
    """Two robots run a corridor head-on past one siding, which both reach at t = 3: held to the
    other's path, neither can duck into it in time, while jointly one waits for the other."""
    grid = np.array([[cell == "@" for cell in row] for row in ["@@@.@@@", ".......", "@@@@@@@"]])
    east, west = tuple((1, col) for col in range(7)), tuple((1, col) for col in range(6, -1, -1))
    problem, plan = PlanningProblem(grid, (east[0], west[0]), (east[-1], west[-1])), Plan((east, west))
    envs = []
    context = RunContext(trainer=learns_nothing(envs=envs), agent=agent(), seed=0)
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), context, max_attempts=0, max_areas=1)
    (attempt,) = replan.report.details["attempts"]
    assert envs == [] and replan.segments is None
    assert attempt["result"].startswith("no robot of the group has a plan alone in this area")
    area = collision_area(problem, plan, (0, 1), detect_conflicts(plan), 2, 4)
    assert fewest_steps_to_success(window_env(problem, plan, area, joint_agent(context.agent)[1])) == 6


@pytest.mark.parametrize(
    "settings, message",
    [
        ({"alone_attempts": -1}, "alone_attempts must be at least 0, got -1"),
        ({"max_attempts": 0, "alone_attempts": 0}, "max_attempts must be at least 1, got 0"),
        ({"max_attempts": -1, "alone_attempts": 1}, "max_attempts must be at least 0, got -1"),
    ],
)
def test_stage3_refuses_negative_alone_attempts_and_no_attempt_at_all(settings, message):
    with pytest.raises(ValueError, match=message):
        JointReplanSettings(**settings)
    JointReplanSettings(max_attempts=0, alone_attempts=1)


def test_the_robot_alone_learns_to_step_aside_and_the_pair_is_clear():
    problem, plan = corridor()
    replan = replan_jointly(
        problem, plan, (0, 1), detect_conflicts(plan), RunContext(agent=agent(), seed=0), max_attempts=0
    )
    assert replan.area.robots == (0,) and replan.report.details["attempts"][0]["cost"] == 4
    spliced = splice_paths(plan, replan.area.robots, replan.area.t_start, replan.area.t_end, replan.segments)
    assert spliced.paths[0] == ((1, 3), (1, 3), (0, 3), (0, 3), (1, 3))
    assert detect_conflicts(spliced) == []


RESTING_WINDOWS = "maze32_even1_32robots_resting.json"


def stored_window(name, file="maze32_even1_32robots.json"):
    """A window of ``benchmarks/windows/`` (a round's plan of a MovingAI run) by its name."""
    stored = json.loads((Path(__file__).parents[1] / "benchmarks" / "windows" / file).read_text())
    window = next(w for w in stored["windows"] if w["name"] == name)
    scenario = load_scenario(stored["scenario"], num_robots=stored["num_robots"])
    plan = Plan(tuple(tuple(tuple(cell) for cell in path) for path in window["paths"]))
    return PlanningProblem.from_scenario(scenario), plan, tuple(r - 1 for r in window["robots"]), window["margin"]


def test_a_maze_pair_the_joint_learner_fails_is_solved_by_one_robot_alone():
    """Robots 31 and 32 of maze-32-32-2 at 32 robots (round 9): the joint learner learned no
    plan on its 5 x 5 area for 4 seeds of 4 at 15,000 steps (benchmarks/notes/2026-12-24-experiment-log.md); robot 31
    alone, robot 32 held, finds the window's shortest plan."""
    problem, plan, group, margin = stored_window("maze32 even-1 round9 robots 31-32")
    conflicts = detect_conflicts(plan)
    replan = replan_jointly(
        problem, plan, group, conflicts, RunContext(agent=agent(), seed=0), margin=margin, max_attempts=0
    )
    assert replan.segments is not None and replan.area.robots == (30,)
    attempt = replan.report.details["attempts"][0]
    # as few steps as the pair's joint plan in the area
    assert (
        attempt["alone"]["fewest_steps"]
        == 7
        == fewest_steps_to_success(
            window_env(
                problem, plan, collision_area(problem, plan, group, conflicts, margin, 4), joint_agent(agent())[1]
            )
        )
    )
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    assert not [c for c in detect_conflicts(spliced) if set(c.robots) == set(group)]


@pytest.mark.slow
def test_a_maze_pair_gives_way_round_a_robot_resting_on_its_goal_with_no_return_penalty():
    """Robots 13 and 29 of maze-32-32-2 at 32 robots (round 7): robot 13 rests on its goal and
    the area's cheapest plan keeps it there, robot 29 stepping aside for a confirmed robot and
    back onto its window start. With the paper's -1 for that step the first attempt gave up at
    16,000 env steps in the run and in three replays (benchmarks/notes/2026-12-24-experiment-log.md)."""
    problem, plan, group, margin = stored_window("maze32 even-1 round7 robots 13-29", RESTING_WINDOWS)
    context = RunContext(agent=agent(), seed=0)
    replan = replan_jointly(
        problem, plan, group, detect_conflicts(plan), context, margin=margin, max_attempts=1, alone_attempts=0
    )
    attempt = replan.report.details["attempts"][0]
    assert attempt["leave_goal_rewards"] == [-3.0, 0.0] and attempt["return_to_start_reward"] == 0.0
    assert attempt["fewest_steps"] == 4 and attempt["rested"] == [16, 0]
    assert replan.segments is not None, attempt
    assert attempt["cost"] == attempt["lowest_cost"] == 6
    assert set(replan.segments[0]) == {plan.paths[12][-1]}  # robot 13 never leaves its goal


def head_on_with_crossing():
    """benchmarks/stage3_windows.py's corridor: two robots swap ends of a corridor with sidings
    while a third drops through (1, 5) at t = 2; alone, robot 2 must step back onto its start."""
    grid = np.array([[cell == "@" for cell in row] for row in ["@@@.@.@", ".......", "@@@@@.@"]])
    east, west = tuple((1, col) for col in range(7)), tuple((1, col) for col in range(6, -1, -1))
    crossing = ((0, 5), (0, 5), (1, 5), (2, 5))
    starts, goals = (east[0], west[0], crossing[0]), (east[-1], west[-1], crossing[-1])
    return PlanningProblem(grid, starts, goals), Plan((east, west, crossing))


@pytest.mark.parametrize(
    "case, alone_first, max_steps, robots",
    [
        (corridor, True, 7, [1, 2]),
        (corridor, False, 7, [2]),
        (corridor, True, 1, [2]),
        (head_on_with_crossing, True, None, [2]),
    ],
    ids=["as cheap alone", "not asked", "too long alone", "dearer alone"],
)
def test_alone_first_trains_one_robot_first_where_its_plan_is_as_cheap_as_the_groups(
    monkeypatch, case, alone_first, max_steps, robots
):
    problem, plan = case()
    envs = []
    context = RunContext(trainer=learns_nothing(envs=envs), agent=agent(), seed=0)
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        context,
        alone_first=alone_first,
        alone_first_max_steps=max_steps,
        max_attempts=1,
        alone_attempts=0,
    )
    attempts = replan.report.details["attempts"]
    assert [env.n_robots for env in envs] == robots
    first = attempts[0]
    if robots[0] == 1:
        assert first["alone"]["window_cost"] <= first["lowest_cost"]
        assert first["alone"]["fewest_steps"] <= max_steps
        # it is no joint attempt: the group then trains on the same area, its max_attempts intact
        joint = attempts[1]
        assert "alone" not in joint and [joint[key] for key in ("rows", "cols", "t")] == [
            first[key] for key in ("rows", "cols", "t")
        ]
        assert "retry_model" not in joint
        return
    assert "alone" not in first and len(attempts) == 1
    split = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), context, max_attempts=0, max_areas=1)
    alone = split.report.details["attempts"][0]["alone"]
    if max_steps == 1:
        # as cheap, but its plan is longer than alone_first_max_steps
        assert alone["window_cost"] <= first["lowest_cost"] and alone["fewest_steps"] > max_steps
    elif alone_first:
        # robot 2 has a plan alone there, but the window then costs more than jointly
        assert alone["window_cost"] > first["lowest_cost"]


def test_alone_first_max_steps_below_one_is_refused():
    with pytest.raises(ValueError, match="alone_first_max_steps must be at least 1 or null, got 0"):
        JointReplanSettings(alone_first_max_steps=0)


# Two rooms, a wall between them with a door at (1, 1) and another at (1, 5). Robot 1 arrives on
# its goal in the first door at t = 2 and rests there; robot 2 walks west above the wall, waits
# by the first door until t = 10 and then passes through it. The first area (margin 2) does not
# reach the other door, so its cheapest plan moves robot 1 aside (12 steps more: it arrives anew,
# 10 steps later). Robot 2's way through the other door leaves its path at t = 1, on (0, 5): from
# there it arrives at t = 7, as soon as from its start and sooner than from any later step.
DOORS_ROWS = [".......", "@.@@@.@", "......."]
DOORS = np.array([[cell == "@" for cell in row] for row in DOORS_ROWS])
IN_THE_DOOR = ((2, 2), (2, 1), (1, 1))
THROUGH_THE_DOOR = ((0, 6), (0, 5), (0, 4), (0, 3), (0, 2)) + ((0, 1),) * 6 + ((1, 1), (2, 1))
THE_OTHER_WAY = ((0, 5), (1, 5), (2, 5), (2, 4), (2, 3), (2, 2), (2, 1))


def resting_in_a_door(grid=DOORS):
    plan = Plan((IN_THE_DOOR, THROUGH_THE_DOOR))
    problem = PlanningProblem(grid, (IN_THE_DOOR[0], THROUGH_THE_DOOR[0]), (IN_THE_DOOR[-1], THROUGH_THE_DOOR[-1]))
    return problem, plan


def no_joint_training(make_env, make_model, **kwargs):
    raise RuntimeError("stop here: the area trains")


@pytest.mark.slow
def test_a_robot_passing_a_resting_robots_goal_is_rerouted_through_the_other_door():
    problem, plan = resting_in_a_door()
    replan = replan_jointly(
        problem,
        plan,
        (0, 1),
        detect_conflicts(plan),
        RunContext(trainer=no_joint_training, agent=agent(), seed=0),
        reroute_around_rest=True,
    )
    attempt = replan.report.details["attempts"][0]
    assert attempt["rested"] == [7, 0] and attempt["resting_robots_stay"] is False
    reroute = attempt["reroute"]
    assert (reroute["robots"], reroute["blocked_goals_of"]) == ([2], [1])
    assert (reroute["t_start"], reroute["extra"], reroute["area_extra"]) == (1, 7 - 12, 12), reroute
    assert replan.report.success and replan.report.env_steps == reroute["env_steps"] > 0
    assert replan.area.robots == (1,) and replan.area.t_start == 1
    assert replan.segments[0][: len(THE_OTHER_WAY)] == THE_OTHER_WAY
    spliced = splice_paths(plan, replan.area.robots, 1, replan.area.t_end, replan.segments)
    assert spliced.paths[0] == IN_THE_DOOR and not detect_conflicts(spliced)
    assert spliced.paths[1][:8] == THROUGH_THE_DOOR[:1] + THE_OTHER_WAY and spliced.sum_of_costs == 2 + 7


ONE_DOOR = np.array([[cell == "@" for cell in row] for row in [".......", "@.@@@@@", "......."]])


@pytest.mark.parametrize("reroute, grid", [(False, DOORS), (True, ONE_DOOR)], ids=["off", "no other door"])
def test_without_a_way_around_the_resting_robot_the_area_trains(reroute, grid):
    problem, plan = resting_in_a_door(grid)
    with pytest.raises(RuntimeError, match="the area trains"):
        context = RunContext(trainer=no_joint_training, agent=agent(), seed=0)
        replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), context, reroute_around_rest=reroute)


def test_a_robot_with_no_way_around_the_resting_robots_trains_nothing(monkeypatch):
    problem, plan = resting_in_a_door(ONE_DOOR)
    monkeypatch.setattr(reroute, "learn_one_path", no_joint_training)
    context = RunContext(agent=agent(), seed=0)
    found = reroute.reroute_passers(problem, plan, replan_area(problem, plan), (7, 0), 12, context, "stage3")
    assert (found.replan, found.env_steps) == (None, 0)
    assert found.record["result"] == "robot 2 has no way to its goal around the resting robots: not trained"


def test_rerouted_paths_that_add_as_much_as_the_area_are_not_kept(monkeypatch):
    problem, plan = resting_in_a_door()
    area = replan_area(problem, plan)
    long_way = THE_OTHER_WAY[:3] + ((2, 6),) + THE_OTHER_WAY[2:]  # a loop: it arrives at t = 9
    monkeypatch.setattr(reroute, "learn_one_path", lambda *args: (long_way, 123, 0.1))
    context = RunContext(agent=agent(), seed=0)
    added = 9 - plan.costs[1]
    kept = reroute.reroute_passers(problem, plan, area, (7, 0), added + 1, context, "stage3")
    assert kept.replan is not None and kept.replan.segments[0][: len(long_way)] == long_way
    assert (kept.env_steps, kept.record["extra"]) == (123, added)
    same = reroute.reroute_passers(problem, plan, area, (7, 0), added, context, "stage3")
    assert same.replan is None and same.record["result"].startswith("kept to the area")


def test_a_negative_window_extra_is_what_the_plan_gains():
    problem, plan = resting_in_a_door()
    area = replan_area(problem, plan)
    current = segment_cost(plan, 0, area.t_start, area.robot_ends[0], 0)
    current += segment_cost(plan, 1, area.t_start, area.robot_ends[1], 0)
    assert window_extra(plan, area, current) == 0
    assert window_extra(plan, area, current - 2) == -2


# A third robot comes up through the other door (at t = 2) and stays above the wall: robot 2's
# way round meets it there, where its current path meets no robot but robot 1.
UP_THROUGH_THE_OTHER_DOOR = ((2, 6), (2, 5), (1, 5), (0, 5), (0, 4))


@pytest.mark.parametrize("allowed", [None, 1, 0])
def test_a_way_round_that_meets_more_robots_is_kept_only_if_allowed(monkeypatch, allowed):
    plan = Plan((IN_THE_DOOR, THROUGH_THE_DOOR, UP_THROUGH_THE_OTHER_DOOR))
    problem = PlanningProblem(DOORS, tuple(path[0] for path in plan.paths), tuple(path[-1] for path in plan.paths))
    conflicts = detect_conflicts(plan)
    assert [(c.robots, c.t) for c in conflicts] == [((0, 1), 11)]
    area = collision_area(problem, plan, (0, 1), conflicts, margin=2)
    monkeypatch.setattr(reroute, "learn_one_path", lambda *args: (THE_OTHER_WAY, 100, 0.1))
    context = RunContext(agent=agent(), seed=0)
    found = reroute.reroute_passers(problem, plan, area, (7, 0), 12, context, "stage3", reroute.RerouteLimits(allowed))
    assert found.record["blocked_goals_of"] == [1, 3]
    if allowed is None:
        assert found.replan is not None and "partners" not in found.record
    elif allowed:
        assert found.replan is not None and found.record["partners"] == [[], [3]]
    else:
        assert found.replan is None and found.record["partners"] == [[], [3]]
        assert found.record["result"] == "kept to the area: the ways meet 1 other robots, the paths 0 (0 more allowed)"


@pytest.mark.parametrize("spare", [0, 1])
def test_a_way_round_may_meet_one_more_robot_per_steps_it_saves(monkeypatch, spare):
    plan = Plan((IN_THE_DOOR, THROUGH_THE_DOOR, UP_THROUGH_THE_OTHER_DOOR))
    problem = PlanningProblem(DOORS, tuple(path[0] for path in plan.paths), tuple(path[-1] for path in plan.paths))
    area = collision_area(problem, plan, (0, 1), detect_conflicts(plan), margin=2)
    monkeypatch.setattr(reroute, "learn_one_path", lambda *args: (THE_OTHER_WAY, 100, 0.1))
    context = RunContext(agent=agent(), seed=0)
    refused = reroute.reroute_passers(problem, plan, area, (7, 0), 12, context, "stage3", reroute.RerouteLimits(0))
    saved = 12 - refused.record["extra"]
    assert refused.replan is None and saved > 1
    found = reroute.reroute_passers(
        problem, plan, area, (7, 0), 12, context, "stage3", reroute.RerouteLimits(0, saved + spare)
    )
    assert found.record["partners"] == [[], [3]]
    if spare:
        assert found.replan is None
        assert found.record["result"].endswith("(0 more allowed)")
    else:
        assert found.replan is not None


# Two robots run a one-cell corridor toward each other; the only siding, above (1, 3), is the
# goal of a third robot that rests there from t = 0 (its start is its goal). Held to that rest no
# area has a joint plan, nor a plan for either robot alone; without it one robot steps aside.
ONE_SIDING_ROWS = ["@@@.@@@", "......."]
ONE_SIDING = np.array([[cell == "@" for cell in row] for row in ONE_SIDING_ROWS])


def siding_taken():
    west_to_east = tuple((1, col) for col in range(7))
    plan = Plan((west_to_east, west_to_east[::-1], ((0, 3),)))
    problem = PlanningProblem(ONE_SIDING, tuple(p[0] for p in plan.paths), tuple(p[-1] for p in plan.paths))
    return problem, plan


@pytest.mark.parametrize("when", ["first area", "where nothing trains", "plan without it too long", "never"])
def test_a_robot_whose_confirmed_path_leaves_no_plan_anywhere_is_left_out(monkeypatch, when):
    problem, plan = siding_taken()
    conflicts = detect_conflicts(plan)
    assert {c.robots for c in conflicts} == {(0, 1)}  # robot 3 is no partner
    envs, searches = [], []
    seek = loop.blocking_robot
    monkeypatch.setattr(loop, "blocking_robot", lambda *args: searches.append(args) or seek(*args))
    context = RunContext(trainer=learns_nothing(envs=envs), agent=agent(), seed=0)
    settings = {
        "first area": {},  # the default: the first area has no plan, which is above any steps
        "where nothing trains": {"blocker_above_steps": None},
        # without robot 3 the first area's plan takes 6 steps: too many to leave it out at once
        "plan without it too long": {"blocker_above_steps": 5},
        "never": {"unconfirm_blocker": False},
    }[when]
    replan = replan_jointly(problem, plan, (0, 1), conflicts, context, max_attempts=1, max_areas=2, **settings)
    details = replan.report.details
    attempts = details["attempts"]
    assert replan.segments is None
    # the first area is searched for its blocker once, if at all: the fallback keeps the answer
    assert len(searches) == (0 if when == "never" else 1)
    if when == "first area":
        assert attempts[0]["fewest_steps"] is None
        assert attempts[0]["result"] == "not trained: robot 3 left out of the confirmed paths"
        left_out_from = 1
    else:
        # both areas, jointly and for each robot alone, without a plan and untrained
        assert [a["result"].startswith("no ") and "not trained" in a["result"] for a in attempts[:4]] == [True] * 4
        left_out_from = 4
    if when == "never":
        assert len(attempts) == 4 and not envs and "unconfirmed_blocker" not in details
        return
    assert details["unconfirmed_blocker"] == 3 and details["unconfirmed"] == [3]
    # then the first area again, trained without robot 3's rest: a plan there
    assert attempts[left_out_from]["t"] == attempts[0]["t"] and attempts[left_out_from]["fewest_steps"] is not None
    assert len(envs) >= 1 and all(env.reservations is None for env in envs)


@pytest.mark.parametrize("above", [None, 3, 9])
def test_a_robot_is_left_out_of_the_first_area_only_if_that_shortens_a_plan_above_the_steps(monkeypatch, above):
    """The corridor's first area holds a 4-step plan with robot 3's crossing confirmed, and one
    as short without it: above 3 steps the blocker is sought and kept, else not sought at all."""
    problem, plan = corridor()
    conflicts = detect_conflicts(plan)
    envs, sought = [], []
    seek = loop.blocking_robot

    def blocking_robot(*args):
        found = seek(*args)
        sought.append(found)
        return found

    monkeypatch.setattr(loop, "blocking_robot", blocking_robot)
    context = RunContext(trainer=learns_nothing(envs=envs), agent=agent(), seed=0)
    replan = replan_jointly(
        problem, plan, (0, 1), conflicts, context, max_attempts=1, max_areas=1, blocker_above_steps=above
    )
    attempts = replan.report.details["attempts"]
    assert attempts[0]["fewest_steps"] == 4 and "env_steps" in attempts[0]  # trained at once
    assert sought == ([(2, 4)] if above == 3 else [])
    assert "unconfirmed_blocker" not in replan.report.details
    assert envs and all(env.reservations is not None for env in envs)


def test_the_search_for_the_blocking_robot_keeps_to_the_runs_deadline(monkeypatch, deadline_after_checks):
    problem, plan = siding_taken()
    conflicts = detect_conflicts(plan)
    trainer = learns_nothing()
    # the checks of the areas' searches, jointly and alone, before the blocking robot is sought
    areas = deadline_after_checks(10_000)
    context = RunContext(trainer=trainer, agent=agent(), seed=0, deadline=areas)
    replan_jointly(problem, plan, (0, 1), conflicts, context, max_attempts=1, max_areas=2, unconfirm_blocker=False)
    assert areas.checked > 0
    calls = []
    seek = loop.blocking_robot

    def blocking_robot(*args):
        calls.append("sought")
        robot = seek(*args)
        calls.append("found")
        return robot

    monkeypatch.setattr(loop, "blocking_robot", blocking_robot)
    context = RunContext(trainer=trainer, agent=agent(), seed=0, deadline=deadline_after_checks(areas.checked))
    with pytest.raises(TimeLimitReached, match="reached in an exhaustive search"):
        # sought where nothing trained, after every area's searches
        replan_jointly(problem, plan, (0, 1), conflicts, context, max_attempts=1, max_areas=2, blocker_above_steps=None)
    assert calls == ["sought"]  # the deadline passed in its search


def test_a_robot_that_leaves_no_plan_anywhere_is_looked_for_only_where_nothing_trained(monkeypatch):
    """A group whose trainings learned nothing fails as before: its areas held plans."""
    problem, plan = corridor()
    looked = []
    monkeypatch.setattr(loop, "blocking_robot", lambda *args: looked.append(args) or (2, 1))
    context = RunContext(trainer=learns_nothing(), agent=agent(), seed=0)
    replan = replan_jointly(problem, plan, (0, 1), detect_conflicts(plan), context, max_attempts=1, max_areas=1)
    assert replan.segments is None and not looked and "unconfirmed_blocker" not in replan.report.details


@pytest.mark.slow
def test_the_pair_learns_its_plan_without_the_blocking_robot_and_meets_only_it():
    problem, plan = siding_taken()
    conflicts = detect_conflicts(plan)
    replan = replan_jointly(problem, plan, (0, 1), conflicts, RunContext(agent=agent(), seed=0))
    assert replan.segments is not None, replan.report.details["attempts"]
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    left = detect_conflicts(spliced)
    # one robot stepped into the siding, onto robot 3's goal: the next round's conflict
    assert left and all(2 in c.robots for c in left)
    assert any((0, 3) in path for path in spliced.paths[:2])
