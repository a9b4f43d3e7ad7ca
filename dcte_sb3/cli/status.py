"""Exit statuses shared by the commands, and how a ``dcte-run`` sweep gets its jobs' statuses.

Kept apart from :mod:`dcte_sb3.cli.run` so that the Hydra callback and the app share one list
even when the app runs as ``python -m dcte_sb3.cli.run`` (a second copy of that module).
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from pathlib import Path

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

EXIT_SUCCESS, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_STATUS_FILE = "exit_status"
exit_codes: list[int] = []


def quiet_on_broken_pipe(main: Callable) -> Callable:
    """A command piped into ``head`` ends without a traceback when the reader stops reading
    (the recipe from Python's signal documentation)."""

    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        try:
            result = main(*args, **kwargs)
            sys.stdout.flush()
            return result
        except BrokenPipeError:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            sys.exit(EXIT_FAILED)

    return wrapper


class SweepExitStatus(Callback):
    """Gives ``dcte-run -m`` the worst exit status of its jobs, whichever launcher ran them.

    Every job directory of the sweep (one ``.hydra/config.yaml`` each) should hold the job's
    ``exit_status``; a job that left none ended without reporting, which counts as a failure.
    """

    def on_multirun_end(self, config: DictConfig, **kwargs) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        jobs = {path.parent.parent for path in sweep_dir.rglob(".hydra/config.yaml")}
        for job in sorted(jobs):
            try:
                exit_codes.append(int((job / EXIT_STATUS_FILE).read_text()))
            except (OSError, ValueError):
                exit_codes.append(EXIT_FAILED)
