"""Monte Carlo tolerance analysis of a machined part (``shockopt tolerance``).

The samples are drawn in this process, input by input in the order of their names,
from ``numpy.random.default_rng(tolerances.seed)``: the same seed gives the same
samples whatever the number of workers.  Each sample is the part simulated with its
values (:func:`shockopt.simulation.part.simulate_part`, the verification's own
simulation, without the momentum and energy balance: they need only the force) on a
Dask cluster (:mod:`shockopt.jobs.executor`).  A sample that cannot
be simulated (a value out of its physical range, a gap closed by the machining error,
an integrator failure) is recorded with its reason and counted, not fatal; a sample
whose run bottoms out or does not end is simulated and fails the acceptance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from shockopt.config.schema import Problem
from shockopt.config.tolerances import TolerancesSpec
from shockopt.criteria import judge, rules
from shockopt.domain.problem import DesignProblem
from shockopt.jobs.allocation import allocate
from shockopt.jobs.allocation import sentence as allocation_sentence
from shockopt.physics.shaft import Profile
from shockopt.simulation.simulate import Gap
from shockopt.simulation.srs import history_metrics

#: the metrics of a sample (simulation_metrics keys) kept in samples.csv
METRICS = (
    "nrmse",
    "peak_error",
    "time_to_peak_error_s",
    "impulse_error",
    "duration_error_s",
    "centroid_time_error_s",
    "rms_duration_error_s",
    "max_stroke_m",
    "min_gap_m",
)
ENDED_OK = ("muzzle_unloaded", "pad_separation")
#: samples per Dask task (a task costs about 1 ms of overhead, a sample 3-5 ms)
CHUNK = 50


def draw_samples(problem: Problem, spec: TolerancesSpec) -> dict[str, np.ndarray]:
    """Every input's values (SI) for every sample (:meth:`TolerancesSpec.draw`)."""
    return spec.draw(problem.model)


def machining_error(part: Profile, error: tuple) -> tuple:
    """A sample's machining error of h(s) (:meth:`TolerancesSpec.split`), checked:
    ValueError when the part's gap could close with it."""
    off, amp = error[0], error[1]
    lowest = part.gap_m.min() + off - abs(amp)
    if lowest <= 0:
        raise ValueError(f"the machining error may close the gap ({lowest * 1e6:.3g} um)")
    return error


def _run_chunk(job) -> list[dict]:
    """Simulate the samples of one chunk: (problem, part, wavelength, [(index, values)],
    the metrics to keep)."""
    from shockopt.simulation.part import simulate_part
    from shockopt.simulation.simulate import SimulationError

    grammar, problem, part, spec, items, metrics = job
    rows = []
    for i, values in items:
        row = {"sample": i, **values, "ended_by": "", "error": ""}
        try:
            model, error = spec.split(values)
            if model:  # a sample outside the model's range: the file grammar's message
                grammar.with_model(**model)
            pr = problem.with_model(**model)
            error = machining_error(part, error)
            sim = simulate_part(pr, part, error, balance=False, limits=False, compiled=True)
            row.update({k: sim.metrics[k] for k in metrics}, ended_by=sim.metrics["ended_by"])
            row.update(history_metrics(pr, sim))
        except (SimulationError, ValueError) as e:  # pydantic's errors are ValueErrors
            row["error"] = " ".join(str(e).split())[:200]
        rows.append(row)
    return rows


def acceptable(spec: TolerancesSpec, row: dict) -> bool:
    """A run's metrics (a samples.csv row) against ``spec.acceptance``, and inside the
    target's corridor when the row has its excursion."""
    if row["error"] or row["ended_by"] not in ENDED_OK:
        return False
    return spec.acceptance.met_by(row)


@dataclass
class ToleranceResult:
    """The samples (one row each: inputs SI, metrics SI, how it ended, whether accepted)."""

    problem: DesignProblem
    spec: TolerancesSpec
    rows: list[dict]
    nominal: dict  # the part's metrics with the nominal values
    inputs: list[str] = field(default_factory=list)
    metrics: tuple = METRICS
    sensitivities: list = field(default_factory=list)  # :func:`sensitivities`, ranked
    chart: list = field(default_factory=list)  # :func:`best_velocity` per temperature

    machining: dict | None = None  # :func:`offset_limits`
    allocation: dict | None = None  # shockopt.jobs.allocation.allocate
    part_file: str | None = None  # the part's CSV, when it came from one (provenance)

    def accepted(self, row: dict) -> bool:
        return acceptable(self.spec, row)

    def criteria(self) -> list[str]:
        """The acceptance criteria, as the report and the command line state them."""
        corridor = self.problem.curve.corridor
        described = None if corridor is None else corridor.describe()
        return rules(self.spec.acceptance.model_dump(), described)

    @property
    def yield_fraction(self) -> float:
        return sum(self.accepted(r) for r in self.rows) / len(self.rows)

    def summary(self) -> dict:
        return tolerance_summary(self)

    def save(self, folder, summary: dict | None = None):
        """samples.csv, summary.json, histograms.png, inputs.png, written whole;
        ``summary``: this result's summary() when the caller has it already (it hashes
        the input files and asks git for the commit)."""
        from shockopt.output.tolerance import save_tolerance

        return save_tolerance(self, self.summary() if summary is None else summary, folder)


def run_tolerance(
    problem: Problem, part: Profile, workers=None, scheduler=None, progress=None
) -> ToleranceResult:
    """Draw the samples of ``problem.tolerances`` and simulate every one with ``part``."""
    from shockopt.jobs.executor import dask_client, map_chunks
    from shockopt.progress import say
    from shockopt.simulation.part import simulate_part

    spec = problem.tolerances or TolerancesSpec()
    values = draw_samples(problem, spec)
    grammar, problem = problem, problem.to_domain().with_simulation(rtol=spec.rtol, atol=spec.atol)
    keys = list(values)
    metrics = METRICS + (("corridor_excursion",) if problem.curve.corridor else ())
    run = (grammar, problem, part, spec, metrics)
    jobs = _sample_jobs(run, values, keys)
    chart = spec.operating_chart
    with dask_client(workers, scheduler) as client:
        # the sensitivities (about 30 runs) and the chart's temperatures as more tasks
        inputs = sorted(spec.inputs)
        sens = client.submit(sensitivities, problem, part, inputs, spec.inputs, pure=False)
        temps = (
            []
            if chart is None
            else [
                client.submit(
                    best_velocity,
                    problem,
                    part,
                    T,
                    chart.impact_velocity.min,
                    chart.impact_velocity.max,
                    pure=False,
                )
                for T in chart.oil_temperatures
            ]
        )
        machining = client.submit(offset_limits, problem, part, spec, pure=False)
        chunks = map_chunks(client, _run_chunk, jobs, progress)
        allocation = None
        if spec.allocate is not None:  # on the same samples (common random numbers)
            accepted = sum(acceptable(spec, r) for chunk in chunks for r in chunk)
            allocation = allocate(
                spec, grammar.model, _allocation_runs(client, run, keys, progress), say, accepted
            )
        say("the sensitivities, the operating chart and the machining search")
        sens, rows_chart = sens.result(), [f.result() for f in temps]
        machining = machining.result()
    rows = [r for chunk in chunks for r in chunk]
    nominal = simulate_part(problem, part, balance=False, limits=False).metrics
    return ToleranceResult(
        problem, spec, rows, nominal, keys, metrics, sens, rows_chart, machining, allocation
    )


def _allocation_runs(client, run, keys, progress):
    """evaluate(values) -> the number of the samples of ``values`` that meet, on the
    analysis's cluster (the allocation's searches, shockopt.jobs.allocation)."""
    from shockopt.jobs.executor import map_chunks

    spec = run[3]

    def evaluate(values) -> int:
        chunks = map_chunks(client, _run_chunk, _sample_jobs(run, values, keys), progress)
        return sum(acceptable(spec, r) for chunk in chunks for r in chunk)

    return evaluate


def _sample_jobs(run, values: dict, keys) -> list[tuple]:
    """The chunks of samples of ``values`` (the draw's arrays) as _run_chunk's jobs;
    ``run``: (grammar, problem, part, spec, metrics)."""
    grammar, problem, part, spec, metrics = run
    items = [(i, {k: float(values[k][i]) for k in keys}) for i in range(spec.samples)]
    return [
        (grammar, problem, part, spec, items[j : j + CHUNK], metrics)
        for j in range(0, len(items), CHUNK)
    ]


def failed_by(spec: TolerancesSpec, rows: list[dict]) -> dict[str, int]:
    """Per criterion (:func:`shockopt.criteria.judge`), the rows that miss it."""
    out: dict[str, int] = {}
    acceptance = spec.acceptance.model_dump()
    for row in rows:
        for j in judge(acceptance, row):
            out[j.key] = out.get(j.key, 0) + (not j.ok)
    return out


def tolerance_summary(r: ToleranceResult) -> dict:
    """summary.json of a tolerance analysis (SI; fractions for the relative errors)."""
    from shockopt.provenance import stamp

    ok = [row for row in r.rows if not row["error"]]
    a = r.spec.acceptance
    stats = {}
    for k in r.metrics:
        v = np.array([row[k] for row in ok], dtype=float)
        if v.size:
            q = np.percentile(v, [5, 50, 95])
            stats[k] = {"p5": q[0], "median": q[1], "p95": q[2], "min": v.min(), "max": v.max()}
    return {
        "problem": r.problem.name,
        "samples": len(r.rows),
        "seed": r.spec.seed,
        "inputs": {
            k: {**s.model_dump(exclude_none=True), "relative": s.relative, "width": s.width}
            for k, s in r.spec.inputs.items()
        },
        "acceptance": {**a.model_dump(), "criteria": r.criteria()},
        "yield": r.yield_fraction,
        "accepted": sum(r.accepted(row) for row in r.rows),
        "not_simulated": len(r.rows) - len(ok),
        "not_ended": sum(1 for row in ok if row["ended_by"] not in ENDED_OK),
        # how many simulated samples miss each criterion (a sample may miss several)
        "failed_by": failed_by(r.spec, ok),
        "nominal": r.nominal,
        "metrics": stats,
        # d metric (fraction) per 1 % of the input (1 um of the gap offset), and at its
        # spread; ranked by the nrmse's (simulation.sensitivity)
        "sensitivities": r.sensitivities,
        # per oil temperature: the impact velocity at which this part meets the
        # acceptance with the least nrmse (SI; met False: no velocity meets)
        "operating_chart": r.chart,
        # the uniform gap offsets (each way) with which the nominal run is still accepted
        "machining": r.machining,
        # per allocated input: the widest band that keeps the yield's lower 95 % bound at
        # or above tolerances.allocate.yield (shockopt.jobs.allocation)
        "allocation": None
        if r.allocation is None
        else {
            k: {**rec, "sentence": allocation_sentence(k, rec)} for k, rec in r.allocation.items()
        },
        "provenance": stamp(r.problem, [r.part_file] if r.part_file else []),
    }


#: the metrics of the sensitivity table (simulation_metrics keys)
SENSITIVE = ("nrmse", "peak_error", "time_to_peak_error_s", "impulse_error", "duration_error_s")


def sensitivities(problem: DesignProblem, part: Profile, keys, spreads=None) -> list[dict]:
    """The nominal part's sensitivities to each input of ``keys`` (model values of the
    parameter vector and the gap offset), ranked by the nrmse's; ``spreads``: their
    ``tolerances.inputs``, for the change at each input's spread.

    Per step of the input (1 % of its nominal value, 1 um of the gap offset): central
    secants of whole simulations at +- one step, so that the end of the event, where
    the dynamics switch, is taken as it happens (:mod:`shockopt.simulation.sensitivity`);
    ``linearity``: how far the secants at +- half a step differ from them (the largest
    over the metrics, relative).  The peak error's local slope from CVODES' forward
    sensitivities beside it.  ``*_at_spread``: the secant times the input's own spread
    (one standard deviation or half width)."""
    from shockopt.physics.parameters import BY_KEY, NP, PARAM_NAMES
    from shockopt.simulation.part import simulate_part
    from shockopt.simulation.sensitivity import peak_slopes

    cols = []  # (input, its column of q or None, step, step's name)
    for key in keys:
        if key == "gap_offset":
            cols.append((key, NP, 1e-6, "1 um"))
        elif key == "oil_temperature":
            cols.append((key, None, 1.0, "1 K"))
        elif key in BY_KEY and BY_KEY[key].symbol in PARAM_NAMES:
            nominal = getattr(problem.model, key)
            cols.append((key, PARAM_NAMES.index(BY_KEY[key].symbol), 0.01 * nominal, "1 %"))
    if not cols:
        return []

    def run(key, delta):
        if key == "gap_offset":
            return simulate_part(
                problem, part, (delta, 0.0, 0.0, 0.0), balance=False, limits=False
            ).metrics
        pr = problem.with_model(**{key: getattr(problem.model, key) + delta})
        return simulate_part(pr, part, balance=False, limits=False).metrics

    in_q = [c[1] for c in cols if c[1] is not None]
    slopes = iter(peak_slopes(problem, Gap.profile(*part.as_table()), in_q) if in_q else [])
    rows = []
    for key, col, step, per in cols:
        up, down, up2, down2 = (run(key, d) for d in (step, -step, step / 2, -step / 2))
        full = {m: (up[m] - down[m]) / 2 for m in SENSITIVE}
        half = {m: up2[m] - down2[m] for m in SENSITIVE}
        row = {"input": key, "per": per, **{f"d_{m}_per_step": full[m] for m in SENSITIVE}}
        row["linearity"] = max(
            abs(half[m] - full[m]) / max(abs(full[m]), 1e-12) for m in ("nrmse", "peak_error")
        )
        row["peak_error_local_slope_per_step"] = None if col is None else float(next(slopes) * step)
        s = (spreads or {}).get(key)
        if s is not None:
            width = s.width * (getattr(problem.model, key) if s.relative else 1.0)
            row.update({f"d_{m}_at_spread": full[m] * width / step for m in SENSITIVE})
        rows.append(row)
    return sorted(rows, key=lambda r: -abs(r["d_nrmse_per_step"]))


#: the operating chart's search: a scan of the velocity range, then golden sections
#: around the best scanned point (and a bisection to where the run meets) down to this
#: width [m/s]
SCAN_POINTS, VELOCITY_TOLERANCE = 9, 1e-3
#: where the least-nrmse velocity's run misses the acceptance: the scan's two intervals
#: around it sampled again at this many points (50 mm/s apart over 10-20 m/s), so that a
#: narrow band of velocities that meet is found between the scan's points
FINE_POINTS = 51


def best_velocity(problem: DesignProblem, part: Profile, T: float, lo: float, hi: float) -> dict:
    """At oil temperature T [K]: the impact velocity in [lo, hi] at which the part's
    verified run meets the acceptance (:func:`~shockopt.criteria.criteria_met`,
    the problem's, its SRS band included) and holds every limit on the continuous run,
    with the least nrmse, the verdict first as the
    solve policy orders parts.  The least-nrmse velocity (a scan, then golden sections
    to VELOCITY_TOLERANCE) when its run meets; else the velocity nearest it at which
    the run still meets (the scanned velocity that meets nearest it, the scan refined
    around the least-nrmse one by FINE_POINTS, then a bisection between the two); else,
    no scanned velocity meeting, the least-nrmse one (``met`` False).
    The fit at the problem's own velocity beside it.  A run that cannot be simulated or
    bottoms out counts as no fit (inf) and as not meeting."""
    from shockopt.criteria import criteria_met

    pr = problem.with_model(oil_temperature=T)
    # the criteria from a run without the limits (the same states and force: the limits'
    # total variations do not steer the steps; 6 ms a run instead of 44); the limits
    # only where the criteria are met
    criteria_run = cache(lambda v: _chart_run(pr, part, v, False))
    metrics = cache(lambda v: _chart_run(pr, part, v, True))

    def fit(v):
        m = criteria_run(v)
        return np.inf if m is None else m["nrmse"]

    def meets(v):  # every criterion met, the SRS band's too, and every limit held
        m = criteria_run(v)
        if m is None or not criteria_met(pr, m, srs=True):
            return False
        full = metrics(v)
        return full is not None and not full["limit_violations"]

    grid = np.linspace(lo, hi, SCAN_POINTS)
    fitted, (a, b) = _least(fit, grid)
    v, met = fitted, meets(fitted)
    if not met:  # the range scanned again, finely around the least-nrmse velocity
        ok = [x for x in (*grid, *np.linspace(a, b, FINE_POINTS)) if meets(x)]
        if ok:
            v, met = _boundary(meets, min(ok, key=lambda x: abs(x - fitted)), fitted), True
    best, own = metrics(v), criteria_run(problem.model.impact_velocity)
    return {
        "oil_temperature_K": T,
        "consistency": pr.model.effective_consistency,
        "impact_velocity": v if best else None,
        "nrmse": best["nrmse"] if best else None,
        "peak_error": best["peak_error"] if best else None,
        "met": met,
        # the limits the chosen velocity's run breaks (a run that meets breaks none)
        "limit_violations": best["limit_violations"] if best else [],
        # the least-nrmse velocity, when the chart's is another (the acceptance moved it)
        "least_nrmse_velocity": None if v == fitted else fitted,
        "nrmse_at_own_velocity": own["nrmse"] if own else None,
        "at_range_end": bool(best) and min(v - lo, hi - v) < 2 * VELOCITY_TOLERANCE,
    }


def _chart_run(pr: DesignProblem, part: Profile, v: float, limits: bool) -> dict | None:
    """The chart's run at the impact velocity v: its metrics (the SRS band's too) and
    the limits it breaks (on the continuous run, as a design's verdict judges them, with
    ``limits``); None when it cannot be simulated or bottoms out."""
    from shockopt.simulation.part import simulate_part
    from shockopt.simulation.simulate import SimulationError

    try:
        at_v = pr.with_model(impact_velocity=float(v))
        sim = simulate_part(at_v, part, balance=False, limits=limits, compiled=True)
    except (SimulationError, ValueError):
        return None
    m = {**sim.metrics, **history_metrics(pr, sim)}
    m["limit_violations"] = sim.summary["limit_violations"]
    return m if m["ended_by"] in ENDED_OK else None


def _least(fit, grid) -> tuple[float, tuple[float, float]]:
    """The least of ``fit`` over a scan ``grid`` then golden sections to
    VELOCITY_TOLERANCE around its best point; and that point's two scan intervals."""
    i = int(np.argmin([fit(v) for v in grid]))
    bracket = a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = fit(c), fit(d)
    while b - a > VELOCITY_TOLERANCE:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = fit(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = fit(d)
    return 0.5 * (a + b), bracket


def _boundary(meets, inside: float, outside: float) -> float:
    """Between a velocity whose run meets and one whose run does not: the one that meets
    nearest the other, by bisection to VELOCITY_TOLERANCE."""
    while abs(inside - outside) > VELOCITY_TOLERANCE:
        mid = 0.5 * (inside + outside)
        inside, outside = (mid, outside) if meets(mid) else (inside, mid)
    return inside


#: the uniform gap offset searched for the machining tolerance, each way, and the
#: resolution of the search [m]
OFFSET_RANGE, OFFSET_RESOLUTION = 100e-6, 0.25e-6


def offset_limits(problem: DesignProblem, part: Profile, spec: TolerancesSpec) -> dict:
    """The machining tolerance of the part: the largest uniform gap offsets, each way,
    with which the run at the nominal values is still accepted (bisection of whole
    simulations to OFFSET_RESOLUTION; at most OFFSET_RANGE).  The gap is the bore radius
    minus the shaft's, so a gap offset +x is a diameter -2x: ``diameter_m`` is the
    diameter's allowed deviation (lower, upper).  None where the nominal part itself is
    not accepted."""
    from shockopt.simulation.part import simulate_part
    from shockopt.simulation.simulate import SimulationError

    def ok(offset):
        try:
            error = machining_error(part, (offset, 0.0, 0.0, 0.0))
            sim = simulate_part(problem, part, error, balance=False, limits=False, compiled=True)
        except (SimulationError, ValueError):
            return False
        return acceptable(spec, {**sim.metrics, **history_metrics(problem, sim), "error": ""})

    if not ok(0.0):
        return {
            "gap_offset_m": None,
            "diameter_m": None,
            "note": "the nominal part is not accepted",
        }
    limits = []
    for sign in (-1.0, 1.0):
        lo, hi = 0.0, OFFSET_RANGE
        if ok(sign * hi):
            limits.append(sign * hi)
            continue
        while hi - lo > OFFSET_RESOLUTION:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if ok(sign * mid) else (lo, mid)
        limits.append(sign * lo)
    low, high = limits
    return {
        "gap_offset_m": [low, high],
        "diameter_m": [-2 * high, -2 * low],
        "at_search_end": [low <= -OFFSET_RANGE, high >= OFFSET_RANGE],
    }
