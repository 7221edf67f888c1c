"""Parameter studies at constant gap (paper Sec. 5, Figs. 7-11).

A study file names a base problem and the parameters to vary::

    name: gap_width
    base: ../reference.yaml      # relative to the study file
    gap: 1.2 mm                  # the constant gap of every point (unless varied)
    vary:
      gap: [0.8 mm, 1.0 mm, 1.2 mm, 1.4 mm, 1.6 mm]

``vary`` keys: ``gap``, ``shock_mass`` (the moving/fixed split keeps its ratio)
or any ``model:`` key; several keys vary together, point by point.  Every
point is simulated (in parallel with ``--jobs``, on a Dask cluster); a point that fails, bottoms
out or does not end is recorded as such and the sweep goes on.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import Field, ValidationError, field_validator

from shockopt.config.schema import (
    NAME_PATTERN,
    ModelSpec,
    Problem,
    ProblemError,
    _Strict,
    format_error,
    load_problem,
    read_yaml_mapping,
)
from shockopt.config.units import short, to_si
from shockopt.folders import atomic_dir, write_json
from shockopt.plotting import MN, MS
from shockopt.provenance import shown_path
from shockopt.simulation.simulate import Gap, SimulationError, simulate

#: duration_s is the pulse at simulation.pulse_threshold of the peak; closing_speed_zero_s
#: is the paper's end of the shock wave (Sec. 3): the closing speed back to ~0
ROW_KEYS = (
    "peak_force_N",
    "time_to_peak_s",
    "duration_s",
    "closing_speed_zero_s",
    "end_time_s",
    "impulse_Ns",
    "max_stroke_m",
)
UNITS = {"gap": "mm", "shock_mass": "kg", "land_length": "mm", "impact_velocity": "m/s"}


class StudySpec(_Strict):
    name: Annotated[str, Field(pattern=NAME_PATTERN)]  # a folder name, as a problem's
    description: str = ""
    base: str
    gap: Any = None
    vary: dict[str, list[Any]] = Field(min_length=1)

    @field_validator("vary")
    @classmethod
    def _keys(cls, v):
        allowed = {"gap", "shock_mass", *ModelSpec.model_fields}
        lengths = set()
        for key, values in v.items():
            if key not in allowed:
                raise ValueError(f"{key}: cannot be varied; allowed: gap, shock_mass, model keys")
            if len(values) < 1:
                raise ValueError(f"{key}: give at least one value")
            lengths.add(len(values))
        if len(lengths) > 1:
            raise ValueError("all varied parameters need the same number of values")
        return v


def load_study(path: str | Path) -> tuple[StudySpec, Problem]:
    path = Path(path)
    raw = read_yaml_mapping(path, "name, base, gap, vary")
    try:
        study = StudySpec.model_validate(raw)
    except ValidationError as e:
        raise ProblemError(format_error(str(path), e)) from None
    base_path = (path.parent / study.base).resolve()
    if not base_path.is_file():
        raise ProblemError(
            f"{path}: base: no problem file at {base_path} (a path relative to the study file)"
        )
    return study, load_problem(base_path)  # its own errors name the base file


def points(study: StudySpec, base: Problem, label: str) -> list[dict]:
    """One dict per point: its values, the problem and the gap (SI)."""
    n = len(next(iter(study.vary.values())))
    out = []
    for i in range(n):
        values = {k: v[i] for k, v in study.vary.items()}
        problem, h = _point_problem(study, base, values, f"{label}: vary", i)
        si = {}
        for key in values:
            if key == "gap":
                si[key] = h
            elif key == "shock_mass":
                si[key] = problem.model.shock_mass
            else:
                si[key] = getattr(problem.model, key)
        out.append({"values": values, "si": si, "problem": problem, "gap": h})
    return out


def _point_problem(study: StudySpec, base: Problem, values: dict, where: str, i: int):
    """(problem, gap [m]) of point i; ProblemError naming vary.<key>[i] otherwise."""
    model = base.model.model_dump()
    gap, key = study.gap, "gap"
    try:
        for key, value in values.items():
            if key == "gap":
                gap = value
            elif key == "shock_mass":
                M = to_si(value, "kg")
                ratio = base.model.moving_mass / base.model.shock_mass
                model["moving_mass"], model["fixed_mass"] = ratio * M, (1 - ratio) * M
            else:
                model[key] = value
        key = "gap"
        if gap is None:
            raise ValueError("no gap: set 'gap:' or vary it")
        h = to_si(gap, "m")
        if h <= 0:
            raise ValueError(f"must be > 0, got {short(gap)}")
        return base.model_copy(update={"model": ModelSpec(**model)}), h
    except ValidationError as e:
        raise ProblemError(f"{format_error(f'{where}[{i}]', e)}") from None
    except ValueError as e:
        raise ProblemError(f"{where}.{key}[{i}]: {e}") from None


def _run_point(point: dict) -> dict:
    row = {"ended_by": "failed", "error": None}
    try:
        sim = simulate(point["problem"].to_domain(), Gap.constant(point["gap"]))
    except SimulationError as e:
        row["error"] = str(e)
        return {"row": row, "t": None, "F": None}
    row.update({k: sim.summary[k] for k in ROW_KEYS})
    row["ended_by"] = sim.summary["ended_by"]
    return {"row": row, "t": sim.t, "F": sim.F_n}


def _run_points(points: list[dict]) -> list[dict]:
    return [_run_point(p) for p in points]


def _label(values: dict) -> str:
    parts = []
    for key, v in values.items():
        unit = UNITS.get(key)
        if isinstance(v, int | float) and unit == "mm":
            v = f"{v * 1e3:g} mm"
        parts.append(f"{key} = {v}")
    return ", ".join(parts)


@dataclass
class SweepResult:
    """A parameter study: one row per point (SI metrics, how it ended) and its curves."""

    study: StudySpec
    base: Problem
    points: list[dict]
    rows: list[dict]
    results: list[dict]  # per point: the row and the force history (t, F) or None

    @property
    def failed(self) -> int:
        return sum(r["failed"] for r in self.rows)

    def summary(self) -> dict:
        s = self.study
        return {
            "study": s.name,
            "description": s.description,
            "base": shown_path(self.base.source),
            "points": len(self.rows),
            "failed": self.failed,
            "rows": self.rows,
        }

    def plot(self, path) -> None:
        """The force of every point over the base problem's target (dashed), PNG."""
        _plot(path, self.study, self.base, self.points, self.results, self.rows)

    def save(self, folder) -> Path:
        """points.csv, summary.json and force.png, written whole."""
        folder = Path(folder)
        with atomic_dir(folder) as tmp:
            _write_rows(tmp / "points.csv", self.rows)
            write_json(tmp / "summary.json", self.summary())
            self.plot(tmp / "force.png")
        return folder


def run_sweep(
    study: StudySpec, base: Problem, path, jobs: int = 1, progress=None, scheduler=None
) -> SweepResult:
    """Simulate every point of a loaded study (:func:`load_study`): in this process with
    ``jobs`` 1, else on the tolerance analysis' Dask cluster (:mod:`shockopt.jobs.executor`:
    a local one of ``jobs`` workers, or the one at ``scheduler``).

    ``progress(i, n)`` is called after each point (the command line draws a bar).
    """
    pts = points(study, base, str(path))
    results = []
    if jobs > 1 or scheduler:
        from shockopt.jobs.executor import dask_client, map_chunks

        with dask_client(min(jobs, os.cpu_count() or 1), scheduler) as client:
            chunks = [[p] for p in pts]  # a point is a whole event: one task each
            results = [r for c in map_chunks(client, _run_points, chunks, progress) for r in c]
    else:
        for i, p in enumerate(pts):
            results.append(_run_point(p))
            if progress:
                progress(i + 1, len(pts))
    ok_reasons = ("muzzle_unloaded", "pad_separation")
    rows = []
    for p, r in zip(pts, results, strict=True):
        key = next(iter(p["si"]))
        row = {"parameter": key, "value": p["si"][key], "label": _label(p["values"])}
        row.update({f"{k}_si": v for k, v in p["si"].items()} if len(p["si"]) > 1 else {})
        row.update(r["row"])
        row["failed"] = row["ended_by"] not in ok_reasons
        rows.append(row)
    return SweepResult(study, base, pts, rows, results)


def _write_rows(path, rows):
    """points.csv: parameter, value (SI), the metrics (SI), ended_by, label."""
    import csv

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["parameter", "value", *ROW_KEYS, "ended_by", "label"])
        for r in rows:
            w.writerow(
                [r["parameter"], f"{r['value']:.9g}"]
                + [("" if r.get(k) is None else f"{r[k]:.9g}") for k in ROW_KEYS]
                + [r["ended_by"], r["label"]]
            )


def _plot(path, study, base, pts, results, rows):
    from matplotlib import colormaps

    from shockopt.plotting import figure

    with figure(path, figsize=(7, 4.2)) as (_, ax):
        c = base.target.target_curve()  # the base problem's target, for reference
        t = np.linspace(0.0, c.duration, 1000)
        ax.plot(t * MS, c.force(t) * MN, "k--", lw=1.2, label=f"target of {base.name} (dashed)")
        colors = colormaps["viridis"]([i / max(1, len(pts) - 1) for i in range(len(pts))])
        for c, r, row in zip(colors, results, rows, strict=True):
            label = row["label"] + ("" if not row["failed"] else f" ({row['ended_by']})")
            if r["t"] is not None:
                ax.plot(r["t"] * MS, r["F"] * MN, color=c, lw=1.4, label=label)
            else:
                ax.plot([], [], color=c, label=label)
        ax.set_xlabel("Time [ms]")
        ax.set_ylabel("Muzzle force F_n [MN]")
        ax.set_title(f"{study.name}: {study.description or 'parameter study'}", fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
