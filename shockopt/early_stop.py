"""Ctrl-C before the command's supervisor is in place (:mod:`shockopt.supervise`).

:func:`install` makes a SIGINT or SIGTERM end the process at once with 130 or 143 and one
line, no traceback: nothing has been written yet.  It imports nothing heavy, so that the
entry point (:mod:`shockopt.__main__`) can set it before anything else is compiled or
imported (on a loaded machine without a bytecode cache, a Ctrl-C 0.15 s after the start
fell into the compilation of ``shockopt.cli`` and Python printed a traceback).  A SIGINT
that the caller ignores (a background job of a script) stays ignored.  The supervisor
replaces these handlers while it runs and puts them back after.
"""

# the C module under ``signal``: importing ``signal`` itself builds its enums, and a
# Ctrl-C 0.08 s after the start fell into that (the handlers are the same table)
import _signal
import os


def _stop(signum, _frame):
    os.write(2, b"interrupted; no result was written\n")
    os._exit(130 if signum == _signal.SIGINT else 143)


def install() -> None:
    if _signal.getsignal(_signal.SIGINT) is not _signal.SIG_IGN:
        _signal.signal(_signal.SIGINT, _stop)
    _signal.signal(_signal.SIGTERM, _stop)
