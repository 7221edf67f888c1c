"""The problem files' common pieces: the error, plain numbers, CSV tables."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
from pydantic import (
    BeforeValidator,
    Strict,
    ValidationInfo,
)

from shockopt.config.textfiles import InputFileError
from shockopt.config.textfiles import read_table as read_csv


class ProblemError(ValueError):
    """Bad input: ``str(err)`` is the one message shown to the user."""


def _plain_number(v):
    """A real number for a unitless solver setting: no booleans, no strings."""
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise ValueError(f"expected a number, got {_short(v)}")
    try:
        out = float(v)
    except OverflowError:
        raise ValueError("number too large") from None
    if not np.isfinite(out):
        raise ValueError(f"must be finite, got {_short(v)}")
    return out


def _short(v, width: int = 60) -> str:
    """repr(v), cut to ``width`` characters (error messages stay one short line)."""
    r = repr(v)
    return r if len(r) <= width else r[: width - 3] + "..."


Int = Annotated[int, Strict()]  # YAML's true/false are not 1/0
Bool = Annotated[bool, Strict()]  # and 1/0 or "yes" are not true/false
Real = Annotated[float, BeforeValidator(_plain_number)]


# -------------------------------------------------------------------------- tables
def read_table(path: Path, columns: tuple[str, str], kind: str, optional=()) -> tuple:
    """A 2-column CSV (header, finite numbers), first column strictly increasing from >= 0.

    ``kind`` 'gap': gaps > 0; a profile's stroke starts at 0 (the land entry).
    Returns (data, optional columns).
    """
    label = str(path)
    try:
        data, extra = read_csv(path, columns, optional)
    except InputFileError as e:
        raise ValueError(str(e)) from None
    x = data[:, 0]
    if np.any(np.diff(x) <= 0):
        i = int(np.flatnonzero(np.diff(x) <= 0)[0])
        raise ValueError(f"{label}: {columns[0]} must be strictly increasing (data row {i + 2})")
    if x[0] < 0:
        raise ValueError(f"{label}: {columns[0]} must start at >= 0, got {x[0]:g}")
    if columns[0] == "stroke_m":
        if x[0] > 1e-9:
            raise ValueError(f"{label}: stroke_m must start at 0 (the land entry), got {x[0]:g} m")
        data[0, 0] = 0.0
    if kind == "gap" and np.any(data[:, 1] <= 0):
        raise ValueError(f"{label}: gap_m must be > 0")
    return data, extra


def _table(info: ValidationInfo, name: str, columns, kind, optional=()):
    base = (info.context or {}).get("base_dir", Path("."))
    return read_table((Path(base) / name).resolve(), columns, kind, optional)
