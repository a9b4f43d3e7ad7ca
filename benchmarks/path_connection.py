"""Stage 4's `remove_needless_waits` on the plans finished runs met, against another revision.

    python benchmarks/path_connection.py RUNS_DIR [RUNS_DIR ...] [--against 39a6abf]

Every run directory under RUNS_DIR with a resume cache (``cache/``) is replayed round by round:
its stage-1 paths, then each round's cached stage-3 segments spliced in, then
``remove_needless_waits``, as the pipeline did with its default groups of two robots (a round
whose groups are not all cached ends the replay). Each round's call is timed here and, with
``--against``, with that git revision's ``splice.py`` and ``conflicts.py`` (loaded from ``git
show``) on the same plan; the two must give the same paths. Prints the calls, the total time of each and their ratio.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dcte_sb3.pipeline.dcte import _decode_replan
from dcte_sb3.plans import splice
from dcte_sb3.plans.conflicts import cluster_conflicts, detect_conflicts, split_cluster
from dcte_sb3.plans.plan import Plan


def revision_splice(revision: str, folder: Path):
    """That revision's ``splice`` module, importing its own ``conflicts``."""
    for name in ("splice", "conflicts"):
        text = subprocess.run(
            ["git", "show", f"{revision}:dcte_sb3/pipeline/{name}.py"], capture_output=True, text=True, check=True
        ).stdout
        text = text.replace("from dcte_sb3.plans.conflicts import", "from conflicts_then import")
        (folder / f"{name}_then.py").write_text(text)
    sys.path.insert(0, str(folder))
    spec = importlib.util.spec_from_file_location("splice_then", folder / "splice_then.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def stage4_inputs(cache: Path):
    """The plan of each round of a run, just before its ``remove_needless_waits``."""
    stage1 = sorted(cache.glob("stage1_robot*_*.json"), key=lambda path: int(path.name.split("_")[1][5:]))
    plan = Plan(tuple(tuple(map(tuple, json.loads(path.read_text())["path"])) for path in stage1))
    for round_number in range(1, 1000):
        conflicts = detect_conflicts(plan)
        groups = [group for cluster in cluster_conflicts(conflicts) for group in split_cluster(cluster, conflicts, 2)]
        entries = [
            list(cache.glob(f"stage3_round{round_number}_robots{'-'.join(str(r + 1) for r in group)}_*.json"))
            for group in groups
        ]
        if not groups or not all(entries):
            return
        for found in entries:
            replan = _decode_replan(json.loads(found[0].read_text()))
            area, segments = replan.area, replan.segments
            if segments is not None:
                plan = splice.splice_paths(plan, area.robots, area.t_start, area.t_end, segments, area.robot_ends)
        yield plan
        plan = splice.remove_needless_waits(plan)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--against", help="a git revision to time and check against")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        then = revision_splice(args.against, Path(folder)) if args.against else None
        calls, now_s, then_s = 0, 0.0, 0.0
        for cache in sorted({path.parent for root in args.runs for path in root.rglob("cache/stage1_robot1_*.json")}):
            for plan in stage4_inputs(cache):
                started = time.perf_counter()
                result = splice.remove_needless_waits(plan)
                now_s += time.perf_counter() - started
                if then is not None:
                    started = time.perf_counter()
                    before = then.remove_needless_waits(plan)
                    then_s += time.perf_counter() - started
                    if before.paths != result.paths:
                        raise SystemExit(f"{cache}: {args.against} gives other paths")
                calls += 1
    print(f"{calls} calls of remove_needless_waits: {now_s:.2f} s")
    if then is not None:
        print(f"at {args.against}: {then_s:.2f} s, the same paths; ratio {then_s / now_s:.2f}")


if __name__ == "__main__":
    main()
