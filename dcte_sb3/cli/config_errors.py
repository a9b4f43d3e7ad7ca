"""Hydra's own config errors (an unknown group option, a bad override) as one line.

Hydra prints them over several lines and exits before any job runs. ``dcte-run`` holds what is
written to stderr until its first job starts, and on such an exit prints :func:`one_line` of it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from dcte_sb3.cli.status import EXIT_BAD_INPUT


class StartupStderr:
    """stderr that holds what is written until the first job starts; then everything held is
    written out and the rest passes straight through."""

    def __init__(self, stream) -> None:
        self._stream = stream
        self._held: list[str] | None = []

    def write(self, text: str) -> int:
        if self._held is None:
            return self._stream.write(text)
        self._held.append(text)
        return len(text)

    def release(self) -> None:
        if self._held is not None:
            self._stream.write("".join(self._held))
            self._held = None

    def take(self) -> str:
        """What was held, which is then dropped; later writes pass through."""
        text = "".join(self._held or [])
        self._held = None
        return text

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def one_line(hydra_message: str) -> str:
    """Hydra's multi-line config error as one line: the message, then any list of options."""
    parts: list[str] = []
    listing: list[str] | None = None
    for raw in hydra_message.splitlines():
        line = raw.strip()
        if line.startswith("Config search path"):
            break
        if not line or line.startswith(("Set the environment variable HYDRA_FULL_ERROR", "full_key:", "object_type=")):
            continue
        if listing is not None and raw.startswith(("\t", "  ")):
            listing.append(line)
            continue
        if listing is not None:
            parts[-1] += " " + ", ".join(listing)
            listing = None
        parts.append(line)
        if line.endswith(":") and line.lower().startswith("available"):
            listing = []
    if listing:
        parts[-1] += " " + ", ".join(listing)
    text = ""
    for part in parts:
        text += part if not text else (" " if text.endswith((".", ":")) else "; ") + part
    return text or "invalid configuration"


@contextmanager
def one_line_config_errors(command: str, app_started: Callable[[], bool]) -> Iterator[None]:
    """Around a Hydra app's start: stderr held until the app releases it (``StartupStderr``), and
    Hydra's own config error (it exits 1 before the app runs) said as one line and exit status 2."""
    stderr = sys.stderr
    startup = StartupStderr(stderr)
    sys.stderr = startup
    try:
        yield
    except SystemExit as stop:
        if stop.code not in (0, None, EXIT_BAD_INPUT) and not app_started():
            print(f"{command}: {one_line(startup.take())}", file=stderr)
            sys.exit(EXIT_BAD_INPUT)
        raise
    finally:
        startup.release()
        sys.stderr = stderr
