"""Writing results: whole or not at all.

Every command writes into a temporary folder beside its output folder and
moves it into place only when everything is written (:func:`atomic_dir`), so a
folder never mixes an old and a new run and a crash or a kill at any moment
loses no earlier result:

- the new folder replaces the old one by one atomic ``renameat2(RENAME_EXCHANGE)``
  (Linux); elsewhere by two renames, with the old folder restored at the next
  run if a kill fell between them;
- temporary folders carry the pid of their run; the next run into the same
  place removes those whose run is gone;
- folders get the usual permissions (the umask), not the 0700 of ``mkdtemp``;
- the destination is checked before any work (:func:`check_destination`).
"""

from __future__ import annotations

import contextlib
import csv
import ctypes
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np

_REPORT_FD: int | None = None  # the supervisor's pipe (shockopt.supervise)
_TEMP = re.compile(r"^\.(?P<name>.+)\.(?P<kind>tmp|old)-(?P<pid>\d+)-")


class DestinationError(ValueError):
    """The output folder cannot be written; ``str(err)`` says why."""


def report_temp_dirs_to(fd: int) -> None:
    global _REPORT_FD
    _REPORT_FD = fd


def check_destination(final: Path, key: str = "--out") -> None:
    """Fail early (before hours of work) if ``final`` cannot become a result folder."""
    if "\0" in str(final):  # no folder has that name (the file system calls would raise)
        raise DestinationError(f"{key}: {str(final)!r} is not a folder name")
    final = Path(final)
    if final.exists() and not final.is_dir():
        raise DestinationError(f"{key}: {final} exists and is not a folder; choose another path")
    parent = final.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise DestinationError(f"{key}: {final} lies below {parent}, which is a file")
    try:  # a real probe: permission bits, read-only mounts and immutable folders alike
        os.rmdir(tempfile.mkdtemp(prefix=f".{final.name}.probe-", dir=parent))
    except OSError as e:
        raise DestinationError(f"{key}: cannot write into {parent} ({e.strerror})") from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    """Is the run with this pid still going?  A zombie (killed, not yet reaped) is not."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rpartition(")")[2].split()[0] not in ("Z", "X")


def clean_leftovers(final: Path) -> None:
    """Remove temporary folders of dead runs beside ``final``; restore an old result
    that a kill between the two fallback renames left without its folder."""
    if not final.parent.is_dir():
        return
    for p in final.parent.iterdir():
        m = _TEMP.match(p.name)
        if not m or m["name"] != final.name or _alive(int(m["pid"])):
            continue
        if m["kind"] == "old" and not final.exists():
            with contextlib.suppress(OSError):
                p.rename(final)
                continue
        shutil.rmtree(p, ignore_errors=True)


_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    global _libc
    try:
        if _libc is None:
            _libc = ctypes.CDLL(None, use_errno=True)
        fn = _libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    rc = fn(AT_FDCWD, os.fsencode(str(a)), AT_FDCWD, os.fsencode(str(b)), RENAME_EXCHANGE)
    return rc == 0


@contextlib.contextmanager
def atomic_dir(final: Path):
    """Yield a temporary folder that replaces ``final`` when the block succeeds."""
    final = Path(final)
    check_destination(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(final)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent))
    if _REPORT_FD is not None:
        with contextlib.suppress(OSError):
            os.write(_REPORT_FD, f"{tmp}\n".encode())
    try:
        tmp.chmod(0o777 & ~_umask())
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if final.exists() and _exchange(tmp, final):
        shutil.rmtree(tmp, ignore_errors=True)  # now holds the old result
        return
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{os.getpid()}-0")
        final.rename(old)
    tmp.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def write_csv(path: Path, columns: dict[str, np.ndarray], fmt: str = "%.9g") -> None:
    """One column per key (the key is the header, with its unit)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], dtype=float) for k in names])
    with Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in data:
            w.writerow([fmt % v for v in row])


def write_json(path: Path, obj) -> None:
    Path(path).write_text(json.dumps(_plain(obj), indent=2, sort_keys=False) + "\n")


def _plain(obj):
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj
