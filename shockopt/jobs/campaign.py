"""The test campaign: every measured shot judged, the machine learned shot by shot.

**Judged.**  A measured shot's muzzle force (filtered as the file declares) is compared
with the target on the record's clock (the impact at the shot's ``t_offset``) by the
same metrics (:func:`~shockopt.simulation.metrics.match_metrics`) and the same verdict
(:func:`~shockopt.criteria.verdict_of`, the problem's acceptance, its SRS band when it
has one) as a design's verified run; the chamber-pressure and stroke limits are judged on
the channels the record has.

**Learned.**  The campaign's unknowns are the values in ``fit`` shared by every shot
(the oil's consistency at the problem's reference temperature, carried to each shot's
own temperature by the problem's oil, Walther; the pad's damping; ...) and, when
``pad_stiffness`` is fitted, one spring rate per pad batch.  Their prior is the
problem's: each value's ``tolerances.inputs`` spread (normal: its std; uniform: its half
width / sqrt 3), else the calibration's PRIOR_HALF_WIDTH / 1.96; a batch's spring rate
starts from its inspected rate (``pad_batches``) with the inspection's spread, else from
the problem's value with the batch-to-batch spread.

The shots update the prior one by one (a Laplace filter): shot k's maximum a posteriori
estimate, with the estimate after shot k-1 as its Gaussian prior, by bounded
Gauss-Newton on CVODES's exact sensitivities.  Each channel of each shot is weighed by
its noise: 1/S(0), S(0) the low-frequency spectral density of its raw residual's
autoregressive model (:mod:`shockopt.jobs.calibration_statistics`), which is the
likelihood's weight for a smooth model channel whatever the record's colour or filter.
The update's covariance is the sandwich H^-1 (sum_b J_b' S_b J_b / S_b(0)^2 + P) H^-1,
H = sum_b J_b'J_b / S_b(0) + P, P the prior's precision: H^-1 when the noise models
hold, wider when they do not.  The estimate after every shot is kept (the report's
history); zero shots give the prior, many the calibration's estimate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from shockopt import progress
from shockopt.config.campaign import Campaign
from shockopt.jobs import calibration_statistics as stats
from shockopt.jobs.calibrate import channel_weight, shot_model
from shockopt.physics.filters import cfc_filter

#: a Gauss-Newton solve of one update: steps at most
MAX_EVALUATIONS = 30
#: an update stops when its next step would move every value by less than this share
#: of its standard error
STEP_SHARE = 0.02
#: a step of at most this share of every standard error is the last one (see _map): the
#: values move by a fraction of a per cent of themselves, where the model is linear
FREEZE_SHARE = 1.0
#: the noise weights are estimated again at the solution and the solve repeated when
#: one of them moved by more than this factor
REWEIGHT_FACTOR = 1.25


class FitError(RuntimeError):
    """The shots cannot be fitted (the model fails on them): exit 3."""


@dataclass
class Unknowns:
    """The campaign's learned values: names ('pad_stiffness [B1]' for a batch), the model
    key of each, its batch (None: shared), the prior's mean and std and the bounds (SI)."""

    names: list[str]
    keys: list[str]
    batches: list[str | None]
    mean: np.ndarray
    std: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def of_shot(self, fit: list[str], batch: str) -> np.ndarray:
        """The selection S (len(fit) x unknowns): the shot's values S theta, in fit's order."""
        S = np.zeros((len(fit), len(self.names)))
        for i, key in enumerate(fit):
            j = self.index(key, batch if key == "pad_stiffness" else None)
            S[i, j] = 1.0
        return S

    def index(self, key: str, batch: str | None = None) -> int:
        for j, (k, b) in enumerate(zip(self.keys, self.batches, strict=True)):
            if k == key and b == batch:
                return j
        raise KeyError(f"{key} [{batch}]")

    @property
    def typical(self) -> np.ndarray:
        return np.maximum(np.abs(self.mean), self.std)


def prior_std(problem, key: str, value: float, lo: float, hi: float) -> float:
    """A value's prior standard deviation (SI): its tolerances.inputs spread, else the
    calibration's PRIOR_HALF_WIDTH / 1.96 (relative to the value, or to a tenth of its
    bounds for a value at 0)."""
    spreads = problem.tolerances.inputs if problem.tolerances is not None else {}
    s = spreads.get(key)
    size = abs(value) if value != 0 else (min(hi, 10.0) - lo) / 10
    if s is None:
        return stats.PRIOR_HALF_WIDTH[key] / 1.96 * size
    w = s.width if s.distribution == "normal" else s.width / np.sqrt(3.0)
    return w * size if s.relative else w


def unknowns_of(c: Campaign) -> Unknowns:
    """The shared values, then a spring rate per batch (the shots' in order, the next
    shot's last) when ``pad_stiffness`` is fitted."""
    fit, m = c.spec.fit, c.problem.model
    names, keys, batches, mean, std, lo, hi = [], [], [], [], [], [], []

    def add(name, key, batch, mu, sd):
        a, b = c.spec.bounds_of(key)
        names.append(name), keys.append(key), batches.append(batch)
        mean.append(mu), std.append(sd), lo.append(a), hi.append(b)

    for key in fit:
        if key != "pad_stiffness":
            v = float(getattr(m, key))
            add(key, key, None, v, prior_std(c.problem, key, v, *c.spec.bounds_of(key)))
    if "pad_stiffness" in fit:
        seen = [c.spec.batch_of(i) for i in range(len(c.shots))] + [c.spec.next_batch]
        for b in dict.fromkeys(seen):
            inspected = c.spec.pad_batches.get(b)
            if inspected is not None:
                mu, sd = inspected.pad_stiffness, inspected.rel_std * inspected.pad_stiffness
            else:
                mu = float(m.pad_stiffness)
                sd = prior_std(c.problem, "pad_stiffness", mu, *c.spec.bounds_of("pad_stiffness"))
            add(f"pad_stiffness [{b}]", "pad_stiffness", b, mu, sd)
    return Unknowns(names, keys, batches, *(np.array(x, float) for x in (mean, std, lo, hi)))


# -- judging a measured shot ----------------------------------------------------------


def judge_shot(problem, shot):
    """(metrics, Verdict) of a measured shot (see the module docstring); ``problem``:
    the domain problem."""
    from shockopt.criteria import verdict_of
    from shockopt.simulation.limits import _row
    from shockopt.simulation.metrics import match_metrics
    from shockopt.simulation.srs import criterion_metrics

    t = shot.t - shot.spec.t_offset
    F = shot.channels["muzzle_force_N"]
    stroke = shot.channels.get("stroke_m")
    max_stroke = float(np.max(stroke)) if stroke is not None else np.nan
    reached = shot.part.stroke_m <= (max_stroke if stroke is not None else np.inf)
    min_gap = float(np.min(shot.part.gap_m[reached])) if reached.any() else np.nan
    thr = problem.simulation.pulse_threshold
    metrics = match_metrics(problem.curve, t, F, thr, max_stroke, min_gap)
    band = problem.acceptance.get("srs")
    if band is not None:
        after = t >= 0
        metrics.update(criterion_metrics(problem, t[after], F[after], band))
    d, tol = problem.design, problem.design.limit_tolerance
    limits = {}
    if "pressure_Pa" in shot.channels:
        peak_p = float(np.max(shot.channels["pressure_Pa"]))
        limits["chamber_pressure"] = _row(peak_p, d.pressure_limit, "max", tol)
    if stroke is not None:
        limits["stroke"] = _row(max_stroke, d.stroke_limit, "max", tol)
    corridor = problem.curve.corridor
    described = None if corridor is None else corridor.describe()
    return metrics, verdict_of(problem.acceptance, metrics, limits, corridor=described)


# -- learning the machine ---------------------------------------------------------------


@dataclass
class Estimate:
    """The unknowns' estimate (SI) and its covariance, after some shots."""

    shots: int
    mean: np.ndarray
    cov: np.ndarray

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.maximum(np.diag(self.cov), 0.0))

    def ci95(self) -> np.ndarray:
        return np.column_stack([self.mean - 1.96 * self.std, self.mean + 1.96 * self.std])


@dataclass
class Learned:
    unknowns: Unknowns
    history: list[Estimate]  # after 0, 1, ..., n shots (the sequential filter)
    final: Estimate  # after every shot
    noise: list[dict] = field(default_factory=list)  # each channel's noise weight
    fitted: list[dict] = field(default_factory=list)  # each shot's model at the estimate
    evaluations: int = 0
    elapsed_s: float = 0.0
    reused: int = 0  # updates read from the cache


class _ShotTerm:
    """One shot's residual blocks, weighed by its channels' noise, in the unknowns."""

    def __init__(self, campaign: Campaign, unknowns: Unknowns, i: int):
        shot = campaign.shots[i]
        self.shot, self.label = shot, shot.label
        self.model = shot_model(campaign.problem, shot, campaign.spec.fit)
        # the model's runs: with the sensitivities (jacobian True) or without them, the last
        # Jacobian kept (near the point: see _map's FREEZE_SHARE); the last run kept
        self._full, self._last, self._J, self.jacobian = self.model.function, {}, None, True
        self.model.function = self._call
        self.S = unknowns.of_shot(campaign.spec.fit, campaign.spec.batch_of(i))
        # the calibration's normalization; the noise weight lam then sets each channel's
        # share (a shot's ``weight`` would cancel in lam: the campaign does not read it)
        self.weights = {
            n: channel_weight(v) for n, v in shot.channels.items() if n in self.model.channels
        }
        self.lam = {n: _first_noise_weight(shot, n, w) for n, w in self.weights.items()}
        self.evaluations = 0

    def _call(self, values):
        """The model at ``values``: (grid values, Jacobian); without ``jacobian`` a run
        without sensitivities and the last Jacobian (the first run always has one)."""
        key = np.asarray(values, float).tobytes()
        hit = self._last.get(key)
        if hit is not None and (hit[2] or not self.jacobian):
            return hit[:2]
        fresh = self.jacobian or self._J is None
        if fresh:
            Y, self._J = self._full(values)
            self.evaluations += 1
        else:
            Y = self.model.values_only(values)
        self._last = {key: (Y, self._J, fresh)}
        return Y, self._J

    def rows(self, theta, jacobian: bool = True):
        """(sqrt(lambda) r, sqrt(lambda) J) of the shot at theta (every channel); without
        ``jacobian`` J is the last one's (no sensitivities run)."""
        values = self.S @ theta
        self.jacobian = jacobian
        try:
            Y, dY, _ = self.model.evaluate(values, self.shot.spec.t_offset)
        finally:
            self.jacobian = True
        rs, Js = [], []
        for c, name in enumerate(self.model.channels):
            w, sl = self.weights[name], np.sqrt(self.lam[name])
            rs.append(sl * w * (Y[:, c] - self.shot.channels[name]))
            Js.append(sl * w * dY[:, c, :] @ self.S)
        return np.concatenate(rs), np.vstack(Js)

    def blocks(self, theta):
        """Each channel's Block at theta (the raw residual, unweighed by lambda), with the
        last Jacobian."""
        values = self.S @ theta
        self.jacobian = False
        try:
            Y, dY, _ = self.model.evaluate(values, self.shot.spec.t_offset, filtered=False)
        finally:
            self.jacobian = True
        out = []
        for c, name in enumerate(self.model.channels):
            w = self.weights[name]
            residual = w * (Y[:, c] - self.shot.raw[name])
            J = w * dY[:, c, :] @ self.S
            filt = self.shot.filtered
            if filt is not None:  # the Jacobian as the fit sees it
                J = np.column_stack([cfc_filter(self.shot.t, col, filt) for col in J.T])
            rows = slice(0, len(residual))
            b = stats.Block(self.label, name, rows, self.shot.t, residual, Y[:, c], filt)
            out.append((b, J))
        return out

    def reweigh(self, theta) -> bool:
        """Each channel's noise weight from its residual at theta; True if one moved by
        more than REWEIGHT_FACTOR."""
        moved = False
        for b, _ in self.blocks(theta):
            a, s2 = stats.noise_model(b.raw_residual)
            lam = 1.0 / max(s2 * float(np.sum(a)) ** -2, 1e-300)
            old = self.lam[b.channel]
            moved |= not (1 / REWEIGHT_FACTOR <= lam / old <= REWEIGHT_FACTOR)
            self.lam[b.channel] = lam
        return moved

    def misfit(self, theta) -> list[dict]:
        """Each channel's misfit test at theta (calibration_statistics.misfit): the
        residual in the signal's band against the record's noise there."""
        return [stats.misfit(b) for b, _ in self.blocks(theta)]

    def meat(self, theta) -> np.ndarray:
        """sum over the channels of lambda^2 J' S J (S: the channel's AR noise model)."""
        out = 0.0
        for b, J in self.blocks(theta):
            m, _ = stats.block_meat(J, b)
            out = out + self.lam[b.channel] ** 2 * m
        return out


def _first_noise_weight(shot, name: str, w: float) -> float:
    """1/S(0) of white noise of the raw record's own scatter (its second differences'
    median absolute deviation), before any model residual exists."""
    x = shot.raw[name] * w
    d2 = np.diff(x, 2)
    sigma = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / np.sqrt(6.0)
    return 1.0 / max(sigma**2, 1e-300)


def _map(terms, unknowns: Unknowns, mean, precision, start):
    """The maximum a posteriori estimate of the terms' shots under the Gaussian prior
    (mean, precision), from ``start``, by bounded Gauss-Newton with a backtracking line
    search, in the typical sizes' units: (theta, H = J'J of the weighed rows at theta).
    It stops when a step would move every value by less than STEP_SHARE of its standard
    error (the estimate then within that of the optimum), without running that step; and
    after a step of at most FREEZE_SHARE of them, run without the sensitivities (the next
    Gauss-Newton step would be of the order of its square), H from the Jacobian before it."""
    typ = unknowns.typical
    L = _chol(precision)  # precision = L L'
    lo, hi = unknowns.lo / typ, unknowns.hi / typ

    def both(u, jacobian=True):
        theta = u * typ
        rs, Js = [L.T @ (theta - mean)], [L.T * typ[None, :]]
        for t in terms:
            r, J = t.rows(theta, jacobian)
            rs.append(r), Js.append(J * typ[None, :])
        r = np.concatenate(rs)
        return r, np.vstack(Js), float(r @ r)

    u = np.clip(start / typ, lo, hi)
    try:
        r, J, cost = both(u)
        for _ in range(MAX_EVALUATIONS):
            A, g = J.T @ J, J.T @ r
            Ainv = np.linalg.pinv(A)
            step = np.clip(u - Ainv @ g, lo, hi) - u
            sigma = np.sqrt(np.maximum(np.diag(Ainv), 1e-300))
            if np.all(np.abs(step) <= STEP_SHARE * sigma):
                break
            last = bool(np.all(np.abs(step) <= FREEZE_SHARE * sigma))
            for alpha in (1.0, 0.5, 0.25, 0.125):
                r2, J2, cost2 = both(u + alpha * step, jacobian=not last)
                if cost2 < cost:
                    u, r, cost = u + alpha * step, r2, cost2
                    J = J if last else J2
                    break
            else:
                break  # no decrease along the step: at the optimum to round-off
            if last:
                break
    except RuntimeError as e:  # CVODES failed on a shot
        raise FitError(" ".join(str(e).split())[:300]) from None
    Jt = J / typ[None, :]
    return u * typ, Jt.T @ Jt


def _chol(P: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(0.5 * (P + P.T))
    return V * np.sqrt(np.maximum(w, 0.0))[None, :]


def _update(terms, unknowns, mean, cov, start):
    """One Laplace update: the MAP of the terms under N(mean, cov), the noise weights
    estimated again there (and the MAP again when they moved); (theta, covariance).
    The matrices are inverted in the typical sizes' units (the values span 1 to 1e9)."""
    D = unknowns.typical
    P = _scaled_inverse(cov, D)
    theta, H = _map(terms, unknowns, mean, P, start)
    if terms and any([t.reweigh(theta) for t in terms]):
        theta, H = _map(terms, unknowns, mean, P, theta)
    Hinv = _scaled_inverse(H, 1.0 / D)
    meat = P + sum((t.meat(theta) for t in terms), np.zeros_like(P))
    c = Hinv @ meat @ Hinv
    return theta, 0.5 * (c + c.T)


def _scaled_inverse(A: np.ndarray, D: np.ndarray) -> np.ndarray:
    """A^-1 computed as D (D A D)^-1 D... in the units D: inv(A) = D inv(D A D) D."""
    As = A / np.outer(D, D)
    return np.linalg.pinv(0.5 * (As + As.T)) / np.outer(D, D)


def learn(c: Campaign, cached: bool = True) -> Learned:
    """The machine from the campaign's shots (see the module docstring).  With
    ``cached``, each update is kept on disk (:mod:`shockopt.jobs.campaign_cache`) under
    the hash of everything it rests on (the problem's and part's files, the fit, the
    shots up to it and their records, shockopt's source), so that a campaign run after
    every shot learns only from the new one."""
    from shockopt.jobs import campaign_cache

    t0 = time.perf_counter()
    u = unknowns_of(c)
    prior = Estimate(0, u.mean.copy(), np.diag(u.std**2))
    history, est, fitted, noise, evaluations, reused = [prior], prior, [], [], 0, 0
    key = campaign_cache.base_key(c) if cached else None
    for i in range(len(c.shots)):
        seen = _seen(c, u, i + 1)
        if key is not None:
            key = campaign_cache.shot_key(key, c, i)
            hit = campaign_cache.load(key, [u.names[j] for j in seen])
            if hit is not None:
                est = _embedded(u, prior, seen, i + 1, hit["mean"], hit["cov"])
                history.append(est)
                fitted.append(
                    {"t": c.shots[i].t, "muzzle_force_N": hit["fitted"], "misfit": hit["misfit"]}
                )
                noise += hit["noise"]
                reused += 1
                continue
        progress.say(f"campaign: learning from shot {i + 1}/{len(c.shots)} ({c.shots[i].label})")
        term = _ShotTerm(c, u, i)
        theta, cov = _update([term], u, est.mean, est.cov, est.mean)
        est = Estimate(i + 1, theta, cov)
        history.append(est)
        fitted.append(_fitted(term, theta))
        fitted[-1]["misfit"] = term.misfit(theta)
        lam = [
            {"shot": term.label, "channel": n, "noise_weight": float(v)}
            for n, v in term.lam.items()
        ]
        noise += lam
        evaluations += term.evaluations
        if key is not None:
            names = [u.names[j] for j in seen]
            F, misfit = fitted[-1]["muzzle_force_N"], fitted[-1]["misfit"]
            cov_seen = cov[np.ix_(seen, seen)]
            campaign_cache.store(key, names, theta[seen], cov_seen, F, lam, misfit)
    out = Learned(u, history, est, noise=noise, fitted=fitted, evaluations=evaluations)
    out.reused = reused
    out.elapsed_s = time.perf_counter() - t0
    return out


def _seen(c: Campaign, u: Unknowns, k: int) -> list[int]:
    """The unknowns the first k shots can have moved: the shared ones and their batches'."""
    batches = {c.spec.batch_of(i) for i in range(k)}
    return [j for j, b in enumerate(u.batches) if b is None or b in batches]


def _embedded(u: Unknowns, prior: Estimate, seen, shots, mean, cov) -> Estimate:
    """A cached estimate over the seen unknowns, the others at their prior (independent
    of the seen ones until a shot on their batch)."""
    m, C = prior.mean.copy(), prior.cov.copy()
    m[seen] = mean
    C[np.ix_(seen, seen)] = cov
    return Estimate(shots, m, C)


def _fitted(term: _ShotTerm, theta) -> dict:
    """The shot's muzzle force at theta (filtered as its record), without sensitivities."""
    term.jacobian = False
    try:
        Y, _, _ = term.model.evaluate(term.S @ theta, term.shot.spec.t_offset)
    finally:
        term.jacobian = True
    c = term.model.channels.index("muzzle_force_N")
    return {"t": term.shot.t, "muzzle_force_N": Y[:, c]}


def machine_values(c: Campaign, est: Estimate, batch: str) -> dict:
    """The model values (SI) of the estimate for a shot on ``batch``: the shared fitted
    values and that batch's spring rate."""
    u = unknowns_of(c)
    out = {}
    for j, (key, b) in enumerate(zip(u.keys, u.batches, strict=True)):
        if b is None or b == batch:
            out[key] = float(est.mean[j])
    return out
