"""Measured target curves: the CFC filters of SAE J211 / ISO 6487, noise below zero
clipped after filtering (and said so), peak metrics on the filtered curve."""

from __future__ import annotations

import numpy as np
import pytest

import shockopt
from shockopt.physics.filters import CLASSES, cfc_filter, coefficients


def test_the_filter_is_phaseless_and_keeps_dc():
    """Forward and backward: a symmetric pulse stays where it was, a constant stays."""
    t = np.arange(0, 0.02, 1e-5)
    x = np.exp(-(((t - 0.01) / 1e-3) ** 2))
    y = cfc_filter(t, x, "CFC1000")
    assert t[np.argmax(y)] == pytest.approx(0.01, abs=1e-5)
    assert np.allclose(cfc_filter(t, np.full_like(t, 3.0), "CFC600"), 3.0)


@pytest.mark.parametrize("name", list(CLASSES))
def test_the_response_of_each_class(name):
    """The 2-pole pass is -3 dB at 2.0775 CFC (its design frequency, J211 Appendix C)
    once prewarped; forward and backward that is -6 dB.  The class's own frequency
    passes within 0.5 dB of 0 (J211's corridor at CFC: +0.5 / -1 dB), a tenth of it
    within 0.1 %, ten times it is down by more than 30 dB."""
    from scipy.signal import freqz

    cfc = CLASSES[name]
    dt = 1 / (100 * cfc)
    b, a = coefficients(cfc, dt)

    def gain(f):  # both passes
        return abs(freqz(b, a, worN=[2 * np.pi * f * dt])[1][0]) ** 2

    assert 20 * np.log10(gain(2.0775 * cfc)) == pytest.approx(-6.0, abs=0.4)
    assert -0.5 <= 20 * np.log10(gain(cfc)) <= 0.5
    assert gain(0.1 * cfc) == pytest.approx(1.0, abs=1e-3)
    assert 20 * np.log10(gain(10 * cfc)) < -30


def _measured(tmp_path, seed=1, filt="CFC1000", load=True, noise=0.01):
    """The reference target sampled at 100 kHz with white noise (a fraction of the
    peak), and 4 ms of the zero line after it."""
    ref = shockopt.reference_problem().to_domain().curve
    t = np.arange(0, ref.duration + 4e-3, 1e-5)
    rng = np.random.default_rng(seed)
    f = np.where(t <= ref.duration, ref.force(t), 0.0)
    f = f + noise * ref.peak * rng.standard_normal(t.size)
    rows = "\n".join(f"{a:.8g},{b:.8g}" for a, b in zip(t, f, strict=True))
    (tmp_path / "shot.csv").write_text("time_s,force_N\n" + rows)
    y = tmp_path / "p.yaml"
    extra = f"  filter: {filt}\n" if filt else ""
    y.write_text("target:\n  kind: csv\n  file: shot.csv\n" + extra)
    return ref, (shockopt.load_problem(y).to_domain() if load else y), f


def test_noise_below_zero_is_clipped_after_filtering_and_said_so(tmp_path):
    ref, p, raw = _measured(tmp_path, filt=None)
    assert (raw < 0).sum() > 10  # the noisy tail dips below zero
    assert p.curve.samples[1].min() >= 0
    assert "clipped to 0" in p.target["treatment"] and "filtered" not in p.target["treatment"]


def test_peak_metrics_come_from_the_filtered_curve(tmp_path):
    """Unfiltered, the peak is the noise's maximum about the crest.  Filtered, it is the
    clean curve's filtered peak to 0.2 % whatever the noise draw (CFC1000 rounds the
    breech pulse's crest, a corner, by about 1 %: that is the filter, not the noise)."""
    (tmp_path / "clean").mkdir()
    _, clean, _ = _measured(tmp_path / "clean", noise=0.0)
    for seed in (1, 2, 3):
        d = tmp_path / f"s{seed}"
        d.mkdir()
        ref, filtered, _ = _measured(d, seed=seed)
        _, unfiltered, _ = _measured(d, seed=seed, filt=None)
        assert filtered.curve.peak == pytest.approx(clean.curve.peak, rel=2e-3)
        noisy = abs(unfiltered.curve.peak - ref.peak)
        assert noisy > 2 * abs(filtered.curve.peak - clean.curve.peak)
        assert filtered.curve.time_to_peak == pytest.approx(clean.curve.time_to_peak, abs=5e-5)
        assert "filtered CFC1000" in filtered.target["treatment"]


def test_a_bad_filter_or_an_uneven_record_is_one_message(tmp_path):
    import contextlib
    import io

    from shockopt.cli import main

    _measured(tmp_path, filt="CFC9", load=False)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["check", str(tmp_path / "p.yaml")])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and "target.filter" in lines[0] and "CFC1000" in lines[0]
    t = np.r_[0, np.cumsum(np.full(99, 1e-5)), 2e-3]
    (tmp_path / "odd.csv").write_text("time_s,force_N\n" + "\n".join(f"{a},{1e6}" for a in t))
    (tmp_path / "q.yaml").write_text("target: {kind: csv, file: odd.csv, filter: CFC60}\n")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["check", str(tmp_path / "q.yaml")])
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and "evenly spaced" in lines[0] and "odd.csv" in lines[0]
