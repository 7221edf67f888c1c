"""The acceptance criteria (shockopt.criteria): one registry row each, one verdict.

The rule is checked against its definition over generated metrics and bounds; the
grammar of ``tolerances.acceptance`` is derived from the rows; the verdict of a design
drives its exit code, summary.json's ``verdict`` block and its report."""

from __future__ import annotations

import html
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.tolerances import Acceptance
from shockopt.criteria import BY_KEY, CRITERIA, Verdict, judge, met, rules, verdict_of

finite = st.floats(-1.0, 1.0, allow_nan=False)
bound = st.floats(1e-4, 0.5, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(
    values=st.fixed_dictionaries({c.metric: finite for c in CRITERIA}),
    bounds=st.fixed_dictionaries({}, optional={c.key: bound for c in CRITERIA}),
    excursion=st.one_of(st.none(), st.floats(-0.0, 0.3)),
)
def test_a_criterion_holds_when_its_metric_is_within_its_bound(values, bounds, excursion):
    """Each judged row: ok exactly when |metric| <= bound (the nrmse: metric <= bound),
    its margin the bound minus that, of the sign of ok; the criteria with no default
    are judged only where given; the corridor whenever the run has its excursion."""
    metrics = {**values, "corridor_excursion": excursion}
    rows = {j.key: j for j in judge(bounds, metrics)}
    for c in CRITERIA:
        b = bounds.get(c.key, c.default)
        if b is None:
            assert c.key not in rows
            continue
        v = values[c.metric]
        measured = abs(v) if c.two_sided else v
        assert rows[c.key].ok is (measured <= b)
        assert rows[c.key].margin == pytest.approx(b - measured, abs=1e-15)
        assert (rows[c.key].margin >= 0) is rows[c.key].ok
    assert ("corridor" in rows) is (excursion is not None)
    if excursion is not None:
        assert rows["corridor"].ok is (excursion <= 0)
    assert met(bounds, metrics) is all(j.ok for j in rows.values())


def test_the_acceptance_grammar_is_the_registry():
    """tolerances.acceptance has one key per row, with its default, in its unit (and
    the SRS band, a criterion of its own kind)."""
    assert set(Acceptance.model_fields) == set(BY_KEY) | {"srs"}
    a = Acceptance()
    for c in CRITERIA:
        assert getattr(a, c.key) == c.default
    given = Acceptance(time_to_peak_error="0.2 ms", impulse_error="5 %", nrmse=0.06)
    assert given.time_to_peak_error == pytest.approx(2e-4)
    assert given.impulse_error == pytest.approx(0.05) and given.nrmse == 0.06
    assert rules(given.model_dump()) == [
        "nrmse <= 6 %",
        "|peak error| <= 10 %",
        "|time-to-peak error| <= 0.2 ms",
        "|impulse error| <= 5 %",
    ]


def test_a_verdict_is_met_only_with_every_criterion_limit_and_scenario():
    ok_metrics = {"nrmse": 0.05, "peak_error": 0.02}
    bad_metrics = {"nrmse": 0.05, "peak_error": -0.12}
    limits = {"stroke": {"ok": True}, "chamber_pressure": {"ok": True}}
    broken = {**limits, "stroke": {"ok": False}}
    a = {"nrmse": 0.08, "peak_error": 0.1}
    assert verdict_of(a, ok_metrics, limits).met
    assert not verdict_of(a, bad_metrics, limits).met
    v = verdict_of(a, ok_metrics, broken)
    assert not v.met and v.criteria_met and v.broken_limits == ["stroke"]
    scen = [("soft pad", bad_metrics, []), ("hard pad", ok_metrics, [])]
    v = verdict_of(a, ok_metrics, limits, scen)
    assert not v.met and v.missed == ["scenario soft pad: peak error -12.00 %"]
    assert verdict_of(a, ok_metrics, limits, [("x", ok_metrics, ["stroke"])]).missed == [
        "scenario x: limit stroke"
    ]
    assert not Verdict(reason="no verified part (failed)").met


def test_a_new_criterion_is_judged_from_the_problem_file_to_the_exit_code(tmp_path, run_cli):
    """impulse_error is one registry row.  Given in a problem file, the reference design
    (impulse +1.74 %) misses it at 1 %: its folder is written, summary.json's verdict says
    so, its report says DOES NOT MEET, exit 5; at 2 % the same run meets it."""
    path = tmp_path / "p.yaml"
    path.write_text("name: reference\ntolerances:\n  acceptance: {impulse_error: 1 %}\n")
    out = tmp_path / "design"
    code, _, err = run_cli("design", path, "--out", out, "--no-pdf", "--quiet")
    s = json.loads((out / "summary.json").read_text())
    assert code == 5 and s["status"] == "converged" and not s["verdict"]["met"]
    impulse = next(j for j in s["verdict"]["criteria"] if j["key"] == "impulse_error")
    assert not impulse["ok"] and impulse["value"] == s["verified"]["impulse_error"] > 0.01
    assert "impulse error" in err and "exit 5" in err
    assert "DOES NOT MEET" in (out / "report.html").read_text()
    again = verdict_of({**s["acceptance"], "impulse_error": 0.02}, s["verified"], s["limits"])
    assert again.met


def test_the_srs_criterion_reads_a_scaled_history_exactly():
    """The SRS is linear in the history: a run that is the target times a has the
    target's SRS times a, 20 log10(a) dB at every point.  x1.2 (+1.58 dB) is inside the
    inner band everywhere; x1.5 (+3.52 dB) is outside the inner band at every point
    (share 0) but inside the outer one; x2.5 (+7.96 dB) is outside both."""
    from shockopt.config.schema import Problem
    from shockopt.config.tolerances import SrsBand
    from shockopt.simulation.srs import criterion_metrics

    pr, band = Problem().to_domain(), SrsBand().model_dump()
    t = np.arange(0.0, pr.curve.duration, 1e-5)
    rule = {"nrmse": None, "peak_error": None, "srs": band}
    for a, share, outer in ((1.2, 1.0, 6 - 20 * np.log10(1.2)), (1.5, 0.0, 6 - 20 * np.log10(1.5))):
        m = criterion_metrics(pr, t, a * pr.curve.force(t), band)
        assert m["srs_inner_share"] == share
        assert m["srs_outer_margin_db"] == pytest.approx(outer, abs=1e-6)
        assert m["srs_worst_db"] == pytest.approx(20 * np.log10(a), abs=1e-6)
        (row,) = [j for j in judge(rule, m) if j.key == "srs"]
        assert row.ok is (share >= 0.9)
    m = criterion_metrics(pr, t, 2.5 * pr.curve.force(t), band)
    assert m["srs_outer_margin_db"] < 0 and not met(rule, m)


def test_an_srs_criterion_in_a_problem_file_is_judged_with_its_margin(tmp_path, run_cli):
    """tolerances.acceptance.srs: {} (MIL-STD-810H's kind of band) on the reference: the
    verdict has its row, with the margin in dB, in summary.json and on page one."""
    path = tmp_path / "p.yaml"
    path.write_text("name: reference\ntolerances:\n  acceptance: {srs: {}}\n")
    out = tmp_path / "design"
    code, _, _ = run_cli("design", path, "--out", out, "--no-pdf", "--quiet")
    s = json.loads((out / "summary.json").read_text())
    (row,) = [j for j in s["verdict"]["criteria"] if j["key"] == "srs"]
    assert "dB to the outer band" in row["shown_margin"] and 0 <= row["value"] <= 1
    assert code == (0 if s["verdict"]["met"] else 5)
    assert row["required"].startswith("SRS (Q = 10, 1/12-octave points, 100 Hz to 10 kHz)")
    assert row["required"] in html.unescape((out / "report.html").read_text())


def test_temporal_moments_of_a_gaussian_and_of_a_shifted_target():
    """A Gaussian pulse exp(-(t - mu)^2 / (2 s^2)): F^2 is a Gaussian of variance s^2 / 2,
    so its central time is mu and its RMS duration s / sqrt(2).  The target delayed by
    0.1 ms: central time error +0.1 ms, RMS duration error 0; as criteria (each one
    registry row), a 0.05 ms bound on the central time fails, one on the RMS duration
    holds."""
    from shockopt.config.schema import Problem
    from shockopt.simulation.metrics import match_metrics, temporal_moments

    mu, s = 3e-3, 5e-4
    t = np.linspace(0.0, 8e-3, 20001)
    T, D = temporal_moments(t, np.exp(-((t - mu) ** 2) / (2 * s**2)))
    assert T == pytest.approx(mu, rel=1e-9) and D == pytest.approx(s / np.sqrt(2), rel=1e-6)
    curve, delay = Problem().to_domain().curve, 1e-4
    t = np.linspace(0.0, curve.duration, 20001)
    m = match_metrics(curve, t + delay, curve.force(t), 0.1, 0.0, 0.0)
    assert m["centroid_time_error_s"] == pytest.approx(delay, rel=1e-3)
    assert abs(m["rms_duration_error_s"]) < 1e-3 * delay
    rows = {j.key: j for j in judge({"centroid_time_error": 5e-5, "rms_duration_error": 5e-5}, m)}
    assert not rows["centroid_time_error"].ok and rows["rms_duration_error"].ok
