"""Monte Carlo tolerance analysis (issue 11) on a real local Dask cluster."""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from shockopt.config.schema import Problem
from shockopt.criteria import judge
from shockopt.jobs.tolerance import ENDED_OK, METRICS, draw_samples, run_tolerance
from shockopt.physics.shaft import Profile

ROOT = Path(__file__).resolve().parent.parent
PART_CSV = ROOT / "results" / "reference" / "design" / "profile.csv"


@pytest.fixture(scope="module")
def part():
    rows = list(csv.DictReader(PART_CSV.read_text().splitlines()))
    s = np.array([float(r["stroke_m"]) for r in rows])
    return Profile(s, np.array([float(r["gap_m"]) for r in rows]), reached_m=float(s[-1]))


def problem(samples, inputs, seed=3, **acceptance):
    return Problem(tolerances={"samples": samples, "seed": seed, "inputs": inputs,
                               "acceptance": acceptance or {}})  # fmt: skip


EVERY_KIND = {
    "consistency": {"rel_std": "5 %"},
    "pad_stiffness": {"distribution": "uniform", "rel_half_width": "10 %"},
    "impact_velocity": {"std": "0.1 m/s"},
    "gap_offset": {"std": "5 um"},
    "gap_waviness": {"std": "2 um", "wavelength": "20 mm"},
}


def test_samples_follow_their_distributions():
    """2000 draws: the normal's standard deviation and the uniform's bounds as declared
    (absolute in SI, relative to the nominal value), the phase uniform on [0, 2 pi)."""
    pr = problem(2000, EVERY_KIND)
    v = draw_samples(pr, pr.tolerances)
    m = pr.model
    assert np.std(v["consistency"]) / m.consistency == pytest.approx(0.05, rel=0.08)
    assert np.mean(v["consistency"]) / m.consistency == pytest.approx(1.0, abs=0.005)
    k = v["pad_stiffness"] / m.pad_stiffness
    assert 0.9 <= k.min() < 0.905 and 1.095 < k.max() <= 1.1
    assert np.std(v["impact_velocity"]) == pytest.approx(0.1, rel=0.08)
    assert np.std(v["gap_offset"]) == pytest.approx(5e-6, rel=0.08)
    phase = v["gap_waviness_phase"]
    assert phase.min() >= 0 and phase.max() < 2 * np.pi


def test_zero_spreads_give_the_nominal_metrics_exactly(part):
    """Every input with a zero width: every sample is the nominal run, to the last bit."""
    zero = {k: {**s, **{w: 0 for w in s if w in ("std", "rel_std", "rel_half_width")}}
            for k, s in EVERY_KIND.items()}  # fmt: skip
    r = run_tolerance(problem(6, zero), part, workers=1)
    for row in r.rows:
        assert row["error"] == ""
        assert {k: row[k] for k in METRICS} == {k: r.nominal[k] for k in METRICS}


def _children():
    """This process's children but multiprocessing's resource tracker, which the first
    spawned worker starts and which lives until this process ends (not a worker: the
    test's verdict hung on whether an earlier test had started it)."""
    out = []
    for c in psutil.Process().children(recursive=True):
        try:
            if c.is_running() and "resource_tracker" not in " ".join(c.cmdline()):
                out.append(c)
        except psutil.NoSuchProcess:
            continue
    return out


def test_same_seed_same_samples_on_one_and_two_workers_and_no_process_left(part):
    """The samples are drawn before they are sent out: 1 and 2 workers give the same rows.
    The local cluster is started and stopped by the run: no worker process is left."""
    before = {c.pid for c in _children()}
    pr = problem(120, EVERY_KIND)
    one = run_tolerance(pr, part, workers=1)
    two = run_tolerance(pr, part, workers=2)
    assert one.rows == two.rows
    assert len({row["nrmse"] for row in one.rows}) > 100  # the samples differ
    # the summary's misses per criterion, counted again here from the rows; a sample that
    # ends is accepted exactly when it misses no criterion
    failed = one.summary()["failed_by"]
    ended = [row for row in one.rows if not row["error"] and row["ended_by"] in ENDED_OK]
    bounds = pr.tolerances.acceptance
    for key, metric in (("nrmse", "nrmse"), ("peak_error", "peak_error")):
        v = np.array([row[metric] for row in one.rows if not row["error"]])
        assert failed[key] == int((np.abs(v) > getattr(bounds, key)).sum())
    missed_none = [all(j.ok for j in judge(bounds.model_dump(), r)) for r in ended]
    assert [one.accepted(r) for r in ended] == missed_none
    deadline = time.monotonic() + 10
    while {c.pid for c in _children()} - before and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not {c.pid for c in _children()} - before


def test_a_sample_that_cannot_run_is_recorded_and_counted(part):
    """A machining error that could close the gap, and a negative pad stiffness: recorded
    with the reason, counted as not simulated and not accepted; the others run."""
    pr = problem(40, {"gap_offset": {"std": "0.4 mm"}, "pad_stiffness": {"rel_std": "60 %"}})
    r = run_tolerance(pr, part, workers=1)
    bad = [row for row in r.rows if row["error"]]
    assert bad and len(bad) < len(r.rows)
    assert any("close the gap" in row["error"] for row in bad)
    assert any("pad_stiffness" in row["error"] for row in bad)
    assert r.summary()["not_simulated"] == len(bad)
    assert not any(r.accepted(row) for row in bad)


def test_the_command_writes_samples_summary_and_plots(tmp_path, run_cli):
    """samples.csv holds every sample with its inputs and metrics; the yield in
    summary.json is the share of rows meeting every criterion, recomputed here."""
    f = tmp_path / "p.yaml"
    f.write_text(
        "name: tol\ntolerances:\n  samples: 30\n  seed: 2\n  inputs:\n"
        "    consistency: {rel_std: 8 %}\n    impact_velocity: {std: 0.2 m/s}\n"
        "  acceptance: {nrmse: 5 %, peak_error: 9 %}\n"
    )
    code, out, err = run_cli("tolerance", f, "--profile", PART_CSV, "--out", tmp_path / "o",
                             "--workers", 1)  # fmt: skip
    assert code == 0, err
    assert "yield" in out
    rows = list(csv.DictReader((tmp_path / "o" / "samples.csv").read_text().splitlines()))
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert len(rows) == summary["samples"] == 30
    assert "impact_velocity_m_per_s" in rows[0] and "consistency_Pa_s^n" in rows[0]
    ok = [float(r["nrmse"]) <= 0.05 and abs(float(r["peak_error"])) <= 0.09 for r in rows]
    assert summary["yield"] == pytest.approx(np.mean(ok))
    assert [r["accepted"] == "True" for r in rows] == ok
    for png in ("histograms.png", "inputs.png"):
        assert (tmp_path / "o" / png).stat().st_size > 10_000


@pytest.mark.parametrize(
    "block, why",
    [
        ("inputs: {viscosity: {std: 1}}", "viscosity: not an input"),
        ("inputs: {consistency: {std: 0.1}}", "give rel_std"),
        ("inputs: {gap_offset: {rel_std: 1 %}}", "absolute"),
        ("inputs: {gap_waviness: {std: 2 um}}", "wavelength"),
        ("inputs: {pad_stiffness: {distribution: uniform, std: 1 %}}", "half_width"),
        ("inputs: {impact_velocity: {std: 0.1 kg}}", "m/s"),
    ],
)
def test_a_bad_tolerances_block_is_named(tmp_path, run_cli, block, why):
    f = tmp_path / "p.yaml"
    f.write_text(f"tolerances:\n  {block}\n")
    code, _, err = run_cli("check", f)
    assert code == 2 and "tolerances" in err and why in err, err


def test_an_existing_cluster_is_used_and_left_running(part):
    """--scheduler ADDRESS: the job runs on that cluster, which it does not stop."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=":0") as cluster:
        r = run_tolerance(problem(20, EVERY_KIND), part, scheduler=cluster.scheduler_address)
        local = run_tolerance(problem(20, EVERY_KIND), part, workers=1)
        assert r.rows == local.rows
        with Client(cluster.scheduler_address) as c:
            assert len(c.scheduler_info()["workers"]) == 1


def test_a_target_corridor_is_an_acceptance_criterion(part):
    """With a corridor (10 %, 0.2 ms) and loose nrmse and peak criteria, a sample is
    accepted exactly when it stays inside the corridor; some do, some do not; a rejected
    sample's excursion is that of its own independent simulation."""
    from shockopt.simulation.part import simulate_part

    corridor = {"band": "10 %", "time_tolerance": "0.2 ms"}
    inputs = {"impact_velocity": {"std": "0.5 m/s"}}
    pr = Problem(target={"kind": "breech", "corridor": corridor},
                 tolerances={"samples": 24, "seed": 3, "inputs": inputs,
                             "acceptance": {"nrmse": 0.5, "peak_error": 0.5}})  # fmt: skip
    r = run_tolerance(pr, part, workers=1)
    assert "corridor_excursion" in r.metrics
    assert all(r.accepted(row) == (row["corridor_excursion"] == 0.0) for row in r.rows)
    assert 0 < r.yield_fraction < 1
    assert any("corridor" in c for c in r.criteria())
    out = max(r.rows, key=lambda row: row["corridor_excursion"])
    rerun = r.problem.with_model(impact_velocity=out["impact_velocity"])  # its tolerances
    sim = simulate_part(rerun, part, balance=False)
    assert sim.metrics["corridor_excursion"] == out["corridor_excursion"] > 0


def test_the_machining_tolerance_is_the_last_accepted_offset_each_way(part):
    """offset_limits: the nominal run with the gap offset at each limit is accepted, one
    resolution step beyond it is not (independent simulations); the diameter's band is
    the offsets' (gap = bore radius - shaft radius: a gap +x is a diameter -2x)."""
    from shockopt.jobs.tolerance import OFFSET_RESOLUTION, acceptable, offset_limits
    from shockopt.simulation.part import simulate_part

    pr = problem(1, {}, nrmse=0.06, peak_error=0.10)
    spec, pr = pr.tolerances, pr.to_domain()
    lim = offset_limits(pr, part, spec)
    low, high = lim["gap_offset_m"]
    assert -100e-6 < low < 0 < high < 100e-6
    assert lim["diameter_m"] == [-2 * high, -2 * low]

    def ok(x):
        m = simulate_part(pr, part, (x, 0.0, 0.0, 0.0), balance=False).metrics
        return acceptable(spec, {**m, "error": ""})

    assert ok(low) and ok(high)
    assert not ok(low - 2 * OFFSET_RESOLUTION) and not ok(high + 2 * OFFSET_RESOLUTION)


def test_an_srs_criterion_is_judged_on_every_sample(part):
    """tolerances.acceptance.srs: each sample's row holds its SRS metrics, computed from its
    own force history, and it is accepted exactly when every criterion, the SRS band's
    included, holds; pads 30 % softer or stiffer move the spectrum, so the share of
    points inside the band differs between samples."""
    from shockopt.criteria import SRS_METRICS, met

    pr = problem(8, {"pad_stiffness": {"distribution": "uniform", "rel_half_width": "30 %"}},
                 srs={})  # fmt: skip
    r = run_tolerance(pr, part, workers=1)
    acceptance = pr.tolerances.acceptance.model_dump()
    for row in r.rows:
        assert row["error"] == "" and all(k in row for k in SRS_METRICS)
        assert 0.0 <= row["srs_inner_share"] <= 1.0
        assert r.accepted(row) is met(acceptance, row)
    assert len({row["srs_worst_db"] for row in r.rows}) == len(r.rows)
    assert any("SRS" in rule for rule in r.criteria())


def _allocating(tmp_path, inputs, samples=200, **changes):
    import yaml

    raw = yaml.safe_load((ROOT / "problems" / "tolerance.yaml").read_text())
    raw["tolerances"].pop("operating_chart")
    raw["tolerances"].update(samples=samples, allocate={"yield": "95 %", "inputs": inputs})
    for key, value in changes.items():
        raw["tolerances"]["inputs"][key] = value
    path = tmp_path / "alloc.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_allocation_gives_the_band_of_the_yield_floor_on_common_samples(tmp_path, run_cli):
    """The pad band that keeps the robust part's lower 95 % yield bound at 95 %: at it the
    bound holds, one bisection step wider it does not (the same samples, only the pad's
    deviation scaled), and the terminal says it as a purchase specification."""
    from shockopt.jobs.allocation import RESOLUTION

    path = _allocating(tmp_path, ["pad_stiffness"])
    part = ROOT / "results" / "robust" / "design" / "profile.csv"
    code, out, err = run_cli("tolerance", path, "--profile", part, "--out", tmp_path / "t")
    assert code == 0, err
    s = json.loads((tmp_path / "t" / "summary.json").read_text())
    rec = s["allocation"]["pad_stiffness"]
    assert rec["met"] and rec["yield_lower95"] >= 0.95
    assert rec["rel_half_width"] == pytest.approx(rec["scale_of_declared"] * 0.10)
    line = next(ln for ln in out.splitlines() if "allocation:" in ln)
    assert f"pad spring rate within +-{rec['rel_half_width'] * 100:.3g} % of 500 MN/m" in line
    # one step wider: the analysis at that band, as a user would run it, misses the floor
    wider = (rec["scale_of_declared"] + RESOLUTION) * 0.10
    path2 = _allocating(
        tmp_path,
        ["pad_stiffness"],
        pad_stiffness={"distribution": "uniform", "rel_half_width": wider},
    )
    import yaml

    raw = yaml.safe_load(path2.read_text())
    raw["tolerances"].pop("allocate")
    path2.write_text(yaml.safe_dump(raw))
    code, _, err = run_cli("tolerance", path2, "--profile", part, "--out", tmp_path / "w")
    s2 = json.loads((tmp_path / "w" / "summary.json").read_text())
    from shockopt.jobs.allocation import lower_bound

    assert lower_bound(s2["accepted"], s2["samples"]) < 0.95


def test_allocating_an_undeclared_input_is_one_message(tmp_path, run_cli):
    path = _allocating(tmp_path, ["bulk_modulus"])
    code, _, err = run_cli("check", path)
    assert code == 2 and "tolerances.allocate.inputs: bulk_modulus" in err, err
    assert len(err.strip().splitlines()) == 1


def test_the_lower_bound_is_clopper_pearsons():
    """Against the exact binomial tail: P(X >= met | p = bound) = 5 %."""
    from scipy.stats import binom

    from shockopt.jobs.allocation import lower_bound

    for met, n in ((190, 200), (2000, 2000), (1, 50)):
        p = lower_bound(met, n)
        assert binom.sf(met - 1, n, p) == pytest.approx(0.05, rel=1e-6)


@pytest.mark.slow
def test_the_allocated_pad_band_holds_at_2000_samples_and_a_half_wider_one_does_not(
    tmp_path, run_cli
):
    """Issue 44's figures: the band for a 95 % yield under problems/tolerance.yaml on the
    robust part; shockopt tolerance with it (2000 samples, a new seed) gives at least 94 %,
    with a band 1.5 times as wide less than 95 %."""
    import yaml

    part = ROOT / "results" / "robust" / "design" / "profile.csv"
    path = _allocating(tmp_path, ["pad_stiffness"], samples=2000)
    code, _, err = run_cli("tolerance", path, "--profile", part, "--out", tmp_path / "a")
    band = json.loads((tmp_path / "a" / "summary.json").read_text())["allocation"]["pad_stiffness"]
    for factor, check in ((1.0, lambda y: y >= 0.94), (1.5, lambda y: y < 0.95)):
        spread = {"distribution": "uniform", "rel_half_width": factor * band["rel_half_width"]}
        p = _allocating(tmp_path, ["pad_stiffness"], samples=2000, pad_stiffness=spread)
        raw = yaml.safe_load(p.read_text())
        raw["tolerances"].pop("allocate")
        raw["tolerances"]["seed"] = 7
        p.write_text(yaml.safe_dump(raw))
        code, _, err = run_cli("tolerance", p, "--profile", part, "--out", tmp_path / f"x{factor}")
        y = json.loads((tmp_path / f"x{factor}" / "summary.json").read_text())["yield"]
        assert check(y), (factor, y, band)


@pytest.mark.slow
def test_the_machining_tolerance_is_allocated_by_the_same_mechanism(tmp_path, run_cli):
    """tolerances.allocate: [gap_offset] (the pads bought to +-5 %): the shaft diameter's
    band (twice the gap offset's) that keeps the lower 95 % yield bound at the floor,
    said as a diameter tolerance."""
    pads = {"distribution": "uniform", "rel_half_width": 0.05}
    path = _allocating(tmp_path, ["gap_offset"], pad_stiffness=pads)
    part = ROOT / "results" / "robust" / "design" / "profile.csv"
    code, out, err = run_cli("tolerance", path, "--profile", part, "--out", tmp_path / "t")
    assert code == 0, err
    rec = json.loads((tmp_path / "t" / "summary.json").read_text())["allocation"]["gap_offset"]
    assert rec["met"] and rec["yield_lower95"] >= 0.95, rec
    assert rec["half_width"] == pytest.approx(1.96 * rec["scale_of_declared"] * 5e-6)
    line = next(ln for ln in out.splitlines() if "allocation:" in ln)
    band = f"+-{2 * rec['half_width'] * 1e6:.3g} um"
    assert f"shaft diameter (the machining tolerance, a uniform gap error) within {band}" in line
