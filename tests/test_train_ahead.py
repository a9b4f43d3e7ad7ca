"""Stage 3's next attempt trained ahead on a spare worker: the same replan as attempts in turn."""

import multiprocessing
import os
import signal
import sys
import time

import pytest
from stage3_cases import agent, corridor

from dcte_sb3.deadline import TimeLimitReached
from dcte_sb3.plans.conflicts import detect_conflicts
from dcte_sb3.runtime import workers
from dcte_sb3.runtime.ahead import PRESUMED, PresumedFailed, fork_ahead, settled_in_fork, trained_ahead
from dcte_sb3.runtime.context import RunContext
from dcte_sb3.runtime.workers import run_jobs, spare_workers_tracked, take_spare_worker
from dcte_sb3.stages.replan import replan_jointly
from dcte_sb3.stages.replan.training import discard_later_attempts

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks are Linux only")


@settled_in_fork
def _ahead(outcome):
    """Fork; the fork ends with ``outcome`` (returned, or raised if an exception); the caller
    takes the fork's outcome as its own."""
    try:
        fork = fork_ahead()
    except PresumedFailed:
        if isinstance(outcome, BaseException):
            raise outcome from None
        return outcome
    return fork.outcome()


def test_a_trainer_trained_ahead_without_a_spare_worker_trains_alone():
    calls = []

    def trainer(*args, **kwargs):
        calls.append((args, kwargs))
        return "result"

    assert not spare_workers_tracked()
    assert trained_ahead(trainer, "presumed")(1, total_timesteps=8) == ("result", None)
    assert calls == [((1,), {"total_timesteps": 8, "callback": None})]


def test_a_trainer_trained_ahead_gives_the_presumed_result_where_its_fork_stops():
    def stopped_in_the_fork(*args, **kwargs):
        raise PresumedFailed

    assert trained_ahead(stopped_in_the_fork, "presumed")() == ("presumed", PRESUMED)

    def crashed(*args, **kwargs):
        raise ValueError("bad window")

    with pytest.raises(ValueError, match="bad window"):
        trained_ahead(crashed, "presumed")()


def test_the_trainer_takes_what_its_fork_returns_or_raises():
    assert _ahead({"plan": (1, 2)}) == {"plan": (1, 2)}
    with pytest.raises(TimeLimitReached, match="time_limit_s=5 reached in stage3_round2"):
        _ahead(TimeLimitReached(5, "stage3_round2"))


def test_a_fork_that_dies_without_an_outcome_leaves_the_trainer_to_go_on():
    try:
        fork = fork_ahead()
    except PresumedFailed:
        os._exit(3)
    assert fork.outcome() is None


def test_a_cancelled_fork_is_ended():
    try:
        fork = fork_ahead()
    except PresumedFailed:
        time.sleep(60)
        os._exit(0)
    assert fork.cancel() < 10
    with pytest.raises(ProcessLookupError):
        os.kill(fork.pid, 0)


def test_a_fork_ended_while_it_asks_for_a_spare_worker_leaves_the_count_free():
    # A fork polls the shared spare count as it trains; SIGTERM ends it with os._exit. Ended
    # inside the count's lock, it left the lock taken and its trainer waiting for good (a run
    # hung in CI). Each fork here does nothing but poll, so SIGTERM lands inside the lock often.
    spare = multiprocessing.get_context("fork").Value("i", 1)
    with workers._spare_workers(spare):
        for _ in range(40):
            assert take_spare_worker()
            try:
                fork = fork_ahead()
            except PresumedFailed:
                while True:
                    take_spare_worker()
            time.sleep(0.01)  # the fork is polling by then
            os.kill(fork.pid, signal.SIGTERM)
            os.waitpid(fork.pid, 0)
            os.close(fork.reader)
            assert spare.get_lock().acquire(timeout=5), "the fork's end left the spare count locked"
            spare.get_lock().release()
            workers.give_back_worker()
    assert spare.value == 1


def test_a_fork_cancelled_as_soon_as_it_is_made_is_ended():
    # The fork inherits this process's SIGTERM handler until it installs its own; here one that
    # ends nothing, as a run's or Ray's need not. A cancel in that gap was lost, and the trainer
    # waited for the fork's whole training (60 s in CI).
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: None)
    try:
        for _ in range(5):
            try:
                fork = fork_ahead()
            except PresumedFailed:
                time.sleep(5)
                os._exit(0)
            assert fork.cancel() < 3
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_the_workers_a_batch_leaves_idle_are_spare():
    def takes(_):
        taken = [take_spare_worker() for _ in range(3)]
        for _ in range(sum(taken)):
            workers.give_back_worker()
        return taken, spare_workers_tracked()

    results = []
    run_jobs(takes, ["one job"], 3, lambda job, result: results.append(result), train_ahead=True)
    assert results == [([True, True, False], True)]
    results.clear()
    run_jobs(takes, ["one job"], 3, lambda job, result: results.append(result), train_ahead=False)
    assert results == [([False, False, False], False)]
    assert not spare_workers_tracked()  # only while jobs run


def _quick_or_waiting(job):
    if job == "quick":
        return True
    # every worker has a job at first: one is spare once the quick job is done
    for _ in range(500):
        if take_spare_worker():
            return True
        time.sleep(0.01)
    return False


def test_a_worker_whose_job_is_done_is_spare_to_the_others():
    results = {}
    run_jobs(_quick_or_waiting, ["quick", "waiting"], 2, results.__setitem__, train_ahead=True)
    assert results == {"quick": True, "waiting": True}


def _strip_timings(details):
    return [{k: v for k, v in a.items() if k not in ("wall_time_s", "search_time_s")} for a in details["attempts"]]


def _replan_both_ways(**stage):
    """The corridor pair replanned in this process, and then with a spare worker to go ahead."""
    problem, plan = corridor()
    conflicts = detect_conflicts(plan)

    def replan(_):
        return replan_jointly(problem, plan, (0, 1), conflicts, RunContext(agent=agent(), seed=0), **stage)

    in_turn = replan(None)
    results = []
    run_jobs(replan, ["group"], 2, lambda job, result: results.append(result), train_ahead=True)
    return in_turn, results[0]


@pytest.mark.slow
def test_an_attempt_trained_ahead_gives_the_replan_of_attempts_in_turn():
    # the first attempt learns nothing (learning rate 0) and gives up; the retry learns
    in_turn, ahead = _replan_both_ways(
        model={"learning_rate": 0.0}, retry_model={"learning_rate": 0.001}, give_up_steps=2000, alone_attempts=0
    )
    attempts = in_turn.report.details["attempts"]
    assert attempts[0]["result"].startswith("gave up") and attempts[1]["result"].startswith("solved")
    assert ahead.report.details["trained_ahead"] == [1]
    assert ahead.segments == in_turn.segments
    assert _strip_timings(ahead.report.details) == _strip_timings(in_turn.report.details)
    assert ahead.report.env_steps == in_turn.report.env_steps


@pytest.mark.slow
def test_a_fork_whose_attempt_learns_a_plan_is_cancelled():
    in_turn, ahead = _replan_both_ways()
    assert len(in_turn.report.details["attempts"]) == 1
    assert ahead.report.details["trained_ahead_cancelled_s"] > 0
    assert ahead.segments == in_turn.segments
    assert _strip_timings(ahead.report.details) == _strip_timings(in_turn.report.details)


def test_a_cancelled_fork_leaves_no_files_of_the_attempts_it_trained(tmp_path):
    names = [
        "stage3_round2_robots1-2_attempt1_1",  # the attempt that learned a plan
        "stage3_round2_robots1-2_attempt2_1",  # trained ahead
        "stage3_round2_robots2_attempt4_1",  # a robot of the group alone, trained ahead
        "stage3_round2_robots3-4_attempt2_1",  # another group's
        "stage3_round12_robots1-2_attempt2_1",  # another round's
    ]
    for name in names:
        (tmp_path / "tensorboard" / name).mkdir(parents=True)
    (tmp_path / "models").mkdir()
    for name in ("stage3_round2_robots1-2_attempt1.zip", "stage3_round2_robots1-2_attempt3.zip"):
        (tmp_path / "models" / name).touch()
    discard_later_attempts(RunContext(agent=None, run_dir=tmp_path), "stage3_round2", (0, 1), attempt=0)
    assert sorted(p.name for p in (tmp_path / "tensorboard").iterdir()) == sorted([names[0], names[3], names[4]])
    assert [p.name for p in (tmp_path / "models").iterdir()] == ["stage3_round2_robots1-2_attempt1.zip"]
