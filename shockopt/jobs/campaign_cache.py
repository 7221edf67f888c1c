"""The campaign's updates kept between runs: shot k's estimate (over the values its
shots can have moved), its channels' noise weights and its fitted force, in
``<cache>/campaign/<key>.npz`` (the cache folder of the compiled functions,
:func:`shockopt.simulation.compiled.cache_folder`).

A key is a chain: the hash of the base (the problem's and the part's files, the fit, its
bounds, the filter, the inspected batches, shockopt's own source) and of every shot up
to k (its file's bytes, its velocity, temperature, batch, delay, weight and channels).
A changed file, a changed earlier shot or a changed shockopt is a new key: the cache
cannot serve a stale update.  A file is written whole (a temporary file renamed)."""

from __future__ import annotations

import hashlib
import json
import os
from functools import cache
from pathlib import Path

import numpy as np


def _folder() -> Path:
    from shockopt.simulation.compiled import cache_folder

    return cache_folder() / "campaign"


def _file_hash(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@cache
def source_hash() -> str:
    """The hash of shockopt's Python source (a changed model, a new key)."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent.parent
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def base_key(c) -> str:
    dom = c.problem.to_domain()
    spec = c.spec
    parts = {
        "source": source_hash(),
        "problem": [_file_hash(Path(f)) for f in dom.files],
        "part": _file_hash(c.path.parent / spec.part),
        "fit": list(spec.fit),
        "bounds": {k: list(v) for k, v in spec.bounds.items()},
        "filter": spec.filter,
        "pad_batches": {k: v.model_dump() for k, v in spec.pad_batches.items()},
    }
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def shot_key(previous: str, c, i: int) -> str:
    s = c.spec.shots[i]
    spec = s.model_dump(mode="json")
    spec["part"] = _file_hash(c.path.parent / (s.part or c.spec.part))
    spec["file"] = _file_hash(c.path.parent / s.file)
    text = previous + json.dumps(spec, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def load(key: str, names: list[str]) -> dict | None:
    path = _folder() / f"{key}.npz"
    try:
        with np.load(path, allow_pickle=False) as d:
            if list(d["names"]) != names:
                return None
            noise, misfit = json.loads(str(d["noise"])), json.loads(str(d["misfit"]))
            out = {"mean": d["mean"], "cov": d["cov"], "fitted": d["fitted"], "noise": noise}
            return {**out, "misfit": misfit}
    except (OSError, KeyError, ValueError):
        return None


def store(key: str, names, mean, cov, fitted, noise, misfit) -> None:
    folder = _folder()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{key}.{os.getpid()}.npz"
        arrays = {"names": np.array(names), "mean": mean, "cov": cov, "fitted": fitted}
        np.savez(tmp, **arrays, noise=json.dumps(noise), misfit=json.dumps(misfit))
        os.replace(tmp, folder / f"{key}.npz")
    except OSError:  # a read-only cache: the next run learns again
        pass
