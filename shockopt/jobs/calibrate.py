"""The machine from its shots: fit model values to measured shots of known parts.

``calibrate(spec, problem, shots)`` minimizes the weighted least squares of every given
channel of every shot, each channel normalized by its own measured peak and by its
number of samples (so that each channel weighs as its nrmse^2), over the values in
``fit``, inside their bounds.  Each shot is the problem with the shot's impact velocity
(and oil temperature) and part; the model runs over the shot's whole record.

The Jacobian is exact: CVODES' forward sensitivities through the event's graph
(:func:`shockopt.simulation.sensitivity.signal_graph`), one column per fitted value;
scipy's ``least_squares`` (trust-region reflective, bounded) iterates on it.  Several
starts (``starts``): the problem's own values, then values drawn around them with a fixed
seed (a factor of 1/2-2, or a quarter of the bounds for a value at 0); the best is kept.

At the solution the Gauss-Newton covariance s^2 (J^T J)^-1, s^2 the residual variance,
gives each value's standard error and 95 % interval (Student's t) and the correlations.
A value is *not identified* when its interval's half-width exceeds IDENTIFIED_HALF_WIDTH
of its value or it correlates beyond IDENTIFIED_CORRELATION with another: the shots do
not separate it, and the report says so instead of printing it with false precision.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from shockopt import progress
from shockopt.jobs import calibration_statistics as stats
from shockopt.jobs.calibration_statistics import Block
from shockopt.physics.parameters import BY_KEY, NP, PARAM_NAMES
from shockopt.simulation.sensitivity import signal_graph
from shockopt.simulation.simulate import NHP, Gap

#: a fitted trigger delay stays within this of the given one, scaled by OFFSET_SCALE [s]
OFFSET_RANGE, OFFSET_SCALE = 1e-3, 1e-4
#: residual evaluations of one start (each with its Jacobian)
MAX_EVALUATIONS = 60
#: CVODES tolerances of the fit's runs and sensitivities (the verification's are 1e-8):
#: measured on three synthetic shots with 1 % noise, the fitted values moved by less
#: than a tenth of their standard errors against 1e-8, at a third of the time
FIT_RTOL, FIT_ATOL = 1e-6, 1e-8


@dataclass
class ShotModel:
    """One shot's model: the graph q -> channels on the output grid, its Jacobian in
    the fitted values, the interpolation onto the shot's samples."""

    shot: object
    problem: object
    q0: np.ndarray  # the shot's parameter vector and gap parameters
    scale: np.ndarray  # q[sym] = value x scale (the consistency at the shot's temperature)
    columns: list[int]  # the fitted values' slots in q
    channels: list[str]
    function: ca.Function  # (values) -> (grid values, Jacobian)
    grid: np.ndarray
    values_only: ca.Function | None = None  # (values) -> grid values, no sensitivities

    def evaluate(self, values: np.ndarray, offset: float = 0.0, filtered: bool = True):
        """(model channels at the shot's samples (n, c), their Jacobian in the values
        (n, c, k) and in the offset (n, c)), filtered as the measured channels were
        (``filtered``: else as the model gives them).

        ``offset``: the impact's time on the record's clock (the trigger delay): the
        sample at t is the model at t - offset, at rest (its impact state) before it."""
        Y, J = self.function(values)
        Y = np.asarray(Y)
        J = np.asarray(J).reshape(Y.shape[0], Y.shape[1], len(values), order="F")
        t, filt = self.shot.t - offset, self.shot.filtered if filtered else None
        rate = np.gradient(Y, self.grid, axis=0)  # d/dt of each channel on the grid
        columns = [Y[:, c] for c in range(Y.shape[1])]
        columns += [J[:, c, k] for c in range(Y.shape[1]) for k in range(len(values))]
        columns += [-rate[:, c] * (self.grid > 0) for c in range(Y.shape[1])]
        on_shot = np.column_stack([_resampled(t, self.grid, y, filt) for y in columns])
        n, c, k = len(t), Y.shape[1], len(values)
        return on_shot[:, :c], on_shot[:, c : c + c * k].reshape(n, c, k), on_shot[:, c + c * k :]


def _resampled(t, grid, y, filt):
    """y on the grid, at the model's times t (its first value before 0), and filtered by
    the class ``filt``."""
    out = np.interp(t, grid, y)
    if filt is None:
        return out
    from shockopt.physics.filters import cfc_filter

    return cfc_filter(t, out, filt)


def shot_model(problem, shot, fit: list[str]) -> ShotModel:
    """The problem at the shot's impact velocity (and oil temperature), over its record."""
    changes = {"impact_velocity": shot.spec.impact_velocity}
    if shot.spec.oil_temperature is not None:
        changes["oil_temperature"] = shot.spec.oil_temperature
    pr = problem.with_model(**changes).to_domain()  # the file grammar checks the shot's values
    # the model on the record's own sample step (at most the problem's): the pad's force
    # jumps by c_p V0 at the impact, and a coarser grid smears that over its step, which
    # a fitted trigger delay then followed by half the step (10 us at 20 us)
    dt = float(np.clip(np.median(np.diff(shot.t)), 1e-6, pr.simulation.output_step))
    update = {"rtol": FIT_RTOL, "atol": FIT_ATOL, "output_step": dt}
    pr = pr.with_simulation(**update)
    gap = Gap.profile(shot.part.stroke_m, shot.part.gap_m)
    samples = int(np.ceil(shot.t[-1] / dt)) + 1
    channels = list(shot.channels)
    graph = signal_graph(pr, gap, samples, channels, balance=False)
    q0 = np.append(pr.model.param_vector(), gap.parameters())
    columns = [PARAM_NAMES.index(BY_KEY[k].symbol) for k in fit]
    base = np.array([getattr(problem.model, k) for k in fit], dtype=float)
    scale = np.array([q0[c] / b if b else 1.0 for c, b in zip(columns, base, strict=True)])
    v = ca.MX.sym("v", len(fit))
    E = np.zeros((NP + NHP, len(fit)))
    E[columns, range(len(fit))] = scale
    keep = np.ones(NP + NHP)
    keep[columns] = 0.0
    Y = graph(q0 * keep + ca.mtimes(ca.DM(E), v))
    fn = ca.Function("shot", [v], [Y, ca.jacobian(ca.vec(Y), v)])
    grid = dt * np.arange(samples)
    values_only = ca.Function("shot_values", [v], [Y])
    return ShotModel(shot, pr, q0, scale, columns, channels, fn, grid, values_only)


@dataclass
class Calibration:
    """The fit's outcome (SI values; see summary())."""

    fit: list[str]  # the model values; ``names``: them and the fitted trigger delays
    names: list[str]
    initial: np.ndarray
    values: np.ndarray
    shots: list[dict]  # per shot: label, nrmse per channel before and after, curves
    starts: list[dict]
    cost: float
    dof: int
    elapsed_s: float
    std: np.ndarray
    std_white: np.ndarray  # what independent errors of one pooled variance would give
    ci95: np.ndarray  # (names, 2)
    correlation: np.ndarray
    condition_number: float
    identified: list[bool]  # of the model values (fit)
    prior_rel_half_width: np.ndarray  # of the model values: the prior's 95 % half-width
    directions: list[dict]  # the principal directions, narrowest first
    power_law: dict | None  # K V*^n and its open direction, when both are fitted
    noise: list[dict]  # each block's noise model
    misfit: list[dict]  # each block's misfit test
    reasons: list[str] = field(default_factory=list)  # why each value is not identified
    notes: list[str] = field(default_factory=list)
    interval_method: str = stats.INTERVAL_METHOD
    identified_rule: str = stats.IDENTIFIED_RULE

    @property
    def identifiability(self) -> list[str]:
        """What the shots determine, in sentences (calibration_statistics)."""
        return stats.identifiability_lines(self.power_law, self.directions)

    @property
    def misfit_text(self) -> str | None:
        return misfit_sentence(self)

    @property
    def misfit_ratio(self) -> float | None:
        """The largest flagged block's residual over its noise, None when none is."""
        flagged = [m["ratio"] for m in self.misfit if m["flagged"]]
        return max(flagged) if flagged else None


def _residuals(models, spec, theta):
    """(normalized residual vector, its Jacobian, per shot (channels at the samples));
    theta: the fitted values, then (``fit_offset``) each shot's trigger delay."""
    k, S = len(spec.fit), len(models)
    values = theta[:k]
    offsets = theta[k:] if spec.fit_offset else [s.t_offset for s in spec.shots]
    rs, Js, fitted = [], [], []
    for i, (m, s) in enumerate(zip(models, spec.shots, strict=True)):
        Y, dY, dT = m.evaluate(values, offsets[i])
        fitted.append(Y)
        for c, name in enumerate(m.channels):
            meas = m.shot.channels[name]
            w = channel_weight(meas, s.weight)
            rs.append(w * (Y[:, c] - meas))
            block = np.zeros((len(meas), k + S * spec.fit_offset))
            block[:, :k] = w * dY[:, c, :]
            if spec.fit_offset:
                block[:, k + i] = w * dT[:, c]
            Js.append(block)
    return np.concatenate(rs), np.vstack(Js), fitted


def channel_weight(meas: np.ndarray, weight: float = 1.0) -> float:
    """A channel's residual weight: sqrt(weight / samples) / its measured peak, so that
    its weighted sum of squares is its nrmse^2 (times the shot's ``weight``)."""
    return float(np.sqrt(weight / len(meas)) / max(np.max(np.abs(meas)), 1e-30))


def _starts(spec, x0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    rng = np.random.default_rng(spec.seed)
    out = [np.clip(x0, lo, hi)]
    for _ in range(spec.starts - 1):
        factor = np.exp(rng.uniform(np.log(0.5), np.log(2.0), len(x0)))
        at_zero = rng.uniform(lo, lo + 0.25 * (np.minimum(hi, 10 * np.maximum(lo, 1)) - lo))
        out.append(np.clip(np.where(x0 > 0, x0 * factor, at_zero), lo, hi))
    return out


def calibrate(spec, problem, shots) -> Calibration:
    """Fit ``spec.fit`` to the shots (see the module docstring)."""
    t0 = time.perf_counter()
    models = [shot_model(problem, s, spec.fit) for s in shots]
    x0, typical, lo, hi, names = _unknowns(spec, problem, shots)
    runs = _fit_from_starts(models, spec, x0, typical, lo, hi)
    good = [r for r in runs if r["ok"]]
    if not good:
        raise RuntimeError(f"every start failed: {runs[0]['message']}")
    values = min(good, key=lambda r: r["cost"])["x"] * typical
    for run in runs:
        run.pop("x", None)
    r, J, fitted = _residuals(models, spec, values)
    _, _, before = _residuals(models, spec, x0)
    dof = max(len(r) - len(values), 1)
    blocks = _blocks(models, spec, values)
    st = _statistics(r, J, blocks, values, typical, dof, problem, spec)
    records = [_shot_record(mo, b, a) for mo, b, a in zip(models, before, fitted, strict=True)]
    cal = Calibration(
        fit=list(spec.fit),
        names=names,
        initial=x0,
        values=values,
        shots=records,
        starts=runs,
        cost=float(r @ r),
        dof=dof,
        elapsed_s=time.perf_counter() - t0,
        **st,
    )
    cal.reasons = not_identified(cal)
    _offsets(cal, spec, records)
    return cal


def _blocks(models, spec, values) -> list[Block]:
    """Each channel of each shot at the solution, for the noise models and the misfit
    test: its rows of the residual vector and its raw (unfiltered) residual."""
    k = len(spec.fit)
    offsets = values[k:] if spec.fit_offset else [s.t_offset for s in spec.shots]
    out, row = [], 0
    for m, s, offset in zip(models, spec.shots, offsets, strict=True):
        Y, _, _ = m.evaluate(values[:k], offset, filtered=False)
        for c, name in enumerate(m.channels):
            meas, raw = m.shot.channels[name], m.shot.raw[name]
            w = channel_weight(meas, s.weight)
            rows = slice(row, row + len(meas))
            residual = w * (Y[:, c] - raw)
            out.append(
                Block(m.shot.label, name, rows, m.shot.t, residual, Y[:, c], m.shot.filtered)
            )
            row += len(meas)
    return out


def _unknowns(spec, problem, shots):
    """(start, typical size, lower and upper bounds, names) of the fitted values, each
    shot's trigger delay after them with ``fit_offset`` (within OFFSET_RANGE of its own)."""
    x0 = np.array([getattr(problem.model, k) for k in spec.fit], dtype=float)
    lo, hi = (np.array([spec.bounds_of(k)[i] for k in spec.fit]) for i in (0, 1))
    typical = np.where(x0 != 0, np.abs(x0), np.maximum(hi - lo, 1e-30) / 10)
    names = list(spec.fit)
    if spec.fit_offset:
        given = np.array([s.t_offset for s in spec.shots])
        x0, typical = np.append(x0, given), np.append(typical, np.full(len(given), OFFSET_SCALE))
        lo, hi = np.append(lo, given - OFFSET_RANGE), np.append(hi, given + OFFSET_RANGE)
        names += [f"t_offset ({s.label})" for s in shots]
    return x0, typical, lo, hi, names


def _fit_from_starts(models, spec, x0, typical, lo, hi) -> list[dict]:
    """scipy's bounded least squares from each start, in the scaled values; a run per
    start (its cost, evaluations, status and solution, or why CVODES failed)."""
    from scipy.optimize import least_squares

    cache, where = {}, {"start": 0, "evaluations": 0}
    channels = sum(len(m.channels) for m in models)
    starts = _starts(spec, x0, lo, hi)

    def both(u):
        key = u.tobytes()
        if key not in cache:
            cache.clear()
            r, J, _ = _residuals(models, spec, u * typical)
            cache[key] = (r, J * typical[None, :])
            where["evaluations"] += 1
            rms = np.sqrt(float(r @ r) / max(channels, 1)) * 100
            progress.say(
                f"calibrate: start {where['start']}/{len(starts)}, evaluation "
                f"{where['evaluations']}, residual rms {rms:.3g} % of the peaks"
            )
        return cache[key]

    runs = []
    for k, start in enumerate(starts, 1):
        where.update(start=k, evaluations=0)
        try:
            sol = least_squares(
                lambda u: both(u)[0],
                start / typical,
                jac=lambda u: both(u)[1],
                bounds=(lo / typical, hi / typical),
                method="trf",
                x_scale="jac",
                xtol=1e-10,
                ftol=1e-12,
                gtol=1e-10,
                max_nfev=MAX_EVALUATIONS,
            )
        except RuntimeError as e:  # CVODES failed at this start
            runs.append({"start": start.tolist(), "ok": False, "message": str(e)[:200]})
            continue
        cost, nfev, status = float(2 * sol.cost), int(sol.nfev), int(sol.status)
        run = {"start": start.tolist(), "ok": True, "cost": cost, "nfev": nfev}
        runs.append({**run, "status": status, "x": sol.x})
    return runs


def _statistics(r, J, blocks, values, typical, dof, problem, spec) -> dict:
    """The Calibration's statistics fields: the sandwich covariance over the blocks'
    noise models, the intervals (Student's t), the correlations, the principal
    directions, identifiability against the prior and the misfit test."""
    from scipy.stats import t as student

    cov, noise = stats.sandwich(J, blocks, typical)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    Ju = J * typical[None, :]  # the Gauss-Newton covariance of independent errors
    white = float(r @ r) / dof * np.diag(np.linalg.pinv(Ju.T @ Ju)) * typical**2
    half = student.ppf(0.975, dof) * std
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    Js = J * np.maximum(np.abs(values), typical)[None, :]  # relative changes of each value
    cond = float(np.linalg.cond(Js.T @ Js))
    k = len(spec.fit)
    size = np.maximum(np.abs(values[:k]), 1e-30)
    cov_rel = cov[:k, :k] / np.outer(size, size)
    prior = stats.prior_half_widths(problem, list(spec.fit), values[:k])
    bound = stats.PRIOR_SHARE * prior * size
    identified = [bool(h <= b) for h, b in zip(half[:k], bound, strict=True)]
    return {
        "std": std,
        "std_white": np.sqrt(np.maximum(white, 0.0)),
        "ci95": np.column_stack([values - half, values + half]),
        "correlation": corr,
        "condition_number": cond,
        "identified": identified,
        "prior_rel_half_width": prior,
        "directions": stats.directions(cov_rel, list(spec.fit), prior),
        "power_law": stats.power_law_pair(cov_rel, list(spec.fit), values[:k]),
        "noise": noise,
        "misfit": [stats.misfit(b) for b in blocks],
    }


def _offsets(cal, spec, records) -> None:
    """Each shot's record gets its trigger delay (fitted, with its interval, or given)."""
    k = len(spec.fit)
    for i, rec in enumerate(records):
        fitted = spec.fit_offset
        value = cal.values[k + i] if fitted else spec.shots[i].t_offset
        rec["t_offset_s"] = {
            "value": float(value),
            "fitted": fitted,
            "std_error": float(cal.std[k + i]) if fitted else None,
            "ci95": [float(v) for v in cal.ci95[k + i]] if fitted else None,
        }


def not_identified(cal) -> list[str]:
    """A sentence for each value the shots do not identify: why, with the figures, and
    the value it moves with most."""
    out = []
    share = stats.PRIOR_SHARE
    for i, key in enumerate(cal.fit):
        if cal.identified[i]:
            continue
        half = (cal.ci95[i, 1] - cal.ci95[i, 0]) / 2 / max(abs(cal.values[i]), 1e-30)
        prior = cal.prior_rel_half_width[i]
        why = (
            f"its 95 % interval is +-{half * 100:.3g} % of its value, more than {share:g} "
            f"of the +-{prior * 100:.3g} % known before the shots"
        )
        corr = [(abs(cal.correlation[i, j]), j) for j in range(len(cal.fit)) if j != i]
        if corr and max(corr)[0] > 0.9:
            j = max(corr)[1]
            why += (
                f"; the shots move it with {cal.fit[j]} (correlation {cal.correlation[i, j]:+.3f})"
            )
        out.append(f"{key}: not identified by these shots: {why}")
    return out


def misfit_sentence(cal) -> str | None:
    """The misfit warning, or None: the residual against the records' noise."""
    flagged = [m for m in cal.misfit if m["flagged"]]
    if not flagged:
        return None
    worst = max(flagged, key=lambda m: m["ratio"])
    every = len(flagged) == len(cal.misfit) and len(flagged) > 1
    where = (
        "every channel of every shot"
        if every
        else ", ".join(f"{m['shot']} {m['channel']}" for m in flagged)
    )
    return (
        f"the residual is {worst['rms_ratio']:.2g} times the noise ({worst['ratio']:.2g} times "
        f"in the signal's band; {where}): the model or a value not fitted is off, and the "
        "intervals hold only if the values held fixed are right"
    )


def _shot_record(model: ShotModel, before, after) -> dict:
    shot, out = model.shot, {"before": {}, "after": {}}
    for c, name in enumerate(model.channels):
        meas = shot.channels[name]
        peak = max(np.max(np.abs(meas)), 1e-30)
        for key, Y in (("before", before), ("after", after)):
            out[key][name] = float(np.sqrt(np.mean((Y[:, c] - meas) ** 2)) / peak)
    return {
        "label": shot.label,
        "impact_velocity_m_s": shot.spec.impact_velocity,
        "samples": len(shot.t),
        "nrmse_before": out["before"],
        "nrmse_after": out["after"],
        "t": shot.t,
        "measured": {k: shot.channels[k] for k in model.channels},
        "fitted": {k: after[:, c] for c, k in enumerate(model.channels)},
    }
