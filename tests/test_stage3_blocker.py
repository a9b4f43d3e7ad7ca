"""Stage 3's blocking robot: a robot whose confirmed path leaves no plan is left out of the confirmed paths."""

import numpy as np
import pytest
from stage3_cases import agent, corridor, learns_nothing

from dcte_sb3.deadline import TimeLimitReached
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.replan import (
    loop,
    replan_jointly,
)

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
