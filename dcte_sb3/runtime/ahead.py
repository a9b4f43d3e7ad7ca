"""Stage 3's next attempt trained ahead on a spare worker (``workers.train_ahead``).

A group's attempts run one after another: the next starts only once one has learned no plan,
and a round ends with its slowest group. While an attempt trains and the run's workers have one
to spare (the round's other groups are done), the training process forks. The fork presumes that
the attempt learns no plan and goes on at once with whatever would follow it (the next area,
seed or model, or a robot alone), to the group's end. The trainer then either ends the fork (its
attempt learned a plan) or, having learned none, takes the fork's outcome as its own with its
attempt's record in it. Either way the group's plan, attempts and env steps are those of
attempts in turn, only sooner: a run gives the same plan with or without ``train_ahead``.

Forks exist only on Linux (they die with the process that forked them) and only in local
workers; a fork may fork again when another worker is spare.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import pickle
import signal
import sys
import time
from collections.abc import Callable
from functools import wraps
from typing import Any, TypeVar

from stable_baselines3.common.callbacks import BaseCallback

from dcte_sb3.runtime.workers import give_back_worker, spare_workers_tracked, take_spare_worker

_PR_SET_PDEATHSIG = 1
Function = TypeVar("Function", bound=Callable[..., Any])


class PresumedFailed(Exception):
    """Raised in a fork where its training stops: the fork goes on as if it had learned no plan."""


class Fork:
    """A fork that goes on ahead of an attempt in training, from the trainer's side."""

    def __init__(self, pid: int, reader: int) -> None:
        self.pid = pid
        self.reader = reader
        self.started = time.perf_counter()

    def outcome(self) -> Any:
        """Wait for the fork to end and return what it returned (or raise what it raised), or
        ``None`` if it died without either: the trainer then goes on itself, which gives the
        same outcome. The trainer's own worker is spare while it waits; the fork's becomes the
        trainer's."""
        give_back_worker()
        with os.fdopen(self.reader, "rb") as pipe:
            payload = pipe.read()
        os.waitpid(self.pid, 0)
        _live.discard(self)
        if not payload:
            return None
        value, error = pickle.loads(payload)
        if error is not None:
            raise error
        return value

    def cancel(self) -> float:
        """End the fork (and any fork of its own) and free its worker; the seconds it ran."""
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGTERM)
        os.waitpid(self.pid, 0)
        os.close(self.reader)
        _live.discard(self)
        give_back_worker()
        return time.perf_counter() - self.started


# In a fork: where its outcome goes. In every process: its forks still running.
_outcome_pipe: int | None = None
_live: set[Fork] = set()
# A fork keeps the training it left, unclosed: its TensorBoard writer's thread is the trainer's.
_left_behind: list[BaseException] = []


def can_fork() -> bool:
    return sys.platform.startswith("linux") and hasattr(os, "fork")


def in_fork() -> bool:
    return _outcome_pipe is not None


def fork_ahead() -> Fork | None:
    """Fork: return the fork to the caller (``None`` if the system refuses one), and raise
    :class:`PresumedFailed` in the fork."""
    parent = os.getpid()
    try:
        reader, writer = os.pipe()
    except OSError:
        return None
    # The fork starts with SIGTERM held back until its own handler is in place: a cancel that
    # came sooner would meet the handler it inherited (the run's, or none that ends it) and be lost.
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        pid = os.fork()
    except OSError:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(reader)
        os.close(writer)
        return None
    if pid:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(writer)
        fork = Fork(pid, reader)
        _live.add(fork)
        return fork
    os.close(reader)
    _become_fork(writer, parent)
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    raise PresumedFailed


def _become_fork(writer: int, parent: int) -> None:
    global _outcome_pipe
    if _outcome_pipe is not None:
        os.close(_outcome_pipe)  # the trainer's own way to its trainer: held, it would hide its end
    _outcome_pipe = writer
    _live.clear()  # the trainer's forks are not this one's
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:
        os._exit(1)
    signal.signal(signal.SIGTERM, _end_fork)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the trainer's: it ends its forks


def _end_fork(signum: int, frame: object) -> None:
    for fork in list(_live):
        fork.cancel()
    os._exit(1)


def settled_in_fork(function: Function) -> Function:
    """Decorate stage 3's replanning: in a fork, its outcome goes to the trainer and the fork
    exits instead of returning."""

    @wraps(function)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            value = function(*args, **kwargs)
        except BaseException as error:
            if in_fork():
                _send_and_exit(None, error)
            raise
        if in_fork():
            _send_and_exit(value, None)
        return value

    return wrapper  # type: ignore[return-value]


def _send_and_exit(value: Any, error: BaseException | None) -> None:
    try:
        payload = pickle.dumps((value, error))
    except Exception as unpicklable:
        payload = pickle.dumps((None, RuntimeError(f"{error!r} (not picklable: {unpicklable})")))
    try:
        with os.fdopen(_outcome_pipe, "wb") as pipe:
            pipe.write(payload)
    finally:
        os._exit(0)


def left_behind(error: PresumedFailed) -> None:
    """Keep the training a fork left (through the exception's traceback) from being collected."""
    _left_behind.append(error)


class TrainAhead(BaseCallback):
    """Forks the training process once a worker is spare (polled every ``poll_every`` steps):
    the trainer goes on training with :attr:`fork` set, and the fork's training stops with
    :class:`PresumedFailed`."""

    def __init__(self, poll_every: int = 16, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.poll_every = poll_every
        self.fork: Fork | None = None
        self._refused = False

    def _on_step(self) -> bool:
        if self.fork is None and not self._refused and self.n_calls % self.poll_every == 0 and take_spare_worker():
            self.fork = fork_ahead()
            if self.fork is None:
                # no fork to be had (process or file limits): the attempts go in turn
                self._refused = True
                give_back_worker()
        return True


#: what a trainer :func:`trained_ahead` wraps gives back in the fork, beside the presumed result
PRESUMED = object()


def trained_ahead(trainer: Callable[..., Any], presumed: Any) -> Callable[..., tuple[Any, Any]]:
    """``trainer`` (:func:`~dcte_sb3.rl.training.train_on_grid`'s arguments, ``callback``
    among them) with a spare worker going on ahead of its training, if the run has one.

    The wrapped trainer gives the training's result and the fork gone on ahead of it
    (``None``: none went), and, in the fork itself, ``presumed`` (a result that learned no
    plan) and :data:`PRESUMED`. A training that raises ends its fork first."""

    @wraps(trainer)
    def train(*args: Any, **kwargs: Any) -> tuple[Any, Any]:
        ahead = TrainAhead() if can_fork() and spare_workers_tracked() else None
        try:
            result = trainer(*args, callback=ahead, **kwargs)
        except PresumedFailed as stopped:
            left_behind(stopped)
            return presumed, PRESUMED
        except BaseException:
            if ahead is not None and ahead.fork is not None:
                ahead.fork.cancel()
            raise
        return result, None if ahead is None else ahead.fork

    return train
