"""Property tests: every success any pipeline reports passes an independent check, and the
validator catches every kind of injected fault."""

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dcte_sb3.baselines.cbs import CBSPipeline
from dcte_sb3.config import load_group_config
from dcte_sb3.pipeline.dcte import DCTEPipeline
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.individual import astar_individual_paths, learn_individual_paths
from dcte_sb3.stages.replan import replan_jointly, replan_prioritized
from dcte_sb3.stages.shared_policy import learn_shared_policy_paths
from dcte_sb3.world import ScenarioError, make_scenario


@st.composite
def scenarios(draw, max_side=6, max_robots=4):
    rows, cols = draw(st.integers(3, max_side)), draw(st.integers(3, max_side))
    grid = np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))).reshape(rows, cols)
    grid &= np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))).reshape(rows, cols)
    free = [tuple(map(int, cell)) for cell in np.argwhere(~grid)]
    assume(len(free) >= 2)
    n = draw(st.integers(1, min(max_robots, len(free) // 2)))
    cells = draw(st.permutations(free))[: 2 * n]
    try:
        return make_scenario(grid, list(zip(cells[:n], cells[n:])))
    except ScenarioError:
        assume(False)


def independent_check(scenario, paths):
    """Whether ``paths`` solve ``scenario``, by a few plain lines that share nothing with the
    package: the pipeline's own success rests on its validator, so a test must not use it too."""
    if len(paths) != scenario.n_robots:
        return False
    for path, robot in zip(paths, scenario.robots):
        if not path or path[0] != robot.start or path[-1] != robot.goal:
            return False
        for (r0, c0), (r1, c1) in zip(path, path[1:]):
            if abs(r0 - r1) + abs(c0 - c1) > 1:
                return False
        for r, c in path:
            if not (0 <= r < scenario.grid.shape[0] and 0 <= c < scenario.grid.shape[1]) or scenario.grid[r][c]:
                return False
    horizon = max(len(path) for path in paths)
    at = [[path[min(t, len(path) - 1)] for path in paths] for t in range(horizon + 1)]
    for t in range(horizon + 1):
        if len(set(at[t])) < len(paths):
            return False
        if t < horizon:
            for i in range(len(paths)):
                for j in range(len(paths)):
                    if i != j and at[t][i] == at[t + 1][j] and at[t][j] == at[t + 1][i] and at[t][i] != at[t][j]:
                        return False
    return True


def test_the_independent_check_is_not_blind():
    scenario = make_scenario(np.zeros((1, 3), dtype=bool), [((0, 0), (0, 1)), ((0, 1), (0, 0))])
    assert not independent_check(scenario, [((0, 0), (0, 1)), ((0, 1), (0, 0))])  # a swap
    scenario = make_scenario(np.zeros((2, 2), dtype=bool), [((0, 0), (0, 1)), ((1, 1), (1, 0))])
    assert independent_check(scenario, [((0, 0), (0, 1)), ((1, 1), (1, 0))])
    assert not independent_check(scenario, [((0, 0), (0, 1)), ((1, 1), (0, 1), (1, 1), (1, 0))])  # vertex
    assert not independent_check(scenario, [((0, 0), (1, 1), (0, 1)), ((1, 1), (1, 0))])  # diagonal jump


PIPELINES = {
    "dcte (A*, prioritized)": DCTEPipeline(astar_individual_paths, replan_prioritized),
    "dcte (A*, prioritized, one group at a time)": DCTEPipeline(
        astar_individual_paths, replan_prioritized, groups_per_batch=1
    ),
    "cbs": CBSPipeline(time_limit_s=5),
}


@pytest.mark.parametrize("name", PIPELINES)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(scenario=scenarios())
def test_every_reported_success_passes_the_validator(name, scenario):
    result = PIPELINES[name].run(scenario, RunContext(agent=None))
    if result.success:
        assert independent_check(scenario, result.plan.paths)
    else:
        assert result.failure


def _learned_context():
    agent = load_group_config("agent", "tuned")
    # small budgets: the property is about what is reported, not about how well it learns
    agent.single_robot_timesteps, agent.single_robot_timesteps_per_step = 3000, 0
    agent.joint_timesteps = 6000
    return RunContext(agent=agent, seed=0)


LEARNED_STAGE_1 = {
    "per_dqn": lambda cache: learn_individual_paths,
    "shared_policy": lambda cache: functools.partial(
        learn_shared_policy_paths,
        timesteps=2000,
        cache_dir=str(cache),
        model={"policy": "MultiInputPolicy", "policy_kwargs": {"net_arch": [32]}, "buffer_size": 4000},
    ),
}


# stage 3's defaults, and ways round a resting robot kept whatever other robots they meet
LEARNED_STAGE_3 = {"joint": {}, "rerouted, more partners": {"reroute_more_partners": None}}


@pytest.mark.slow
@pytest.mark.parametrize(
    "stage_1, stage_3", [("per_dqn", "joint"), ("shared_policy", "joint"), ("per_dqn", "rerouted, more partners")]
)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(scenario=scenarios(max_side=5, max_robots=3))
def test_every_success_the_learned_dcte_stages_report_passes_the_validator(
    tmp_path_factory, stage_1, stage_3, scenario
):
    plan_individually = LEARNED_STAGE_1[stage_1](tmp_path_factory.mktemp("policies"))
    pipeline = DCTEPipeline(
        plan_individually, functools.partial(replan_jointly, max_attempts=1, **LEARNED_STAGE_3[stage_3])
    )
    result = pipeline.run(scenario, _learned_context())
    if result.success:
        assert independent_check(scenario, result.plan.paths)
    else:
        assert result.failure


def _valid_plan(scenario):
    result = CBSPipeline(time_limit_s=5).run(scenario, RunContext(agent=None))
    assume(result.success and max(len(p) for p in result.plan.paths) >= 3)
    return result.plan


def _replace(plan, robot, path):
    paths = list(plan.paths)
    paths[robot] = tuple(path)
    return Plan(tuple(paths))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(scenario=scenarios(), data=st.data())
def test_the_validator_catches_injected_faults(scenario, data):
    plan = _valid_plan(scenario)
    assert plan_faults(scenario, plan) == []
    robot = data.draw(st.integers(0, plan.n_robots - 1))
    path = list(plan.paths[robot])
    fault = data.draw(st.sampled_from(["jump", "obstacle", "wrong_goal", "vertex", "swap"]))
    if fault == "jump":
        assume(len(path) >= 3)
        t = data.draw(st.integers(1, len(path) - 2))
        assume(abs(path[t - 1][0] - path[t + 1][0]) + abs(path[t - 1][1] - path[t + 1][1]) == 2)
        broken = _replace(plan, robot, path[:t] + path[t + 1 :])
        expected = "jump"
    elif fault == "obstacle":
        obstacles = [tuple(map(int, c)) for c in np.argwhere(scenario.grid)]
        assume(obstacles)
        cell = data.draw(st.sampled_from(obstacles))
        t = data.draw(st.integers(0, len(path) - 1))
        broken = _replace(plan, robot, path[:t] + [cell] + path[t + 1 :])
        expected = "obstacle"
    elif fault == "wrong_goal":
        assume(len(path) >= 2)
        broken = _replace(plan, robot, path[:-1])
        expected = "not its goal"
    else:
        assume(plan.n_robots >= 2)
        other = data.draw(st.integers(0, plan.n_robots - 1).filter(lambda r: r != robot))
        mate = list(plan.paths[other])
        if fault == "vertex":
            # robot follows the other robot's path exactly: same cell at every step
            broken = _replace(plan, robot, mate)
            expected = "vertex conflict"
        else:
            # the two robots trade places in one step at the start
            a, b = path[0], mate[0]
            assume(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1)
            broken = _replace(_replace(plan, robot, [a, b]), other, [b, a])
            expected = "swap conflict"
    faults = plan_faults(scenario, broken)
    assert any(expected in f for f in faults), (fault, faults)
