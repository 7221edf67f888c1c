"""shockopt calibrate: shots made by shockopt's own simulator from known values, with
noise, fitted back; the readers (CSV, TDMS) and their errors; identifiability."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import load_problem
from shockopt.config.shots import load_shots
from shockopt.jobs.calibrate import calibrate
from shockopt.simulation.simulate import Gap, simulate

ROOT = Path(__file__).parent.parent
MACHINE = ROOT / "problems/machine.yaml"
PARTS = {
    "a": ROOT / "results/reference/design/profile.csv",
    "b": ROOT / "results/machine/design/profile.csv",
}
#: the machine the shots come from, unlike problems/machine.yaml's textbook values: the
#: worked example's (benchmarks/example_shots.py writes it beside its shots)
TRUE = json.loads((ROOT / "results/calibration/shots/truth.json").read_text())
FIT = list(TRUE)
NOISE = 0.01  # of each channel's peak


def part_gap(name: str) -> Gap:
    d = np.loadtxt(PARTS[name], delimiter=",", skiprows=1)
    return Gap.profile(d[:, 0], d[:, 1])


def true_run(V: float, part: str, step: float = 1e-5):
    pr = load_problem(MACHINE).to_domain().with_model(**TRUE, impact_velocity=V)
    pr = pr.with_simulation(output_step=step)
    return pr, simulate(pr, part_gap(part), limits=False)


def write_shots(folder: Path, shots, fit=FIT, seed=1, channels=("F", "P"), delay=0.0) -> Path:
    """CSV shots of the true machine with noise, and their shots file; ``delay``: the
    impact's time on the records' clock (the record starts that much before it)."""
    rng = np.random.default_rng(seed)
    rows = []
    for i, (V, part) in enumerate(shots):
        _, sim = true_run(V, part)
        t = np.arange(min(int((sim.t[-1] + delay) * 1e5) + 1, 1500)) / 1e5  # 100 kHz
        n = len(t)
        cols = {"time_s": t}
        F, P = (np.interp(t - delay, sim.t, y, left=0.0) for y in (sim.F_n, sim.dp))
        if "F" in channels:
            cols["muzzle_force_N"] = F + rng.normal(0, NOISE * sim.F_n.max(), n)
        if "P" in channels:
            cols["pressure_Pa"] = P + rng.normal(0, NOISE * sim.dp.max(), n)
        name = f"shot{i + 1}.csv"
        table = np.column_stack(list(cols.values()))
        np.savetxt(folder / name, table, delimiter=",", header=",".join(cols), comments="")
        rows.append(f"  - {{file: {name}, impact_velocity: {V} m/s, part: {PARTS[part]}}}")
    path = folder / "shots.yaml"
    head = f"problem: {MACHINE}\nfit: [{', '.join(fit)}]\nstarts: 1\nshots:\n"
    path.write_text(head + "\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def three_shots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("shots")
    path = write_shots(folder, [(12.0, "a"), (15.0, "a"), (14.0, "b")])
    spec, problem, shots = load_shots(path)
    return path, problem, calibrate(spec, problem, shots)


def test_the_fitted_values_come_back_inside_their_intervals(three_shots):
    _, _, cal = three_shots
    for i, key in enumerate(cal.fit):
        lo, hi = cal.ci95[i]
        assert lo <= TRUE[key] <= hi, (key, cal.values[i], (lo, hi))
    # the fit reaches the noise: every channel's nrmse is the 1 % noise's
    for shot in cal.shots:
        for ch, after in shot["nrmse_after"].items():
            assert 0.8 * NOISE < after < 1.2 * NOISE, (shot["label"], ch, after)
            assert shot["nrmse_before"][ch] > 3 * NOISE  # the textbook values miss


def test_a_trigger_delay_is_fitted_with_the_values(tmp_path):
    """Records that start 0.3 ms before the impact: with fit_offset the delays come back
    inside their intervals, and the values inside theirs (every value fitted: one left at
    its textbook value, the pad damping's jump at the impact, moves the delays)."""
    path = write_shots(tmp_path, [(12.0, "a"), (15.0, "b")], delay=3e-4)
    path.write_text(path.read_text().replace("starts: 1", "starts: 1\nfit_offset: true"))
    spec, problem, shots = load_shots(path)
    cal = calibrate(spec, problem, shots)
    for rec in cal.shots:
        lo, hi = rec["t_offset_s"]["ci95"]
        assert lo <= 3e-4 <= hi and hi - lo < 1e-4, rec["t_offset_s"]
    for i, key in enumerate(cal.fit):
        lo, hi = cal.ci95[i]
        assert lo <= TRUE[key] <= hi, (key, cal.values[i], (lo, hi))


def test_held_out_shots_are_predicted_within_1_5_percent(three_shots):
    """Another velocity on part a, another on part b: the calibrated model against the
    true machine's noise-free curve."""
    _, problem, cal = three_shots
    fitted = problem.with_model(**dict(zip(cal.fit, cal.values, strict=True)))
    for V, part in ((13.0, "a"), (16.0, "b")):
        truth_pr, truth = true_run(V, part, 2e-5)
        sim = simulate(
            fitted.to_domain().with_model(impact_velocity=V), part_gap(part), limits=False
        )
        F = np.interp(truth.t, sim.t, sim.F_n, right=0.0)
        nrmse = np.sqrt(np.mean((F - truth.F_n) ** 2)) / truth.F_n.max()
        assert nrmse < 0.015, (V, part, nrmse)


def test_a_design_on_the_calibrated_model_is_as_good_on_the_true_machine(three_shots, tmp_path):
    """Within 0.5 point of the design made on the true machine itself."""
    from shockopt.jobs.design import design, verify_profile

    path, problem, cal = three_shots
    true_pr = problem.with_model(**TRUE)
    fitted = problem.with_model(**dict(zip(cal.fit, cal.values, strict=True)))
    own = design(true_pr, baseline=False)
    ours = design(fitted, baseline=False)
    assert own.status == ours.status == "converged"
    on_truth = verify_profile(true_pr.to_domain(), ours.profile).metrics["nrmse"]
    assert on_truth < own.verified.metrics["nrmse"] + 0.005


@pytest.mark.slow
def test_the_command_writes_a_calibrated_problem_that_designs(three_shots, tmp_path, run_cli):
    path = three_shots[0]
    out = tmp_path / "cal"
    code, text, err = run_cli("calibrate", path, "--out", out)
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert set(s["parameters"]) == set(FIT) and s["condition_number"] > 1
    for p in s["parameters"].values():
        assert {"value", "initial", "std_error", "ci95"} <= set(p)
    assert len(s["shots"]) == 3 and all((out / f"shot{i}.png").is_file() for i in (1, 2, 3))
    code, _, err = run_cli("check", out / "calibrated.yaml")
    assert code == 0, err
    calibrated = load_problem(out / "calibrated.yaml")
    assert calibrated.model.kinetic_loss == pytest.approx(s["parameters"]["kinetic_loss"]["value"])
    assert "not identified" in (out / "report.html").read_text()  # K and n, see below


def test_one_shot_of_one_part_cannot_separate_k_and_n_and_the_report_says_so(tmp_path, run_cli):
    """The power law's K and n move together at the shear rates of one shot: the fit
    reports the consistency as not identified (its interval wider than half the prior's),
    with the value it moves with, and the combination the shot does determine."""
    path = write_shots(tmp_path, [(15.0, "a")], fit=["consistency", "flow_index"])
    out = tmp_path / "cal"
    code, text, err = run_cli("calibrate", path, "--out", out)
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    k = s["parameters"]["consistency"]
    half = (k["ci95"][1] - k["ci95"][0]) / 2 / k["value"]
    assert not k["identified"] and half > 0.5 * k["prior_rel_half_width"]
    assert abs(s["correlation"]["matrix"][0][1]) > 0.95
    assert s["power_law"]["rel_half_width"] < 0.1 * s["power_law"]["open_rel_half_width"]
    html = (out / "report.html").read_text()
    assert "move it with flow_index" in html and "not identified" in text
    assert "consistency * shear_rate^flow_index" in text


def test_the_worked_examples_k_and_n_are_one_combination_and_one_open_direction(three_shots):
    """The three shots determine K gamma*^n to well under 1 % (the truth inside), and
    leave the direction along which K and n trade open, several times wider; on white
    noise the intervals are the Gauss-Newton ones of independent errors, within 10 %."""
    _, _, cal = three_shots
    pl = cal.power_law
    assert pl["rel_half_width"] < 0.01 and pl["open_rel_half_width"] > 5 * pl["rel_half_width"]
    i, j = cal.fit.index("consistency"), cal.fit.index("flow_index")
    gamma = pl["shear_rate_per_s"]
    fitted = np.log(cal.values[i]) + cal.values[j] * np.log(gamma)
    truth = np.log(TRUE["consistency"]) + TRUE["flow_index"] * np.log(gamma)
    assert abs(fitted - truth) < pl["rel_half_width"]
    assert any("shear_rate^flow_index" in line for line in cal.identifiability)
    ratio = cal.std[: len(FIT)] / cal.std_white[: len(FIT)]
    assert np.all(np.abs(ratio - 1) < 0.1), dict(zip(FIT, ratio, strict=True))
    assert cal.misfit_ratio is None and all(n["ar_order"] <= 3 for n in cal.noise)


def test_a_value_held_fixed_off_its_truth_is_reported_as_a_misfit(tmp_path, run_cli):
    """The worked example's shots (results/calibration/shots) with only the pad's
    stiffness and damping free (the others at the textbook's): the residual is more than
    the noise, and the terminal, the summary and the report say that the intervals hold
    only given the fixed values."""
    folder = ROOT / "results/calibration/shots"
    raw = yaml.safe_load((folder / "shots.yaml").read_text())
    raw["problem"] = str((folder / raw["problem"]).resolve())
    raw["fit"] = ["pad_stiffness", "pad_damping"]
    for shot in raw["shots"]:
        shot["file"], shot["part"] = (str((folder / shot[k]).resolve()) for k in ("file", "part"))
    path = tmp_path / "shots.yaml"
    path.write_text(yaml.safe_dump(raw))
    out = tmp_path / "cal"
    code, text, err = run_cli("calibrate", path, "--out", out)
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    assert s["misfit"]["flagged"] and s["misfit"]["ratio"] > 2
    assert all(p["conditional"] for p in s["parameters"].values())
    assert "times the noise" in text and "value not fitted is off" in text
    assert "Misfit:" in (out / "report.html").read_text()


# ------------------------------------------------------------------------ channels
def synthetic_shot(folder, name, v, part, rng, rate=100e3, channels=("muzzle_force_N",)):
    from shockopt.jobs.synthetic import record, write_csv

    pr = load_problem(MACHINE).to_domain().with_model(**TRUE, impact_velocity=v)
    rec = record(pr, PARTS[part], rng, rate=rate, channels=channels)
    write_csv(folder / name, rec)
    return rec


def test_force_pressure_and_stroke_channels_calibrate_at_their_own_rates(tmp_path):
    """Two shots with all three channels, at 100 and 50 kHz: the stroke channel is fitted
    (it crashed the signal graph), each shot on its own sample step, and the values come
    back inside their intervals."""
    rng = np.random.default_rng(4)
    every = ("muzzle_force_N", "pressure_Pa", "stroke_m")
    synthetic_shot(tmp_path, "s1.csv", 12.0, "a", rng, 100e3, every)
    synthetic_shot(tmp_path, "s2.csv", 15.0, "b", rng, 50e3, every)
    fit = ["pad_stiffness", "kinetic_loss", "bulk_modulus"]
    held = {k: v for k, v in TRUE.items() if k not in fit}  # the others at the truth
    raw = yaml.safe_load(MACHINE.read_text())
    raw["model"].update(held)
    (tmp_path / "machine.yaml").write_text(yaml.safe_dump(raw))
    (tmp_path / "shots.yaml").write_text(
        f"problem: machine.yaml\nfit: [{', '.join(fit)}]\nstarts: 1\nshots:\n"
        f"  - {{file: s1.csv, impact_velocity: 12 m/s, part: {PARTS['a']}}}\n"
        f"  - {{file: s2.csv, impact_velocity: 15 m/s, part: {PARTS['b']}}}\n"
    )
    spec, problem, shots = load_shots(tmp_path / "shots.yaml")
    assert [s.t[1] for s in shots] == pytest.approx([1e-5, 2e-5], rel=1e-9)
    cal = calibrate(spec, problem, shots)
    assert {n["channel"] for n in cal.noise} == set(every) and cal.misfit_ratio is None
    for i, key in enumerate(fit):
        lo, hi = cal.ci95[i]
        assert lo <= TRUE[key] <= hi, (key, cal.values[i], (lo, hi))


def test_a_tdms_shot_with_waveform_timing_calibrates_as_its_csv_twin(tmp_path):
    """The same record as CSV (a time column) and as TDMS (LabVIEW's wf_increment and
    wf_start_offset, no time channel), force, pressure and stroke: the same samples, the
    same fit (to the fit's own convergence, a few % of the standard error)."""
    from shockopt.jobs.synthetic import write_tdms

    rng = np.random.default_rng(5)
    every = ("muzzle_force_N", "pressure_Pa", "stroke_m")
    rec = synthetic_shot(tmp_path, "s1.csv", 14.0, "a", rng, channels=every)
    write_tdms(tmp_path / "s1.tdms", rec)
    head = f"problem: {MACHINE}\nfit: [pad_stiffness, pad_damping]\nstarts: 1\nshots:\n"
    (tmp_path / "csv.yaml").write_text(
        head + f"  - {{file: s1.csv, impact_velocity: 14 m/s, part: {PARTS['a']}}}\n"
    )
    (tmp_path / "tdms.yaml").write_text(
        head + f"  - {{file: s1.tdms, group: shock, impact_velocity: 14 m/s, part: {PARTS['a']}}}\n"
    )
    fits = []
    for name in ("csv.yaml", "tdms.yaml"):
        spec, problem, (shot,) = load_shots(tmp_path / name)
        assert np.allclose(shot.t, rec["time_s"], rtol=0, atol=1e-12)
        assert set(shot.channels) == set(every)
        fits.append(calibrate(spec, problem, [shot]))
    a, b = fits
    assert np.all(np.abs(a.values - b.values) < 0.05 * a.std)  # the fit's own tolerance
    assert np.allclose(a.std, b.std, rtol=0.02)


@pytest.mark.parametrize("kind", ["csv", "tdms"])
def test_a_mapped_channel_the_file_lacks_is_named(tmp_path, run_cli, kind):
    from shockopt.jobs.synthetic import write_tdms

    rng = np.random.default_rng(6)
    rec = synthetic_shot(tmp_path, "s1.csv", 14.0, "a", rng)
    if kind == "tdms":
        write_tdms(tmp_path / "s1.tdms", rec)
    group = ", group: shock" if kind == "tdms" else ""
    (tmp_path / "shots.yaml").write_text(
        f"problem: {MACHINE}\nfit: [pad_stiffness]\nshots:\n  - {{file: s1.{kind}{group}, "
        f"impact_velocity: 14 m/s, part: {PARTS['a']}, channels: {{pressure_Pa: {{column: "
        "p_chamber, unit: bar}}}\n"
    )
    code, _, err = run_cli("calibrate", tmp_path / "shots.yaml", "--out", tmp_path / "out")
    assert code == 2 and f"s1.{kind}" in err and "p_chamber" in err and "pressure_Pa" in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


# ------------------------------------------------------------------------ readers
def test_a_tdms_shot_reads_as_its_csv(tmp_path):
    """LabVIEW TDMS (written by npTDMS): time in ms, force in kN, mapped by channels."""
    from nptdms import ChannelObject, TdmsWriter

    path = write_shots(tmp_path, [(14.0, "a")], channels=("F",))
    csv = np.loadtxt(tmp_path / "shot1.csv", delimiter=",", skiprows=1)
    with TdmsWriter(tmp_path / "run7.tdms") as w:
        t, F = (
            ChannelObject("shock", "t", csv[:, 0] * 1e3),
            ChannelObject("shock", "F", csv[:, 1] * 1e-3),
        )
        w.write_segment([t, F])
    text = path.read_text().replace(
        "{file: shot1.csv,",
        "{file: run7.tdms, group: shock, channels: {time_s: {column: t, unit: ms}, "
        "muzzle_force_N: {column: F, unit: kN}},",
    )
    (tmp_path / "tdms.yaml").write_text(text)
    _, _, (a,) = load_shots(path)
    _, _, (b,) = load_shots(tmp_path / "tdms.yaml")
    assert np.allclose(a.t, b.t, rtol=1e-12) and np.allclose(
        a.channels["muzzle_force_N"], b.channels["muzzle_force_N"], rtol=1e-12
    )


BAD = [
    ("fit: [viscosity]", "fit", "cannot be fitted"),
    ("shots: []", "shots", "at least 1"),
    ("problem: nope.yaml", "problem", "no problem file"),
]


@pytest.mark.parametrize("change, where, what", BAD)
def test_a_bad_shots_file_is_one_message(tmp_path, run_cli, change, where, what):
    path = write_shots(tmp_path, [(14.0, "a")], channels=("F",))
    key = change.split(":")[0]
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith(f"{key}:")]
    if key == "shots":
        lines = [ln for ln in lines if not ln.startswith("  - ")]
    path.write_text("\n".join([*lines, change]) + "\n")
    code, _, err = run_cli("calibrate", path, "--out", tmp_path / "out")
    assert code == 2 and where in err and what in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.fixture(scope="module")
def one_shot(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("one")
    write_shots(folder, [(14.0, "a")], channels=("F",))
    return folder


@settings(max_examples=25, deadline=None)
@given(row=st.integers(2, 400), value=st.sampled_from(["nan", "x", "", "1e400", "--"]))
def test_a_bad_row_of_a_shot_is_named(tmp_path_factory, one_shot, row, value):
    """Any row of a shot's CSV corrupted: one message naming the file and the row."""
    import shutil

    from shockopt.config.schema import ProblemError

    folder = tmp_path_factory.mktemp("bad")
    for name in ("shots.yaml", "shot1.csv"):
        shutil.copy(one_shot / name, folder / name)
    path = folder / "shots.yaml"
    lines = (folder / "shot1.csv").read_text().splitlines()
    cells = lines[row].split(",")
    cells[1] = value
    lines[row] = ",".join(cells)
    (folder / "shot1.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(ProblemError) as e:
        load_shots(path)
    message = str(e.value)
    assert "shot1.csv" in message and (f"row {row}" in message or f"line {row + 1}" in message)


def test_ctrl_c_during_the_fit_stops_within_a_second(three_shots, tmp_path):
    from test_interrupts import interrupt_after, start

    out = tmp_path / "cal"
    proc = start("calibrate", three_shots[0], "--out", out)
    elapsed, _, err = interrupt_after(proc, 4.0)  # the fit runs about 10 s
    assert proc.returncode == 130 and elapsed < 1.0, (elapsed, err)
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists() and [p.name for p in tmp_path.iterdir()] == []


@pytest.mark.slow
def test_intervals_hold_on_filtered_coloured_records():
    """20 synthetic three-shot sets of one machine, AR(1) sensor noise 0.9 at the 10 us
    step, filtered by CFC1000 (benchmarks/calibration_coverage.py): the true value inside
    its 95 % interval in 85-99 % of the (set, value) cases, each value's estimates spread
    as their mean reported standard error within a factor of 1.5, and no set flagged as
    a misfit (the model is right)."""
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from calibration_coverage import coverage

    out = coverage(sets=20, phi=0.9, filt="CFC1000", workers=2)
    assert 0.85 <= out["coverage"] <= 0.99, out["coverage_per_value"]
    ratios = np.array(out["spread_over_se"])
    assert np.all((ratios > 1 / 1.5) & (ratios < 1.5)), dict(zip(out["names"], ratios, strict=True))
    assert out["misfit_flagged"] == 0
