"""Stage 3's resolver part (dcte_sb3/stages/replan/parts/resolver.py): the pretrained resolver's
plan first, then its fine-tuning, then training, in that order, and the report says which."""

from dataclasses import replace

import numpy as np
import pytest
from stage3_cases import agent, blocked_siding, corridor, corridor_crossed_late, learns_nothing

from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.pretrain.resolver import Demonstrations, PretrainSettings, pretrain_steps
from dcte_sb3.rl.resolver import RESOLVER_ENV, new_resolver, save_resolver
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.search.joint_states import fewest_steps_plan
from dcte_sb3.stages.replan import collision_area, conflict_partners, replan_jointly, window_env
from dcte_sb3.stages.replan.parts import resolver as resolver_part
from dcte_sb3.stages.replan.settings import JointReplanSettings

NETWORK = {"size": 11, "channels": [4, 8], "net_arch": [32]}
CARD = {"config": {"network": NETWORK, "learning_rate": 1e-3, "gamma": 0.9}}


def _corridor_window_env(margin=2, case=corridor, released=(), held=False):
    problem, plan = case()
    conflicts = detect_conflicts(plan)
    area = collision_area(problem, plan, (0, 1), conflicts, margin=margin, max_conflict_steps=4)
    unconfirmed = () if held else (*conflict_partners((0, 1), conflicts), *released)
    return window_env(problem, plan, area, RESOLVER_ENV, unconfirmed=unconfirmed)


def _resolver(tmp_path, taught: bool, margin=2, case=corridor, released=(), held=False):
    """An artefact of a small resolver: taught the plan of the corridor window of ``margin``
    (of ``case``, with the robots ``released`` left out of the confirmed paths, or every
    partner ``held`` to its path; it solves it), or untrained."""
    model = new_resolver(NETWORK, 1e-3, 0.9, seed=0)
    if taught:
        env = _corridor_window_env(margin, case, released, held)
        teacher = fewest_steps_plan(env)
        demonstrations = Demonstrations.empty()
        env.reset(seed=0)
        demonstrations.add_rollout(env, teacher)
        settings = PretrainSettings(gradient_steps=300, batch_size=16, target_update_interval=100)
        pretrain_steps(model, demonstrations, settings, np.random.default_rng(0))
    name = f"taught{margin}{case.__name__}{released}{held}.zip" if taught else "untrained.zip"
    return save_resolver(model, CARD, tmp_path / name)


def _replan(resolver, case=corridor, trainer=None, **knobs):
    problem, plan = case()
    conflicts = detect_conflicts(plan)
    context = RunContext(agent=agent(), seed=0, trainer=trainer)
    replan = replan_jointly(problem, plan, (0, 1), conflicts, context, resolver=str(resolver), **knobs)
    return problem, plan, replan


def test_a_window_the_resolver_solves_ends_by_inference_without_training(tmp_path):
    problem, plan, replan = _replan(_resolver(tmp_path, taught=True))
    details = replan.report.details
    assert details["solved_by"] == "inference" and details["planner"] == "joint_per_dqn+resolver+search"
    first = details["attempts"][0]
    assert first["resolver"]["result"].startswith("solved by inference") and "env_steps" not in first
    assert replan.report.env_steps == 0
    assert details["assists"]["resolver_pretrained_on_search_plans"]["uses"] == 1
    assert _spliced_is_valid(problem, plan, replan)


def test_a_window_the_resolver_fails_goes_to_fine_tuning_then_to_training(tmp_path):
    # an untrained resolver's rollout fails; 16 steps of fine-tuning learn nothing; training does
    problem, plan, replan = _replan(_resolver(tmp_path, taught=False), fine_tune_steps=16, search_areas=False,
                                    **_SEARCH_PARTS_OFF)  # fmt: skip
    details = replan.report.details
    first = details["attempts"][0]
    assert first["resolver"]["result"] == "neither inference nor fine-tuning found a valid joint plan"
    assert first["resolver"]["fine_tune_steps"] >= 16 and first["resolver"]["inference_ms"] >= 0
    assert sum(first["resolver"]["failed"].values()) == first["resolver"]["areas"] >= 1  # each area's rollout, why
    assert details["solved_by"] == "trained" and first["result"].startswith("solved in")
    assert replan.report.env_steps == first["resolver"]["fine_tune_steps"] + first["env_steps"]
    assert details["planner"] == "joint_per_dqn+resolver"  # nothing searched
    assert _spliced_is_valid(problem, plan, replan)


def _spliced_is_valid(problem, plan, replan):
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    ends = all(
        path[0] == start and path[-1] == goal for path, start, goal in zip(spliced.paths, problem.starts, problem.goals)
    )
    return ends and not detect_conflicts(spliced)


_SEARCH_PARTS_OFF = {
    "alone_attempts": 0,
    "reroute_around_rest": False,
    "unconfirm_blocker": False,
    "initial_exploration_per_step": None,
    "patience_above_lowest": None,
}


def test_fine_tuning_needs_a_resolver():
    with pytest.raises(ValueError, match="fine_tune_steps must be at least 0, and 0 without a resolver"):
        JointReplanSettings(fine_tune_steps=100)


def test_inference_goes_on_to_the_larger_areas_before_anything_trains(tmp_path, monkeypatch):
    # a resolver taught the widest corridor window, made to fail on the narrower ones
    real_rollout = resolver_part.resolver_rollout

    def wide_only(model, env, masked=True):
        rollout = real_rollout(model, env, masked)
        return rollout if env.grid.shape[1] >= 7 else replace(rollout, success=False)

    monkeypatch.setattr(resolver_part, "resolver_rollout", wide_only)
    problem, plan, replan = _replan(_resolver(tmp_path, taught=True, margin=3), margin=1, search_areas=False,
                                    **_SEARCH_PARTS_OFF)  # fmt: skip
    details = replan.report.details
    (attempt,) = details["attempts"]
    assert details["solved_by"] == "inference" and replan.report.env_steps == 0
    assert attempt["resolver"]["areas"] == 3 and attempt["resolver"]["result"].startswith(
        "solved by inference on area 3"
    )
    assert replan.area.cols == (0, 7) and attempt["resolver"]["area"]["cols"] == [0, 7]
    assert _spliced_is_valid(problem, plan, replan)


def test_a_pair_planned_only_without_a_confirmed_robot_releases_that_robot(tmp_path):
    # robot 3 is parked in the only siding: no joint plan with its path confirmed (the search
    # says so), the resolver's with it left out; it is released, and its conflict is the next round's
    with_robot_3 = _corridor_window_env(case=blocked_siding)
    assert fewest_steps_plan(with_robot_3) is None
    resolver = _resolver(tmp_path, taught=True, case=blocked_siding, released=(2,))
    problem, plan, replan = _replan(resolver, case=blocked_siding, release_blockers=True, search_areas=False,
                                    **_SEARCH_PARTS_OFF)  # fmt: skip
    details = replan.report.details
    (attempt,) = details["attempts"]
    assert details["solved_by"] == "inference" and replan.report.env_steps == 0
    assert details["released"] == 3 and details["unconfirmed"] == [3]
    assert attempt["resolver"]["released"] == 3 and attempt["resolver"]["release_rollouts"] >= 1
    assert attempt["resolver"]["released_resting"] is True  # parked in the siding from the start
    assert "with robot 3 released" in attempt["resolver"]["result"]
    assert details["assists"]["robot_released_by_resolver"]["uses"] == 1
    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    assert {robot for conflict in detect_conflicts(spliced) for robot in conflict.robots} == {0, 2}


def test_without_release_the_blocked_pair_goes_on_to_training(tmp_path):
    resolver = _resolver(tmp_path, taught=True, case=blocked_siding, released=(2,))
    trainings = []
    _, _, replan = _replan(resolver, case=blocked_siding, trainer=learns_nothing(envs=trainings), search_areas=False,
                           max_areas=1, max_attempts=1, **_SEARCH_PARTS_OFF)  # fmt: skip
    details = replan.report.details
    assert "released" not in details and trainings and not replan.report.success
    assert details["attempts"][0]["resolver"]["result"] == "inference found no valid joint plan"


def test_release_needs_a_resolver():
    with pytest.raises(ValueError, match="release_blockers needs a resolver"):
        JointReplanSettings(release_blockers=True)


def test_the_resolver_holds_an_idle_partner_to_its_path_first(tmp_path):
    # robot 3 runs into robot 2 and no other group replans it: the pair's plan keeps clear of it
    resolver = _resolver(tmp_path, taught=True, case=corridor_crossed_late, held=True)
    problem, plan, replan = _replan(resolver, case=corridor_crossed_late, replanned=(),
                                    resolver_holds_idle_partners=True, search_areas=False,
                                    **_SEARCH_PARTS_OFF)  # fmt: skip
    details = replan.report.details
    (attempt,) = details["attempts"]
    assert details["unconfirmed"] == [3] and attempt["resolver"]["held_partners"] == [3]
    assert details["solved_by"] == "inference" and _spliced_is_valid(problem, plan, replan)


def test_a_partner_another_group_replans_is_not_held(tmp_path):
    resolver = _resolver(tmp_path, taught=True, case=corridor_crossed_late, held=True)
    _, _, replan = _replan(resolver, case=corridor_crossed_late, replanned=(2,), trainer=learns_nothing(),
                           resolver_holds_idle_partners=True, search_areas=False, max_areas=1, max_attempts=1,
                           **_SEARCH_PARTS_OFF)  # fmt: skip
    assert all("held_partners" not in attempt.get("resolver", {}) for attempt in replan.report.details["attempts"])


def _out_and_back():
    """Two robots that each step into the middle of an open 3 x 3 grid and back, meeting there at
    t = 1: each ends its window on the cell it starts it on, and nothing else moves."""
    from dcte_sb3.plans.plan import Plan
    from dcte_sb3.plans.problem import PlanningProblem

    grid = np.zeros((3, 3), dtype=bool)
    plan = Plan((((1, 0), (1, 1), (1, 0)), ((0, 1), (1, 1), (0, 1))))
    return PlanningProblem(grid, ((1, 0), (0, 1)), ((1, 0), (0, 1))), plan


def test_a_window_whose_robots_end_where_they_start_keeps_them_waiting_there(tmp_path):
    # Such a window's env is solved at its reset. Its episodes step away and back, and no such
    # episode is a valid plan, so every rollout, fine-tuning and training was refused
    # ("refused_by_group_env" on the dense maps) and the group failed. Its plan is no step, and
    # each robot waits on its cell to the window's end: the rest of its path keeps its timing.
    problem, plan, replan = _replan(_resolver(tmp_path, taught=False), case=_out_and_back, fine_tune_steps=0)
    assert replan.report.details["solved_by"] == "inference"
    area = replan.area
    waits = [end - area.t_start + 1 for end in area.robot_ends]
    assert area.t_start == 0 and replan.segments == (((1, 0),) * waits[0], ((0, 1),) * waits[1])
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    assert detect_conflicts(spliced) == [] and [set(path) for path in spliced.paths] == [{(1, 0)}, {(0, 1)}]


def _out_and_back_passed():
    """:func:`_out_and_back` with a third robot, in no conflict, that steps onto robot 1's cell
    (1, 0) at t = 1, while robot 1 is out, and back."""
    from dcte_sb3.plans.plan import Plan
    from dcte_sb3.plans.problem import PlanningProblem

    problem, plan = _out_and_back()
    passing = ((2, 0), (1, 0), (2, 0))
    return (
        PlanningProblem(problem.grid, (*problem.starts, (2, 0)), (*problem.goals, (2, 0))),
        Plan((*plan.paths, passing)),
    )


@pytest.mark.parametrize("hold", ["none", "unmoved", "all"])
def test_a_window_exit_held_to_the_windows_end_keeps_its_robot_out_of_a_passing_robots_way(tmp_path, hold):
    # Counted from the window's start, robot 1's exit is reached at the reset and it waits
    # there where robot 3 passes at t = 1; held to its end step, the window is not solved until
    # robot 1 has stepped aside for robot 3 and back.
    problem, plan, replan = _replan(
        _resolver(tmp_path, taught=False), case=_out_and_back_passed, fine_tune_steps=0, hold_local_goals=hold
    )
    area = replan.area
    assert replan.segments is not None and area.robots == (0, 1)
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments, area.robot_ends)
    conflicts = detect_conflicts(spliced)
    if hold == "none":
        assert replan.segments[0] == ((1, 0),) * (area.robot_ends[0] + 1)
        assert {c.robots for c in conflicts} == {(0, 2)}
    else:
        assert conflicts == [] and spliced.paths[0][1] != (1, 0) and _spliced_is_valid(problem, plan, replan)


def test_unmoved_holds_only_the_exits_of_a_window_whose_robots_all_end_where_they_start():
    from dcte_sb3.plans.plan import Plan
    from dcte_sb3.plans.problem import PlanningProblem

    problem, plan = _out_and_back_passed()
    # robot 2 ends its window on (0, 2), not where it starts: the window's robots move
    moved_problem = PlanningProblem(problem.grid, problem.starts, (problem.goals[0], (0, 2), problem.goals[2]))
    moved_plan = Plan((plan.paths[0], ((0, 1), (1, 1), (0, 2)), plan.paths[2]))
    held = {}
    for name, (case_problem, case_plan) in {"unmoved": (problem, plan), "moved": (moved_problem, moved_plan)}.items():
        area = collision_area(case_problem, case_plan, (0, 1), detect_conflicts(case_plan), margin=2)
        for hold in ("none", "unmoved", "all"):
            env = window_env(case_problem, case_plan, area, {}, hold_local_goals=hold)
            held[name, hold] = env.goal_from.tolist()
    # robot 3 passes robot 1's exit (1, 0) at t = 1: held, it counts from t = 2
    assert held["unmoved", "none"] == [0, 0] and held["unmoved", "unmoved"] == held["unmoved", "all"] == [2, 0]
    assert held["moved", "none"] == held["moved", "unmoved"] == [0, 0] and held["moved", "all"] == [2, 0]
    with pytest.raises(ValueError, match="hold_local_goals must be one of none, unmoved, all, got 'yes'"):
        JointReplanSettings(hold_local_goals="yes")


def test_with_every_exit_held_a_plan_keeps_each_robot_on_its_exit_to_its_end_step():
    from dcte_sb3.plans.plan import CollisionArea
    from dcte_sb3.rl.callbacks import GreedyRollout
    from dcte_sb3.stages.replan.area import window_segments

    # a window from t = 2 whose robots end at steps 6 and 5; the plan arrives in two steps
    area = CollisionArea((0, 1), (1, 4), (0, 3), 2, 6, ((1, 1),), ends=(6, 5))
    plan = GreedyRollout([[(0, 0), (0, 2)], [(0, 1), (1, 2)], [(0, 2), (2, 2)]], success=True, collided=False)
    moved = window_segments(area, plan)
    assert moved == (((1, 0), (1, 1), (1, 2)), ((1, 2), (2, 2), (3, 2)))  # the rest comes earlier
    waiting = window_segments(area, plan, wait_to_ends=True)
    assert waiting == (moved[0] + ((1, 2),) * 2, moved[1] + ((3, 2),))  # to steps 6 and 5
