"""shockopt campaign: measured shots judged, the machine learned shot by shot, the next
shot planned, on synthetic campaigns of a machine whose true values are known
(shockopt.jobs.campaign_sim)."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shockopt.config.campaign import load_campaign
from shockopt.config.schema import ProblemError
from shockopt.jobs import campaign_sim, synthetic
from shockopt.jobs.campaign import judge_shot, learn

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(autouse=True)
def own_cache(tmp_path, monkeypatch):
    """Each test learns afresh (the campaign's updates are cached by their inputs)."""
    monkeypatch.setenv("SHOCKOPT_CACHE", str(tmp_path / "cache"))


def hall(shots: int, batches=("B1", "B1", "B2"), **changes):
    h = campaign_sim.reference_hall(ROOT, shots=shots)
    schedule = tuple((b, 1800.0) for b in batches[:shots])
    return replace(h, schedule=schedule, **changes)


def fire(h, folder: Path, velocities) -> Path:
    """The hall's shots fired at the given velocities: their records and the campaign
    file (the next shot at the last one's conditions), 16 plan draws for speed."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(h.seed)
    fired = []
    for k, ((batch, _), T, v) in enumerate(
        zip(h.schedule, h.temperatures(), velocities, strict=True)
    ):
        true_v, _ = campaign_sim._fire(h, folder, k, batch, T, v, rng)
        fired.append(campaign_sim.Fired(batch, T, v, true_v, False, {}))
    path = campaign_sim._write_campaign(h, folder, fired, fired[-1].batch, fired[-1].temperature)
    raw = yaml.safe_load(path.read_text())
    raw["plan_samples"] = 16
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def copied(campaign: Path, folder: Path) -> Path:
    """The campaign's folder copied, its problem and part referred to where they are."""
    shutil.copytree(campaign.parent, folder)
    raw = yaml.safe_load((folder / "campaign.yaml").read_text())
    for key in ("problem", "part"):
        raw[key] = str((campaign.parent / raw[key]).resolve())
    (folder / "campaign.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    return folder / "campaign.yaml"


@pytest.fixture(scope="module")
def three(tmp_path_factory) -> Path:
    """Shots 1-2 on batch B1, shot 3 on a new batch B2."""
    return fire(hall(3), tmp_path_factory.mktemp("three"), [14.5, 15.0, 14.8])


def test_a_campaign_is_judged_learned_and_planned(three, tmp_path, run_cli):
    code, out, err = run_cli("campaign", three, "--out", tmp_path / "c")
    assert code == 0, err
    lines = out.splitlines()
    assert sum(ln.startswith("shot ") for ln in lines) == 3
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert [sh["verdict"]["met"] for sh in s["shots"]] == [
        ln.split(": ")[1] == "met" for ln in lines if ln.startswith("shot ")
    ]
    n = s["next_shot"]
    lo, hi = 10.0, 20.0
    assert lo <= n["impact_velocity_m_s"] <= hi and 0 <= n["p_meet"] <= 1
    assert set(n["predicted"]) >= {"nrmse", "peak_error", "time_to_peak_error_s"}
    assert (n["advice"] == []) == (n["p_meet"] >= 0.8)
    card = f"next shot: fire at {n['impact_velocity_m_s']:.2f} m/s"
    assert any(ln.startswith(card) for ln in lines)
    html = (tmp_path / "c" / "report.html").read_text()
    assert card in html and html.count("<img") == 3
    md = (tmp_path / "c" / "report.md").read_text()
    assert "| shot | pad batch | oil temperature [degC] |" in md


def test_the_learned_values_come_back_inside_their_intervals(three):
    c = load_campaign(three)
    h = hall(3)
    learned = learn(c)
    u, est = learned.unknowns, learned.final
    truth = {
        **h.truth,
        "pad_stiffness [B1]": h.batches["B1"],
        "pad_stiffness [B2]": h.batches["B2"],
    }
    for name, value in truth.items():
        j = u.names.index(name)
        lo, hi = est.ci95()[j]
        assert lo <= value <= hi, (name, value, lo, hi)
        # and far narrower than before the shots
        assert est.std[j] < 0.5 * learned.history[0].std[j], name


def test_a_new_batch_learns_its_stiffness_and_keeps_the_others(three):
    learned = learn(load_campaign(three))
    u, (before, after) = learned.unknowns, learned.history[2:4]
    h = hall(3)
    b1, b2 = u.names.index("pad_stiffness [B1]"), u.names.index("pad_stiffness [B2]")
    # B2 was its prior until its first shot, then moves to its true rate
    assert before.mean[b2] == learned.history[0].mean[b2]
    prior_miss = abs(before.mean[b2] - h.batches["B2"])
    assert abs(after.mean[b2] - h.batches["B2"]) < 0.2 * prior_miss
    # B1's rate, learned from two shots, stays within its standard error
    assert abs(after.mean[b1] - before.mean[b1]) < before.std[b1]


def test_zero_shots_plan_from_the_prior(tmp_path, run_cli):
    h = hall(1)
    path = fire(h, tmp_path / "z", [15.0])
    raw = yaml.safe_load(path.read_text())
    raw["shots"] = []
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    code, out, err = run_cli("campaign", path, "--out", tmp_path / "c")
    assert code == 0, err
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert s["shots"] == [] and len(s["machine"]["history"]) == 1
    for v in s["machine"]["values"].values():
        assert v["value"] == v["prior"]["value"] and v["ci95"] == pytest.approx(v["prior"]["ci95"])
    assert "next shot: fire at" in out


def test_a_noise_free_shot_is_judged_as_its_simulation(tmp_path):
    """The measured shot's metrics are the model's own on the same run."""
    from shockopt.simulation.part import simulate_part

    h = hall(1, noise=0.0, filter=None)
    path = fire(h, tmp_path / "n", [14.8])
    c = load_campaign(path)
    metrics, verdict = judge_shot(c.problem.to_domain(), c.shots[0])
    pr = campaign_sim.true_problem(h, "B1", h.temperatures()[0], c.spec.shots[0].impact_velocity)
    sim = simulate_part(pr, campaign_sim._part(h), balance=False, limits=False)
    for key, tol in (("nrmse", 2e-4), ("peak_error", 2e-3), ("time_to_peak_error_s", 2e-5)):
        assert metrics[key] == pytest.approx(sim.metrics[key], abs=tol), key
    from shockopt.criteria import criteria_met

    assert verdict.criteria_met == criteria_met(pr, sim.metrics)


def test_a_second_run_reuses_the_learned_shots_and_a_changed_record_does_not(three, tmp_path):
    first = learn(load_campaign(three))
    again = learn(load_campaign(three))
    assert again.reused == 3 and again.evaluations == 0
    assert np.array_equal(again.final.mean, first.final.mean)
    copy = copied(three, tmp_path / "copy").parent
    rec = copy / "shot2.csv"
    lines = rec.read_text().splitlines()
    lines[200] = lines[200].replace(",", ",1", 1)  # one sample of shot 2 changed
    rec.write_text("\n".join(lines) + "\n")
    changed = learn(load_campaign(copy / "campaign.yaml"))
    assert changed.reused == 1 and changed.evaluations > 0


def test_tdms_shots_are_learned_as_their_csv_twins(three, tmp_path):
    copy = copied(three, tmp_path / "tdms").parent
    raw = yaml.safe_load((copy / "campaign.yaml").read_text())
    for s in raw["shots"]:
        d = np.loadtxt(copy / s["file"], delimiter=",", skiprows=1)
        names = (copy / s["file"]).read_text().splitlines()[0].split(",")
        tdms = Path(s["file"]).with_suffix(".tdms").name
        synthetic.write_tdms(copy / tdms, {n: d[:, i] for i, n in enumerate(names)})
        s.update(file=tdms, group="shock")
    (copy / "campaign.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    a, b = learn(load_campaign(three)), learn(load_campaign(copy / "campaign.yaml"))
    # the same within the updates' stopping rule (a step under STEP_SHARE of a standard
    # error): the TDMS's waveform clock and the CSV's printed times differ in round-off
    from shockopt.jobs.campaign import STEP_SHARE

    assert np.all(np.abs(a.final.mean - b.final.mean) <= 2 * STEP_SHARE * a.final.std)


MUTABLE = {
    "plan_samples": st.one_of(st.integers(-5, 7), st.integers(4097, 10**6), st.text(max_size=4)),
    "fit": st.lists(
        st.sampled_from(["consistency", "viscosity", "impact_velocity", "pad_damping"]), max_size=3
    ),
    "next.impact_velocity.min": st.one_of(
        st.floats(-50, 40), st.sampled_from(["fast", "12 kg", "-3 m/s"])
    ),
    "next.oil_temperature": st.one_of(st.floats(-400, 400), st.sampled_from(["hot", "40 m/s"])),
    "next.pad_batch": st.one_of(st.integers(), st.none()),
    "pad_batches.B3.rel_std": st.one_of(st.floats(-2, 2), st.sampled_from(["3 %", "120 %", "x"])),
    "shots.0.impact_velocity": st.one_of(st.floats(-10, 200), st.sampled_from(["14 m/s", "14 s"])),
    "shots.0.file": st.sampled_from(["missing.csv", "", "shot2.csv"]),
    "part": st.sampled_from(["nope.csv", "shot1.csv"]),
}


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(key=st.sampled_from(sorted(MUTABLE)), data=st.data())
def test_any_bad_value_is_one_message_naming_the_file_and_key(three, tmp_path_factory, key, data):
    """A value changed anywhere: the file reads, or one ProblemError names the file and
    the key (or the file it points to) and what is allowed."""
    value = data.draw(MUTABLE[key])
    path = copied(three, tmp_path_factory.mktemp("bad") / "c")
    raw = yaml.safe_load(path.read_text())
    node, *parts = key.split(".")
    target = raw
    for p in [node, *parts][:-1]:
        target = target[int(p)] if p.isdigit() else target[p]
    last = [node, *parts][-1]
    target[int(last) if last.isdigit() else last] = value
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    try:
        load_campaign(path)
    except ProblemError as e:
        message = str(e)
        assert "\n" not in message.strip() and str(path) in message, message
        named = [node, *(p for p in parts if not p.isdigit())][-1]
        pointed = str(value) if isinstance(value, str) and value else "\0"
        assert named in message or pointed in message, message


def test_a_bad_campaign_file_exits_2_with_one_line_and_keeps_the_earlier_result(
    three, tmp_path, run_cli
):
    out = tmp_path / "c"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    bad = copied(three, tmp_path / "bad")
    raw = yaml.safe_load(bad.read_text())
    raw["next"]["impact_velocity"] = {"min": "17 m/s", "max": "12 m/s"}
    bad.write_text(yaml.safe_dump(raw, sort_keys=False))
    code, _, err = run_cli("campaign", bad, "--out", out)
    assert code == 2 and "next.impact_velocity" in err and "min < max" in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert (out / "summary.json").read_text() == "{}"


def test_ctrl_c_while_learning_stops_within_a_second(three, tmp_path):
    from test_interrupts import interrupt_after, start

    out = tmp_path / "c"
    proc = start("campaign", three, "--out", out)
    elapsed, _, err = interrupt_after(proc, 4.0)
    assert proc.returncode == 130 and elapsed < 1.0, (elapsed, err)
    assert "Traceback" not in err and not out.exists()


def test_the_docs_table_is_the_shipped_demo():
    """docs/campaign.md's table is written from results/campaign/demo.json."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("demo", ROOT / "benchmarks" / "campaign_demo.py")
    demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(demo)
    rows = json.loads((ROOT / "results" / "campaign" / "demo.json").read_text())["rows"]
    page = (ROOT / "docs" / "campaign.md").read_text()
    shown = page.split(demo.BEGIN)[1].split(demo.END)[0].strip()
    assert shown == demo.docs_block(rows), "run benchmarks/campaign_demo.py --docs"


@pytest.mark.slow
def test_the_planner_meets_as_often_as_the_oracle_and_more_than_fixed_or_chart(tmp_path):
    """The synthetic hall of docs/campaign.md (three seeds of 10 shots, from the third):
    the planner meets at least 95 % of the oracle's meeting shots, and more than the
    fixed-velocity and the operating chart's campaigns."""
    met = {}
    for seed in (0, 1, 2):
        h = campaign_sim.reference_hall(ROOT, seed=seed, shots=10)
        for policy in ("planner", "fixed", "chart", "oracle"):
            fired = campaign_sim.run(h, policy, tmp_path / f"{seed}{policy}")
            met[policy] = met.get(policy, 0) + sum(f.met for f in fired[2:])
    assert met["planner"] >= 0.95 * met["oracle"], met
    assert met["planner"] > max(met["fixed"], met["chart"]), met


@pytest.mark.slow
def test_a_shot_the_learned_model_cannot_explain_is_named(three, tmp_path, run_cli):
    """A shot logged with a wrong velocity (18 m/s for 14.5): the terminal and the report
    say that the model does not explain it, by how much against the record's noise."""
    copy = copied(three, tmp_path / "wrong").parent
    raw = yaml.safe_load((copy / "campaign.yaml").read_text())
    raw["shots"][0]["impact_velocity"] = "18 m/s"
    (copy / "campaign.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    code, out, err = run_cli("campaign", copy / "campaign.yaml", "--out", tmp_path / "c")
    assert code == 0, err
    warned = [ln for ln in out.splitlines() if ln.startswith("warning: shot1.csv: the learned")]
    assert len(warned) == 1 and "times the record's noise" in warned[0]
    s = json.loads((tmp_path / "c" / "summary.json").read_text())
    assert s["shots"][0]["misfit_sentence"] and not any(
        sh["misfit_sentence"] for sh in s["shots"][1:]
    )
    assert "Warning: shot1.csv" in (tmp_path / "c" / "report.html").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("phi, filt", [(0.8, "CFC1000"), (0.0, None)], ids=["coloured", "white"])
def test_the_learned_intervals_hold_on_filtered_coloured_records(tmp_path, phi, filt):
    """One shot of batch B1, coloured noise (AR(1), phi 0.8) through CFC1000, and white
    noise unfiltered, 8 seeds each: the truth's Mahalanobis distances under the learned
    covariance sum like chi^2 with 3 x 8 degrees of freedom (below its 99.9 % point): the
    intervals are honest on filtered, coloured records and on plain CSV ones."""
    from scipy.stats import chi2

    total, dof = 0.0, 0
    for seed in range(8):
        h = replace(hall(1, phi=phi, filter=filt), seed=seed)
        c = load_campaign(fire(h, tmp_path / f"s{seed}", [14.6]))
        learned = learn(c, cached=False)
        u, est = learned.unknowns, learned.final
        truth = {**h.truth, "pad_stiffness [B1]": h.batches["B1"]}
        j = [u.names.index(n) for n in truth]
        d = est.mean[j] - np.array(list(truth.values()))
        total += float(d @ np.linalg.solve(est.cov[np.ix_(j, j)], d))
        dof += len(j)
    assert total <= chi2.ppf(0.999, dof), (total, dof)


@pytest.mark.slow
def test_the_last_lever_is_a_second_cut_for_the_learned_machine(three):
    """When no velocity, oil temperature or batch reaches 80 %, the advice designs a
    second cut of the part (design.recut_of) for the learned machine: its verified verdict
    said, or, when the solve does not converge, its diagnosis (never a result).  On this
    part the profile transcription's recut stalls (IPOPT's iterations run out): the
    advice says so with the iterations."""
    from shockopt.jobs.campaign_advice import recut_lever

    c = load_campaign(three)
    lever = recut_lever(c, learn(c).final)
    assert lever["lever"] == "recut"
    if "nrmse" in lever:
        assert "a second cut of the part for the learned machine" in lever["sentence"]
        assert ("MEETS" in lever["sentence"]) == lever["met"]
    else:
        assert not lever["met"] and "could not be designed" in lever["sentence"]
        assert "iterations" in lever["sentence"], lever


def test_ctrl_c_while_planning_on_both_cores_leaves_no_worker(three, tmp_path):
    """Ctrl-C once the plan's draws run on forked workers: exit 130 within a second, no
    folder, and no worker left behind."""
    import select
    import signal
    import time

    from test_interrupts import processes_mentioning, start

    out = tmp_path / "c"
    proc = start("campaign", three, "--out", out)
    seen, deadline, buf = False, time.monotonic() + 120, ""
    while not seen and time.monotonic() < deadline and proc.poll() is None:
        ready, _, _ = select.select([proc.stderr], [], [], 1.0)
        if ready:
            line = proc.stderr.readline()
            buf += line
            seen = "planning, draw" in line
    assert seen, buf
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 130 and time.monotonic() - t0 < 1.0, err
    assert "Traceback" not in err and not out.exists()
    time.sleep(0.5)
    assert processes_mentioning(str(out)) == []
