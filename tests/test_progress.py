"""A long design shows its progress: on a terminal one updating line (the stage, each
solver iteration with its objective and infeasibility, the best verified fit so far);
into a log plain lines at most every 2 s and every finished stage; nothing with --quiet.
A real pseudo-terminal, a real process."""

from __future__ import annotations

import os
import pty
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SMALL = "name: small\nsolver: {intervals: 40}\n"


def _on_a_terminal(args, cwd) -> str:
    """Run ``shockopt ARGS`` with stdout and stderr on a pseudo-terminal; its output."""
    import fcntl
    import struct
    import termios

    main, child = pty.openpty()
    fcntl.ioctl(child, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 160, 0, 0))  # 160 columns
    proc = subprocess.Popen([sys.executable, "-m", "shockopt", *args], cwd=cwd, stdin=child,
                            stdout=child, stderr=child, close_fds=True)  # fmt: skip
    os.close(child)
    out = b""
    while True:
        try:
            chunk = os.read(main, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    os.close(main)
    assert proc.wait(timeout=120) == 0, out.decode(errors="replace")
    return out.decode(errors="replace")


@pytest.mark.parametrize("quiet", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_the_design_shows_its_progress_on_a_terminal_only(tmp_path, quiet):
    (tmp_path / "small.yaml").write_text(SMALL)
    args = ["design", "small.yaml", "--out", "d", "--no-pdf"] + (["--quiet"] if quiet else [])
    text = _on_a_terminal(args, tmp_path)
    shown = "best so far" in text and "iterations, verified" in text
    iterations = "iteration 3, objective" in text and "infeasibility" in text
    assert shown != quiet and iterations != quiet, text


def test_into_a_log_the_progress_is_plain_lines_at_most_every_two_seconds(tmp_path, run_cli):
    """stderr no terminal: 'progress:' lines, no carriage return or escape, each either a
    finished stage or at least 2 s after the one before; with --quiet none."""
    import re
    import time

    from shockopt import cli, progress

    (tmp_path / "small.yaml").write_text(SMALL)
    stamps = []
    real_print = print

    def stamped(*args, **kwargs):
        if kwargs.get("file") is sys.stderr and args and str(args[0]).startswith("progress:"):
            stamps.append((time.monotonic(), str(args[0])))
        real_print(*args, **kwargs)

    progress.print = stamped  # the printing module's own print, timed
    try:
        code, out, err = run_cli("design", tmp_path / "small.yaml", "--out", tmp_path / "d",
                                 "--no-pdf")  # fmt: skip
    finally:
        del progress.print
    assert code == 0 and "\r" not in err and "\033" not in err
    lines = [ln for ln in err.splitlines() if ln.startswith("progress:")]
    assert lines and len(lines) == len(stamps)
    for (t0, _), (t1, text) in zip(stamps, stamps[1:], strict=False):
        assert re.search(r"verified [0-9.]+ %", text) or t1 - t0 >= cli.LOG_EVERY - 0.01
    code, out, err = run_cli("design", tmp_path / "small.yaml", "--out", tmp_path / "q",
                             "--no-pdf", "--quiet")  # fmt: skip
    assert code == 0 and "progress:" not in err


SILENT_PHASE = """
import sys, time
from shockopt import progress
from shockopt.cli import _progress_shown
from shockopt.supervise import run_supervised

def work():
    with _progress_shown():
        progress.say("robust stage: iteration 1, objective 0.1, infeasibility 0.01")
        time.sleep({busy})  # one long solver call: the child prints nothing
    time.sleep({after})  # no phase showing progress: no heartbeat
    return 0

sys.exit(run_supervised(work))
"""


def test_a_phase_silent_inside_one_call_still_shows_progress_every_two_seconds(tmp_path):
    """The child sits 5 s in one call after its last progress line: the supervising
    parent says, at most HEARTBEAT (2 s) apart, that the same phase still runs; once the
    phase is over (2.5 s more of work without progress) it says nothing.  A real fork, a
    real process, lines timed as they arrive."""
    import time

    from shockopt.supervise import HEARTBEAT

    script = tmp_path / "silent.py"
    script.write_text(SILENT_PHASE.format(busy=5.0, after=2.5))
    start = time.monotonic()
    with subprocess.Popen([sys.executable, str(script)], stderr=subprocess.PIPE, text=True) as proc:
        arrived = [(time.monotonic() - start, line.rstrip()) for line in proc.stderr]
    assert proc.returncode == 0
    times = [t for t, line in arrived]
    assert all(line.startswith("progress: robust stage: iteration 1") for _, line in arrived)
    assert any("still running" in line for _, line in arrived), arrived
    gaps = np.diff([0.0, *times])
    assert gaps.max() <= HEARTBEAT + 0.6, arrived  # the poll's 0.25 s, a loaded machine
    assert times[-1] < 5.0 + 1.0 and len(arrived) >= 3, arrived  # none after the phase


def test_a_tolerance_run_into_a_log_is_never_silent_for_more_than_two_seconds(tmp_path):
    """``shockopt tolerance`` with stderr into a pipe: 'progress:' lines through the
    workers' start and the samples (chunks done), at most HEARTBEAT (2 s) apart from the
    first to the process's end (the supervising parent fills the silences)."""
    import time

    from shockopt.supervise import HEARTBEAT

    root = Path(__file__).parent.parent
    text = (root / "problems/tolerance.yaml").read_text()
    text = text[: text.index("  # the stand operator's chart")]  # no chart: a short run
    (tmp_path / "tol.yaml").write_text(text.replace("samples: 2000", "samples: 100"))
    part = root / "results/reference/design/profile.csv"
    args = ["tolerance", "tol.yaml", "--profile", str(part), "--workers", "1", "--out", "t"]
    start = time.monotonic()
    with subprocess.Popen(
        [sys.executable, "-m", "shockopt", *args], cwd=tmp_path, stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL, text=True,
    ) as proc:  # fmt: skip
        arrived = [(time.monotonic() - start, line.rstrip()) for line in proc.stderr]
    end = time.monotonic() - start
    assert proc.returncode == 0, arrived
    said = [(t, line) for t, line in arrived if line.startswith("progress:")]
    assert any("chunks of samples done" in line for _, line in said), arrived
    gaps = np.diff([t for t, _ in said] + [end])
    assert gaps.max() <= HEARTBEAT + 0.6, said
