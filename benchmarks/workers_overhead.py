"""The cost of ``workers=ray`` against ``workers=local`` (issues 13 and 44), paired in one run.

    python benchmarks/workers_overhead.py [--pairs 3] [--cases paper3 room16 room32]
        [--backends local ray local_no_ahead ray_nice0] [--csv rows.csv]

Each trial runs the same ``dcte-run`` once per backend, in an order that rotates between trials,
and reads the pipeline's wall time from ``result.json``. The Ray run's wall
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

from rows import write_rows

CASES = {
    "paper3": [],
    "room16": ["scenario=movingai", "scenario.path=movingai/room-32-32-4-even-1.scen", "scenario.num_robots=16"],
    "room32": ["scenario=movingai", "scenario.path=movingai/room-32-32-4-even-1.scen", "scenario.num_robots=32"],
}
BACKENDS = {
    "local": ["workers=local", "n_jobs=2"],
    "ray": ["workers=ray", "workers.num_cpus=2"],
    # local workers without train-ahead, which Ray does not have: Ray's overhead like for like
    "local_no_ahead": ["workers=local", "n_jobs=2", "workers.train_ahead=false"],
    # Ray's actors at the run's own nice value, not Ray's 15
    "ray_nice0": ["workers=ray", "workers.num_cpus=2", "workers.worker_niceness=0"],
}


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
    parser.add_argument("--pairs", type=int, default=3, help="trials per case: each runs every backend once")
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--backends", nargs="+", default=["local", "ray"], choices=list(BACKENDS))
    parser.add_argument("--csv", type=Path, help="write one row per run here")
    args = parser.parse_args()
    if args.backends[0] != "local":
        parser.error("the first backend is the one the others are compared with: local")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    startups = [ray_startup_s() for _ in range(3)]
    startup = statistics.median(init_s + imports_s for init_s, imports_s in startups)
    init_s = statistics.median(init_s for init_s, _ in startups)
    imports_s = statistics.median(imports_s for _, imports_s in startups)
    print(
        f"a cold Ray's start-up, median of 3: {startup:.2f} s (ray.init {init_s:.2f} s, "
        f"then the workers' first imports {imports_s:.2f} s)\n"
    )
    print("| case | trial | backend | wall s | start-up s | over local | minus start-up, over local | peak MB |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for case in args.cases:
            ratios: dict[str, list[tuple[float, float]]] = {backend: [] for backend in args.backends[1:]}
            for trial in range(args.pairs):
                # the order rotates between trials, so that no backend always runs first
                order = args.backends[trial % len(args.backends) :] + args.backends[: trial % len(args.backends)]
                outcome = {}
                for position, backend in enumerate(order):
                    run_dir = Path(scratch) / f"{case}_{trial}_{backend}"
                    outcome[backend] = (position, *timed_run([*CASES[case], *BACKENDS[backend]], run_dir))
                local_s = outcome["local"][1]["wall_time_s"]
                for backend in args.backends:
                    position, result, peak = outcome[backend]
                    wall_s, started_s = result["wall_time_s"], result.get("workers_startup_s", 0.0)
                    same = result["paths"] == outcome["local"][1]["paths"]
                    if backend != "local":
                        ratios[backend].append((wall_s / local_s, (wall_s - started_s) / local_s))
                    rows.append(
                        dict(
                            case=case,
                            trial=trial,
                            backend=backend,
                            position=position,
                            wall_time_s=wall_s,
                            workers_startup_s=started_s,
                            peak_mb=round(peak),
                            same_paths_as_local=same,
                            sum_of_costs=result["sum_of_costs"],
                            success=result["success"],
                        )
                    )
                    print(
                        f"| {case} | {trial} | {backend} | {wall_s:.1f} | {started_s:.1f} | {wall_s / local_s:.3f} "
                        f"| {(wall_s - started_s) / local_s:.3f} | {peak:,.0f} |" + ("" if same else " other paths!")
                    )
            for backend, pairs in ratios.items():
                total, net = statistics.median(r for r, _ in pairs), statistics.median(n for _, n in pairs)
                print(f"| {case} | median | {backend} | | | {total:.3f} | {net:.3f} | |")
    if args.csv:
        write_rows(args.csv, rows)
        print(f"\nrows: {args.csv}")


if __name__ == "__main__":
    main()
