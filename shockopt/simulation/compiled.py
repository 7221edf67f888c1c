"""Compiled model functions for the runs that repeat one part many times (the Monte
Carlo's samples, the operating chart's velocities).

CasADi's shell JIT (``jit: True``) turns the integrator's right-hand side, its
Jacobian and the output map into C, compiled by the machine's gcc (or cc) once per
process, per model, gap mode and part: CasADi's functions are keyed by the model
(which holds its submodels) and the part's table, so a changed model is a new
function and a new compile, never a stale one.  The compile costs 0.3-0.4 s a
function, so a single verified run stays interpreted (each design verifies new parts).
Without a C compiler everything runs interpreted, and a warning says so once.
"""

from __future__ import annotations

import shutil
import warnings
from functools import cache


@cache
def compiler() -> str | None:
    """The C compiler the JIT uses (gcc, else cc), or None, said once."""
    found = shutil.which("gcc") or shutil.which("cc")
    if found is None:
        warnings.warn(
            "no C compiler (gcc or cc) on this machine: the model functions run "
            "interpreted, slower (shockopt/simulation/compiled.py)",
            RuntimeWarning,
            stacklevel=2,
        )
    return found


def options(compiled: bool) -> dict:
    """A CasADi function's options: the JIT's when ``compiled`` and a compiler exists."""
    if not compiled or compiler() is None:
        return {}
    return {
        "jit": True,
        "compiler": "shell",
        "jit_options": {"compiler": compiler(), "flags": ["-O2"], "verbose": False},
    }
