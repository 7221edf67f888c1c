"""The ``shockopt`` command's entry point (also ``python -m shockopt``).

Ctrl-C is handled from its first line: until the command's supervisor is in place
(:mod:`shockopt.supervise`), a SIGINT or SIGTERM ends it with 130 or 143 and one line,
no traceback.  Nothing has been written by then.  This module imports nothing heavy:
``shockopt.cli`` itself is compiled and imported after the handler is set (on a loaded
machine without a bytecode cache, a Ctrl-C 0.15 s after the start fell into that
compilation and Python printed a traceback).  A SIGINT that the caller ignores (a
background job of a script) stays ignored.  Python's own start before this module runs
(site, and an editable install's import finder: 0.05-0.08 s on a 2-core machine) is
out of any program's reach.
"""

# the C module under ``signal``: importing ``signal`` itself builds its enums, and a
# Ctrl-C 0.08 s after the start fell into that (the handlers are the same table)
import _signal
import os
import sys


def _early_stop(signum, _frame):
    os.write(2, b"interrupted; no result was written\n")
    os._exit(130 if signum == _signal.SIGINT else 143)


def main() -> int:
    if _signal.getsignal(_signal.SIGINT) is not _signal.SIG_IGN:
        _signal.signal(_signal.SIGINT, _early_stop)
    _signal.signal(_signal.SIGTERM, _early_stop)
    from shockopt.cli import main as command

    return command()


if __name__ == "__main__":
    sys.exit(main())
