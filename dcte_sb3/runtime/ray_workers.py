"""Stage work on a pool of warm Ray actors (``workers=ray``): stage 1's robots and stage 3's
groups of a round.

Ray is imported only when a run with these workers first sends work (``pip install
'dcte_sb3[ray]'``). ``address`` is ``None`` for a Ray started in this process (``num_cpus`` CPUs,
default all; ``"local"`` starts a new one even if another runs), ``"auto"`` to join the cluster
this machine belongs to, the head's ``host:port`` (the address ``ray start --head`` prints), or a
``ray://host:port`` URL (Ray Client): what ``ray.init(address=...)`` takes. The nodes need the
same dcte_sb3 installed.

Warm workers: the run's first stage work starts a pool of actors (:class:`WarmWorker`), one per
``num_cpus_per_task`` CPUs of the cluster (at most ``max_in_flight``, and no more than the work
needs; a later stage with more jobs adds to it), and every later job of the run goes to them:
stage 1, the rounds of stage 3 and the replans after events. Each actor imports torch and what
the run has imported of dcte_sb3 (its stages and pipeline) once, when it starts, instead of on
each worker process's first task; the pool is
released when the run ends. A job goes to an idle actor, so a long training never holds up the
jobs queued behind it. The time from ``ray.init`` to a ready pool is :attr:`RayWorkers.startup_s`
(``result.json``'s ``workers_startup_s``).

Files: a task writes its models and TensorBoard files to the run directory's path on its node.
When that node shares the run directory with this one (a local Ray, or a cluster on a shared
file system) they are in place already; otherwise the task sends back every file it wrote there,
and this process writes them into the run directory. A marker file that this process writes into
the run directory, with a token of its own, tells a task which case it is in.

Ctrl-C, SIGTERM and the run's time limit stop the remote work: a local Ray that the run started
is shut down with it when the run ends, and on a cluster the actors with a job are killed
(``ray.kill``). An actor lost with its node stops the run as :class:`WorkersLost` (resumable).
Seeds are per robot and per group, and each actor runs one torch thread, so a seed gives the same
paths here as with ``workers=local`` (whose forked processes also run job after job).
"""

from __future__ import annotations

import os
import re
import secrets
import signal
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dcte_sb3.runtime.workers import Job, Result, WorkersLost, worker_node

MARKER = ".ray_run_dir"


def call_and_collect(
    function: Callable[[Job], Result], job: Job, output_dir: str | None, token: str | None
) -> tuple[Result, dict[str, bytes], str | None]:
    """What a Ray task runs: ``function(job)``, then the files it wrote under ``output_dir``
    (relative path -> bytes) when this node does not share that directory with the driver, and
    the Ray node it ran on (``None`` outside Ray)."""
    import torch as th

    th.set_num_threads(1)
    started = time.time()
    result = function(job)
    node = worker_node()
    if output_dir is None or _shares_run_dir(Path(output_dir), token):
        return result, {}, node
    root = Path(output_dir)
    written = {}
    for path in root.rglob("*"):
        # one second of slack: some file systems keep modification times to the second
        if path.is_file() and path.name != MARKER and path.stat().st_mtime >= started - 1.0:
            written[str(path.relative_to(root))] = path.read_bytes()
    return result, written, node


class WarmWorker:
    """A Ray actor of the pool: it imports torch and ``modules`` once, at its start, and then runs
    jobs (:func:`call_and_collect`) one at a time until the run releases it."""

    def __init__(self, modules: Sequence[str] = ()) -> None:
        import importlib

        import torch as th
        import torch._dynamo  # noqa: F401  (a process's first torch optimizer imports it: about a second)

        for name in modules:
            importlib.import_module(name)
        th.set_num_threads(1)

    def ready(self) -> str | None:
        """The actor's Ray node, once it has started."""
        return worker_node()

    def call(
        self, function: Callable[[Job], Result], job: Job, output_dir: str | None, token: str | None
    ) -> tuple[Result, dict[str, bytes], str | None]:
        return call_and_collect(function, job, output_dir, token)


# How long a pool waits for its actors to start (import torch and the stages) before it starts
# sending them jobs anyway: a job sent to an actor that has not started waits for it.
READY_TIMEOUT_S = 120.0


def _shares_run_dir(output_dir: Path, token: str | None) -> bool:
    try:
        return token is not None and (output_dir / MARKER).read_text() == token
    except OSError:
        return False


# host:port, the host a name, an IPv4 address or a bracketed IPv6 one; optionally as ray://
_ADDRESS = re.compile(r"(ray://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})")


def check_ray_address(address: str | None) -> None:
    """Refuse, in one line, an address ``ray.init`` would not take: it takes ``None``,
    ``"auto"``, ``"local"``, ``host:port`` and ``ray://host:port``."""
    if address is None or address in ("auto", "local"):
        return
    match = _ADDRESS.fullmatch(str(address))
    if match is None or not 0 < int(match[3]) < 65536:
        raise ValueError(
            f"workers.address must be null, auto, local, the head's host:port or a ray://host:port URL, got {address!r}"
        )


@dataclass
class RayWorkers:
    """Stage work on a pool of warm Ray actors; see the module docstring.

    :param address: ``None`` or ``"local"`` (a local Ray), ``"auto"``, the head's ``host:port``,
        or a ``ray://host:port`` URL.
    :param num_cpus_per_task: CPUs Ray reserves for each actor of the pool (each runs one torch
        thread); the pool has one actor per that many CPUs of the cluster.
    :param num_cpus: CPUs of a local Ray (``None``: all); ignored when joining a cluster.
    :param max_in_flight: the most jobs running at once, the pool's largest size (``None``: as
        many as the cluster's CPUs hold).
    :param worker_niceness: the nice value of a local Ray's workers, the actors of the pool
        (0 to 19; ``None``: Ray's own, 15, which makes them yield the CPU to every other process
        of the machine, Ray's own among them); ignored when joining a cluster, whose nodes set it.
    :param name: the workers' label in ``result.json``.
    """

    address: str | None = None
    num_cpus_per_task: float = 1.0
    num_cpus: int | None = None
    max_in_flight: int | None = None
    worker_niceness: int | None = None
    name: str = "ray"
    #: how many jobs ran on each Ray node (its id), over the run: ``result.json``'s
    #: ``tasks_per_node``
    tasks_per_node: dict[str, int] = field(default_factory=dict, init=False)
    #: seconds spent starting Ray (``ray.init``) and the pool's actors, over the run:
    #: ``result.json``'s ``workers_startup_s``
    startup_s: float = field(default=0.0, init=False)
    _started_ray: bool = field(default=False, init=False, repr=False)
    _token: str = field(default_factory=lambda: secrets.token_hex(16), init=False, repr=False)
    _markers: set[Path] = field(default_factory=set, init=False, repr=False)
    _actors: list[Any] = field(default_factory=list, init=False, repr=False)

    def __post_init__(self) -> None:
        check_ray_address(self.address)
        if not self.num_cpus_per_task > 0:
            raise ValueError(f"workers.num_cpus_per_task must be positive, got {self.num_cpus_per_task}")
        for key in ("num_cpus", "max_in_flight"):
            value = getattr(self, key)
            if value is not None and int(value) < 1:
                raise ValueError(f"workers.{key} must be at least 1 or null, got {value}")
        if self.worker_niceness is not None and not 0 <= int(self.worker_niceness) <= 19:
            raise ValueError(f"workers.worker_niceness must be 0 to 19 or null, got {self.worker_niceness}")

    @property
    def runs_in_process(self) -> bool:
        return False

    @property
    def starts_local_ray(self) -> bool:
        """Whether the run starts a Ray of its own (and shuts it down at its end)."""
        return self.address in (None, "local")

    def _ray(self):
        try:
            import ray
        except ImportError:
            raise RuntimeError("workers=ray needs Ray: pip install 'dcte_sb3[ray]'") from None
        if not ray.is_initialized():
            started = time.perf_counter()
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "logging_level": "ERROR"}
            if self.starts_local_ray:
                options["num_cpus"] = self.num_cpus
                if self.worker_niceness is not None:
                    options["_system_config"] = {"worker_niceness": int(self.worker_niceness)}
            # ray.init installs its own SIGTERM handler, which exits at once; the run's handler
            # must stay, so that SIGTERM stops the remote work and records an interrupted run.
            handlers = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
            ray.init(address=self.address, **options)
            for number, handler in handlers.items():
                signal.signal(number, handler)
            self._started_ray = True
            self.startup_s += time.perf_counter() - started
        return ray

    def _pool(self, ray, jobs: int) -> list[Any]:
        """The pool's actors, grown (up to the cluster's CPUs and ``max_in_flight``) to as many
        as ``jobs`` can use, and waited for until they have started."""
        size = max(1, int(ray.cluster_resources().get("CPU", 1) // self.num_cpus_per_task))
        if self.max_in_flight is not None:
            size = min(size, int(self.max_in_flight))
        wanted = min(size, jobs) - len(self._actors)
        if wanted > 0:
            started = time.perf_counter()
            actor = ray.remote(num_cpus=self.num_cpus_per_task, max_restarts=0, max_task_retries=0)(WarmWorker)
            modules = _run_modules()
            new = [actor.remote(modules) for _ in range(wanted)]
            ray.wait([worker.ready.remote() for worker in new], num_returns=wanted, timeout=READY_TIMEOUT_S)
            self._actors += new
            self.startup_s += time.perf_counter() - started
        return list(self._actors)

    def run(
        self,
        function: Callable[[Job], Result],
        jobs: Sequence[Job],
        finished: Callable[[Job, Result], None],
        output_dir: Path | None = None,
    ) -> None:
        if not jobs:
            return
        ray = self._ray()
        if output_dir is not None:
            output_dir.mkdir(parents=True, exist_ok=True)
            (output_dir / MARKER).write_text(self._token)
            self._markers.add(output_dir / MARKER)
        idle = self._pool(ray, len(jobs))
        shared = ray.put(function)  # sent to the object store once, not with every job
        queue = list(jobs)
        running: dict[Any, tuple[Job, Any]] = {}
        directory = None if output_dir is None else str(output_dir)
        try:
            while queue or running:
                while queue and idle:
                    job, actor = queue.pop(0), idle.pop(0)
                    running[actor.call.remote(shared, job, directory, self._token)] = (job, actor)
                done, _ = ray.wait(list(running), num_returns=1)
                for ref in done:
                    job, actor = running.pop(ref)
                    result, files, node = _outcome(ray, ref)
                    idle.append(actor)
                    if output_dir is not None:
                        _write_files(output_dir, files)
                    self.tasks_per_node[str(node)] = self.tasks_per_node.get(str(node), 0) + 1
                    finished(job, result)
        except BaseException:
            # A local Ray that this run started stops its actors when close() shuts it down;
            # actors on a cluster outlive an interrupted job, so the busy ones are killed.
            if not (self._started_ray and self.starts_local_ray):
                for _, actor in running.values():
                    ray.kill(actor, no_restart=True)
                    self._actors.remove(actor)
            raise

    def close(self) -> None:
        for marker in self._markers:
            marker.unlink(missing_ok=True)
        self._markers.clear()
        if self._started_ray:
            import ray

            if not self.starts_local_ray:
                for actor in self._actors:
                    ray.kill(actor, no_restart=True)
            ray.shutdown()
            self._started_ray = False
        self._actors.clear()


def _run_modules() -> list[str]:
    """What this process has imported of dcte_sb3 (the stages and pipeline of the run), but the
    command line's: what a pool's actor imports at its start, so that no job imports it later."""
    return sorted(name for name in sys.modules if name.startswith("dcte_sb3.") and not name.startswith("dcte_sb3.cli"))


def _outcome(ray, ref) -> tuple[Any, dict[str, bytes], str | None]:
    """A finished job's result, files and node; its own exception as local workers raise it, or
    :class:`WorkersLost` when its actor or node is gone (Ray does not retry a job)."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as error:
        raise error.cause from None
    except (ray.exceptions.RayActorError, ray.exceptions.NodeDiedError, ray.exceptions.WorkerCrashedError) as error:
        # with no restarts, an actor Ray calls unavailable (its node gone, or out of reach) holds
        # the job until the run ends: stop, resumable, rather than wait
        why = str(error).split(". ")[0].rstrip(".")
        raise WorkersLost(f"workers=ray lost a task ({type(error).__name__}): {why}") from error


def _write_files(root: Path, files: dict[str, bytes]) -> None:
    for relative, content in files.items():
        target = root / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_name(target.name + ".partial")
        partial.write_bytes(content)
        os.replace(partial, target)
