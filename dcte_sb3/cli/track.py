"""``dcte-track RESULT_JSON``: drive a run's executed paths with pybullet LIMO robots.

    dcte-track runs/paper3/dcte/<run>/result.json [--gif track.gif] [--out track.json]

The obstacles that appeared during the run (``applied_events``) drop in at their time steps.
Writes ``track.json`` beside the result (or to ``--out``; an existing file is kept unless
``--overwrite``) and prints a table per robot. Exit status 0 when every robot reached its goal
with no contact, 1 when not, 2 for bad input (one line on stderr), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from dataclasses import replace
from pathlib import Path

from dcte_sb3.cli.status import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_SUCCESS, quiet_on_broken_pipe
from dcte_sb3.plans.plan import Plan
from dcte_sb3.plans.problem import PlanningProblem
from dcte_sb3.plans.validate import plan_faults
from dcte_sb3.reports.summary import print_track
from dcte_sb3.tracker.controller import WaypointController
from dcte_sb3.tracker.tracker import TRACK_FILE, PybulletTracker, track_plan, write_track
from dcte_sb3.world import ObstacleEvent, Scenario, ScenarioError, scenario_from_dict


class TrackInputError(Exception):
    """A result file the tracker cannot use; the message is the line shown."""


def load_run(path: Path) -> tuple[Scenario, Plan, list[ObstacleEvent]]:
    """The scenario, the executed plan and the obstacles that appeared, from a ``result.json``."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise TrackInputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise TrackInputError(f"{path}: not a readable JSON file ({error.__class__.__name__})") from None
    if not isinstance(data, dict) or not {"scenario", "paths", "pipeline"} <= set(data):
        raise TrackInputError(f"{path}: not a dcte-run result (needs scenario, pipeline and paths)")
    try:
        scenario = scenario_from_dict(data["scenario"], f"{path}: scenario")
    except ScenarioError as error:
        raise TrackInputError(str(error)) from None
    paths = data["paths"]
    if paths is None:
        raise TrackInputError(f"{path}: the run has no paths to track (it failed: {data.get('failure')})")
    try:
        plan = Plan.from_lists(paths)
    except (TypeError, ValueError, IndexError, KeyError):
        raise TrackInputError(f"{path}: 'paths' must be one list of [row, col] cells per robot") from None
    if plan.n_robots != scenario.n_robots:
        raise TrackInputError(f"{path}: {plan.n_robots} paths for {scenario.n_robots} robots")
    height, width = scenario.grid.shape
    for robot, (cells, spec) in enumerate(zip(plan.paths, scenario.robots), start=1):
        if not cells or cells[0] != spec.start:
            raise TrackInputError(f"{path}: robot {robot}'s path does not begin at its start {list(spec.start)}")
        outside = next((c for c in cells if not (0 <= c[0] < height and 0 <= c[1] < width)), None)
        if outside is not None:
            raise TrackInputError(f"{path}: robot {robot}'s path leaves the {height}x{width} map at {list(outside)}")
    try:
        events = [
            ObstacleEvent(int(e["t"]), tuple((int(r), int(c)) for r, c in e["block"]))
            for e in data.get("applied_events") or []
        ]
    except (TypeError, ValueError, KeyError):
        raise TrackInputError(f"{path}: 'applied_events' must be a list of {{t, block}} entries") from None
    return scenario, plan, events


def _parser() -> argparse.ArgumentParser:
    defaults = WaypointController()
    parser = argparse.ArgumentParser(prog="dcte-track", description=__doc__.split("\n\n")[0])
    parser.add_argument("result", type=Path, help="a result.json written by dcte-run")
    parser.add_argument("--gif", type=Path, default=None, help="also write a GIF of the run (TinyRenderer)")
    parser.add_argument("--out", type=Path, default=None, help=f"where to write {TRACK_FILE} (default: beside RESULT)")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing track file")
    parser.add_argument("--speed", type=float, default=defaults.speed_mps, help="cruise speed in m/s")
    return parser


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


@quiet_on_broken_pipe
def main(argv: list[str] | None = None) -> None:
    args = _parser().parse_args(argv)
    out = args.out or args.result.parent / TRACK_FILE
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        if out.exists() and not args.overwrite:
            raise TrackInputError(f"{out} exists; pass --overwrite or choose another --out")
        scenario, plan, events = load_run(args.result)
        problem = PlanningProblem.from_scenario(scenario)
        try:
            tracker = PybulletTracker(controller=WaypointController(speed_mps=args.speed))
        except ValueError as error:
            raise TrackInputError(str(error)) from None
        _, record = track_plan(problem, plan, events, tracker, gif_path=args.gif)
        faults = plan_faults(scenario, plan, events)
        if faults:
            # A plan the grid validator rejects is not a success however well it was driven.
            record = replace(record, failures=[f"plan: {fault}" for fault in faults] + record.failures)
    except TrackInputError as error:
        print(f"dcte-track: {error}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        print("dcte-track: interrupted; nothing written", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)
    write_track(out, record)
    print_track(record.to_dict())
    print(f"dcte-track: {'all robots reached their goals without contact' if record.success else 'FAILED'} -> {out}")
    sys.exit(EXIT_SUCCESS if record.success else EXIT_FAILED)


if __name__ == "__main__":
    main()
