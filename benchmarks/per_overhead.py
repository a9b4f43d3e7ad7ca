"""PER's cost and benefit: PERDQN with prioritized replay against SB3's DQN with uniform replay.

    python benchmarks/per_overhead.py [--seeds 10] [--agent tuned] [--scenarios paper3 warehouse]

Each part runs three learners: PERDQN (default ``batches_per_draw``), PERDQN with
``batches_per_draw=1`` (priorities written back after every gradient step) and SB3's DQN.

1. Throughput: env steps per second of each on the same env and seeds, in one run, full budget
   (no early stopping), reported as a ratio to DQN's. Target (issue 16): PER costs at most 10 %
   on the tuned preset.
2. Steps to solve: env steps until the greedy rollout first reaches the goal (checked every
   100 steps), for every single robot of each scenario over ``--seeds`` seeds, with and without PER;
   a run that never solves counts at its budget (the agent's stage-1 budget for the robot).
3. Sum tree: microseconds per prioritized search of a batch of 32 (``SumTree.find``) on trees of
   20,000 and 1,000,000 leaves, the median of 2,000 searches.
4. Optimizer: milliseconds per PERDQN gradient step (``train``) on a 32 x 32 room with the
   preset's network, with torch's fused CPU Adam (the tuned preset) and with the default one.
5. Train: where a gradient step's time goes, DQN's ``train`` on its uniform buffer against
   PERDQN's on the prioritized one (alpha 0, uniform priorities, and the preset's alpha, with
   the default ``batches_per_draw`` and with 1: priorities written back after every step), on
   the same filled buffer, network and batches; with the time of the buffer's ``sample`` and
   ``update_priorities`` apart (hot: called in a loop of their own). Target (issue 16): PER costs at
   most 10 % per gradient step.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import statistics
import time

import numpy as np
import torch as th
from stable_baselines3 import DQN
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.env_util import make_vec_env

from dcte_sb3 import PERDQN
from dcte_sb3.config import load_group_config
from dcte_sb3.envs import scenario_env
from dcte_sb3.rl.agent import env_options, model_factory
from dcte_sb3.rl.sum_tree import SumTree
from dcte_sb3.rl.training import train_on_grid
from dcte_sb3.stages.individual import single_robot_budget
from dcte_sb3.world import distance_map, load_scenario


def uniform_factory(agent):
    """The same agent as plain SB3 DQN with its uniform ReplayBuffer."""
    per = model_factory(agent)
    kwargs = dict(per.keywords)
    kwargs.pop("replay_buffer_kwargs", None)
    # PERDQN's own policy names (EmbeddingMlpPolicy) as classes, which DQN takes too
    kwargs["policy"] = PERDQN.policy_aliases.get(kwargs["policy"], kwargs["policy"])

    def make(**more):
        return DQN(replay_buffer_class=ReplayBuffer, **kwargs, **more)

    return make


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--agent", default="tuned")
    parser.add_argument("--scenarios", nargs="+", default=["paper3", "warehouse"])
    parser.add_argument("--throughput-steps", type=int, default=16_000)
    parts = ["throughput", "solve", "sumtree", "optimizer", "train", "all"]
    parser.add_argument("--part", choices=parts, default="all")
    args = parser.parse_args()
    th.set_num_threads(1)
    agent = load_group_config("agent", args.agent)
    factories = {
        "PERDQN + PER": model_factory(agent),
        "PERDQN + PER, batches_per_draw 1": functools.partial(model_factory(agent), batches_per_draw=1),
        "DQN (uniform)": uniform_factory(agent),
    }
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, 1 torch thread, Python {platform.python_version()}")
    print(f"agent: {args.agent}, n_envs {agent.n_envs}, batch {agent.model.batch_size}\n")

    if args.part in ("throughput", "all"):
        throughput(agent, factories, args.throughput_steps)
    if args.part in ("solve", "all"):
        steps_to_solve(agent, factories, args.scenarios, args.seeds)
    if args.part in ("sumtree", "all"):
        sum_tree_search()
    if args.part in ("optimizer", "all"):
        gradient_step_time(agent)
    if args.part in ("train", "all"):
        train_step_breakdown(agent)


def gradient_step_time(agent, steps: int = 800) -> None:
    """PERDQN.train's time per gradient step, fused Adam against torch's default Adam."""
    from stable_baselines3.common.logger import configure

    room = load_scenario("movingai/room-32-32-4-even-1.scen", num_robots=1)
    print("| Adam | ms per gradient step (batch 32) |\n|---|---|")
    for label, fused in (("fused", True), ("default", False)):
        model_agent = agent.copy()
        model_agent.model.policy_kwargs.optimizer_kwargs = {"fused": fused}
        options = env_options(model_agent)
        env = make_vec_env(
            lambda options=options: scenario_env(room, "single", 0, **options), n_envs=agent.n_envs, seed=0
        )
        model = model_factory(model_agent)(env=env, seed=0)
        model.learn(2000)
        model.set_logger(configure(None, []))
        start = time.perf_counter()
        model.train(steps, int(agent.model.batch_size))
        print(f"| {label} | {1000 * (time.perf_counter() - start) / steps:.2f} |")


def train_step_breakdown(agent, steps: int = 2000, repeats: int = 5) -> None:
    """Milliseconds per gradient step of each learner's ``train``, medians over ``repeats``
    alternating rounds, on one buffer filled by 5,000 steps of the preset on room-32-32-4."""
    from stable_baselines3.common.logger import configure

    room = load_scenario("movingai/room-32-32-4-even-1.scen", num_robots=1)
    options = env_options(agent)
    batch = int(agent.model.batch_size)
    models = {}
    alpha = agent.model.replay_buffer_kwargs.alpha
    for name, factory, extra in (
        ("DQN, uniform ReplayBuffer", uniform_factory(agent), {}),
        ("PERDQN, alpha 0", model_factory(agent), {"replay_buffer_kwargs": {"alpha": 0.0, "beta0": 0.4}}),
        (f"PERDQN, alpha {alpha}", model_factory(agent), {}),
        (f"PERDQN, alpha {alpha}, batches_per_draw 1", model_factory(agent), {"batches_per_draw": 1}),
    ):
        env = make_vec_env(lambda: scenario_env(room, "single", 0, **options), n_envs=agent.n_envs, seed=0)
        model = factory(env=env, seed=0, **extra)
        model.learn(5000)
        model.set_logger(configure(None, []))
        models[name] = model
    times: dict[str, list[float]] = {name: [] for name in models}
    parts: dict[str, list[float]] = {"sample": [], "update_priorities": []}
    names = list(models)
    for repeat in range(repeats):
        for name in names if repeat % 2 == 0 else names[::-1]:
            start = time.perf_counter()
            models[name].train(steps, batch)
            times[name].append(1000 * (time.perf_counter() - start) / steps)
        buffer = models[names[2]].replay_buffer
        start = time.perf_counter()
        samples = [buffer.sample(batch) for _ in range(steps)]
        parts["sample"].append(1000 * (time.perf_counter() - start) / steps)
        errors = np.random.default_rng(repeat).random(batch)
        start = time.perf_counter()
        for sample in samples:
            buffer.update_priorities(sample.indices, errors)
        parts["update_priorities"].append(1000 * (time.perf_counter() - start) / steps)
    base = statistics.median(times[names[0]])
    print(f"train() on room-32-32-4 robot 1, batch {batch}, {steps} gradient steps x {repeats} rounds:\n")
    print("| learner | ms per gradient step (median) | against DQN |\n|---|---|---|")
    for name in names:
        median = statistics.median(times[name])
        print(f"| {name} | {median:.3f} | {median / base:.3f} |")
    uniform_sample = []
    buffer = models[names[0]].replay_buffer
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(steps):
            buffer.sample(batch)
        uniform_sample.append(1000 * (time.perf_counter() - start) / steps)
    print("\n| part | ms per call (median) |\n|---|---|")
    print(f"| ReplayBuffer.sample | {statistics.median(uniform_sample):.3f} |")
    print(f"| PrioritizedReplayBuffer.sample | {statistics.median(parts['sample']):.3f} |")
    print(f"| PrioritizedReplayBuffer.update_priorities | {statistics.median(parts['update_priorities']):.3f} |\n")


def sum_tree_search(batch: int = 32, repeats: int = 2000) -> None:
    """Time one batch's prioritized search, as PrioritizedReplayBuffer.sample runs it."""
    print("| leaves | us per search of a batch of 32 (median) |\n|---|---|")
    rng = np.random.default_rng(0)
    for leaves in (20_000, 1_000_000):
        tree = SumTree(leaves)
        tree.update(np.arange(leaves), rng.random(leaves))
        times = []
        for _ in range(repeats):
            values = (np.arange(batch) + rng.random(batch)) * (tree.total / batch)
            start = time.perf_counter()
            tree.find(values)
            times.append(time.perf_counter() - start)
        print(f"| {leaves:,} | {1e6 * statistics.median(times):.0f} |")


def throughput(agent, factories, total_timesteps: int, seeds: int = 4) -> None:
    """Time ``learn`` alone (no env or model construction), alternating which learner goes first."""
    paper3 = load_scenario("paper3")
    seconds = dict.fromkeys(factories, 0.0)
    names = list(factories)
    for seed in range(seeds):
        for name in names if seed % 2 == 0 else names[::-1]:
            env = make_vec_env(
                lambda: scenario_env(paper3, "single", 0, **env_options(agent)), n_envs=agent.n_envs, seed=seed
            )
            model = factories[name](env=env, seed=seed)
            start = time.perf_counter()
            model.learn(total_timesteps)
            seconds[name] += time.perf_counter() - start
    rates = {name: seeds * total_timesteps / spent for name, spent in seconds.items()}
    print(f"throughput on paper3 robot 1, {seeds} seeds x {total_timesteps} steps, full budget:\n")
    print("| learner | env steps/s |\n|---|---|")
    for name, rate in rates.items():
        print(f"| {name} | {rate:,.0f} |")
    print()
    for name in names[:-1]:
        ratio = rates[name] / rates["DQN (uniform)"]
        print(f"{name}: throughput ratio {ratio:.3f} (cost {100 * (1 - ratio):.1f} %; target <= 10 %)")
    print()


def steps_to_solve(agent, factories, scenarios: list[str], seeds: int) -> None:
    print("steps to solve (greedy rollout reaches the goal; budget: the agent's stage-1 budget):\n")
    print("| scenario | learner | solved | median steps | mean steps | optimal paths |\n|---|---|---|---|---|---|")
    for scenario_name in scenarios:
        scenario = load_scenario(scenario_name)
        for name, factory in factories.items():
            steps, solved, optimal = solve_runs(scenario, agent, factory, seeds)
            runs = len(steps)
            print(
                f"| {scenario_name} | {name} | {solved}/{runs} | {statistics.median(steps):,.0f} | "
                f"{statistics.fmean(steps):,.0f} | {optimal}/{runs} |"
            )


def solve_runs(scenario, agent, factory, seeds: int) -> tuple[list[int], int, int]:
    """Train every single robot of ``scenario`` for each seed until its greedy rollout first
    solves (checked every 100 steps). Returns the steps to solve (the budget for a run that
    never does), how many runs solved, and how many of those found a shortest path."""
    steps, solved, optimal = [], 0, 0
    for robot, spec in enumerate(scenario.robots):
        shortest = distance_map(scenario.grid, spec.goal)[spec.start]
        budget = single_robot_budget(agent, shortest)
        for seed in range(seeds):
            result = train_on_grid(
                lambda robot=robot: scenario_env(scenario, "single", robot, **env_options(agent)),
                factory,
                total_timesteps=budget,
                n_envs=agent.n_envs,
                seed=seed,
                check_freq=100,
                patience=0,
            )
            found = result.best is not None
            solved += found
            optimal += found and result.best.steps == shortest
            steps.append(result.first_success_step if found else budget)
    return steps, solved, optimal


if __name__ == "__main__":
    main()
