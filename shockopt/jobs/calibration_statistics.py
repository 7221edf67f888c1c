"""How well a calibration knows each value: intervals that hold on filtered, coloured
records, the combinations the shots determine, and a test of the fit against the noise.

**Intervals.**  The fit is ordinary (weighted) least squares, and its estimate is kept.
Its covariance is the sandwich (J'J)^-1 (sum_b J_b' S_b J_b) (J'J)^-1 over the blocks b
(one channel of one shot), with S_b the block's error covariance: the errors of one
channel of one shot are a stationary process of their own, independent of the other
blocks'.  Each block's raw residual (measured - model, unfiltered) gets an
autoregressive model AR(p) by Burg's method, its order p <= AR_MAX_ORDER chosen by
Akaike's criterion; the declared filter F (CFC, zero-phase) is linear, so the filtered
errors' covariance is F S_raw F' and J_b' F S_raw F' J_b = sigma^2 K'K with K the
columns F'J_b run backward through 1/A(z) (A^-T: S_raw = sigma^2 A^-1 A^-T).  F' is taken
as F (a zero-phase filter is symmetric away from the record's ends, where the
Jacobian vanishes: before the impact and after the event).  On white noise without a
filter, p = 0 and this is the Gauss-Newton covariance of each block's own variance.
This is the parametric (autoregressive) estimate of the long-run covariance, as in
den Haan & Levin (1997), "A practitioner's guide to robust covariance matrix
estimation", with the regressors known instead of estimated.

**Identifiability.**  The honest covariance, in relative changes of the values, is
decomposed into its principal directions: the combinations the shots determine (narrow)
and the directions they leave open (wide).  A value is *not identified* when its 95 %
interval is wider than PRIOR_SHARE of its prior's (the problem's ``tolerances.inputs``
spread, else PRIOR_HALF_WIDTH): the shots must at least halve what was known before
them, i.e. carry at least 4 times the prior's information, so that a combination of
prior and shots would rest for at least 80 % on the shots.

**Misfit.**  The residual in the channel's own band (where 99.9 % of the model channel's
energy lies) is compared with the noise there, as the record shows it apart from the
signal: an AR model (order <= WHITTLE_MAX_ORDER, by Akaike) fitted by Whittle's
likelihood to the raw residual's periodogram *above* the band, where the model has no
signal and a misfit no energy, and carried into the band.  Where the mean ratio of
the periodogram to that spectrum in the band passes its MISFIT_LEVEL point (the
periodogram's chi^2 and the carried level's own error), the
residual is more than the noise explains: the model or a value not fitted is off, and
the intervals hold only if the values held fixed are right.  This assumes that the
noise's spectrum inside the band continues its shape above it (an AR model of low
order: white, or a sensor's first-order colour), not a hum or drift confined to the
band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shockopt.physics.parameters import PARAMETERS

#: the largest autoregressive order of a block's noise model (Akaike chooses below it):
#: set on AR(1) sensor noise (Akaike picks 1-3) and white noise (0-2) at 100 kHz
AR_MAX_ORDER = 20
#: a value is identified when its 95 % interval is at most this share of its prior's
PRIOR_SHARE = 0.5
#: the 95 % half-width, relative, of what a test hall knows of each value before its
#: shots, where the problem declares no spread (tolerances.inputs; the parameter table's
#: ``prior``): an oil's data sheet
#: (consistency, flow index), the pad's hardness band (+-5 Shore A: -25 to +41 %), the
#: gap jet's loss (entrance ~0.5 + exit ~1.0), entrained air in the oil (bulk modulus),
#: the light gate (impact velocity)
PRIOR_HALF_WIDTH = {p.key: p.prior for p in PARAMETERS if p.prior is not None}
#: the misfit test's noise model: the largest AR order of its fit above the band (AR(1)
#: sensor noise at 100 kHz takes 1-3, white noise 0)
WHITTLE_MAX_ORDER = 4
#: a block's model channel holds this share of its energy in its band
BAND_ENERGY = 0.999
#: the misfit test's level (per block)
MISFIT_LEVEL = 0.999


@dataclass
class Block:
    """One channel of one shot: its rows of the residual vector and what the noise model
    and the misfit test read (SI times; residuals normalized as the fit weighs them)."""

    shot: str
    channel: str
    rows: slice
    t: np.ndarray
    raw_residual: np.ndarray  # w (model - measured), unfiltered
    raw_model: np.ndarray  # the model channel at the samples, unfiltered
    filt: str | None


def burg(x: np.ndarray, order: int) -> list[tuple[np.ndarray, float]]:
    """Burg's AR estimates of x for every order 0..order: (A's coefficients [1, a1..ap],
    the innovation variance), A(z) e = w."""
    f, b = x.astype(float).copy(), x.astype(float).copy()
    a, E = np.array([1.0]), float(x @ x) / len(x)
    out = [(a.copy(), E)]
    for m in range(min(order, len(x) - 2)):
        ff, bb = f[m + 1 :], b[m:-1]
        den = ff @ ff + bb @ bb
        k = -2.0 * (ff @ bb) / den if den > 0 else 0.0
        f[m + 1 :], b[m + 1 :] = ff + k * bb, bb + k * ff
        a = _lengthened(a, k)
        E *= 1.0 - k * k
        out.append((a.copy(), E))
    return out


def noise_model(u: np.ndarray, max_order: int = AR_MAX_ORDER) -> tuple[np.ndarray, float]:
    """(A's coefficients, innovation variance) of the AR model of u, its order by Akaike."""
    fits = burg(u, max_order)
    n = len(u)
    aic = [n * np.log(max(E, 1e-300)) + 2 * p for p, (_, E) in enumerate(fits)]
    return fits[int(np.argmin(aic))]


def block_meat(J: np.ndarray, block: Block) -> tuple[np.ndarray, dict]:
    """J_b' S_b J_b (see the module docstring) and the block's noise figures."""
    from scipy.signal import lfilter

    a, s2 = noise_model(block.raw_residual)
    G = J
    if block.filt is not None:
        from shockopt.physics.filters import cfc_filter

        G = np.column_stack([cfc_filter(block.t, J[:, j], block.filt) for j in range(J.shape[1])])
    K = lfilter([1.0], a, G[::-1], axis=0)[::-1]
    long_run = float(np.sum(a) ** -2)  # S(0) / sigma^2 of the AR model: its long-run gain
    info = {"ar_order": len(a) - 1, "innovation_var": float(s2), "long_run_gain": long_run}
    return s2 * (K.T @ K), info


def sandwich(J: np.ndarray, blocks: list[Block], typical: np.ndarray):
    """(covariance of the values, each block's noise figures): the sandwich over the
    blocks, in the scaled values (J's columns times ``typical``) for its conditioning."""
    Ju = J * typical[None, :]
    bread = np.linalg.pinv(Ju.T @ Ju)
    meat = np.zeros_like(bread)
    noise = []
    for b in blocks:
        m, info = block_meat(Ju[b.rows], b)
        meat += m
        noise.append({"shot": b.shot, "channel": b.channel, **info})
    cov = bread @ meat @ bread * np.outer(typical, typical)
    return 0.5 * (cov + cov.T), noise


def prior_half_widths(problem, names: list[str], values: np.ndarray) -> np.ndarray:
    """The relative 95 % half-width of each value's prior: the problem's
    tolerances.inputs spread (normal: 1.96 std, uniform: the half width), else
    PRIOR_HALF_WIDTH."""
    spreads = problem.tolerances.inputs if problem.tolerances is not None else {}
    out = []
    for key, value in zip(names, values, strict=True):
        s = spreads.get(key)
        if s is None:
            out.append(PRIOR_HALF_WIDTH[key])
            continue
        w = s.width * (1.96 if s.distribution == "normal" else 1.0)
        out.append(w if s.relative else w / max(abs(value), 1e-30))
    return np.array(out)


def directions(cov_rel: np.ndarray, names: list[str], prior: np.ndarray) -> list[dict]:
    """The principal directions of the relative covariance, narrowest first: each with
    its components (unit vector of relative changes), its 95 % half-width and the
    prior's along it, and whether the shots determine it (PRIOR_SHARE)."""
    lam, vec = np.linalg.eigh(cov_rel)
    out = []
    for i in np.argsort(lam):
        v = vec[:, i] * np.sign(vec[np.argmax(np.abs(vec[:, i])), i])
        half = 1.96 * np.sqrt(max(lam[i], 0.0))
        along = float(np.sqrt(np.sum((v * prior) ** 2)))
        out.append(
            {
                "components": {n: float(c) for n, c in zip(names, v, strict=True)},
                "rel_half_width": float(half),
                "prior_rel_half_width": along,
                "determined": bool(half <= PRIOR_SHARE * along),
            }
        )
    return out


def power_law_pair(cov_rel, names, values) -> dict | None:
    """The consistency and flow index as the shots see them (None unless both are
    fitted).  The power law's stress is K gamma^n: the shots pin it at the shear rates of
    their gaps, so the combination they determine best is K gamma*^n, the
    d ln(K gamma*^n) = dK/K + n ln(gamma*) dn/n of least variance (the others profiled
    out), at the shear rate gamma* that this gives; the open direction is the long axis
    of (dK/K, dn/n)'s ellipse.  Half-widths 95 %, relative."""
    if "consistency" not in names or "flow_index" not in names:
        return None
    i, j = names.index("consistency"), names.index("flow_index")
    n = float(values[j])
    C = cov_rel[np.ix_([i, j], [i, j])]
    beta = -C[0, 1] / C[1, 1] if C[1, 1] > 0 else 0.0  # = n ln(gamma*)
    var = C[0, 0] + 2 * beta * C[0, 1] + beta**2 * C[1, 1]
    lam, vec = np.linalg.eigh(C)
    wk, wn = vec[:, 1] * np.sign(vec[0, 1] or 1.0)
    return {
        "combination": "consistency * shear_rate^flow_index",
        "shear_rate_per_s": float(np.exp(beta / n)),
        "rel_half_width": float(1.96 * np.sqrt(max(var, 0.0))),
        # the open direction per 1 % of K: the relative change of n that goes with it
        "open_flow_index_per_consistency": float(wn / wk) if wk else float("inf"),
        "open_rel_half_width": float(1.96 * np.sqrt(max(lam[1], 0.0))),
    }


def band_edge(t: np.ndarray, y: np.ndarray) -> float:
    """The frequency below which BAND_ENERGY of y's energy lies [Hz]."""
    Y = np.abs(np.fft.rfft(y - np.mean(y))) ** 2
    f = np.fft.rfftfreq(len(y), float(np.median(np.diff(t))))
    c = np.cumsum(Y) / max(np.sum(Y), 1e-300)
    return float(f[min(np.searchsorted(c, BAND_ENERGY), len(f) - 1)])


def _ar_spectrum(a: np.ndarray, s2: float, w: np.ndarray) -> np.ndarray:
    """The AR model's spectrum at the angular frequencies w [rad/sample] (periodogram
    units: |FFT|^2 / n)."""
    z = np.exp(-1j * np.outer(w, np.arange(len(a))))
    # a root of A on the unit circle (a Whittle step's reflection coefficient at +-1): an
    # infinite spectrum there, not a division by zero
    return s2 / np.maximum(np.abs(z @ a) ** 2, 1e-300)


def _lengthened(a: np.ndarray, k: float) -> np.ndarray:
    """A's coefficients one order up with the reflection coefficient k (Levinson's step,
    Burg's and Whittle's fits alike)."""
    a = np.append(a, 0.0)
    return a + k * a[::-1]


def _from_reflections(k: np.ndarray) -> np.ndarray:
    a = np.array([1.0])
    for kk in k:
        a = _lengthened(a, kk)
    return a


def _theta_spectrum(theta, w) -> np.ndarray:
    """The spectrum at w of the AR model (log innovation variance, atanh of the
    reflection coefficients) theta."""
    return _ar_spectrum(_from_reflections(np.tanh(theta[1:])), np.exp(theta[0]), w)


def _whittle_nll(theta, P, w):
    """Whittle's negative log-likelihood of the periodogram P at w for the AR model
    theta (_theta_spectrum)."""
    S = _theta_spectrum(theta, w)
    return float(np.sum(np.log(S) + P / S))


def whittle_noise(P: np.ndarray, w: np.ndarray, max_order: int = WHITTLE_MAX_ORDER):
    """theta (see _whittle_nll) of the AR model fitted to the periodogram ordinates P at
    w alone, its order by Akaike."""
    from scipy.optimize import minimize

    best = None
    for p in range(max_order + 1):
        theta0 = np.concatenate([[np.log(np.mean(P))], np.zeros(p)])
        r = minimize(_whittle_nll, theta0, args=(P, w), method="BFGS")
        aic = 2 * r.fun + 2 * (p + 1)
        if best is None or aic < best[0]:
            best = (aic, r.x)
    return best[1]


def _hessian(f, x, h=1e-3):
    n = len(x)
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            e_i, e_j = np.eye(n)[i] * h, np.eye(n)[j] * h
            H[i, j] = H[j, i] = (
                f(x + e_i + e_j) - f(x + e_i - e_j) - f(x - e_i + e_j) + f(x - e_i - e_j)
            ) / (4 * h * h)
    return H


def misfit(block: Block) -> dict:
    """The block's residual in its band against the noise there (see the module
    docstring).  The raw residual's periodogram; the noise's AR model fitted by Whittle's
    likelihood to the ordinates above the band (up to 0.8 Nyquist) and carried into it.
    The statistic is the mean ratio of the two in the band, R^2; without a misfit,
    ln R^2 is the log of a chi^2_d / d (d = 2 x the band's ordinates) plus the error of
    the carried level (its variance from Whittle's information, by the delta method):
    normal with variance 2/d + var(level), flagged beyond its MISFIT_LEVEL point."""
    from scipy.stats import norm

    u = block.raw_residual - np.mean(block.raw_residual)
    fs = 1.0 / float(np.median(np.diff(block.t)))
    edge = band_edge(block.t, block.raw_model)
    f = np.fft.rfftfreq(len(u), 1.0 / fs)
    P, w = np.abs(np.fft.rfft(u)) ** 2 / len(u), 2 * np.pi * f / fs
    band, above = (f > 0) & (f <= edge), (f > edge) & (f <= 0.4 * fs)
    out = {"shot": block.shot, "channel": block.channel, "band_hz": edge}
    if band.sum() < 2 or above.sum() < 16:
        return {**out, "ratio": None, "limit": None, "flagged": False}
    theta = whittle_noise(P[above], w[above])

    def level(th):  # ln of the model's mean spectrum in the band
        return float(np.log(np.mean(_theta_spectrum(th, w[band]))))

    S = _theta_spectrum(theta, w)
    H = _hessian(lambda th: _whittle_nll(th, P[above], w[above]), theta)
    grad = np.array(
        [(level(theta + e) - level(theta - e)) / 2e-4 for e in np.eye(len(theta)) * 1e-4]
    )
    var_level = float(max(grad @ np.linalg.pinv(H) @ grad, 0.0))
    d = 2 * int(band.sum())
    ratio = float(np.sqrt(np.mean(P[band] / S[band])))
    limit = float(np.exp(0.5 * norm.ppf(MISFIT_LEVEL) * np.sqrt(2 / d + var_level)))
    return {
        **out,
        "noise_ar_order": len(theta) - 1,
        "ratio": ratio,
        "limit": limit,
        # the whole record's residual over the noise's rms, the model's spectrum everywhere
        "rms_ratio": float(np.sqrt(np.sum(P[1:]) / np.sum(S[1:]))),
        "flagged": bool(ratio > limit),
    }


IDENTIFIED_RULE = (
    f"95 % interval at most {PRIOR_SHARE:g} of the prior's (tolerances.inputs, else the "
    "defaults of docs/calibrate.md)"
)
INTERVAL_METHOD = (
    "sandwich covariance of the least squares over each shot's channels, each with its "
    "own autoregressive noise model (Burg, order by Akaike) of its raw residual, "
    "through the declared filter; Student's t"
)


def _signed(components: dict, least: float = 0.1) -> str:
    big = sorted(components.items(), key=lambda kv: -abs(kv[1]))
    return " ".join(f"{c:+.2f} {k}" for k, c in big if abs(c) >= least)


def identifiability_lines(power_law, dirs) -> list[str]:
    """What the shots determine, in sentences: the power law's pair, then each
    principal direction (relative changes) with its 95 % half-width."""
    out = []
    pl = power_law
    if pl is not None:
        out.append(
            f"consistency * shear_rate^flow_index at {pl['shear_rate_per_s']:.3g} 1/s is known "
            f"to +-{pl['rel_half_width'] * 100:.2g} %; the open direction (consistency +1 % "
            f"with flow_index {pl['open_flow_index_per_consistency']:+.3g} %) only to "
            f"+-{pl['open_rel_half_width'] * 100:.2g} %"
        )
    for d in dirs:
        state = "determined" if d["determined"] else "OPEN"
        out.append(
            f"{_signed(d['components'])} (relative changes): +-{d['rel_half_width'] * 100:.2g} % "
            f"against the prior's +-{d['prior_rel_half_width'] * 100:.2g} %: {state}"
        )
    return out
