"""The calibration's statistics against closed forms: Burg's estimate of a known AR
process, the sandwich's meat against the explicit covariance of AR(1) errors (filtered
or not), the intervals' coverage on a linear model with coloured, filtered errors, the
misfit test's false alarms on coloured noise and its alarm on a structured residual,
and the power law's determined combination."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import toeplitz

from shockopt.jobs import calibration_statistics as stats
from shockopt.jobs.synthetic import ar1_noise
from shockopt.physics.filters import cfc_filter

DT = 1e-5
T = np.arange(1000) * DT


def pulse_columns() -> np.ndarray:
    """Smooth regressors like a force pulse's derivatives, zero at the record's ends."""
    g = np.exp(-(((T - 3e-3) / 1e-3) ** 2))
    s = np.exp(-(((T - 4e-3) / 1.5e-3) ** 2)) * np.sin(2 * np.pi * 250 * (T - 4e-3))
    return np.column_stack([g, s, g * (T - 3e-3) / 1e-3])


def block(residual, model=None, filt=None):
    model = pulse_columns()[:, 0] if model is None else model
    return stats.Block("shot", "muzzle_force_N", slice(0, len(T)), T, residual, model, filt)


def test_burg_recovers_an_ar1_process():
    rng = np.random.default_rng(0)
    x = ar1_noise(rng, 20000, 0.9, 1.0)
    a, s2 = stats.noise_model(x)
    assert -a[1] == pytest.approx(0.9, abs=0.01) and np.all(np.abs(a[2:]) < 0.05)
    assert s2 == pytest.approx(1 - 0.81, rel=0.03)  # innovation variance of rms 1
    # its long-run variance (the spectrum at 0), sigma^2 / (1 - phi)^2 = 19, to its 6 %
    assert s2 / np.sum(a) ** 2 == pytest.approx(19.0, rel=0.2)


@pytest.mark.parametrize("filt", [None, "CFC1000"])
def test_the_meat_is_the_explicit_covariance_of_ar1_errors(filt, monkeypatch):
    """J' F S F' J with S = sigma^2 phi^|i-j| / (1 - phi^2) and F the filter as a matrix
    (each unit vector filtered), against block_meat with the true AR(1)."""
    J, phi = pulse_columns(), 0.9
    n = len(T)
    S = toeplitz(phi ** np.arange(n)) / (1 - phi**2)
    if filt is None:
        F = np.eye(n)
    else:
        F = np.column_stack([cfc_filter(T, e, filt) for e in np.eye(n)])
    Jf = F @ J  # the filtered model's Jacobian, as the fit sees it
    explicit = Jf.T @ F @ S @ F.T @ Jf

    # the block's noise model fixed at the truth
    monkeypatch.setattr(stats, "noise_model", lambda u, max_order=0: (np.array([1.0, -phi]), 1.0))
    meat, info = stats.block_meat(Jf, block(np.zeros(n), filt=filt))
    assert info["ar_order"] == 1
    assert np.allclose(meat, explicit, rtol=2e-3, atol=1e-6 * np.abs(explicit).max())


def test_intervals_hold_on_a_linear_model_with_coloured_filtered_errors():
    """y = J beta + F e, e AR(1) 0.9: least squares of the filtered record; the sandwich's
    95 % intervals cover beta in 90-99 % of 400 draws, and the standard errors are the
    estimates' spread within 15 %, where independent errors' are several times too small."""
    rng = np.random.default_rng(1)
    J = np.column_stack([cfc_filter(T, c, "CFC1000") for c in pulse_columns().T])
    beta = np.array([1.0, -0.5, 0.3])
    pinv = np.linalg.pinv(J)
    est, se, se_white, inside = [], [], [], 0
    for _ in range(400):
        e = ar1_noise(rng, len(T), 0.9, 0.05)
        y = J @ beta + cfc_filter(T, e, "CFC1000")
        b = pinv @ y
        r = y - J @ b
        cov, _ = stats.sandwich(J, [block(J @ b - (J @ beta + e), filt="CFC1000")], np.ones(3))
        s = np.sqrt(np.diag(cov))
        est.append(b)
        se.append(s)
        se_white.append(np.sqrt(r @ r / (len(T) - 3) * np.diag(np.linalg.inv(J.T @ J))))
        inside += np.sum(np.abs(b - beta) <= 1.96 * s)
    spread = np.std(est, axis=0)
    assert 0.90 <= inside / (400 * 3) <= 0.99
    assert np.all(np.abs(np.mean(se, axis=0) / spread - 1) < 0.15), np.mean(se, axis=0) / spread
    assert np.all(spread / np.mean(se_white, axis=0) > 3)


def test_white_errors_give_the_gauss_newton_covariance():
    """No colour, no filter: the sandwich is s^2 (J'J)^-1 of the block's own variance."""
    rng = np.random.default_rng(2)
    J = pulse_columns()
    r = rng.normal(0, 0.01, len(T))
    cov, noise = stats.sandwich(J, [block(r)], np.ones(3))
    classic = (r @ r / len(T)) * np.linalg.inv(J.T @ J)
    assert noise[0]["ar_order"] <= 2
    assert np.allclose(np.sqrt(np.diag(cov)), np.sqrt(np.diag(classic)), rtol=0.1)


def test_the_misfit_test_passes_coloured_noise_and_flags_a_structured_residual():
    """AR(1) noise of any colour 0-0.95 alone: no alarm in 30 records (the test's level
    is 0.1 %); the same noise plus a residual shaped like the pulse, 4 times the noise in
    the band (its periodogram there 15 times the noise's spectrum): flagged every time
    while the noise's corner frequency, (1 - phi) / (2 pi dt), is at least 4 times the
    band's edge (phi <= 0.76 here, 500 Hz); nearer, the level carried into the band is too
    uncertain for the test to tell (phi = 0.95: a corner at 800 Hz)."""
    rng = np.random.default_rng(3)
    model = pulse_columns()[:, 0]
    f = np.fft.rfftfreq(len(T), DT)
    band = (f > 0) & (f <= stats.band_edge(T, model))
    shape = pulse_columns()[:, 1]
    shape_level = np.mean(np.abs(np.fft.rfft(shape))[band] ** 2 / len(T))
    alarms, caught = 0, 0
    for i in range(30):
        phi = 0.95 * (i % 6) / 5
        e = ar1_noise(rng, len(T), phi, 0.01)
        alarms += stats.misfit(block(e, model))["flagged"]
        noise_level = 0.01**2 * (1 + phi) / (1 - phi)  # the AR(1)'s spectrum near 0
        structured = e + np.sqrt(15 * noise_level / shape_level) * shape
        if phi <= 0.76:
            caught += stats.misfit(block(structured, model))["flagged"]
    assert alarms == 0 and caught == 25


def test_the_power_law_pair_is_one_combination_and_one_open_direction():
    """A covariance built from a known valley: dK/K = -beta dn/n leaves the force alone;
    the determined combination is K gamma^n at n ln gamma = beta (across the valley, its
    width the narrow one), no other beta is narrower, and the open direction is the
    valley's, its width the wide one."""
    n, beta = 0.9, 12.0
    along = np.array([1.0, -1.0 / beta])  # (dK/K, dn/n) along the valley
    across = np.array([1.0, beta])  # d ln(K gamma^n) = dK/K + beta dn/n is 0 along it
    along, across = along / np.linalg.norm(along), across / np.linalg.norm(across)
    cov = 0.04**2 * np.outer(along, along) + 1e-6**2 * np.outer(across, across)
    pl = stats.power_law_pair(cov, ["consistency", "flow_index"], np.array([0.6, n]))
    b = n * np.log(pl["shear_rate_per_s"])
    assert b == pytest.approx(beta, rel=1e-3)

    def width(bb):
        g = np.array([1.0, bb])
        return 1.96 * np.sqrt(g @ cov @ g)

    assert pl["rel_half_width"] == pytest.approx(width(b), rel=1e-9)
    assert width(b) < min(width(b - 0.1), width(b + 0.1))
    assert pl["open_rel_half_width"] == pytest.approx(1.96 * 0.04, rel=1e-3)
    assert pl["open_flow_index_per_consistency"] == pytest.approx(-1 / beta, rel=1e-3)
