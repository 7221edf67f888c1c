"""The jobs users wait on, side by side in one run, each as a ratio to the reference's
``shockopt design --no-pdf`` of the same run (issue 42's table).

    python benchmarks/bench_jobs.py [--runs 3] [--only design robust tolerance yield]

Each job is the command a user types, in a fresh process, timed from start to exit
(wall time, the median of ``--runs``); the baseline is ``shockopt design --no-pdf`` of
the reference, run before each job's own runs, so that a loaded machine moves both.
The yield design takes 15-25 minutes a run: leave it out with ``--only``.  The solve
against a plain Opti transcription is ``benchmarks/bench_opti_baseline.py``'s.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PART = "results/reference/design/profile.csv"

#: name -> the command's arguments after ``shockopt`` (OUT: a fresh folder)
JOBS = {
    "design": ["design", "--no-pdf", "--out", "OUT"],
    "robust": ["design", "problems/robust.yaml", "--no-pdf", "--out", "OUT"],
    "tolerance": [
        "tolerance",
        "problems/tolerance.yaml",
        "--profile",
        PART,
        "--samples",
        "20000",
        "--out",
        "OUT",
    ],
    "yield": ["design", "problems/yield.yaml", "--no-pdf", "--out", "OUT"],
}


def timed(args: list[str]) -> float:
    """One run of ``shockopt ARGS`` in a fresh process [s]; a failure is named."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = [str(Path(tmp) / "out") if a == "OUT" else a for a in args]
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "shockopt", *argv], cwd=ROOT, capture_output=True, text=True
        )
        elapsed = time.perf_counter() - t0
    if done.returncode not in (0, 5):  # 5: the design does not meet (a result still)
        sys.stderr.write(done.stderr)
        raise SystemExit(f"shockopt {' '.join(argv)}: exit {done.returncode}")
    return elapsed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", nargs="+", choices=[k for k in JOBS if k != "design"])
    args = ap.parse_args()
    names = args.only or [k for k in JOBS if k != "design"]
    print(f"# {platform.processor() or platform.machine()}, {platform.python_version()}")
    print("| job | median [s] | baseline median [s] | ratio |")
    print("|---|---:|---:|---:|")
    for name in names:
        base, job = [], []
        for _ in range(args.runs):
            base.append(timed(JOBS["design"]))
            job.append(timed(JOBS[name]))
        b, j = statistics.median(base), statistics.median(job)
        print(f"| `shockopt {' '.join(JOBS[name][:-2])}` | {j:.1f} | {b:.1f} | {j / b:.1f} |")
        sys.stdout.flush()


if __name__ == "__main__":
    main()
