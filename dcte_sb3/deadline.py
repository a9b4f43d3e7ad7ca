"""A run's wall-clock budget (``time_limit_s``), which stages check at their safe points."""

from __future__ import annotations

import time
from dataclasses import dataclass


class TimeLimitReached(Exception):
    """The run's wall-clock budget (``time_limit_s``) ran out; raised at the next safe point."""

    def __init__(self, limit_s: float, where: str) -> None:
        # Both in args: the exception crosses from stage-1 worker processes by pickling.
        super().__init__(limit_s, where)
        self.limit_s = limit_s
        self.where = where

    def __str__(self) -> str:
        return f"time limit time_limit_s={self.limit_s:g} reached in {self.where}"


@dataclass(frozen=True)
class Deadline:
    """When a run's wall-clock budget ends. The clock is ``time.time``, which forked workers
    share with the process that started the run, and Ray tasks on other machines to within
    their clock synchronisation (``time.monotonic`` is per machine)."""

    limit_s: float
    ends_at: float

    @classmethod
    def after(cls, limit_s: float) -> Deadline:
        return cls(float(limit_s), time.time() + float(limit_s))

    def remaining_s(self) -> float:
        return self.ends_at - time.time()

    def passed(self) -> bool:
        return self.remaining_s() <= 0.0

    def check(self, where: str) -> None:
        """Raise :class:`TimeLimitReached` once the budget has run out."""
        if self.passed():
            raise TimeLimitReached(self.limit_s, where)
