"""Do the calibration's 95 % intervals hold on test-hall records?  Synthetic shot sets of
one machine (the worked example's, results/calibration/shots/truth.json), each of three
shots (the reference part at 12 and 15 m/s, the machine's part at 14 m/s; muzzle force
and chamber pressure at 100 kHz, 0.5 ms before the impact), with AR(1) sensor noise of 1 %
rms of each channel's peak, calibrated with the filter; per fitted value: how often the
true value lies inside its interval, and the estimates' spread across the sets against
their mean reported standard error.

    python benchmarks/calibration_coverage.py [--sets 20] [--phi 0.9] [--filter CFC1000]

Each set is calibrated from the file's values (one start), the sets on every core.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
MACHINE = ROOT / "problems" / "machine.yaml"
TRUE = json.loads((ROOT / "results/calibration/shots/truth.json").read_text())
PARTS = {
    "reference": ROOT / "results/reference/design/profile.csv",
    "machine": ROOT / "results/machine/design/profile.csv",
}
SHOTS = ((12.0, "reference"), (15.0, "reference"), (14.0, "machine"))
PRETRIGGER = 5e-4


def write_set(folder: Path, seed: int, phi: float, filt: str | None, noise: float = 0.01):
    """One shot set of the true machine and its shots file; returns the file."""
    from shockopt.config.schema import load_problem
    from shockopt.jobs.synthetic import record, write_csv

    rng = np.random.default_rng(seed)
    base = load_problem(MACHINE).to_domain().with_model(**TRUE)
    rows = []
    for i, (v, part) in enumerate(SHOTS):
        rec = record(
            base.with_model(impact_velocity=v),
            PARTS[part],
            rng,
            noise=noise,
            phi=phi,
            pretrigger=PRETRIGGER,
        )
        write_csv(folder / f"shot{i + 1}.csv", rec)
        rows.append(
            f"  - {{file: shot{i + 1}.csv, impact_velocity: {v} m/s, part: {PARTS[part]}, "
            f"t_offset: {PRETRIGGER} s}}"
        )
    head = f"problem: {MACHINE}\nfit: [{', '.join(TRUE)}]\nstarts: 1\n"
    head += f"filter: {filt}\n" if filt else ""
    path = folder / "shots.yaml"
    path.write_text(head + "shots:\n" + "\n".join(rows) + "\n")
    return path


def one_set(args) -> dict:
    """Calibrate one synthetic set: the estimates, their standard errors and intervals."""
    from shockopt.config.shots import load_shots
    from shockopt.jobs.calibrate import calibrate

    seed, phi, filt = args
    with tempfile.TemporaryDirectory() as tmp:
        spec, problem, shots = load_shots(write_set(Path(tmp), seed, phi, filt))
        t0 = time.perf_counter()
        cal = calibrate(spec, problem, shots)
    truth = np.array([TRUE[k] for k in cal.fit])
    return {
        "seed": seed,
        "values": cal.values.tolist(),
        "std": cal.std.tolist(),
        "std_white": cal.std_white.tolist(),
        "inside": ((cal.ci95[:, 0] <= truth) & (truth <= cal.ci95[:, 1])).tolist(),
        "misfit": cal.misfit_ratio,
        "elapsed_s": time.perf_counter() - t0,
    }


def coverage(sets: int, phi: float, filt: str | None, workers: int, seed0: int = 100) -> dict:
    """The figures of ``sets`` calibrated sets (see the module docstring)."""
    jobs = [(seed0 + i, phi, filt) for i in range(sets)]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        runs = list(pool.map(one_set, jobs))
    V = np.array([r["values"] for r in runs])
    S = np.array([r["std"] for r in runs])
    W = np.array([r["std_white"] for r in runs])
    inside = np.array([r["inside"] for r in runs])
    return {
        "names": list(TRUE),
        "coverage": float(inside.mean()),
        "coverage_per_value": inside.mean(axis=0).tolist(),
        # the estimates' spread across the sets over their mean reported standard error
        "spread_over_se": (V.std(axis=0, ddof=1) / S.mean(axis=0)).tolist(),
        "spread_over_white_se": (V.std(axis=0, ddof=1) / W.mean(axis=0)).tolist(),
        "misfit_flagged": sum(r["misfit"] is not None for r in runs),
        "elapsed_s": [r["elapsed_s"] for r in runs],
        "runs": runs,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", type=int, default=20)
    ap.add_argument("--phi", type=float, default=0.9)
    ap.add_argument("--filter", default="CFC1000", help="a CFC class, or none")
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    args = ap.parse_args()
    filt = None if args.filter.lower() == "none" else args.filter
    t0 = time.perf_counter()
    out = coverage(args.sets, args.phi, filt, args.workers)
    print(f"{platform.node()}: {platform.machine()}, {os.cpu_count()} cores")
    print(
        f"{args.sets} sets, AR(1) {args.phi:g}, filter {filt}: the true value inside its 95 % "
        f"interval in {out['coverage'] * 100:.1f} % of {args.sets * len(out['names'])} cases; "
        f"{out['misfit_flagged']} sets flagged as a misfit"
    )
    print("| value | inside [%] | spread / mean std error | same, independent-error std error |")
    print("|---|---:|---:|---:|")
    for i, name in enumerate(out["names"]):
        print(
            f"| {name} | {out['coverage_per_value'][i] * 100:.0f} | "
            f"{out['spread_over_se'][i]:.2f} | {out['spread_over_white_se'][i]:.2f} |"
        )
    each = statistics.median(out["elapsed_s"])
    print(f"median fit {each:.1f} s; {time.perf_counter() - t0:.0f} s in all")


if __name__ == "__main__":
    main()
