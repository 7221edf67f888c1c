"""What planning one shot costs: ``shockopt campaign`` with 10 shots in its log, against
the reference's ``shockopt design --no-pdf`` in the same run (issue 43's measure: at most
3 times), each a fresh process, alternating, median of ``--runs``.

    python benchmarks/bench_campaign.py [--runs 3] [--shots 10]

Two campaign figures: cold (an empty cache: every shot learned) and warm (the shots
before the last learned by the previous run, as a hall that runs the command after
every shot has them).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from shockopt.jobs import campaign_sim

ROOT = Path(__file__).resolve().parent.parent


def timed(cmd, env) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env, cwd=ROOT)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--shots", type=int, default=10)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        hall = campaign_sim.reference_hall(ROOT, shots=args.shots + 1)
        campaign_sim.run(hall, "fixed", tmp / "log", stop_before_last=True)
        path = tmp / "log" / "campaign.yaml"
        raw = yaml.safe_load(path.read_text())
        raw["shots"] = raw["shots"][:-1]  # the log before the last shot
        before = tmp / "log" / "before.yaml"
        before.write_text(yaml.safe_dump(raw, sort_keys=False))
        shockopt = [sys.executable, "-m", "shockopt"]
        design = [*shockopt, "design", "problems/reference.yaml", "--no-pdf", "--quiet"]
        times = {"design": [], "cold": [], "warm": []}
        for k in range(args.runs):
            env = {**os.environ, "SHOCKOPT_CACHE": str(tmp / f"cache{k}")}
            times["design"].append(timed([*design, "--out", str(tmp / f"d{k}")], env))
            run = [*shockopt, "campaign", str(path)]
            times["cold"].append(timed([*run, "--out", str(tmp / f"c{k}")], env))
            env = {**os.environ, "SHOCKOPT_CACHE": str(tmp / f"warm{k}")}
            timed([*shockopt, "campaign", str(before), "--out", str(tmp / f"b{k}")], env)
            times["warm"].append(timed([*run, "--out", str(tmp / f"w{k}")], env))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"{platform.node()}: {platform.machine()}, {os.cpu_count()} cores, median of {args.runs}")
    for k, v in times.items():
        ratio = "" if k == "design" else f" = {med[k] / med['design']:.2f}x the design"
        print(f"  {k}: {med[k]:.1f} s ({', '.join(f'{x:.1f}' for x in v)}){ratio}")
    print("  (warm: the shots before the last learned by the run before it: one update)")


if __name__ == "__main__":
    main()
