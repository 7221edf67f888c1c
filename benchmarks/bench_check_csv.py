"""Time ``shockopt check`` on a measured target of 10^4 to 10^6 CSV rows (median of 3).

    python benchmarks/bench_check_csv.py

Each run is the whole command in a fresh process (imports included), as a user runs it.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def write_target(folder: Path, rows: int) -> Path:
    t = np.linspace(0.0, 10e-3, rows)
    rng = np.random.default_rng(1)
    F = 9.5e6 * np.sin(0.5 * np.pi * np.minimum(t, 1.5e-3) / 1.5e-3) ** 2
    F = np.where(t > 1.5e-3, 9.5e6 * np.exp(-(t - 1.5e-3) / 2.2e-3), F)
    F = np.maximum(F + rng.normal(0, 5e4, rows), 0.0)
    np.savetxt(folder / "target.csv", np.column_stack([t, F]), delimiter=",",
               header="time_s,force_N", comments="", fmt="%.9g")  # fmt: skip
    f = folder / "measured.yaml"
    f.write_text("name: measured\ntarget: {kind: csv, file: target.csv}\n")
    return f


def main():
    print(f"{'rows':>9} | check [s], median of 3 | exit")
    for rows in (10_000, 100_000, 1_000_000):
        with tempfile.TemporaryDirectory() as d:
            f = write_target(Path(d), rows)
            times, code = [], None
            for _ in range(3):
                t0 = time.perf_counter()
                proc = subprocess.run(
                    [sys.executable, "-m", "shockopt.cli", "check", str(f)], capture_output=True
                )
                times.append(time.perf_counter() - t0)
                code = proc.returncode
        print(f"{rows:>9} | {statistics.median(times):>8.2f} | {code}")


if __name__ == "__main__":
    main()
