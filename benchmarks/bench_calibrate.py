"""What ``shockopt calibrate`` costs: 3 shots of 1500 samples (or fewer), 6 values, the
default 3 starts (the worked example of results/calibration/shots).

    python benchmarks/bench_calibrate.py [--repeat 3]

Each run is the whole command in a fresh process (imports, reading, the fit, the folder).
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

ROOT = Path(__file__).resolve().parent.parent
SHOTS = ROOT / "results" / "calibration" / "shots" / "shots.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    runs = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            cmd = [sys.executable, "-m", "shockopt", "calibrate", str(SHOTS), "--out", tmp + "/c"]
            subprocess.run(cmd, check=True, capture_output=True)
            runs.append(time.perf_counter() - t0)
    print(f"{platform.node()}: {platform.machine()}, {os.cpu_count()} cores")
    print(
        f"shockopt calibrate (3 shots, 6 values, 3 starts): median {statistics.median(runs):.1f} s "
        f"of {args.repeat} ({', '.join(f'{r:.1f}' for r in runs)} s)"
    )


if __name__ == "__main__":
    main()
