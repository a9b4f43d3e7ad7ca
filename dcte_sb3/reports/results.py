"""``result.json``: the machine-readable record of one pipeline run."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from dcte_sb3.pipeline.base import PipelineResult
from dcte_sb3.stages.assists import merge_assists
from dcte_sb3.world.grid import distance_map
from dcte_sb3.world.scenario import Scenario

RESULT_FILE = "result.json"


def lower_bound(scenario: Scenario) -> int:
    """The sum of the robots' shortest-path lengths alone: no plan costs less, with or without
    obstacle events (which only add obstacles), so it is a reference where CBS finds no optimum."""
    return sum(int(distance_map(scenario.grid, robot.goal)[robot.start]) for robot in scenario.robots)


def result_record(
    scenario: Scenario, pipeline: str, seed: int, result: PipelineResult, wall_time_s: float, **extra: Any
) -> dict[str, Any]:
    """The keys other tools read: scenario, pipeline and its label, seed, success and how a run
    ended (``timed_out``, ``interrupted``, ``refused``), paths, costs and references, times, stages.

    ``extra`` adds or overrides keys, e.g. ``optimal_sum_of_costs``, ``label`` or ``error``.
    """
    plan = result.plan
    return {
        "scenario": {
            "name": scenario.name,
            "map_name": scenario.map_name,
            "map": scenario.map_rows(),
            "robots": [{"start": list(r.start), "goal": list(r.goal)} for r in scenario.robots],
            "events": [{"t": e.t, "block": [list(c) for c in e.cells]} for e in scenario.events],
            "cell_size_m": scenario.cell_size_m,
        },
        "pipeline": pipeline,
        "label": pipeline,
        "variant": {},
        "seed": seed,
        "success": result.success,
        "failure": result.failure,
        "timed_out": False,
        "interrupted": False,
        "refused": None,
        "faults": result.faults,
        "paths": plan.to_lists() if plan is not None else None,
        "sum_of_costs": plan.sum_of_costs if plan is not None else None,
        "optimal_sum_of_costs": None,
        "lower_bound": lower_bound(scenario),
        "makespan": plan.makespan if plan is not None else None,
        "costs": list(plan.costs) if plan is not None else None,
        "waits": [plan.waits(r) for r in range(plan.n_robots)] if plan is not None else None,
        "wall_time_s": round(wall_time_s, 4),
        "env_steps": result.env_steps,
        "stages": [stage.to_dict() for stage in result.stages],
        # what the learners were told besides their rewards, over all stages (dcte_sb3.stages.assists)
        "assists": merge_assists(stage.details for stage in result.stages),
        "collision_areas": [
            {
                "robots": [r + 1 for r in a.robots],
                "rows": list(a.rows),
                "cols": list(a.cols),
                "t": [a.t_start, a.t_end],
                "ends": list(a.robot_ends),
            }
            for a in result.areas
        ],
        "applied_events": [{"t": e.t, "block": [list(c) for c in e.cells]} for e in result.applied_events],
        "replans_after_events": result.replans_after_events,
        **extra,
    }


def write_result(run_dir: Path, record: dict[str, Any]) -> Path:
    """Write ``result.json`` atomically: a reader never sees a half-written file."""
    run_dir.mkdir(parents=True, exist_ok=True)
    target = run_dir / RESULT_FILE
    partial = target.with_suffix(".json.partial")
    partial.write_text(json.dumps(record, indent=2) + "\n")
    os.replace(partial, target)
    return target
