"""Stage 3's attempts and what they start from: the exploration rate from the window, the leave
reward dropped after a training that learned nothing, the retry model and env."""

import pytest
from stage3_cases import agent, corridor, learns_nothing, resting_and_passing

from dcte_sb3.envs.grid_world import RETURN_TO_START_REWARD
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.rl.training import TrainingResult
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.stages.replan import (
    replan_jointly,
)
from dcte_sb3.stages.replan.settings import JointReplanSettings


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
