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
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import sys

from shockopt import folders

EXIT_SIGINT, EXIT_SIGTERM = 130, 143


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
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: do the work
        code = 1
        try:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.close(read_fd)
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
    state["pid"] = pid
    if state["signal"] is not None:  # it came during the fork
        _kill(pid)
    os.close(write_fd)
    try:
        _, status = os.waitpid(pid, 0)
    finally:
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
