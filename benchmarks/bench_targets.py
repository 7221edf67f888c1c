"""Reliability of the default design over target kinds and meshes (issue 10).

    python benchmarks/bench_targets.py [--meshes 50 100 200 400] [--kinds ...]
                                       [--transcriptions time profile]

Every built-in target kind at the reference values, each with the reference's impulse
(27.5 kN s, which the impact momentum sets), a double exponential and a measured-looking
CSV (the breech curve sampled at 20 us with 1 % of peak Gaussian noise, seed 0), both
written to a temporary folder at run time; designed with the default settings at each
mesh.  One row per design: status, iterations, solve time, verified nrmse and the stages
that did not converge.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from shockopt.config.schema import Problem, load_problem
from shockopt.jobs.design import design

TARGETS = {
    "breech": {"kind": "breech"},
    "half_sine": {"kind": "half_sine", "peak": "5.4 MN", "duration": "8 ms"},
    "sawtooth": {
        "kind": "terminal_peak_sawtooth",
        "peak": "7.8 MN",
        "rise_time": "6 ms",
        "fall_time": "1 ms",
    },  # fmt: skip
    "trapezoid": {
        "kind": "trapezoid",
        "peak": "5.5 MN",
        "rise_time": "1 ms",
        "hold_time": "3 ms",
        "fall_time": "3 ms",
    },  # fmt: skip
    "double_exp": None,  # a CSV: exp(-t/2.5 ms) - exp(-t/0.4 ms), impulse 27.5 kN s
    "noisy_csv": None,
}


def csv_target(kind: str, folder: Path) -> Path:
    """The CSV targets: written at run time from a formula (nothing is downloaded)."""
    t = np.arange(0.0, 10e-3 + 1e-9, 20e-6)
    if kind == "double_exp":
        f = np.exp(-t / 2.5e-3) - np.exp(-t / 0.4e-3)
        f = 27.5e3 * f / np.trapezoid(f, t)
    else:
        f = Problem().curve.force(t)
        f = np.clip(f + 0.01 * 9.5e6 * np.random.default_rng(0).standard_normal(t.size), 0, None)
    path = folder / f"{kind}.csv"
    np.savetxt(path, np.column_stack([t, f]), delimiter=",", header="time_s,force_N",
               comments="")  # fmt: skip
    return path


def problem(kind: str, transcription: str, intervals: int, folder: Path) -> Problem:
    target = TARGETS[kind] or {"kind": "csv", "file": csv_target(kind, folder).name}
    path = folder / f"{kind}_{transcription}_{intervals}.yaml"
    import yaml

    path.write_text(yaml.safe_dump({
        "name": f"{kind}-{transcription}-{intervals}", "target": target,
        "solver": {"transcription": transcription, "intervals": intervals},
    }))  # fmt: skip
    return load_problem(path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", type=int, nargs="*", default=[50, 100, 200, 400])
    ap.add_argument("--kinds", nargs="*", default=list(TARGETS))
    ap.add_argument("--transcriptions", nargs="*", default=["time", "profile"])
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, Python {platform.python_version()}")
    print("| target | transcription | intervals | status | iterations | solve [s] | "
          "wall [s] | verified nrmse [%] | stages not converged |")  # fmt: skip
    print("|---|---|---:|---|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for kind in args.kinds:
            for tr in args.transcriptions:
                for n in args.meshes:
                    pr = problem(kind, tr, n, Path(tmp))
                    t0 = time.perf_counter()
                    r = design(pr, baseline=False)
                    wall = time.perf_counter() - t0
                    bad = [s["stage"] for s in r.info.get("stages", [])
                           if s["status"] != "converged"]  # fmt: skip
                    fit = r.verified.metrics["nrmse"] * 100 if r.verified else float("nan")
                    its, solve = (r.ocp.iterations, r.ocp.solve_time_s) if r.ocp else (0, 0.0)
                    print(f"| {kind} | {tr} | {n} | {r.status} | {its} | "
                          f"{solve:.2f} | {wall:.2f} | {fit:.2f} | "
                          f"{'; '.join(bad) or '-'} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
