"""The build records the git commit it was built from (shockopt/_build.py), so that a
regular install (pip install .) knows its commit as a source checkout does.  Everything
else is in pyproject.toml."""

import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


def _commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        run = lambda *a: subprocess.run(  # noqa: E731
            ["git", *a], cwd=here, capture_output=True, text=True, timeout=10
        )
        head = run("rev-parse", "HEAD")
        if head.returncode:
            return None
        dirty = run("status", "--porcelain", "--", "shockopt").stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+modified" if dirty else "")


class BuildWithCommit(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "shockopt" / "_build.py"
        target.write_text(
            '"""Written by the build (setup.py): the commit it was built from."""\n\n'
            f"COMMIT = {_commit()!r}\n"
        )


setup(cmdclass={"build_py": BuildWithCommit})
