"""The ``shockopt`` command's entry point (also ``python -m shockopt``).

Ctrl-C is handled from its first line (:mod:`shockopt.early_stop`), before
``shockopt.cli`` is compiled and imported.  Python's own start before this module runs
(site, and an editable install's import finder: 0.05-0.08 s on a 2-core machine) is
out of any program's reach.
"""

import sys

from shockopt import early_stop


def main() -> int:
    early_stop.install()
    from shockopt.cli import main as command

    return command()


if __name__ == "__main__":
    sys.exit(main())
