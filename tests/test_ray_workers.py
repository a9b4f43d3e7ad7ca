"""workers=ray: the same paths as workers=local, files back in the run directory, interruption
and resume across backends. Skipped only where Ray cannot be installed (make test installs it)."""

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from dcte_sb3.runtime.ray_workers import MARKER, RayWorkers, call_and_collect

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'dcte_sb3[ray]')")


def dcte_run(run_dir, *overrides, timeout=300):
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "progress_bar=false", "plot=false"]
    return subprocess.run([*command, *overrides], capture_output=True, text=True, timeout=timeout)


def write_model(job):
    directory, name = job
    (directory / "models").mkdir(parents=True, exist_ok=True)
    (directory / "models" / name).write_bytes(b"weights")
    return name.upper()


def test_a_task_sends_back_its_files_only_where_it_does_not_share_the_run_directory(tmp_path):
    (tmp_path / MARKER).write_text("token-of-this-run")
    assert call_and_collect(write_model, (tmp_path, "a.zip"), str(tmp_path), "token-of-this-run")[:2] == ("A.ZIP", {})
    # another node: no marker with this run's token there, so the files travel with the result
    elsewhere = tmp_path / "node2"
    result, files, _ = call_and_collect(write_model, (elsewhere, "b.zip"), str(elsewhere), "token-of-this-run")
    assert result == "B.ZIP" and files == {"models/b.zip": b"weights"}


@pytest.mark.parametrize(
    "address", [None, "auto", "local", "localhost:6379", "10.0.0.7:6379", "[::1]:6379", "ray://head-node:10001"]
)
def test_every_address_ray_init_takes_is_accepted(address):
    assert RayWorkers(address=address).address == address
    assert RayWorkers(address=address).starts_local_ray == (address in (None, "local"))


@pytest.mark.parametrize("address", ["localhost", "ray://head", "head:0", "head:70000", "http://head:6379", "auto "])
def test_an_address_ray_init_would_not_take_is_refused(address):
    with pytest.raises(ValueError, match="workers.address must be null, auto, local, the head's host:port or a ray://"):
        RayWorkers(address=address)


def test_bad_ray_settings_are_refused():
    with pytest.raises(ValueError, match="num_cpus_per_task must be positive"):
        RayWorkers(num_cpus_per_task=0)
    with pytest.raises(ValueError, match="worker_niceness must be 0 to 19 or null"):
        RayWorkers(worker_niceness=-1)


def test_importing_the_package_does_not_import_ray():
    code = "import sys, dcte_sb3, dcte_sb3.runtime.ray_workers; assert 'ray' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).returncode == 0


@pytest.mark.slow
def test_the_pool_starts_warm_actors_once_and_sends_them_every_later_job():
    """Two batches of jobs, as stage 1 and a round of stage 3 send them: the same two actors
    (one per CPU) run all of them, with torch's optimizer machinery and what this process has
    imported of dcte_sb3 (the stages) imported before the first job; only the first batch pays
    the start-up; a job's own exception comes back as itself; the actors run at the nice value
    the run gave its local Ray."""

    import dcte_sb3.stages.replan  # noqa: F401  (as a run has: what the actors import at their start)

    def where(job):
        warm = all(name in sys.modules for name in ("torch._dynamo", "dcte_sb3.stages.replan"))
        return os.getpid(), warm and os.nice(0) == 3

    def fails(job):
        raise ValueError(f"bad job {job}")

    workers = RayWorkers(num_cpus=2, worker_niceness=3)
    first, second = [], []
    try:
        workers.run(where, [0, 1, 2], lambda job, result: first.append(result))
        startup = workers.startup_s
        workers.run(where, [3, 4, 5, 6], lambda job, result: second.append(result))
        with pytest.raises(ValueError, match="bad job 7"):
            workers.run(fails, [7], lambda job, result: None)
    finally:
        workers.close()
    assert all(warm for _, warm in first + second)
    assert len({pid for pid, _ in first}) == 2 and {pid for pid, _ in second} == {pid for pid, _ in first}
    assert startup > 0 and workers.startup_s == startup
    assert sum(workers.tasks_per_node.values()) == 7


@pytest.fixture(scope="module")
def local_reference(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("local") / "run"
    completed = dcte_run(run_dir, "workers=local", "n_jobs=2")
    assert completed.returncode == 0, completed.stderr
    return json.loads((run_dir / "result.json").read_text())


@pytest.mark.slow
def test_workers_ray_gives_the_paths_of_workers_local_and_its_files_land_in_the_run_dir(tmp_path, local_reference):
    run_dir = tmp_path / "run"
    completed = dcte_run(run_dir, "workers=ray", "workers.num_cpus=2")
    assert completed.returncode == 0, completed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    for key in ("paths", "sum_of_costs", "env_steps", "collision_areas"):
        assert result[key] == local_reference[key], key
    stage3 = [stage for stage in result["stages"] if stage["name"] == "joint_replanning"]
    assert stage3, "paper3 needs a joint replanning, so both stages ran on Ray"
    assert {path.name for path in (run_dir / "models").glob("*.zip")} >= {f"stage1_robot{r}.zip" for r in (1, 2, 3)}
    assert list((run_dir / "tensorboard").glob("stage1_robot1_1/events.out.tfevents.*"))
    assert len(list((run_dir / "cache").glob("stage1_robot*.json"))) == 3
    assert not (run_dir / MARKER).exists()
    # one local node ran every task: stage 1's three robots and stage 3's groups
    assert len(result["tasks_per_node"]) == 1 and sum(result["tasks_per_node"].values()) >= 4
    assert 0 < result["workers_startup_s"] < result["wall_time_s"]


def stopped_by_sigterm(run_dir, *overrides):
    """A ``workers=ray`` run (one task at a time) sent SIGTERM once stage 1's first robot is
    cached; the process and its stderr."""
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "progress_bar=false", "plot=false"]
    process = subprocess.Popen(
        [*command, "workers=ray", "workers.max_in_flight=1", *overrides],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 180
    while not list((run_dir / "cache").glob("stage1_robot*.json")) and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=120)
    return process, stderr


@pytest.mark.slow
def test_a_ray_run_stopped_by_sigterm_resumes_with_local_workers(tmp_path, local_reference):
    run_dir = tmp_path / "run"
    process, stderr = stopped_by_sigterm(run_dir, "workers.num_cpus=2")
    assert process.returncode == 130, stderr
    interrupted = json.loads((run_dir / "result.json").read_text())
    assert interrupted["interrupted"] is True and not interrupted["success"]

    resumed = subprocess.run(
        [sys.executable, "-m", "dcte_sb3.cli.run", f"resume={run_dir}", "workers=local", "progress_bar=false"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert resumed.returncode == 0, resumed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["resumed"] is True and result["stages"][0]["resumed_robots"]
    assert result["paths"] == local_reference["paths"]


def test_a_bad_worker_address_is_bad_input(tmp_path):
    completed = dcte_run(tmp_path / "run", "workers=ray", "workers.address=localhost")
    assert completed.returncode == 2
    assert completed.stderr.strip() == (
        "dcte-run: workers.address must be null, auto, local, the head's host:port or a ray://host:port URL, "
        "got 'localhost'"
    )


@pytest.fixture(scope="module")
def two_nodes(tmp_path_factory):
    """A head and a worker node on this machine (Ray's own ``cluster_utils``, one CPU each), the
    worker node's processes started in a directory of their own (given beside the cluster)."""
    from ray.cluster_utils import Cluster

    if ray.is_initialized():
        ray.shutdown()
    elsewhere = tmp_path_factory.mktemp("node2")
    here = os.getcwd()
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    os.chdir(elsewhere)
    try:
        cluster.add_node(num_cpus=1)
    finally:
        os.chdir(here)
    yield cluster, elsewhere
    cluster.shutdown()


@pytest.mark.slow
def test_a_run_on_a_two_node_cluster_gives_the_local_paths_and_brings_every_file_home(
    tmp_path, monkeypatch, two_nodes, local_reference
):
    """The worker node's processes stand in another directory, so the run's relative run
    directory is another place there, as on a node that does not share the run's file system:
    its files must come back with its results."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import instantiate

    from dcte_sb3.cli.run import EXIT_SUCCESS  # noqa: F401  (registers the config resolvers)
    from dcte_sb3.config import CONF_DIR
    from dcte_sb3.runtime.cache import CACHE_DIR, StageCache
    from dcte_sb3.runtime.context import RunContext

    cluster, elsewhere = two_nodes
    monkeypatch.chdir(tmp_path)
    workers = RayWorkers(address=cluster.address)
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
            cfg = compose("config", overrides=["seed=0"])
        run_dir = Path("run")
        context = RunContext(
            agent=cfg.agent, seed=0, workers=workers, run_dir=run_dir, cache=StageCache(run_dir / CACHE_DIR)
        )
        result = instantiate(cfg.pipeline, _convert_="all").run(
            instantiate(cfg.scenario, _convert_="all"), context, instantiate(cfg.tracker, _convert_="all")
        )
        nodes = {node["NodeID"] for node in ray.nodes()}
    finally:
        workers.close()
        ray.shutdown()  # this process leaves the cluster; the fixture ends it
    assert len(nodes) == 2 and result.success
    # both nodes ran tasks, and the workers say which ran how many; so do the stage reports,
    # of each robot of stage 1 and each group of stage 3
    assert set(workers.tasks_per_node) == nodes and sum(workers.tasks_per_node.values()) >= 3
    recorded = [robot["node"] for robot in result.stages[0].details["robots"].values()]
    recorded += [stage.details["node"] for stage in result.stages if stage.name == "joint_replanning"]
    assert Counter(recorded) == Counter(workers.tasks_per_node)
    assert [[list(cell) for cell in path] for path in result.plan.paths] == local_reference["paths"]
    # the worker node's tasks wrote where its processes stand; every one of those files is home
    away = [path for path in (elsewhere / "run").rglob("*") if path.is_file()]
    assert any(path.suffix == ".zip" for path in away), "no task ran on the worker node"
    for path in away:
        assert (tmp_path / "run" / path.relative_to(elsewhere / "run")).read_bytes() == path.read_bytes()
    home = tmp_path / "run"
    assert {path.name for path in (home / "models").glob("*.zip")} >= {f"stage1_robot{r}.zip" for r in (1, 2, 3)}
    assert len(list((home / "cache").glob("stage1_robot*.json"))) == 3
    assert not (home / MARKER).exists()


@pytest.mark.slow
def test_a_cluster_run_stopped_by_sigterm_resumes_with_local_workers(tmp_path, two_nodes, local_reference):
    """``dcte-run`` joins the cluster by the head's host:port; SIGTERM stops its actors there
    and leaves an interrupted result.json, which local workers resume to the local paths."""
    cluster, _ = two_nodes
    run_dir = tmp_path / "run"
    process, stderr = stopped_by_sigterm(run_dir, f"workers.address={cluster.address}")
    assert "dcte-run: interrupted; finished stages recorded in" in stderr, stderr
    # the run kills its busy actors there (ray.cancel of a task that finishes as it is
    # cancelled could abort the driver after its record, ray-project/ray#54798, in Ray 2.61)
    assert process.returncode == 130, stderr
    assert json.loads((run_dir / "result.json").read_text())["interrupted"] is True
    resumed = dcte_run_resume(run_dir)
    assert resumed.returncode == 0, resumed.stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["resumed"] is True and result["paths"] == local_reference["paths"]


def dcte_run_resume(run_dir):
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"resume={run_dir}", "workers=local", "progress_bar=false"]
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_a_node_that_dies_mid_run_stops_it_as_a_resumable_interruption(tmp_path, two_nodes):
    """A third node joins, and is killed (its raylet and workers) once every stage-1 training
    has started: the run ends with exit status 1, one line naming the lost task and how to go
    on, and an interrupted result.json (what ``resume=`` takes). The last test of the module's
    cluster: a node fewer after it."""
    cluster, _ = two_nodes
    doomed = cluster.add_node(num_cpus=1)
    run_dir = tmp_path / "run"
    command = [sys.executable, "-m", "dcte_sb3.cli.run", f"hydra.run.dir={run_dir}", "progress_bar=false", "plot=false"]
    # trainings of 20,000 steps without early stopping: long enough to be running when killed
    long_trainings = ["agent.early_stopping.patience=null", "agent.single_robot_timesteps=20000"]
    process = subprocess.Popen(
        [*command, *long_trainings, "workers=ray", f"workers.address={cluster.address}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while len(list((run_dir / "tensorboard").glob("stage1_robot*"))) < 3 and time.monotonic() < deadline:
        time.sleep(0.2)
    cluster.remove_node(doomed, allow_graceful=False)
    _, stderr = process.communicate(timeout=180)
    lost = [line for line in stderr.splitlines() if line.startswith("dcte-run: workers=ray lost a task (")]
    assert len(lost) == 1 and f"resume={run_dir}" in lost[0], stderr
    assert process.returncode == 1, stderr
    result = json.loads((run_dir / "result.json").read_text())
    assert result["interrupted"] is True and not result["success"]
    assert result["failure"].startswith("workers=ray lost a task")
