import functools

import numpy as np
import pytest

from dcte_sb3.config import load_group_config
from dcte_sb3.pipeline import dcte as dcte_module
from dcte_sb3.pipeline.dcte import DCTEPipeline
from dcte_sb3.plans.conflicts import cluster_conflicts, detect_conflicts, split_cluster
from dcte_sb3.plans.plan import Conflict, Plan, StageReport
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.splice import splice_paths
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.execute import Execution, GridExecutor
from dcte_sb3.stages.individual import astar_individual_paths, learn_individual_paths
from dcte_sb3.stages.replan import (
    Replan,
    collision_area,
    confirmed_obstacles,
    joint_after_a_return,
    replan_jointly,
    replan_prioritized,
)
from dcte_sb3.world import ObstacleEvent, make_scenario


@pytest.fixture
def context():
    return RunContext(agent=load_group_config("agent", "tuned"), seed=0)


def astar_plan(scenario):
    problem = PlanningProblem.from_scenario(scenario)
    individual = astar_individual_paths(problem, range(scenario.n_robots), None)
    return problem, Plan(tuple(individual.paths[r] for r in range(scenario.n_robots)))


def test_paper3_individual_paths_conflict_only_between_robots_1_and_3(paper3):
    _, plan = astar_plan(paper3)
    conflicts = detect_conflicts(plan)
    assert {c.robots for c in conflicts} == {(0, 2)}  # robot 2 passes first: no conflict
    assert conflicts[0].kind == "vertex" and conflicts[0].cells == ((4, 4),) and conflicts[0].t == 4


class RecordingWorkers:
    """Workers that record the order jobs are handed over in and train none of them."""

    runs_in_process = True

    def __init__(self):
        self.order = []

    def run(self, function, jobs, finished, output_dir=None):
        for job in jobs:
            self.order.append(job.robot)
            finished(job, (job.robot, None, 0, 0.0, False, None))

    def close(self):
        pass


def test_stage1_hands_the_workers_the_longest_shortest_path_first(context):
    # shortest paths of 2, 6 and 4 steps on an open row: the longest training goes first, so
    # that two workers end together instead of one training it alone at the end
    scenario = make_scenario(np.zeros((3, 8), dtype=bool), [((0, 0), (0, 2)), ((1, 0), (1, 6)), ((2, 0), (2, 4))])
    workers = RecordingWorkers()
    learned = learn_individual_paths(
        PlanningProblem.from_scenario(scenario), range(3), RunContext(agent=context.agent, workers=workers)
    )
    assert workers.order == [1, 2, 0]
    assert not learned.report.success and list(learned.report.details["robots"]) == ["1", "2", "3"]


def test_collision_area_covers_the_conflict_and_both_segments(paper3):
    problem, plan = astar_plan(paper3)
    area = collision_area(problem, plan, (0, 2), detect_conflicts(plan), margin=2)
    assert area.robots == (0, 2) and (area.t_start, area.t_end) == (2, 6)
    assert area.rows == (2, 7) and area.cols == (2, 7)
    assert area.contains((4, 4)) and area.to_local((4, 4)) == (2, 2) and area.to_global((0, 0)) == (2, 2)


def test_confirmed_paths_become_reservations_or_static_obstacles(paper3):
    problem, plan = astar_plan(paper3)
    # make robot 2's confirmed path run through the area: pretend the cluster is robots 1 and 3
    # but with a window reaching row 7
    area = collision_area(problem, plan, (0, 2), detect_conflicts(plan), margin=3)
    static, reservations = confirmed_obstacles(problem, plan, area, "both", safety_margin=0)
    row7 = 7 - area.rows[0]
    assert static[row7].any()  # robot 2's row is blocked for the cluster (the paper's way)
    local = area.to_local((7, 4))
    # robot 2 passes (7, 4) at t = 4, i.e. local step 4 - t_start
    assert reservations.holder[4 - area.t_start][local] != -1
    assert reservations.holder[4 - area.t_start + 1][local] == -1


def test_dcte_with_classical_stages_finds_the_optimum_on_paper3(paper3):
    pipeline = DCTEPipeline(astar_individual_paths, replan_prioritized)
    result = pipeline.run(paper3, RunContext(agent=None))
    assert result.success and result.faults == []
    assert result.plan.sum_of_costs == 28  # the stated optimum: one robot waits one step
    assert [s.name for s in result.stages][:3] == ["decentralized_planning", "conflict_detection", "joint_replanning"]


def test_joint_dqn_replans_the_paper3_conflict(paper3, context):
    problem, plan = astar_plan(paper3)
    conflicts = detect_conflicts(plan)
    replan = replan_jointly(problem, plan, (0, 2), conflicts, context)
    assert replan.segments is not None, replan.report.details
    from dcte_sb3.plans.splice import splice_paths

    area = replan.area
    spliced = splice_paths(plan, area.robots, area.t_start, area.t_end, replan.segments)
    assert detect_conflicts(spliced) == []
    assert plan_faults(paper3, spliced) == []


def test_a_large_cluster_splits_into_disjoint_groups_from_its_earliest_conflicts():
    conflicts = [
        Conflict("vertex", (2, 3), 7, ((1, 1),)),
        Conflict("vertex", (0, 1), 2, ((0, 0),)),
        Conflict("swap", (1, 2), 4, ((0, 1), (0, 2))),
        Conflict("vertex", (4, 5), 9, ((3, 3),)),  # another cluster's
    ]
    cluster = (0, 1, 2, 3)
    # pairs: (0, 1) first; (1, 2) waits, since 1 is taken; (2, 3) is a pair of its own
    assert split_cluster(cluster, conflicts, max_robots=2) == [(0, 1), (2, 3)]
    assert split_cluster(cluster, conflicts, max_robots=3) == [(0, 1, 2)]  # 2 joins (0, 1); 3 finds no room
    assert split_cluster(cluster, conflicts, max_robots=4) == [(0, 1, 2, 3)]
    with pytest.raises(ValueError, match="max_robots must be at least 2"):
        split_cluster(cluster, conflicts, max_robots=1)


def test_max_robots_below_two_is_refused():
    with pytest.raises(ValueError, match="max_robots must be at least 2"):
        DCTEPipeline(astar_individual_paths, replan_prioritized, max_robots=1)


def test_a_round_whose_plan_is_an_earlier_rounds_turns_alone_first_off_and_holds_idle_partners():
    """A stand-in for replan_jointly that gives each group back the segments it has: every
    round's plan is the first's, and the rounds after the second train without alone_first and
    hold the group's idle partners."""
    calls = []

    def stage3(
        problem,
        plan,
        group,
        conflicts,
        context,
        round_name="stage3",
        replanned=None,
        alone_first=False,
        confirm_idle_partners=False,
    ):
        calls.append((alone_first, confirm_idle_partners))
        area = collision_area(problem, plan, group, conflicts, 1)
        segments = tuple(
            tuple(plan.position(robot, t) for t in range(area.t_start, end + 1))
            for robot, end in zip(area.robots, area.robot_ends)
        )
        return Replan(area, segments, StageReport("joint_replanning", 0.0, 0, True, {}))

    stage3.after_a_return = joint_after_a_return  # as replan_jointly's, with no monkeypatching
    # two robots head-on along one row
    scenario = make_scenario(np.zeros((3, 5), dtype=bool), [((1, 0), (1, 4)), ((1, 4), (1, 0))])
    pipeline = DCTEPipeline(astar_individual_paths, functools.partial(stage3, alone_first=True), max_rounds=4)
    result = pipeline.run(scenario, RunContext(agent=None))
    assert not result.success and "conflicts remain after max_rounds=4" in result.failure
    connections = [stage.details for stage in result.stages if stage.name == "path_connection"]
    assert [details.get("returned_to_round") for details in connections] == [None, 1, 1, 1]
    assert calls == [(True, False), (True, False), (False, True), (False, True)]
    # the plan it gave up on is on the record (a failed run has no paths), and it is the round's
    unresolved = Plan(tuple(tuple(map(tuple, path)) for path in connections[-1]["unresolved_paths"]))
    assert "unresolved_paths" not in connections[0] and detect_conflicts(unresolved)


def test_the_rounds_after_a_return_keep_every_other_setting_and_any_other_stage_3():
    turned = dcte_module._after_a_return(functools.partial(replan_jointly, alone_first=True, margin=3))
    assert turned.func is replan_jointly
    assert turned.keywords == {"alone_first": False, "margin": 3, "confirm_idle_partners": True}
    assert dcte_module._after_a_return(turned) is turned
    assert dcte_module._after_a_return(replan_jointly).keywords == {"confirm_idle_partners": True}
    assert dcte_module._after_a_return(replan_prioritized) is replan_prioritized


def test_a_stage_3_that_declares_no_hooks_is_checked_by_its_signature():
    def stage3(problem, plan, group, conflicts, context, round_name="stage3", replanned=None, margin=1):
        raise AssertionError("not called")

    with pytest.raises(ValueError, match="pipeline.replan: stage3: .*'width'"):
        DCTEPipeline(astar_individual_paths, functools.partial(stage3, width=2))
    with pytest.raises(ValueError, match="pipeline.replan: replan_jointly: .*'width'"):
        DCTEPipeline(astar_individual_paths, functools.partial(replan_jointly, width=2))
    assert dcte_module._after_a_return(functools.partial(stage3, margin=2)).keywords == {"margin": 2}


def test_grid_executor_reports_collisions_of_a_broken_plan(paper3):
    problem, plan = astar_plan(paper3)  # robots 1 and 3 still collide in [4, 4]
    execution = GridExecutor()(problem, plan, ())
    assert not execution.success
    assert any("vertex collision" in c for c in execution.collisions)


def test_new_obstacle_sends_the_affected_robot_back_to_planning():
    grid = np.zeros((5, 5), dtype=bool)
    scenario = make_scenario(
        grid,
        [((0, 0), (0, 4)), ((4, 0), (4, 4))],
        events=[ObstacleEvent(2, ((0, 3),))],  # appears on robot 1's row ahead of it
    )
    pipeline = DCTEPipeline(astar_individual_paths, replan_prioritized)
    result = pipeline.run(scenario, RunContext(agent=None))
    assert result.success, result.failure
    assert result.replans_after_events == 1
    assert result.applied_events == (ObstacleEvent(2, ((0, 3),)),)
    assert (0, 3) not in result.plan.paths[0][2:]
    assert result.plan.paths[1] == tuple((4, c) for c in range(5))  # unaffected robot kept its path
    assert plan_faults(scenario, result.plan, result.applied_events) == []
    # and the validator does see the new obstacle
    through = Plan.from_lists([[(0, c) for c in range(5)], result.plan.paths[1]])
    assert any("obstacle since step 2" in f for f in plan_faults(scenario, through, result.applied_events))


@pytest.mark.slow
def test_dcte_with_learned_stages_on_paper3(paper3, context):
    pipeline = DCTEPipeline(learn_individual_paths, replan_jointly)
    result = pipeline.run(paper3, context)
    assert result.success, result.failure
    assert plan_faults(paper3, result.plan) == []
    assert result.plan.sum_of_costs <= 30
    assert result.env_steps > 0


def test_a_cluster_replans_around_another_cluster_still_in_conflict():
    # two crossings far apart: replanning the first sees the second's conflicting paths
    scenario = make_scenario(
        np.zeros((7, 7), dtype=bool),
        [((0, 1), (2, 1)), ((1, 0), (1, 2)), ((4, 5), (6, 5)), ((5, 4), (5, 6))],
    )
    problem, plan = astar_plan(scenario)
    assert cluster_conflicts(detect_conflicts(plan)) == [(0, 1), (2, 3)]
    result = DCTEPipeline(astar_individual_paths, replan_prioritized).run(scenario, RunContext(agent=None))
    assert result.success, result.failure


def test_each_group_is_told_which_robots_the_rounds_other_groups_replan():
    scenario = make_scenario(
        np.zeros((7, 7), dtype=bool),
        [((0, 1), (2, 1)), ((1, 0), (1, 2)), ((4, 5), (6, 5)), ((5, 4), (5, 6))],
    )
    told = {}

    def recording(problem, plan, group, conflicts, context, round_name, replanned):
        told[tuple(group)] = replanned
        return replan_prioritized(problem, plan, group, conflicts, context, round_name, replanned)

    result = DCTEPipeline(astar_individual_paths, recording).run(scenario, RunContext(agent=None))
    assert result.success, result.failure
    assert told == {(0, 1): (2, 3), (2, 3): (0, 1)}


@pytest.mark.parametrize("groups_per_batch", [None, 1])
def test_a_batch_of_groups_replans_against_the_plans_of_the_batches_before_it(groups_per_batch):
    scenario = make_scenario(
        np.zeros((7, 7), dtype=bool),
        [((0, 1), (2, 1)), ((1, 0), (1, 2)), ((4, 5), (6, 5)), ((5, 4), (5, 6))],
    )
    calls = []

    def recording(problem, plan, group, conflicts, context, round_name, replanned):
        replan = replan_prioritized(problem, plan, group, conflicts, context, round_name, replanned)
        calls.append((tuple(group), plan, replanned, replan))
        return replan

    pipeline = DCTEPipeline(astar_individual_paths, recording, groups_per_batch=groups_per_batch)
    result = pipeline.run(scenario, RunContext(agent=None))
    assert result.success, result.failure
    (first, first_plan, first_told, first_replan), (second, second_plan, second_told, _) = calls
    assert (first, second) == ((0, 1), (2, 3))
    # the robots of later batches are replanned this round too; those of earlier ones are done
    assert first_told == (2, 3) and second_told == (() if groups_per_batch else (0, 1))
    area = first_replan.area
    spliced = splice_paths(first_plan, area.robots, area.t_start, area.t_end, first_replan.segments, area.robot_ends)
    if groups_per_batch:
        assert second_plan == spliced != first_plan
    else:
        assert second_plan == first_plan


@pytest.mark.parametrize("groups_per_batch", [0, -1, True, 1.5])
def test_groups_per_batch_must_be_a_positive_number_or_null(groups_per_batch):
    with pytest.raises(ValueError, match="groups_per_batch must be a positive number of groups or null"):
        DCTEPipeline(astar_individual_paths, replan_prioritized, groups_per_batch=groups_per_batch)


def test_contacts_before_a_stage6_interruption_fail_the_run():
    """A physical executor reports contacts in the segment that ends at an interruption; the
    grid validator cannot see them, so the pipeline must count every segment's contacts."""
    scenario = make_scenario(np.zeros((3, 5), dtype=bool), [((0, 0), (0, 4)), ((2, 0), (2, 4))])
    calls = []

    def touching_then_clean(problem, plan, events, time_offset=0):
        calls.append(time_offset)
        if time_offset > 0:
            return GridExecutor()(problem, plan, events, time_offset)
        executed = Plan(tuple(path[:2] for path in plan.paths))
        report = StageReport("execution", 0.0, success=False, details={"collisions": ["contact"]})
        return Execution(executed, (False, False), ("robots 1 and 2: contact at 0.5 s",), (), 1, report)

    result = DCTEPipeline(astar_individual_paths, replan_prioritized).run(
        scenario, RunContext(agent=None), touching_then_clean
    )
    assert calls == [0, 1]
    assert plan_faults(scenario, result.plan) == []  # the grid sees nothing wrong ...
    assert not result.success  # ... but the contact counts
    assert "robots 1 and 2: contact at 0.5 s" in result.failure


def test_a_round_whose_every_group_fails_ends_the_run_with_its_plan_on_the_record():
    def stage3(problem, plan, group, conflicts, context, round_name="stage3", replanned=None):
        area = collision_area(problem, plan, group, conflicts, 1)
        return Replan(area, None, StageReport("joint_replanning", 0.0, 0, False, {}))

    scenario = make_scenario(np.zeros((3, 5), dtype=bool), [((1, 0), (1, 4)), ((1, 4), (1, 0))])
    result = DCTEPipeline(astar_individual_paths, stage3).run(scenario, RunContext(agent=None))
    assert not result.success and result.failure == "stage 3 found no joint plan for robots 1, 2 in round 1"
    (detection,) = [stage.details for stage in result.stages if stage.name == "conflict_detection"]
    unresolved = Plan(tuple(tuple(map(tuple, path)) for path in detection["unresolved_paths"]))
    assert unresolved.paths[0][0] == (1, 0) and unresolved.paths[0][-1] == (1, 4) and detect_conflicts(unresolved)
