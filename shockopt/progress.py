"""Progress of long runs for a person at a terminal: the stage, its iterations, the
best verified fit so far.  Silent unless a sink is installed: the command line installs
one on a terminal without ``--quiet`` (cli._progress_line); the API and the tests see
nothing."""

from __future__ import annotations

import contextlib
import os
import sys

_sink = None


def write_line(text: str, tty: bool) -> None:
    """One progress line on stderr: on a terminal the updating line (cut to the
    terminal's width), else a plain ``progress:`` line (the command line's and the
    supervising parent's)."""
    if not tty:
        print(f"progress: {text}", file=sys.stderr, flush=True)
        return
    try:
        width = os.get_terminal_size(sys.stderr.fileno()).columns - 1
    except OSError:
        width = 99
    print(f"\r\033[K{text[:width]}", end="", file=sys.stderr, flush=True)


@contextlib.contextmanager
def shown_by(sink):
    """Send progress to ``sink(text)`` within the block."""
    global _sink
    before, _sink = _sink, sink
    try:
        yield
    finally:
        _sink = before


def say(text: str) -> None:
    if _sink is not None:
        _sink(text)


def active() -> bool:
    """Whether anyone listens (a solver's callback skips its work when not)."""
    return _sink is not None


def iteration(label: str, k: int, objective: float, infeasibility: float) -> None:
    """A solver's iteration: its count, objective and largest constraint violation."""
    say(f"{label}: iteration {k}, objective {objective:.4g}, infeasibility {infeasibility:.2g}")


def stage(entry: dict) -> None:
    """A finished solve stage (strategy's stage record)."""
    if _sink is None:
        return
    fit = entry.get("verified_nrmse")
    fit = f", verified {fit * 100:.2f} %" if fit is not None else ""
    say(f"{entry['stage']}: {entry['status']}, {entry['iterations']} iterations{fit}")
