"""Shared fixtures: the reference problem and an in-process CLI runner."""

from __future__ import annotations

import pytest

from shockopt.cli import main
from shockopt.config.schema import reference_problem


@pytest.fixture(scope="session")
def ref():
    """The reference problem as the inner layers read it (a DesignProblem)."""
    return reference_problem().to_domain()


@pytest.fixture
def run_cli(capsys):
    """Run ``shockopt ARGS`` in-process; return (exit code, stdout, stderr)."""

    def run(*args):
        code = main([str(a) for a in args])
        out = capsys.readouterr()
        return code, out.out, out.err

    return run
