"""DCTE on paper3 (or another scenario) with the default config over many seeds.

    python benchmarks/dcte_paper3.py [--seeds 20] [overrides ...]   # e.g. agent=paper, scenario=corridor

Prints each seed's outcome and a table: success, sum of costs against the optimum (by CBS, on
the scenario the overrides give), wall time, env steps. Targets (issue 4): on paper3 success in
at least 19 of 20 seeds, sum of costs at most 1.05 x the optimum (28), median wall time at most
10 s on the 2-core machine (the paper reports 3 min 36 s). The wall time is the pipeline's own
(stages 1 to 6, what result.json records), without the Python start-up and imports of a fresh
``dcte-run`` process; no TensorBoard files or models are written.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import torch as th
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from dcte_sb3.baselines.cbs import conflict_based_search
from dcte_sb3.cli.run import EXIT_SUCCESS  # noqa: F401  (registers the config resolvers)
from dcte_sb3.config import CONF_DIR
from dcte_sb3.reports.results import lower_bound
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import LocalWorkers


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("overrides", nargs="*", help="Hydra overrides, as for dcte-run")
    args = parser.parse_args()
    th.set_num_threads(1)
    rows = []
    optimum = None
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        for seed in range(args.seeds):
            cfg = compose("config", overrides=[f"seed={seed}", *args.overrides])
            scenario = instantiate(cfg.scenario, _convert_="all")
            if optimum is None:
                search = conflict_based_search(scenario.grid, scenario.starts, scenario.goals, 60)
                optimum = None if search.plan is None else search.plan.sum_of_costs
                print(
                    f"{scenario.name}: optimal sum of costs {optimum} (CBS), lower bound {lower_bound(scenario)} "
                    "(the sum of the robots' shortest paths)",
                    flush=True,
                )
            pipeline = instantiate(cfg.pipeline, _convert_="all")
            executor = instantiate(cfg.tracker, _convert_="all")
            context = RunContext(agent=cfg.agent, seed=seed, workers=LocalWorkers(int(cfg.n_jobs)))
            started = time.perf_counter()
            result = pipeline.run(scenario, context, executor)
            seconds = time.perf_counter() - started
            cost = result.plan.sum_of_costs if result.success else None
            rows.append((seed, result.success, cost, seconds, result.env_steps))
            replans = [stage.details for stage in result.stages if stage.name == "joint_replanning"]
            attempts = sum(len(details.get("attempts", ())) for details in replans)
            print(
                f"seed {seed:2d}: success {result.success}, sum of costs {cost}, {seconds:.1f} s, "
                f"{result.env_steps:,} env steps, {len(replans)} joint replanning(s) in {attempts} attempt(s)"
                f"{'' if result.success else ' - ' + str(result.failure)}",
                flush=True,
            )
    solved = [row for row in rows if row[1]]
    times = [row[3] for row in rows]
    costs = [row[2] for row in solved]
    print(
        f"\nmachine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
        f"overrides: {args.overrides}"
    )
    print(f"| runs | success | median SoC | worst SoC / {optimum} | median wall s | max wall s | median env steps |")
    print("|---|---|---|---|---|---|---|")
    worst = max(costs) / optimum if costs and optimum else float("nan")
    print(
        f"| {len(rows)} | {len(solved)}/{len(rows)} | {statistics.median(costs) if costs else '-'} | {worst:.3f} | "
        f"{statistics.median(times):.1f} | {max(times):.1f} | {statistics.median(r[4] for r in rows):,.0f} |"
    )


if __name__ == "__main__":
    main()
