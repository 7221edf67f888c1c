"""Compiled model functions for the runs that repeat one part many times (the Monte
Carlo's samples, the operating chart's velocities, the machining search).

The output map (the gap and the forces at a chunk's 600 output samples, a third of a
sample's CasADi time interpreted) is generated C compiled by the machine's gcc (or cc)
into a shared library cached on disk (:func:`library`), named by the SHA-256 of its
source: a run never compiles it twice, and a changed model or part (another source)
can never be served a stale library.  The source is written to a temporary folder of
the process (:func:`folder`), never to the working folder.  The compile costs about
0.4 s; a single verified run stays interpreted (each design verifies new parts).
Without a C compiler everything runs interpreted, and a warning says so once.

CasADi's shell JIT of the integrator itself (``jit: True``) was 1.3x more, but it
writes its C beside the working folder's files whatever ``directory`` says, and a
worker its cluster kills leaves them there: not taken.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from functools import cache
from pathlib import Path

import casadi as ca

FLAGS = ("-O2", "-fPIC", "-shared")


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


@cache
def folder() -> Path:
    """This process's folder of generated code, removed when the process exits."""
    made = Path(tempfile.mkdtemp(prefix="shockopt-jit-"))
    atexit.register(shutil.rmtree, made, True)
    return made


def cache_folder() -> Path:
    """Where compiled libraries are kept between runs: $SHOCKOPT_CACHE, else
    $XDG_CACHE_HOME/shockopt, else ~/.cache/shockopt."""
    given = os.environ.get("SHOCKOPT_CACHE")
    base = Path(given) if given else Path(os.environ.get("XDG_CACHE_HOME", "~/.cache")) / "shockopt"
    return base.expanduser()


def library(f: ca.Function) -> ca.Function:
    """``f`` compiled: its generated C built into a shared library of the cache (by
    the source's hash), loaded as an external function; ``f`` itself without a
    compiler or when the build fails (said once)."""
    if compiler() is None:
        return f
    name = f.name()
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    generator.add(f)
    text = generator.dump()
    key = hashlib.sha256((text + " ".join(FLAGS)).encode()).hexdigest()[:24]
    target = cache_folder() / f"{name}-{key}.so"
    if not target.is_file():
        source = folder() / f"{name}-{key}.c"
        source.write_text(text)
        target.parent.mkdir(parents=True, exist_ok=True)
        built = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        done = subprocess.run(
            [compiler(), *FLAGS, str(source), "-o", str(built)], capture_output=True, check=False
        )
        if done.returncode != 0:
            built.unlink(missing_ok=True)
            _failed(done.stderr.decode(errors="replace"))
            return f
        os.replace(built, target)  # whole or not at all, whoever builds it too
    return ca.external(name, str(target))


@cache
def _failed(message: str) -> None:
    warnings.warn(
        f"compiling a model function failed; it runs interpreted: {message[:300]}",
        RuntimeWarning,
        stacklevel=3,
    )
