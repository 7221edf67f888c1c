"""Monte Carlo tolerance analysis of a machined part (``shockopt tolerance``).

The samples are drawn in this process, input by input in the order of their names,
from ``numpy.random.default_rng(tolerances.seed)``: the same seed gives the same
samples whatever the number of workers.  Each sample is the part simulated with its
values (:func:`shockopt.optimal.candidates.simulate_part`, the verification's own
simulation) on a Dask cluster (:mod:`shockopt.jobs.executor`).  A sample that cannot
be simulated (a value out of its physical range, a gap closed by the machining error,
an integrator failure) is recorded with its reason and counted, not fatal; a sample
whose run bottoms out or does not end is simulated and fails the acceptance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shockopt.config.schema import Problem
from shockopt.config.tolerances import GAP_INPUTS, TolerancesSpec
from shockopt.physics.shaft import Profile

#: the metrics of a sample (simulation_metrics keys) kept in samples.csv
METRICS = ("nrmse", "peak_error", "time_to_peak_error_s", "impulse_error", "duration_error_s",
           "max_stroke_m", "min_gap_m")  # fmt: skip
ENDED_OK = ("muzzle_unloaded", "pad_separation")
#: samples per Dask task (a task costs about 1 ms of overhead, a sample 3-5 ms)
CHUNK = 50


def draw_samples(problem: Problem, spec: TolerancesSpec) -> dict[str, np.ndarray]:
    """Every input's values (SI) for every sample; ``gap_waviness_phase`` [rad] with
    ``gap_waviness``."""
    rng = np.random.default_rng(spec.seed)
    n, out = spec.samples, {}
    for key in sorted(spec.inputs):
        s = spec.inputs[key]
        z = rng.standard_normal(n) if s.distribution == "normal" else rng.uniform(-1.0, 1.0, n)
        if key in GAP_INPUTS:
            out[key] = s.width * z
            if key == "gap_waviness":
                out["gap_waviness_phase"] = rng.uniform(0.0, 2 * np.pi, n)
            continue
        nominal = getattr(problem.model, key)
        out[key] = nominal * (1 + s.width * z) if s.relative else nominal + s.width * z
    return out


def machining_error(part: Profile, values: dict, wavelength: float | None) -> tuple:
    """A sample's (offset, amplitude, wavenumber, phase) of h(s); ValueError when the
    part's gap could close with it."""
    off, amp = values.get("gap_offset", 0.0), values.get("gap_waviness", 0.0)
    k = 2 * np.pi / wavelength if wavelength else 0.0
    lowest = part.gap_m.min() + off - abs(amp)
    if lowest <= 0:
        raise ValueError(f"the machining error may close the gap ({lowest * 1e6:.3g} um)")
    return (off, amp, k, values.get("gap_waviness_phase", 0.0))


def _run_chunk(job) -> list[dict]:
    """Simulate the samples of one chunk: (problem, part, wavelength, [(index, values)])."""
    from shockopt.optimal.candidates import simulate_part
    from shockopt.simulation.simulate import SimulationError

    problem, part, wavelength, items = job
    rows = []
    for i, values in items:
        row = {"sample": i, **values, "ended_by": "", "error": ""}
        try:
            model = {k: v for k, v in values.items() if k not in GAP_INPUTS
                     and k != "gap_waviness_phase"}  # fmt: skip
            pr = problem.with_model(**model) if model else problem
            sim = simulate_part(pr, part, machining_error(part, values, wavelength))
            row.update({k: sim.metrics[k] for k in METRICS}, ended_by=sim.metrics["ended_by"])
        except (SimulationError, ValueError) as e:  # pydantic's errors are ValueErrors
            row["error"] = " ".join(str(e).split())[:200]
        rows.append(row)
    return rows


@dataclass
class ToleranceResult:
    """The samples (one row each: inputs SI, metrics SI, how it ended, whether accepted)."""

    problem: Problem
    spec: TolerancesSpec
    rows: list[dict]
    nominal: dict  # the part's metrics with the nominal values
    inputs: list[str] = field(default_factory=list)
    metrics: tuple = METRICS

    def accepted(self, row: dict) -> bool:
        a = self.spec.acceptance
        if row["error"] or row["ended_by"] not in ENDED_OK:
            return False
        ok = row["nrmse"] <= a.nrmse and abs(row["peak_error"]) <= a.peak_error
        if a.time_to_peak_error is not None:
            ok = ok and abs(row["time_to_peak_error_s"]) <= a.time_to_peak_error
        return bool(ok)

    @property
    def yield_fraction(self) -> float:
        return sum(self.accepted(r) for r in self.rows) / len(self.rows)

    def summary(self) -> dict:
        return tolerance_summary(self)

    def save(self, folder):
        """samples.csv, summary.json, histograms.png, inputs.png, written whole."""
        from shockopt.output.tolerance import save_tolerance

        return save_tolerance(self, self.summary(), folder)


def run_tolerance(problem: Problem, part: Profile, workers=None, scheduler=None,
                  progress=None) -> ToleranceResult:  # fmt: skip
    """Draw the samples of ``problem.tolerances`` and simulate every one with ``part``."""
    from shockopt.jobs.executor import dask_client, map_chunks
    from shockopt.optimal.candidates import simulate_part

    spec = problem.tolerances or TolerancesSpec()
    sim = problem.simulation.model_copy(update={"rtol": spec.rtol, "atol": spec.atol})
    problem = problem.model_copy(update={"simulation": sim})
    values = draw_samples(problem, spec)
    keys = list(values)
    items = [(i, {k: float(values[k][i]) for k in keys}) for i in range(spec.samples)]
    wavelength = spec.inputs["gap_waviness"].wavelength if "gap_waviness" in spec.inputs else None
    jobs = [(problem, part, wavelength, items[j : j + CHUNK]) for j in range(0, len(items), CHUNK)]
    with dask_client(workers, scheduler) as client:
        chunks = map_chunks(client, _run_chunk, jobs, progress)
    rows = [r for chunk in chunks for r in chunk]
    nominal = simulate_part(problem, part).metrics
    return ToleranceResult(problem, spec, rows, nominal, keys)


def tolerance_summary(r: ToleranceResult) -> dict:
    """summary.json of a tolerance analysis (SI; fractions for the relative errors)."""
    ok = [row for row in r.rows if not row["error"]]
    a = r.spec.acceptance
    stats = {}
    for k in METRICS:
        v = np.array([row[k] for row in ok], dtype=float)
        if v.size:
            q = np.percentile(v, [5, 50, 95])
            stats[k] = {"p5": q[0], "median": q[1], "p95": q[2], "min": v.min(), "max": v.max()}
    return {
        "problem": r.problem.name,
        "samples": len(r.rows),
        "seed": r.spec.seed,
        "inputs": {k: s.model_dump(exclude_none=True) for k, s in r.spec.inputs.items()},
        "acceptance": a.model_dump(),
        "yield": r.yield_fraction,
        "accepted": sum(r.accepted(row) for row in r.rows),
        "not_simulated": len(r.rows) - len(ok),
        "not_ended": sum(1 for row in ok if row["ended_by"] not in ENDED_OK),
        "nominal": r.nominal,
        "metrics": stats,
    }
