"""Stage 3's ways round robots resting on their goals (``reroute_around_rest``)."""

import numpy as np
import pytest
from stage3_cases import agent, replan_area

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.replan import (
    collision_area,
    replan_jointly,
)
from dcte_sb3.stages.replan.area import segment_cost, window_extra
from dcte_sb3.stages.replan.parts import reroute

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


@pytest.mark.slow
def test_a_way_round_is_learned_by_stage_1_s_own_training():
    """``learn_one_path`` itself (the tests above replace it): robot 2's way through the other
    door, learned alone on the doors map, as short as its distance."""
    from dcte_sb3.stages.individual import learn_one_path

    context = RunContext(agent=agent(), seed=0)
    start, goal = THE_OTHER_WAY[0], THE_OTHER_WAY[-1]
    path, steps, seconds = learn_one_path(DOORS, start, goal, len(THE_OTHER_WAY) - 1, context, seed=0, name="way")
    assert path is not None and path[0] == start and path[-1] == goal
    assert len(path) == len(THE_OTHER_WAY) and steps > 0 and seconds > 0
