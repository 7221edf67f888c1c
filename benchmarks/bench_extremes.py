"""What judging the limits on the continuous run costs (simulation/extremes.py).

    python benchmarks/bench_extremes.py [--repeat 7]

The shipped parts verified with the limits (the total variations and the branch and
bound over the run) and without (limits=False, as the tolerance analysis' samples), at
the default 20 us output step and at 1 us; the median of several runs each, and the
reverse part's peak pressure, which only the continuous run sees.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from shockopt.config.schema import load_problem
from shockopt.physics.parameters import apply_free
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).resolve().parent.parent


def part(folder: str) -> Gap:
    a = np.loadtxt(ROOT / folder / "profile.csv", delimiter=",", skiprows=1)
    return Gap.profile(a[:, 0], a[:, 1])


def median_time(problem, gap, limits, repeat) -> float:
    simulate(problem, gap, limits=limits)  # integrators built and cached
    runs = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        simulate(problem, gap, limits=limits)
        runs.append(time.perf_counter() - t0)
    return statistics.median(runs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    base = load_problem(ROOT / "problems/reference.yaml").to_domain()
    import json

    rev = json.loads((ROOT / "results/reference/reverse/summary.json").read_text())
    cases = {
        "reference design": (base, part("results/reference/design")),
        "reverse part": (
            base.with_model(
                **apply_free({"moving_mass": rev["moving_mass_kg"]}, base.model.shock_mass)
            ),
            part("results/reference/reverse"),
        ),
    }
    for name, (problem, gap) in cases.items():
        for step in (2e-5, 1e-6):
            p = problem.with_simulation(output_step=step)
            on = median_time(p, gap, True, args.repeat)
            off = median_time(p, gap, False, args.repeat)
            peak = simulate(p, gap).summary["limits"]["chamber_pressure"]["value"]
            print(f"{name}, output step {step * 1e6:g} us: {on * 1e3:.0f} ms with the limits, "
                  f"{off * 1e3:.0f} ms without (median of {args.repeat}); peak chamber "
                  f"pressure {peak * 1e-6:.1f} MPa")  # fmt: skip


if __name__ == "__main__":
    main()
