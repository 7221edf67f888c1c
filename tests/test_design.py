"""Optimal-control design: acceptance on the reference problem, constraints, failures."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import load_problem, validate
from shockopt.domain.problem import as_domain
from shockopt.jobs.design import verify
from shockopt.optimal.base import resample_guess
from shockopt.optimal.strategy import solve_optimal
from shockopt.optimal.transcriptions import transcribe
from shockopt.physics.model import closing_speed, state, stroke
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).parent.parent


def variant(problem, *, design=None, solver=None, model=None):
    """The design problem (of a problem file, or itself) with some settings replaced."""
    out = as_domain(problem)
    if design:
        out = out.with_design(**design)
    if solver:
        out = out.with_solver(**solver)
    return out.with_model(**(model or {}))


@pytest.fixture(scope="module")
def reference_design(tmp_path_factory):
    from shockopt.cli import main

    out = tmp_path_factory.mktemp("design") / "design"
    assert main(["design", "--out", str(out), "--quiet", "--no-pdf"]) == 0
    return out, json.loads((out / "summary.json").read_text())


def test_reference_design_meets_acceptance(reference_design):
    out, s = reference_design
    assert s["status"] == "converged" and s["damping_law"] == "paper"
    assert s["verified"]["nrmse"] <= 0.05
    assert s["verified"]["nrmse"] < s["reverse_method"]["verified"]["nrmse"]
    assert s["predicted_vs_verified_nrmse"] <= 0.01
    # the whole pulse was verified: it ran past the target's end until the muzzle unloaded
    assert s["verified"]["ended_by"] in ("muzzle_unloaded", "pad_separation")
    assert s["verified_event"]["end_time_s"] >= 10e-3
    assert s["verified_event"]["final_muzzle_force_N"] <= 0.01 * 9.5e6
    assert s["limit_violations"] == [] and all(r["ok"] for r in s["limits"].values())
    # its peak (-8.4 %) is inside the band less design.margin (+-9 %): no acceptance aim
    assert s["acceptance_aim"] is None and {st["phase"] for st in s["stages"]} <= {"coarse", "full"}
    for name in (
        "profile.csv",
        "schedule.csv",
        "trajectories.csv",
        "report.md",
        "force.png",
        "gap.png",
        "states.png",
    ):
        assert (out / name).stat().st_size > 0, name
    header = (out / "profile.csv").read_text().splitlines()[0]
    assert header == "stroke_m,gap_m,shaft_diameter_m"
    report = (out / "report.md").read_text()
    assert "machining table" in report and "diameter d [mm]" in report


def test_profile_is_machinable_and_inside_the_bounds(ref, reference_design):
    out, _ = reference_design
    data = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    s, h, dia = data.T
    # the whole usable stroke, from exactly 0 to the stroke limit, strictly increasing
    assert s[0] == 0.0 and s[-1] == ref.design.stroke_limit and np.all(np.diff(s) > 0)
    assert h.min() >= ref.design.gap_min * (1 - 1e-9) and h.max() <= ref.design.gap_max
    # the completion rule: beyond the reached stroke the gap is held
    reached = json.loads((out / "summary.json").read_text())["profile_reached_stroke_m"]
    assert 0 < reached < ref.design.stroke_limit
    assert s[-2] == pytest.approx(reached, abs=1e-9) and h[-1] == h[-2]
    np.testing.assert_allclose(dia, 2 * (ref.model.gap_radius - h), rtol=0, atol=1e-9)


def test_same_optimum_from_every_constant_start(ref):
    """Constant starts of 0.5-5 mm (both ends of the range and its middle) reach the same
    verified nrmse within 0.2 points."""
    results = []
    for h0 in (0.5e-3, 2e-3, 5e-3):
        res, _ = solve_optimal(variant(ref, solver={"initial_gap": h0}))
        assert res.status == "converged", (h0, res.return_status)
        results.append(verify(ref, res).metrics["nrmse"])
    assert max(results) - min(results) <= 0.002, results


def test_reverse_method_start_reaches_the_same_optimum(ref):
    res, log = solve_optimal(variant(ref, solver={"initial_guess": "reverse"}))
    assert res.status == "converged" and "reverse method" in log.initial_guess
    default, _ = solve_optimal(ref)
    assert abs(verify(ref, res).metrics["nrmse"] - verify(ref, default).metrics["nrmse"]) <= 0.002


def test_deterministic(ref):
    small = variant(ref, solver={"intervals": 30, "continuation": False})
    a, _ = solve_optimal(small)
    b, _ = solve_optimal(small)
    assert np.array_equal(a.h, b.h) and a.iterations == b.iterations


def test_known_gap_schedule_is_recovered(ref, tmp_path):
    """A target simulated with a known h(t) is matched to verified nrmse <= 1 %.  Without
    the taper limit: the known schedule's part is steeper than the default 0.5 mm/mm
    near impact (it moves while the closing speed is still 0), so no part under it
    reproduces that target (1.07 % with it)."""
    t = np.linspace(0, 0.012, 25)
    h = 1e-3 * (1.2 + 0.3 * np.sin(2 * np.pi * t / 0.012) + 0.4 * t / 0.012)
    sim = simulate(ref, Gap.schedule(t, h))
    rows = "\n".join(f"{a:.10g},{b:.10g}" for a, b in zip(sim.t, sim.F_n, strict=True))
    (tmp_path / "target.csv").write_text("time_s,force_N\n" + rows + "\n")
    raw = {"target": {"kind": "csv", "file": "target.csv"}, "design": {"taper_limit": None}}
    problem = validate(raw, "known", tmp_path).to_domain()
    res, _ = solve_optimal(problem)
    assert res.status == "converged"
    assert verify(problem, res).metrics["nrmse"] <= 0.01


def _solve_small(problem, start=None):
    """40 intervals, no continuation, from a 1.2 mm simulation or from a solution."""
    small = variant(problem, solver={"intervals": 40, "continuation": False})
    tr = transcribe(small)
    if start is None:
        start = simulate(small, Gap.constant(1.2e-3))
    res = tr.solve(resample_guess(tr, start.t, start.x, start.h))
    assert res.status == "converged", res.return_status
    return res


CONSTRAINTS = [
    ("stroke", {"stroke_limit": 0.035}, lambda r, p: stroke(r.x).max() / 0.035),
    ("pressure", {"pressure_limit": 100e6}, lambda r, p: r.dp.max() / 100e6),
    ("gap_min", {"gap_min": 0.6e-3}, lambda r, p: 0.6e-3 / r.h.min()),
    ("gap_max", {"gap_max": 1.6e-3}, lambda r, p: r.h.max() / 1.6e-3),
    ("gap_rate", {"gap_rate_limit": 1.0}, lambda r, p: np.abs(np.diff(r.h) / np.diff(r.t)).max()),
    (
        "final_cannon_velocity",
        {"final_cannon_velocity": 11.2},
        lambda r, p: state(r.x[-1], "v1") / 11.2,
    ),
]


@pytest.mark.parametrize("name,change,ratio", CONSTRAINTS, ids=[c[0] for c in CONSTRAINTS])
def test_constraint_is_active_and_holds(ref, name, change, ratio):
    """The constrained optimum holds the constraint at its bound; released from there,
    the optimizer leaves the bound and improves the fit: the constraint binds.  Each
    against the optimum without the default taper limit, which alone keeps the gap
    above 0.6 mm and the cannon's final speed near 11.2 m/s (the shipped designs hold
    the taper: tests/test_workshop.py)."""
    base = variant(ref, design={"taper_limit": None})
    res = _solve_small(variant(base, design=change))
    free = _solve_small(base, start=res)
    value = ratio(res, ref)
    if name == "gap_rate":
        assert value <= 1.0 * (1 + 1e-6) and value >= 0.99
        assert np.abs(np.diff(free.h) / np.diff(free.t)).max() > 1.0  # binding
    elif name == "final_cannon_velocity":
        assert value == pytest.approx(1.0, abs=1e-8)
        assert abs(state(free.x[-1], "v1") - 11.2) > 0.05  # binding
    else:
        assert value <= 1.0 + 1e-6 and value >= 0.999
        assert ratio(free, ref) > 1.0  # the unconstrained optimum violates it
    assert res.fit_nrmse > free.fit_nrmse  # a binding constraint costs


def test_always_active_path_constraints_hold(ref):
    """V >= 0 with 0 <= V(T) <= v_eps (the damper has stopped: formulation.terminal),
    F_n >= 0, cannon velocity >= 0 and recoil travel bounded."""
    res = _solve_small(ref)
    V = closing_speed(res.x)
    # the NLP's constraints are scaled (V / V0, F_n / peak) and a solution is accepted
    # with scaled violations below 1e-6 (collocation.py): judged in those terms
    V0, tol = ref.model.impact_velocity, 1e-6
    v_eps = ref.model.speed_smoothing
    assert V.min() / V0 >= -tol and -tol <= V[-1] / V0 <= v_eps / V0 + tol
    assert res.F_n.min() / ref.curve.peak >= -tol
    assert state(res.x, "v1").min() >= -1e-12
    assert state(res.x, "x1").max() <= ref.model.recoil_length


def test_recoil_length_constraint_active(ref):
    res = _solve_small(variant(ref, model={"recoil_length": 0.06}))
    assert state(res.x, "x1").max() == pytest.approx(0.06, rel=1e-6)


@pytest.mark.parametrize(
    "target,check,numbers",
    [
        ({"kind": "breech", "peak": "19 MN"}, "impulse", "kN s"),
        ({"kind": "breech", "rise_time": "0.3 ms"}, "rise", "MN by the target's peak time"),
    ],
)
def test_unattainable_target_exits_3_with_numbers(tmp_path, run_cli, target, check, numbers):
    import yaml

    f = tmp_path / "hard.yaml"
    f.write_text(yaml.safe_dump({"target": target}))
    out = tmp_path / "design"
    code, stdout, _ = run_cli("design", f, "--out", out)
    assert code == 3
    assert f"unattainable: {f}" in stdout and f"{check}:" in stdout and numbers in stdout
    assert "To change:" in stdout
    summary = json.loads((tmp_path / "design-failed" / "summary.json").read_text())
    assert summary["status"] == "unattainable" and not out.exists()


def test_impulse_message_shows_both_impulses(tmp_path, run_cli):
    import yaml

    f = tmp_path / "hard.yaml"
    f.write_text(
        yaml.safe_dump({"target": {"kind": "half_sine", "peak": "8 MN", "duration": "8 ms"}})
    )
    code, stdout, _ = run_cli("design", f, "--out", tmp_path / "d")
    assert code == 3
    assert (
        "target impulse 40.74 kN s" in stdout and "the simulator gives about 27.88 kN s" in stdout
    )


def test_cut_short_solve_fails_and_looks_like_no_success(tmp_path, run_cli):
    import yaml

    out = tmp_path / "design"
    out.mkdir()
    (out / "summary.json").write_text('{"status": "converged", "earlier": true, "provenance": {}}')
    f = tmp_path / "short.yaml"
    f.write_text(yaml.safe_dump({"solver": {"max_iter": 3}}))
    code, stdout, _ = run_cli("design", f, "--out", out)
    assert code == 3
    assert "IPOPT did not converge" in stdout and "iterations" in stdout
    assert "largest constraint violations" in stdout
    failed = tmp_path / "design-failed"
    s = json.loads((failed / "summary.json").read_text())
    assert s["status"] == "failed" and all(st["iterations"] <= 3 for st in s["stages"])
    assert s["constraint_violations"]  # by name, with amounts
    # and how far from optimal it stopped (a point can be feasible and still not a design)
    assert s["dual_infeasibility"] > 0 and "dual infeasibility" in stdout
    assert not (failed / "profile.csv").exists() and not (failed / "schedule.csv").exists()
    assert json.loads((out / "summary.json").read_text())["earlier"] is True  # untouched


def test_a_part_whose_peak_misses_its_band_is_designed_again_to_meet_it(tmp_path, run_cli):
    """The reference with a peak band of 5 %: the fit's optimum (the reference part) is
    8.4 % low. The acceptance aim holds the band less design.margin (+-4.5 %) as rows;
    its part meets every criterion at a fit no better than the optimum's, and the design
    exits 0 with the verdict met and says what the aim did."""
    import yaml

    f = tmp_path / "peak5.yaml"
    f.write_text(
        yaml.safe_dump({"name": "peak5", "tolerances": {"acceptance": {"peak_error": "5 %"}}})
    )
    code, stdout, _ = run_cli("design", f, "--out", tmp_path / "out", "--no-pdf")
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    aim, stages = s["acceptance_aim"], s["stages"]
    assert code == 0 and s["verdict"]["met"], stdout
    assert aim["kept"] and aim["band"] == pytest.approx(0.045)
    assert abs(aim["peak_before"]) > 0.05  # the fit's part misses the band
    assert (
        abs(s["verified"]["peak_error"]) <= 0.05
        and aim["peak_after"] == s["verified"]["peak_error"]
    )
    fit, aimed = stages[-2], stages[-1]
    assert aimed["phase"] == "aimed" and aimed["status"] == "converged"
    assert aimed["verified_nrmse"] == pytest.approx(s["verified"]["nrmse"])
    assert aimed["verified_nrmse"] >= fit["verified_nrmse"] - 1e-4  # more rows, no better fit
    assert "aimed at the acceptance" in stdout and "kept" in stdout
    assert "Aimed at the acceptance" in (tmp_path / "out" / "report.md").read_text()


def test_the_acceptance_aim_leaves_a_part_that_misses_the_nrmse_alone(ref):
    """A part that misses the nrmse bound is not aimed at the peak band: the aimed NLP's
    fit can only be worse, so it would miss the nrmse again (a wasted solve)."""
    from dataclasses import replace

    from shockopt.optimal.passes import AcceptanceAim
    from shockopt.optimal.policy import SolvePolicy

    res, _ = solve_optimal(ref)
    tr = transcribe(ref).on_mesh(res.mesh)
    aim = AcceptanceAim(SolvePolicy.of(ref.solver))
    tight_peak = replace(ref, acceptance={**ref.acceptance, "peak_error": 0.05})
    tight_both = replace(tight_peak, acceptance={**tight_peak.acceptance, "nrmse": 0.04})
    assert res.verified_nrmse > 0.04 and abs(res.verified_peak_error) > 0.045
    assert aim.applies(transcribe(tight_peak).on_mesh(res.mesh), res)
    assert not aim.applies(transcribe(tight_both).on_mesh(res.mesh), res)
    assert not aim.applies(tr, res)  # the reference's own band: its peak is inside


@pytest.fixture(scope="module")
def codesign(tmp_path_factory):
    from shockopt.cli import main

    out = tmp_path_factory.mktemp("codesign") / "design"
    args = ["design", str(ROOT / "problems/codesign.yaml"), "--out", str(out), "--quiet"]
    assert main([*args, "--no-pdf"]) == 0
    return json.loads((out / "summary.json").read_text())


def test_codesign_beats_gap_alone(codesign, reference_design):
    _, ref_s = reference_design
    s = codesign
    assert s["status"] == "converged"
    # 3.52 % measured with the default taper limit (2.92 % without it, before the limit)
    assert s["verified"]["nrmse"] <= 0.036
    assert s["verified"]["nrmse"] < ref_s["verified"]["nrmse"]
    assert s["predicted_vs_verified_nrmse"] <= 0.01
    problem = load_problem(ROOT / "problems/codesign.yaml")
    from shockopt.physics.parameters import free_key

    assert set(s["free_parameters"]) == {"pad_stiffness_N_m", "pad_damping_N_s_m", "moving_mass_kg"}
    for name in problem.design.free:
        value = s["free_parameters"][free_key(name)]
        b = problem.design.free[name]
        assert b.min - 1e-9 * b.max <= value <= b.max * (1 + 1e-9)


def test_free_end_time_stays_in_bounds_and_improves_on_the_fixed_one(ref):
    """From the fixed-end-time optimum, end time free in 9-11 ms: a better fit at another
    end time.  (With 8-12 ms IPOPT leaves that start for a worse local optimum, 4.228 %
    at 10.46 ms against 4.203 %: a local solver's answer, not a bound on the optimum.)"""
    fixed = _solve_small(ref)
    problem = variant(
        ref,
        design={"end_time": "free", "end_time_bounds": (9e-3, 11e-3)},
        solver={"intervals": 40, "continuation": False},
    )
    tr = transcribe(problem)
    # start from the fixed-end-time optimum, a feasible point of the free problem
    free = tr.solve(resample_guess(tr, fixed.t, fixed.x, fixed.h, T=fixed.t[-1]))
    assert free.status == "converged"
    assert 9e-3 <= free.t[-1] <= 11e-3 and free.t[-1] != pytest.approx(10e-3)
    V = closing_speed(free.x)
    # the event ends at the free end time: the damper has stopped there (V(T) <= v_eps,
    # judged like the NLP, scaled by V0 to 1e-6)
    V0 = problem.model.impact_velocity
    assert -1e-6 <= V[-1] / V0 <= problem.model.speed_smoothing / V0 + 1e-6
    assert free.fit_nrmse < fixed.fit_nrmse


def test_annular_law_design_needs_gaps_2_to_the_1_over_2n_plus_1_narrower(ref):
    """The annular law gives half the force at a gap: the same force needs the gap
    narrower by 2^(1/(2n+1)) (model.md), C ~ h^-(2n+1)."""
    paper = _solve_small(ref)
    annular = _solve_small(ref.with_model(damping_law="annular"))
    assert annular.fit_nrmse == pytest.approx(paper.fit_nrmse, abs=2e-3)
    n = ref.model.flow_index
    V = closing_speed(paper.x)
    where = V > 1.0  # where the gap sets the force
    ratio = paper.h[where] / np.interp(paper.t[where], annular.t, annular.h)
    assert np.median(ratio) == pytest.approx(2 ** (1 / (2 * n + 1)), rel=0.02)


@pytest.mark.slow
def test_codesign_converges_from_every_constant_start(reference_design):
    """From every constant gap the co-design converges, beats the gap alone (the
    reference's design), and its starts agree within 0.2 point (3.52-3.57 %: one start
    reaches a neighbouring optimum).  It asked for at most 3.5 % from a time when the
    co-design reached 2.9 %, before the taper limit and the end condition; it failed so
    before issue 30 too."""
    problem = load_problem(ROOT / "problems/codesign.yaml").to_domain()
    alone = reference_design[1]["verified"]["nrmse"]
    results = []
    for h0 in (0.5e-3, 1e-3, 2e-3, 3e-3):
        res, _ = solve_optimal(variant(problem, solver={"initial_gap": h0}))
        assert res.status == "converged", (h0, res.return_status)
        results.append(verify(problem, res).metrics["nrmse"])
    assert max(results) < alone and max(results) - min(results) <= 0.002, results


def test_design_profile_round_trips_through_simulate(reference_design, run_cli, tmp_path):
    """profile.csv as written (with its diameter column) is a valid --profile input and
    gives back the verified metrics of the design."""
    out, s = reference_design
    code, _, err = run_cli(
        "simulate", ROOT / "problems/reference.yaml", "--profile", out / "profile.csv",
        "--out", tmp_path / "again",
    )  # fmt: skip
    assert code == 0, err
    again = json.loads((tmp_path / "again" / "summary.json").read_text())
    for key in ("nrmse", "peak_error", "impulse_error", "duration_s", "end_time_s"):
        assert again["match"][key] == pytest.approx(s["verified"][key], abs=2e-5), key
    assert again["ended_by"] == s["verified"]["ended_by"]


def test_profile_with_a_wrong_diameter_column_is_refused(reference_design, run_cli, tmp_path):
    out, _ = reference_design
    lines = (out / "profile.csv").read_text().splitlines()
    s_, h, d = lines[5].split(",")
    lines[5] = f"{s_},{h},{float(d) + 1e-4:.9g}"  # 0.1 mm off the 2 (R_p - h) of the model
    (tmp_path / "p.csv").write_text("\n".join(lines) + "\n")
    code, _, err = run_cli(
        "simulate", ROOT / "problems/reference.yaml", "--profile", tmp_path / "p.csv",
        "--out", tmp_path / "o",
    )  # fmt: skip
    assert code == 2 and "shaft_diameter_m" in err and "data row 6" in err


def test_verified_limit_violation_is_not_presented_as_a_result(tmp_path, run_cli):
    """An active pressure limit holds in the collocation but the verified run exceeds it
    a little (discretization error); with no tolerance allowed that is a rejection:
    exit 4, the complete result in <out>-failed marked NOT accepted, the earlier kept.
    Both runs with ``--no-pdf``: report.html and no report.pdf, and the command says so."""
    import yaml

    f = tmp_path / "tight.yaml"
    f.write_text(
        yaml.safe_dump(
            {
                "name": "tight",
                "design": {"pressure_limit": "150 MPa", "limit_tolerance": 0},
                # without the back-off, which makes this part hold the limit (test_strategy)
                "solver": {"intervals": 40, "continuation": False, "backoff_passes": 0},
            }
        )
    )
    out = tmp_path / "design"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true, "provenance": {}}')
    code, _, err = run_cli("design", f, "--out", out, "--quiet", "--no-pdf")
    assert code == 4 and "peak chamber pressure" in err and "above its limit 150 MPa" in err
    assert json.loads((out / "summary.json").read_text()) == {"earlier": True, "provenance": {}}
    s = json.loads((tmp_path / "design-failed" / "summary.json").read_text())
    assert s["status"] == "limit_violated" and not s["limits"]["chamber_pressure"]["ok"]
    assert s["limits"]["chamber_pressure"]["value"] > 150e6
    assert "NOT accepted" in (tmp_path / "design-failed" / "report.md").read_text()
    code, stdout, _ = run_cli(
        "design", f, "--out", out, "--quiet", "--allow-limit-violations", "--no-pdf"
    )
    assert code == 0 and json.loads((out / "summary.json").read_text())["limit_violations"]
    assert (out / "report.html").is_file() and not (out / "report.pdf").exists()
    assert "no PDF (not asked for)" in stdout


@pytest.mark.parametrize("scheme", ["radau", "legendre"])
@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_collocation_coefficients_equal_casadis(scheme, degree):
    import casadi as ca

    from shockopt.optimal.collocation import collocation_coefficients

    tau = ca.collocation_points(degree, scheme)
    mine = collocation_coefficients(np.array([0.0, *tau]))
    for a, b in zip(mine, ca.collocation_coeff(tau), strict=True):
        np.testing.assert_allclose(a.reshape(np.array(b).shape), np.array(b), rtol=0, atol=1e-13)


def test_the_damper_energy_estimate_is_the_verified_runs_dissipation():
    """The stroke check's E_d from the target alone (momentum, the cannon's work, the
    pad's damping) against the energy the reference part's verified run dissipates in
    its damper (summary.json's adequacy, an independent quadrature of F_DM V): within
    5 %."""
    from shockopt.config.schema import Problem
    from shockopt.optimal.attainability import damper_energy

    pr = Problem().to_domain()
    m = pr.model
    vals = {k: getattr(m, k) for k in ("impact_velocity", "pad_stiffness", "pad_damping")}
    verified = json.loads((ROOT / "results/reference/design/summary.json").read_text())
    dissipated = verified["adequacy"]["dissipated_energy_J"]
    assert damper_energy(pr, vals) == pytest.approx(dissipated, rel=0.05)


@settings(max_examples=10, deadline=None)
@given(limit=st.floats(0.1, 10.0))
def test_a_stroke_limit_below_what_the_energy_needs_exits_3_before_any_solve(limit):
    """Any stroke limit under the ~11 mm the reference's 201 kJ need at the 250 MPa
    limit's force: check names the stroke, its estimate and the fix, exit 3, in about a
    second (no solve)."""
    import tempfile
    import time

    from shockopt.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "short.yaml"
        f.write_text(f"name: short\ndesign:\n  stroke_limit: {limit!r} mm\n")
        t0 = time.perf_counter()
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(["check", str(f)])
        assert code == 3 and time.perf_counter() - t0 < 10
        text = out.getvalue()
        assert "stroke: FAILS" in text and "mm of stroke" in text and "design.stroke_limit" in text


@settings(max_examples=8, deadline=None)
@given(gap_min=st.floats(1.6, 11.0))
def test_a_tightest_gap_too_wide_to_hold_the_peak_exits_3_before_any_solve(gap_min):
    """Any design.gap_min above the ~1.42 mm whose chamber pressure at V0 is the damper's
    share of the peak: check names the gap, the limit's key and a gap that would do, exit
    3, before any solve."""
    import tempfile

    from shockopt.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "wide.yaml"
        f.write_text(f"name: wide\ndesign:\n  gap_min: {gap_min!r} mm\n")
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            code = main(["check", str(f)])
        text = out.getvalue()
        assert code == 3 and "gap: FAILS" in text and "design.gap_min to at most" in text


def test_the_gap_the_check_names_cannot_hold_the_peak_in_a_simulation():
    """The check's bound against the forward model: through a constant gap at the bound
    the check names, the simulated chamber pressure stays under the damper's share of
    the peak (the closing speed never exceeds V0) and the muzzle force under the
    target's peak; a gap 30 % tighter reaches the share."""
    import re

    import shockopt
    from shockopt.config.schema import Problem
    from shockopt.optimal.attainability import check_gap

    wide = Problem.model_validate({"design": {"gap_min": 0.005}})
    pr = wide.to_domain()
    vals = {k: getattr(pr.model, k) for k in ("impact_velocity", "moving_mass")}
    c = check_gap(pr, vals)
    need = float(re.search(r"needs about ([\d.]+) MPa", c.detail).group(1)) * 1e6
    bound = float(re.search(r"at most ([\d.]+) mm", c.fix).group(1)) * 1e-3
    at_bound = shockopt.simulate(Problem(), gap_m=bound)
    assert not c.ok and at_bound.dp.max() < need
    assert at_bound.F_n.max() < pr.curve.peak
    assert shockopt.simulate(Problem(), gap_m=0.7 * bound).dp.max() > need
