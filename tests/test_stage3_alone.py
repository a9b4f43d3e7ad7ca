"""Stage 3's robot alone: after the joint trainings, or first (``alone_first``), the others held to their paths."""

import json
from pathlib import Path

import numpy as np
import pytest
from stage3_cases import agent, corridor, learns_nothing

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.rl.agent import joint_agent
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.joint_states import (
    fewest_steps_to_success,
)
from dcte_sb3.stages.replan import (
    collision_area,
    replan_jointly,
    window_env,
)
from dcte_sb3.stages.replan.settings import JointReplanSettings
from dcte_sb3.world import load_scenario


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
