"""The yield surrogate (``design.robust: yield``) measured against the Monte Carlo.

    python benchmarks/bench_yield_surrogate.py [--part results/yield/design/profile.csv]
                                               [--samples 2000]

For a part and problems/tolerance.yaml's scatter and criteria, on the very samples
``shockopt tolerance`` draws:

1. the Monte Carlo: every sample simulated with the part (the verification's
   simulator), accepted or not;
2. the surrogate's estimates of each sample's nrmse, peak error and time-to-peak error
   (optimal/yield_surrogate.py: the fit's quadrature and the local quadratic at the
   target's peak time, one CVODES run of the shooting transcription per sample);
3. their difference per metric (median and 99th percentile of |estimate - simulated|),
   the samples the surrogate classifies otherwise than the simulation, and the shares:
   the Monte Carlo yield, the surrogate's hard share (every estimate within its bound)
   and its kernel share (the design's objective, Silverman's bandwidths on these samples).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--part", default=str(ROOT / "results/yield/design/profile.csv"))
    ap.add_argument("--samples", type=int, default=2000)
    a = ap.parse_args()

    from shockopt.config.schema import load_problem
    from shockopt.jobs.tolerance import run_tolerance
    from shockopt.optimal.formulation import Formulation, Scenario
    from shockopt.optimal.shooting import ProfileShooting
    from shockopt.physics.shaft import Profile

    tol = load_problem(ROOT / "problems/tolerance.yaml")
    spec = tol.tolerances.model_copy(update={"samples": a.samples})
    tol = tol.model_copy(update={"tolerances": spec})
    tab = np.loadtxt(a.part, delimiter=",", skiprows=1, usecols=(0, 1))
    part = Profile(tab[:, 0], tab[:, 1], reached_m=float(tab[-1, 0]))

    t0 = time.perf_counter()
    mc = run_tolerance(tol, part, workers=2)
    t_mc = time.perf_counter() - t0
    ok = np.array([mc.accepted(r) for r in mc.rows])

    yp = load_problem(ROOT / "problems/yield.yaml")
    yp = yp.model_copy(update={"tolerances": spec}).to_domain()
    values, nominal = spec.draw(tol.model), tol.to_domain()
    cases = []
    for i in range(a.samples):
        model, error = spec.split({k: float(v[i]) for k, v in values.items()})
        cases.append(Scenario(f"sample {i}", 1.0, nominal.with_model(**model), error))
    f = dataclasses.replace(Formulation.of(yp), scenarios=tuple(cases))
    tr = ProfileShooting(f, yp.solver)
    c = tr.spline.fit(*part.as_table(), *tr.ln_bounds)
    t0 = time.perf_counter()
    margins, est = tr._margins(c, [np.array([])] * a.samples)
    t_s = time.perf_counter() - t0

    sim = {
        "nrmse": np.array([r["nrmse"] for r in mc.rows]),
        "peak_error": np.array([r["peak_error"] for r in mc.rows]),
        "time_to_peak_error": np.array([r["time_to_peak_error_s"] for r in mc.rows]),
    }
    print(f"part {a.part}, {a.samples} samples of problems/tolerance.yaml")
    print(f"Monte Carlo: {t_mc:.1f} s; surrogate estimates: {t_s:.1f} s (one process)")
    for j, k in enumerate(tr.surrogate.keys):
        d = np.abs(est[:, j] - sim[k])
        unit, fac = ("ms", 1e3) if k == "time_to_peak_error" else ("pts", 100)
        print(
            f"  {k:<20} |estimate - simulated|: median {np.median(d) * fac:.3g} {unit}, "
            f"99th percentile {np.percentile(d, 99) * fac:.3g} {unit}, max {d.max() * fac:.3g}"
        )
    hard = (margins > 0).all(axis=1)
    tr.surrogate.set_bandwidths(margins)
    kernel = float(tr.surrogate.share(list(margins), np.ones(a.samples)))
    print(f"  Monte Carlo yield {ok.mean():.2%}")
    print(f"  surrogate, hard share (every estimate within its bound) {hard.mean():.2%}")
    print(f"  surrogate, kernel share (bandwidths {np.round(tr.surrogate.scale, 4)}) {kernel:.2%}")
    print(f"  classified otherwise: {(hard != ok).sum()} of {a.samples}")


if __name__ == "__main__":
    main()
