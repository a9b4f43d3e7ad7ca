"""The cost of ``workers=ray`` against ``workers=local`` (issues 13 and 44), paired in one run.

    python benchmarks/workers_overhead.py [--pairs 3] [--cases paper3 room16 room32]

Each pair runs the same ``dcte-run`` twice, local first and then Ray (the order alternates
between pairs), and reads the pipeline's wall time from ``result.json``. The Ray run's wall
time includes starting a local Ray and its pool of warm actors in the run; the run records that
start-up itself (``workers_startup_s``: ``ray.init``, then the actors' imports of torch and the
stages), and the table gives the overhead with and without it. A cold Ray's start-up is also
measured on its own first: ``ray.init``, then one task on each of the two CPUs that imports the
stages, as a worker's first task does (forked local workers inherit those imports from the
run). Peak memory is the largest sum of the resident memory of the run's whole process tree
(the run, its workers, Ray's raylet and workers), sampled every 0.2 s. Target (issue 44): Ray
over local at most 1.10 in the median at 16 and 32 robots, start-up apart. Both backends must
give the same paths; the script says if not.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

CASES = {
    "paper3": [],
    "room16": ["scenario=movingai", "scenario.path=movingai/room-32-32-4-even-1.scen", "scenario.num_robots=16"],
    "room32": ["scenario=movingai", "scenario.path=movingai/room-32-32-4-even-1.scen", "scenario.num_robots=32"],
}
BACKENDS = {"local": ["workers=local", "n_jobs=2"], "ray": ["workers=ray", "workers.num_cpus=2"]}


def tree_rss_mb(root: int) -> float:
    """Resident memory of ``root`` and all its descendants, from /proc."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            status = Path(f"/proc/{entry}/status").read_text()
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
        pid, parent = int(entry), int(fields.get("PPid", "0").strip())
        children.setdefault(parent, []).append(pid)
        rss[pid] = int(fields.get("VmRSS", "0 kB").split()[0])
    total, stack = 0, [root]
    while stack:
        pid = stack.pop()
        total += rss.get(pid, 0)
        stack += children.get(pid, [])
    return total / 1024


def timed_run(overrides: list[str], run_dir: Path) -> tuple[dict, float]:
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "plot=false", "progress_bar=false"]
    process = subprocess.Popen([*command, *overrides], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    peak = 0.0
    stop = threading.Event()

    def sample() -> None:
        nonlocal peak
        while not stop.is_set():
            peak = max(peak, tree_rss_mb(process.pid))
            time.sleep(0.2)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, stderr = process.communicate()
    stop.set()
    sampler.join()
    if process.returncode != 0:
        raise SystemExit(f"{' '.join(overrides)} failed ({process.returncode}): {stderr.strip()[-500:]}")
    return json.loads((run_dir / "result.json").read_text()), peak


WARM_UP = """
import time, ray
started = time.perf_counter()
ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
initialized = time.perf_counter()


@ray.remote(num_cpus=1)
def first_task():
    import torch

    import dcte_sb3.stages.individual
    import dcte_sb3.stages.replan

    torch.optim.Adam(torch.nn.Linear(2, 2).parameters())  # a first optimizer imports torch._dynamo


ray.get([first_task.remote(), first_task.remote()])
print(initialized - started, time.perf_counter() - initialized)
"""


def ray_startup_s() -> tuple[float, float]:
    """``ray.init``'s seconds, and then the workers' first imports' seconds."""
    output = subprocess.run([sys.executable, "-c", WARM_UP], capture_output=True, text=True, check=True).stdout
    init_s, imports_s = map(float, output.split())
    return init_s, imports_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    startups = [ray_startup_s() for _ in range(3)]
    startup = statistics.median(init_s + imports_s for init_s, imports_s in startups)
    init_s = statistics.median(init_s for init_s, _ in startups)
    imports_s = statistics.median(imports_s for _, imports_s in startups)
    print(
        f"Ray start-up, median of 3: {startup:.2f} s (ray.init {init_s:.2f} s, "
        f"then the workers' first imports {imports_s:.2f} s)\n"
    )
    print(
        "| case | pair | local s | ray s | ray start-up s | ray / local | ray minus start-up / local "
        "| peak MB local | peak MB ray |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as scratch:
        for case in args.cases:
            ratios, net = [], []
            for pair in range(args.pairs):
                order = ["local", "ray"] if pair % 2 == 0 else ["ray", "local"]
                outcome = {}
                for backend in order:
                    run_dir = Path(scratch) / f"{case}_{pair}_{backend}"
                    outcome[backend] = timed_run([*CASES[case], *BACKENDS[backend]], run_dir)
                (local, local_peak), (ray, ray_peak) = outcome["local"], outcome["ray"]
                if local["paths"] != ray["paths"]:
                    print(f"| {case} | {pair} | the two backends gave different paths |")
                local_s, ray_s = local["wall_time_s"], ray["wall_time_s"]
                # the run's own start-up where it records one (since issue 44), else the cold one
                ray_startup = ray.get("workers_startup_s", startup)
                ratios.append(ray_s / local_s)
                net.append((ray_s - ray_startup) / local_s)
                print(
                    f"| {case} | {pair} | {local_s:.1f} | {ray_s:.1f} | {ray_startup:.1f} | {ratios[-1]:.3f} "
                    f"| {net[-1]:.3f} | {local_peak:,.0f} | {ray_peak:,.0f} |"
                )
            print(f"| {case} | median | | | | {statistics.median(ratios):.3f} | {statistics.median(net):.3f} | | |")


if __name__ == "__main__":
    main()
