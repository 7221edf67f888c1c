"""What a shipped part's yield under problems/tolerance.yaml hangs on: the same parts,
the same seed, with one thing of the test hall changed at a time.

    python benchmarks/yield_levers.py [--samples 2000] [--parts reference,robust,yield]

Rows: the file as it is; the pad batches' spread narrowed (tolerances.inputs.
pad_stiffness.rel_half_width, 10 % in the file); the stand's shot velocity set higher
(model.impact_velocity, 15 m/s in the file; the shot-to-shot scatter of 0.1 m/s kept).
Each cell is ``shockopt tolerance``'s yield (the operating chart left out: it does not
change the yield) and how many samples miss the nrmse / the peak / the time to peak.
The parts are results/<part>/design/profile.csv (``python benchmarks/regenerate_results.py``).
"""

from __future__ import annotations

import argparse
import copy
import os
import platform
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "problems" / "tolerance.yaml"
#: (row label, pad batches' half width [%], shot velocity [m/s])
LEVERS = (
    ("tolerance.yaml as it is", 10.0, 15.0),
    ("pad batches +-7.5 %", 7.5, 15.0),
    ("pad batches +-5 %", 5.0, 15.0),
    ("shot velocity 15.2 m/s", 10.0, 15.2),
    ("shot velocity 15.5 m/s", 10.0, 15.5),
)


def yield_of(part: str, pad: float, velocity: float, samples: int) -> str:
    from shockopt.cli import _part_file
    from shockopt.config.schema import Problem
    from shockopt.jobs.tolerance import failed_by, run_tolerance

    d = copy.deepcopy(yaml.safe_load(PROBLEM.read_text()))
    d["model"]["impact_velocity"] = f"{velocity} m/s"
    tol = d["tolerances"]
    tol["samples"], tol["operating_chart"] = samples, None
    tol["inputs"]["pad_stiffness"]["rel_half_width"] = f"{pad} %"
    problem = Problem.model_validate({**d, "source": str(PROBLEM)})
    profile = _part_file(str(ROOT / "results" / part / "design" / "profile.csv"), problem, part)
    r = run_tolerance(problem, profile, workers=2)
    miss = failed_by(r.spec, [row for row in r.rows if not row["error"]])
    counts = " / ".join(str(miss.get(k, 0)) for k in ("nrmse", "peak_error", "time_to_peak_error"))
    return f"{r.yield_fraction * 100:.1f} % ({counts})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--parts", default="reference,robust,yield")
    args = ap.parse_args()
    parts = args.parts.split(",")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores; {args.samples} samples, "
          "seed 1; yield (samples missing the nrmse / peak / time to peak)\n")  # fmt: skip
    print("| test hall | " + " | ".join(f"{p} part" for p in parts) + " |")
    print("|---|" + "---:|" * len(parts))
    for label, pad, velocity in LEVERS:
        cells = [yield_of(p, pad, velocity, args.samples) for p in parts]
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
