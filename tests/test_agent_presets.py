import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf, open_dict

from dcte_sb3 import PERDQN, PERQRDQN, PrioritizedReplayBuffer
from dcte_sb3.config import CONF_DIR, load_group_config
from dcte_sb3.envs import scenario_env
from dcte_sb3.rl.agent import env_options, joint_agent, model_factory
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import LocalWorkers
from dcte_sb3.stages.execute import GridExecutor
from dcte_sb3.stages.individual import exploring_starts, single_robot_envs


def test_paper_preset_is_faithful():
    paper = load_group_config("agent", "paper")
    model = paper.model
    assert model.learning_rate == 0.01 and model.gamma == 0.9
    assert model.exploration_final_eps == pytest.approx(0.1)
    assert model.target_update_interval == 200 and model.buffer_size == 2000 and model.batch_size == 32
    assert list(model.policy_kwargs.net_arch) == [10]
    assert paper.joint_timesteps == 16000
    assert paper.env.reward_shaping is False and paper.early_stopping.patience is None
    assert not paper.get("joint_retry_model")  # stage 3's retries train the paper's model too


@pytest.mark.parametrize(("name", "algorithm"), [("paper", PERDQN), ("tuned", PERDQN), ("qrdqn", PERQRDQN)])
def test_agent_presets_build_their_prioritized_learner(paper3, name, algorithm):
    agent = load_group_config("agent", name)
    env = scenario_env(paper3, "single", 0, **env_options(agent))
    model = model_factory(agent)(env=env, seed=0)
    assert type(model) is algorithm and isinstance(model.replay_buffer, PrioritizedReplayBuffer)
    assert model.batch_size == 32


def test_joint_model_may_set_a_key_the_model_section_lacks(paper3):
    agent = load_group_config("agent", "tuned")
    OmegaConf.set_struct(agent, True)  # as Hydra composes it
    with open_dict(agent):
        agent.joint_model.batches_per_draw = 1
    joint, options = joint_agent(agent)
    assert joint.model.batches_per_draw == 1 and "batches_per_draw" not in agent.model
    model = model_factory(joint)(env=scenario_env(paper3, "joint", [0, 1], **options), seed=0)
    assert model.batches_per_draw == 1 and model.gradient_steps == joint.model.gradient_steps == 8


def test_unknown_preset_names_the_available_ones():
    with pytest.raises(FileNotFoundError, match="available: paper, qrdqn, tuned"):
        load_group_config("agent", "fast")


@pytest.mark.parametrize("exploring", [0.0, 1.0])  # 1.0: no training episode starts on the robot's start
def test_stage_1s_training_with_early_stopping_finds_the_shortest_path_from_the_start(paper3, exploring):
    agent = load_group_config("agent", "tuned")
    agent.single_robot_exploring_starts = exploring
    start, goal = paper3.starts[2], paper3.goals[2]
    make_env, make_eval_env = single_robot_envs(agent, paper3.grid, start, goal)
    assert make_env().exploring_starts == exploring and make_eval_env().exploring_starts == 0.0
    result = train_on_grid(
        make_env,
        model_factory(agent),
        make_eval_env=make_eval_env,
        total_timesteps=agent.single_robot_timesteps,
        n_envs=agent.n_envs,
        seed=0,
        check_freq=agent.early_stopping.check_freq,
        patience=agent.early_stopping.patience,
    )
    assert result.best is not None and result.best.steps == 9
    assert result.best.path()[0] == start == (4, 0) and result.best.path()[-1] == goal == (4, 9)
    assert result.env_steps < agent.single_robot_timesteps  # stopped early


def test_stage_1s_exploring_starts_are_the_tuned_presets_and_not_the_papers():
    assert exploring_starts(load_group_config("agent", "tuned")) == 0.9
    assert exploring_starts(load_group_config("agent", "paper")) == 0.0


def test_the_qrdqn_preset_is_the_tuned_one_but_for_its_learner():
    tuned, qrdqn = load_group_config("agent", "tuned"), load_group_config("agent", "qrdqn")
    assert qrdqn.model._target_ == "dcte_sb3.PERQRDQN" and qrdqn.model.policy_kwargs.n_quantiles == 25
    assert qrdqn.model.learning_rate == tuned.model.learning_rate and qrdqn.joint_env == tuned.joint_env


def test_a_joint_rollout_improves_by_its_sum_of_costs_not_only_its_makespan():
    """With several robots the makespan is the slowest robot's: a detour of another robot must
    still count against the plan (it cost paper3 seed 15 the optimum)."""
    from dcte_sb3.rl.callbacks import GreedyRollout, _better

    arrive = [(0, 0), (0, 1), (0, 2), (0, 3)]  # robot 1 takes 3 steps in every plan
    straight = GreedyRollout([[a, b] for a, b in zip(arrive, [(5, 0), (5, 1), (5, 2), (5, 2)])], True, False)
    detour = GreedyRollout([[a, b] for a, b in zip(arrive, [(5, 0), (4, 0), (4, 1), (5, 1)])], True, False)
    assert (straight.steps, detour.steps) == (3, 3)
    assert (straight.cost, detour.cost) == (3 + 2, 3 + 3)
    assert _better(straight, detour) and not _better(detour, straight) and not _better(straight, straight)


def test_a_training_without_any_solved_rollout_gives_up_at_give_up_after(paper3):
    agent = load_group_config("agent", "tuned")
    agent.model.learning_starts = 10**6  # never trains: its greedy rollouts stay unsolved
    result = train_on_grid(
        lambda: scenario_env(paper3, "single", 0, **env_options(agent)),
        model_factory(agent),
        total_timesteps=16_000,
        n_envs=agent.n_envs,
        seed=0,
        check_freq=400,
        patience=2,
        give_up_after=1_200,
    )
    assert result.best is None and result.gave_up
    assert result.env_steps == 1_200  # the first check at or past the limit
    with pytest.raises(ValueError, match="give_up_after must be at least 1"):
        train_on_grid(
            lambda: scenario_env(paper3, "single", 0, **env_options(agent)),
            model_factory(agent),
            total_timesteps=100,
            give_up_after=0,
        )


@pytest.mark.heavy  # 2 to 3 minutes on 2 cores: out of make test, run with pytest -m heavy
def test_the_paper_preset_solves_paper3_at_a_seed_whose_robots_all_learn(paper3):
    """The paper's own recipe end to end (``agent=paper``, the default pipeline), at seed 1: its
    three stage-1 trainings reach their first solved rollout within 2,000 of their 16,000 steps
    on the machine of ``benchmarks/notes/2026-12-25-paper-stage1.md``, a wide margin. Seven of
    20 seeds end in stage 1 there (a robot that reaches its goal at most 4 times), and which
    seeds do depends on the machine's floating point, so a fixed seed is all a test can hold."""
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        cfg = compose("config", overrides=["agent=paper", "seed=1"])
    pipeline = instantiate(cfg.pipeline, _convert_="all")
    context = RunContext(agent=cfg.agent, seed=1, workers=LocalWorkers(2))
    result = pipeline.run(paper3, context, GridExecutor())
    assert result.success, result.failure
    assert result.plan.sum_of_costs <= 29  # the optimum is 28
