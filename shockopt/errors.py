"""Error types that cross layers (the command line maps them to exit codes)."""

from __future__ import annotations


class Failure(RuntimeError):
    """A run that could not produce a result (exit 3); the message says why."""
