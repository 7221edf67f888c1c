"""Where a result comes from: shockopt's version, the git commit of a source checkout,
the date, and the input files with their SHA-256 hashes (summary.json and the report)."""

from __future__ import annotations

import datetime as dt
import hashlib
import os
import subprocess
from importlib import metadata
from pathlib import Path


def version() -> str:
    try:
        return metadata.version("shockopt")
    except metadata.PackageNotFoundError:  # run from a source tree without installing
        return "unknown (not installed)"


def git_commit() -> str | None:
    """The commit of the source checkout this package runs from, ``+modified`` when its
    files differ from it; installed (pip install .), the commit its build recorded
    (setup.py writes shockopt/_build.py); None when neither knows."""
    return _checkout_commit() or _built_commit()


def _built_commit() -> str | None:
    try:
        from shockopt._build import COMMIT
    except ImportError:
        return None
    return COMMIT


def _checkout_commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        if head.returncode:
            return None
        top = subprocess.run(
            ["git", "rev-parse", "--show-toplevel"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.strip()
        if not top or not (Path(top) / "shockopt" / "provenance.py").exists():
            return None  # some other repository above an installed copy
        status = ["git", "status", "--porcelain", "--", "shockopt"]
        dirty = subprocess.run(status, cwd=top, capture_output=True, text=True, timeout=5)
        dirty = dirty.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+modified" if dirty else "")


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def shown_path(path) -> str:
    """A file's path as a result records it: relative to the working folder, so that
    a result names no machine's folders (a file's identity is its hash); a name that is
    no file (the built-in reference problem) as it is."""
    if not Path(path).exists():
        return str(path)
    return Path(os.path.relpath(Path(path).resolve(), Path.cwd())).as_posix()


def file_entry(path: Path) -> dict:
    """A file as the provenance lists it: its path (shown_path), SHA-256 and size."""
    return {"path": shown_path(path), "sha256": sha256(path), "bytes": Path(path).stat().st_size}


def input_files(problem) -> list[dict]:
    """The problem file and the files it names (a target CSV, a gap schedule or profile),
    each with its path and hash; the built-in reference problem has none."""
    return [file_entry(Path(f)) for f in problem.files]


def stamp(problem, extra_files=()) -> dict:
    """The provenance block of a result (UTC date, ISO 8601)."""
    files = input_files(problem) + [file_entry(Path(f)) for f in extra_files]
    return {
        "shockopt_version": version(),
        "git_commit": git_commit(),
        "date_utc": dt.datetime.now(dt.UTC).replace(microsecond=0).isoformat(),
        "input_files": files,
    }
