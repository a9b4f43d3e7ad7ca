"""The table a run ends with: per robot its path length and waits, per stage its time and steps."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from dcte_sb3.pipeline.base import PipelineResult
from dcte_sb3.world.grid import distance_map
from dcte_sb3.world.scenario import Scenario


def print_summary(
    scenario: Scenario, result: PipelineResult, wall_time_s: float, console: Console | None = None
) -> None:
    console = console or Console()
    plan = result.plan
    robots = Table(title="robots")
    for column in ("robot", "start", "goal", "shortest", "cost", "waits"):
        robots.add_column(column, justify="right")
    for robot, spec in enumerate(scenario.robots):
        shortest = int(distance_map(scenario.grid, spec.goal)[spec.start])
        cost = str(plan.costs[robot]) if plan is not None else "-"
        waits = str(plan.waits(robot)) if plan is not None else "-"
        robots.add_row(str(robot + 1), str(list(spec.start)), str(list(spec.goal)), str(shortest), cost, waits)
    stages = Table(title="stages")
    for column in ("stage", "seconds", "env steps", "ok"):
        stages.add_column(column, justify="right")
    for stage in result.stages:
        stages.add_row(stage.name, f"{stage.wall_time_s:.2f}", f"{stage.env_steps:,}", "yes" if stage.success else "no")
    console.print(robots)
    console.print(stages)
    track = next((s.details["track"] for s in reversed(result.stages) if "track" in s.details), None)
    if track is not None:
        print_track(track, console)
    if result.success:
        console.print(
            f"[bold green]validated plan[/]: sum of costs {plan.sum_of_costs}, makespan {plan.makespan}, "
            f"{result.env_steps:,} env steps, {wall_time_s:.1f} s"
        )
    else:
        console.print(f"[bold red]planning failed[/]: {result.failure}")
        for fault in result.faults[:10]:
            console.print(f"  {fault}")


def print_track(track: dict, console: Console | None = None) -> None:
    """The pybullet tracker's measurements (a ``track.json`` record): a row per robot, then totals."""
    console = console or Console()
    table = Table(title="pybullet LIMO tracking")
    for column in ("robot", "reached", "time to goal (s)", "max CTE (m)", "RMS CTE (m)"):
        table.add_column(column, justify="right")
    for robot in track["robots"]:
        table.add_row(
            str(robot["robot"]),
            "yes" if robot["reached_goal"] else "no",
            "-" if robot["time_to_goal_s"] is None else f"{robot['time_to_goal_s']:.1f}",
            f"{robot['max_cross_track_error_m']:.3f}",
            f"{robot['rms_cross_track_error_m']:.3f}",
        )
    console.print(table)
    distance = track["min_robot_distance_m"]
    console.print(
        f"min robot distance {'-' if distance is None else f'{distance:.2f} m'}; contacts: "
        f"{track['robot_robot_contacts']} robot-robot, {track['robot_obstacle_contacts']} robot-obstacle; "
        f"{track['sim_time_s']:.1f} s simulated in {track['wall_time_s']:.1f} s "
        f"({track['real_time_factor']:.0f}x real time)"
    )
    for line in (track["failures"] + track["contacts"])[:10]:
        console.print(f"  {line}")
