"""The folder of a tolerance analysis: samples.csv, summary.json and the plots."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from shockopt.folders import atomic_dir, write_json
from shockopt.physics.parameters import BY_KEY

#: (metric key, axis label, factor to the label's unit, acceptance key)
HISTOGRAMS = (
    ("nrmse", "nrmse [% of target peak]", 100.0, "nrmse"),
    ("peak_error", "peak error [%]", 100.0, "peak_error"),
    ("time_to_peak_error_s", "time-to-peak error [ms]", 1e3, "time_to_peak_error"),
)


def input_label(key: str) -> tuple[str, float]:
    """(axis label with the unit, SI -> that unit) of a tolerance input."""
    if key in ("gap_offset", "gap_waviness"):
        return f"{key.replace('_', ' ')} [um]", 1e6
    if key == "gap_waviness_phase":
        return "waviness phase [rad]", 1.0
    p = BY_KEY[key]
    return f"{p.label} [{p.display}]", p.factor


def save_tolerance(result, summary: dict, folder: Path) -> Path:
    folder = Path(folder)
    with atomic_dir(folder) as tmp:
        _samples_csv(tmp / "samples.csv", result)
        write_json(tmp / "summary.json", summary)
        _histograms(tmp / "histograms.png", result)
        if result.inputs:
            _against_inputs(tmp / "inputs.png", result)
    return folder


def _samples_csv(path: Path, r) -> None:
    cols = ["sample", *r.inputs, *r.metrics, "ended_by", "accepted", "error"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([_si_name(c) for c in cols])
        for row in r.rows:
            out = []
            for c in cols:
                v = r.accepted(row) if c == "accepted" else row.get(c, "")
                out.append(f"{v:.9g}" if isinstance(v, float) else v)
            w.writerow(out)


def _si_name(key: str) -> str:
    """Column names carry their SI unit."""
    if key in ("gap_offset", "gap_waviness"):
        return f"{key}_m"
    if key == "gap_waviness_phase":
        return "gap_waviness_phase_rad"
    if key in BY_KEY:
        unit = BY_KEY[key].si.replace("*", "_").replace("/", "_per_")
        return f"{key}_{unit}" if unit else key
    return key


def _histograms(path: Path, r) -> None:
    from shockopt.plotting import figure

    ok = [row for row in r.rows if not row["error"]]
    a = r.spec.acceptance.model_dump()
    with figure(path, 1, 3, figsize=(11, 3.6), squeeze=False) as (fig, axes):
        for ax, (key, label, f, acc) in zip(axes[0], HISTOGRAMS, strict=True):
            v = np.array([row[key] for row in ok]) * f
            step = r.problem.simulation.output_step * f  # times are on the output grid
            bins = np.arange(v.min() - step / 2, v.max() + step, step) if acc == \
                "time_to_peak_error" else 40  # fmt: skip
            ax.hist(v, bins=bins, color="tab:blue", alpha=0.8, label="samples")
            ax.axvline(r.nominal[key] * f, color="k", lw=1.5, label="nominal values")
            limit = a.get(acc)
            if limit is not None:
                lo = 0 if key == "nrmse" else -limit * f
                for x in {lo, limit * f} - {0}:
                    ax.axvline(x, color="r", ls="--", lw=1.2)
                ax.plot([], [], "r--", label="acceptance")
            ax.set_xlabel(label)
            ax.set_ylabel("samples")
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"{r.problem.name}: {len(r.rows)} samples, yield "
                     f"{r.yield_fraction * 100:.1f} %")  # fmt: skip


def _against_inputs(path: Path, r) -> None:
    from shockopt.plotting import figure

    ok = [row for row in r.rows if not row["error"]]
    keys = r.inputs
    cols = min(3, len(keys))
    rows = -(-len(keys) // cols)
    acc = np.array([r.accepted(row) for row in ok])
    size = (3.8 * cols, 3.2 * rows)
    with figure(path, rows, cols, figsize=size, squeeze=False, dpi=90) as (fig, axes):
        y = np.array([row["nrmse"] for row in ok]) * 100
        for ax, key in zip(axes.ravel(), keys, strict=False):
            label, f = input_label(key)
            x = np.array([row[key] for row in ok]) * f
            ax.plot(x[acc], y[acc], ".", ms=3, color="tab:blue", label="accepted")
            ax.plot(x[~acc], y[~acc], ".", ms=3, color="tab:red", label="not accepted")
            ax.axhline(r.spec.acceptance.nrmse * 100, color="r", ls="--", lw=1)
            ax.set_xlabel(label)
            ax.set_ylabel("nrmse [% of target peak]")
            ax.grid(alpha=0.3)
        for ax in axes.ravel()[len(keys) :]:
            ax.set_visible(False)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"{r.problem.name}: the fit against each input")
