"""A long design shows its progress on a terminal (the stage, its iterations, the best
verified fit so far), and nothing of it when the output is not a terminal or with
--quiet.  A real pseudo-terminal, a real process."""

from __future__ import annotations

import os
import pty
import subprocess
import sys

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
    assert shown != quiet, text


def test_no_progress_when_the_output_is_not_a_terminal(tmp_path, run_cli):
    (tmp_path / "small.yaml").write_text(SMALL)
    code, out, err = run_cli("design", tmp_path / "small.yaml", "--out", tmp_path / "d",
                             "--no-pdf")  # fmt: skip
    assert code == 0 and "best so far" not in out + err and "\r" not in err
