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
- the destination is checked before any work (:func:`check_destination`): a folder
  that holds anything shockopt did not write is refused, never replaced.  A folder
  shockopt wrote is known by its record, ``.shockopt-record.json``: the files it
  wrote there.  A folder of an earlier shockopt (no record, a summary.json with its
  provenance or its study) counts as shockopt's for the file kinds shockopt writes
  (:data:`LEGACY_KINDS`); anything else in it is the user's.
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


RECORD = ".shockopt-record.json"
#: file kinds that a folder of a shockopt without records held
LEGACY_KINDS = (".png", ".csv", ".json", ".md", ".html", ".pdf", ".dxf")


class DestinationError(ValueError):
    """The output folder cannot be written; ``str(err)`` says why."""


def _entries(folder: Path) -> set[str]:
    """Every file and empty folder below ``folder``, as relative POSIX paths."""
    out = set()
    for p in folder.rglob("*"):
        if p.is_dir() and not p.is_symlink() and any(p.iterdir()):
            continue
        out.add(p.relative_to(folder).as_posix())
    return out - {RECORD}


def written_by_shockopt(folder: Path) -> set[str] | None:
    """The files shockopt wrote in ``folder`` (its record), None when it wrote none."""
    record = folder / RECORD
    if record.is_file():
        try:
            files = json.loads(record.read_text()).get("files")
        except (OSError, ValueError, AttributeError):
            return None
        return set(files) if isinstance(files, list) else None
    try:  # a folder of a shockopt without records: its summary names its provenance or study
        summary = json.loads((folder / "summary.json").read_text())
        legacy = isinstance(summary, dict) and bool({"provenance", "study"} & set(summary))
    except (OSError, ValueError):
        return None
    if not legacy:
        return None
    return {e for e in _entries(folder) if e.endswith(LEGACY_KINDS)}


def foreign_entries(folder: Path) -> list[str]:
    """What ``folder`` holds that shockopt did not write (sorted; [] when none)."""
    if not folder.is_dir():
        return []
    entries = _entries(folder)
    ours = written_by_shockopt(folder) or set()
    return sorted(entries - ours)


def _record(tmp: Path, foreign=()) -> None:
    """Write the folder's record: every file in it but the user's ``foreign`` ones."""
    from shockopt import __version__

    files = sorted(_entries(tmp) - set(foreign))
    text = json.dumps({"written_by": "shockopt", "version": __version__, "files": files}, indent=1)
    (tmp / RECORD).write_text(text + "\n")


def report_temp_dirs_to(fd: int) -> None:
    global _REPORT_FD
    _REPORT_FD = fd


def resolved(final: Path) -> Path:
    """The folder a result goes to: symbolic links followed (a link to a folder stays a
    link, its folder gets the result)."""
    final = Path(final)
    return final.resolve() if final.is_symlink() else final


def check_destination(final: Path, key: str = "--out", keep: bool = False) -> None:
    """Fail early (before hours of work) if ``final`` cannot become a result folder:
    not a folder name, a file, the working folder or one above it, below a file, not
    writable, or (unless ``keep``: its contents are carried over) holding anything
    shockopt did not write."""
    if "\0" in str(final):  # no folder has that name (the file system calls would raise)
        raise DestinationError(f"{key}: {str(final)!r} is not a folder name")
    final = resolved(final)
    here, whole = Path.cwd().resolve(), final.resolve()
    if whole == here or here.is_relative_to(whole) or not whole.name:
        raise DestinationError(
            f"{key}: {str(final)!r} is the working folder or one above it; a result replaces "
            f"its folder whole: name a new folder below it, e.g. {key} runs/first"
        )
    if final.exists() and not final.is_dir():
        raise DestinationError(f"{key}: {final} exists and is not a folder; choose another path")
    if not keep and (foreign := foreign_entries(final)):
        shown = ", ".join(foreign[:3]) + (
            f" and {len(foreign) - 3} more" if len(foreign) > 3 else ""
        )
        raise DestinationError(
            f"{key}: {final} holds files shockopt did not write ({shown}); a result replaces "
            "its folder whole: move them, or choose an empty or new folder"
        )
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
def atomic_dir(final: Path, keep: bool = False):
    """Yield a temporary folder that replaces ``final`` when the block succeeds, with
    its record of the files shockopt wrote.  ``keep``: the block carries the folder's
    contents over (``shockopt report``), the user's files among them, which the record
    then leaves out."""
    final = resolved(final)
    check_destination(final, keep=keep)
    foreign = foreign_entries(final) if keep else []
    final.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(final)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent))
    if _REPORT_FD is not None:
        with contextlib.suppress(OSError):
            os.write(_REPORT_FD, f"{tmp}\n".encode())
    try:
        tmp.chmod(0o777 & ~_umask())
        yield tmp
        _record(tmp, foreign)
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
