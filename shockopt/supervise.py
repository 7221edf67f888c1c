"""Interrupts that always work: the command runs in a child process.

CasADi and IPOPT run for seconds inside C++ where Python's own SIGINT handler
cannot act (CasADi may even turn Ctrl-C into an ordinary "stopped" solver
status and the run would go on).  So the ``shockopt`` command forks: the child
does the work and ignores SIGINT; the parent only waits.  On Ctrl-C (SIGINT) or
SIGTERM the parent kills the child's whole process group at once (pool workers
included), removes the temporary folders the child reported, and exits with
130 (143 for SIGTERM).  Started with SIGINT ignored (a background job of a
non-interactive shell), the command keeps ignoring it, as Unix programs do.
Results are only ever moved into place by one atomic exchange
(:func:`shockopt.folders.atomic_dir`), so the earlier result stays as it was,
whatever the moment.  If the parent itself is killed, the child dies with it
(``PR_SET_PDEATHSIG``).

The parent also keeps a long phase from going silent.  A solver may sit several
seconds inside one C++ call (an SQP iteration of a nine-scenario robust design
takes about 5 s) where the child cannot print; the child sends each progress line
it shows to the parent (:func:`report_status`), and the parent, which only waits,
says the phase is still running when the child has shown nothing for HEARTBEAT
seconds: on a terminal as the same updating line, else as a plain ``progress:``
line.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import select
import shutil
import signal
import sys
import time

from shockopt import folders
from shockopt.progress import write_line

EXIT_SIGINT, EXIT_SIGTERM = 130, 143

#: the parent says "still running" after this long without a progress line [s]
HEARTBEAT = 2.0
#: how often the parent looks at the child (a signal ends the wait at once) [s]
POLL = 0.25

_status_fd = None


def report_status(text: str, shown: bool = True) -> None:
    """The child's progress line ("" when the phase ends and it is cleared), and whether
    the child printed it (a log gets one line every 2 s), for the parent's heartbeat;
    nothing when not supervised."""
    if _status_fd is None:
        return
    line = f"{int(shown)} {' '.join(text.split())}"
    with contextlib.suppress(OSError):  # a full pipe: the parent is behind, skip
        os.write(_status_fd, (line + "\n").encode()[:4000])


def run_supervised(fn) -> int:
    """Run ``fn()`` (returning an exit code) in a child process; see the module doc."""
    if not hasattr(os, "fork"):
        return fn()
    state = {"signal": None, "pid": None}

    def stop(signum, _frame):
        state["signal"] = signum
        _kill(state["pid"])

    # installed before the fork: a signal that arrives while forking is not lost.  A
    # SIGINT that the caller ignores (a background job of a script) stays ignored.
    handled = [signal.SIGTERM]
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        handled.append(signal.SIGINT)
    old = {s: signal.signal(s, stop) for s in handled}
    read_fd, write_fd = os.pipe()
    status_read, status_write = os.pipe()
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: do the work
        _child(fn, (read_fd, status_read), write_fd, status_write)
    state["pid"] = pid
    if state["signal"] is not None:  # it came during the fork
        _kill(pid)
    os.close(write_fd)
    os.close(status_write)
    try:
        status = _wait(pid, status_read)
    finally:
        os.close(status_read)
        for s, h in old.items():
            signal.signal(s, h)
    temp_dirs = _drain(read_fd)
    if state["signal"] is not None:
        _kill(pid)  # workers that outlived the child
        for d in temp_dirs:
            shutil.rmtree(d, ignore_errors=True)
        print("interrupted: stopped; the earlier result, if any, is unchanged", file=sys.stderr)
        return EXIT_SIGINT if state["signal"] == signal.SIGINT else EXIT_SIGTERM
    return os.waitstatus_to_exitcode(status) if os.WIFEXITED(status) else 1


def _child(fn, unused, write_fd, status_write) -> None:
    """The child: ignore SIGINT, its own process group, report its temporary folders
    and its progress to the parent, run ``fn``, and leave with its exit code."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for fd in unused:
            os.close(fd)
        global _status_fd
        os.set_blocking(status_write, False)
        _status_fd = status_write
        os.setpgid(0, 0)  # own group: the parent can kill it with its workers
        _die_with_parent()
        folders.report_temp_dirs_to(write_fd)
        code = fn()
    except SystemExit as e:  # argparse's usage errors (exit 2), sys.exit(...)
        code = e.code if isinstance(e.code, int) else 1
    except BaseException:  # noqa: BLE001 - a bug: show it, then leave with 1
        import traceback

        traceback.print_exc()
    finally:
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)


def _wait(pid, status_fd) -> int:
    """Wait for the child, reading its progress lines; when it has shown none for
    HEARTBEAT seconds in a phase that shows progress, say that the phase still runs."""
    tty = sys.stderr.isatty()
    text, since, said = "", time.monotonic(), 0.0
    buffer = b""
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return status
        readable, _, _ = select.select([status_fd], [], [], POLL)
        now = time.monotonic()
        if readable:
            data = os.read(status_fd, 65536)
            if not data:  # the child (and its workers) closed it: just wait
                _, status = os.waitpid(pid, 0)
                return status
            buffer += data
            *lines, buffer = buffer.split(b"\n")
            for line in (raw.decode(errors="replace") for raw in lines):
                shown, text, since = line[:1] == "1", line[2:], now
                said = now if shown else said
        if text and now - said >= HEARTBEAT:
            said = now
            _say_still(text, now - since, tty)


def _say_still(text: str, quiet_s: float, tty: bool) -> None:
    """The child's last status: as it is when it is new (the child's log skipped it),
    else with how long the phase has been on it."""
    line = text if quiet_s < HEARTBEAT else f"{text} (still running, {quiet_s:.0f} s since)"
    with contextlib.suppress(OSError, ValueError):
        write_line(line, tty)


def _kill(pid) -> None:
    """SIGKILL to the child's process group (its pool workers) and to the child."""
    if pid is None:
        return
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGKILL)
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)


def _drain(fd) -> list[str]:
    """What the child wrote to the pipe (never blocks: pool workers may hold it open)."""
    os.set_blocking(fd, False)
    chunks = []
    while True:
        try:
            data = os.read(fd, 65536)
        except OSError:  # BlockingIOError: nothing more for now
            break
        if not data:
            break
        chunks.append(data)
    os.close(fd)
    return [p for p in b"".join(chunks).decode(errors="replace").splitlines() if p]


def _die_with_parent() -> None:
    """Linux: the kernel sends SIGKILL to the child when the parent dies."""
    with contextlib.suppress(Exception):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(EXIT_SIGTERM)
