"""check's peak line: the machine as modelled (column, kinetic loss, pad) bounds the peak
before any solve (shockopt.optimal.peak_bound)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from shockopt.config.schema import load_problem
from shockopt.optimal.attainability import check_peak
from shockopt.optimal.peak_bound import best_peak_error, latest_peak_delay

ROOT = Path(__file__).resolve().parent.parent


def test_check_warns_that_the_machines_peak_band_is_not_attainable_and_names_a_column(run_cli):
    code, out, _ = run_cli("check", ROOT / "problems" / "machine.yaml")
    assert code == 0  # a warning: the design still runs
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("peak:"))
    assert "WARNING: NOT ATTAINABLE" in line
    best = float(re.search(r"best peak error about ([-+\d.]+) %", line).group(1))
    # the design reaches -18.6 % (results/machine/design): the estimate within 5 points,
    # and a bound (no part beats it)
    import json

    s = json.loads((ROOT / "results/machine/design/summary.json").read_text())
    reached = s["verified"]["peak_error"] * 100
    assert abs(best - reached) <= 5 and best >= reached
    fix = out.splitlines()[
        out.splitlines().index(next(ln for ln in out.splitlines() if "peak:" in ln)) + 1
    ]
    assert re.search(r"a column of at most [\d.]+ mm \(model.oil_column now 120 mm\)", fix), fix


def test_check_of_the_reference_is_unchanged_attainable(run_cli):
    code, out, _ = run_cli("check", ROOT / "problems" / "reference.yaml")
    assert code == 0
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("peak:"))
    assert line.strip().startswith("peak: ok:")
    assert "FAILS" not in out and "WARNING" not in out


def test_the_latest_peak_is_the_delay_of_the_nrmse_bound_or_the_time_to_peak_bound():
    import numpy as np

    from shockopt.simulation.metrics import nrmse

    pr = load_problem(ROOT / "problems" / "machine.yaml").to_domain()
    d = latest_peak_delay(pr)
    c = pr.curve
    t = np.linspace(0, c.duration, 4000)
    at = nrmse(c, t, c.force(np.clip(t - d, 0, None)) * (t >= d))
    assert at == pytest.approx(pr.acceptance["nrmse"], rel=1e-3)
    tol = load_problem(ROOT / "problems" / "tolerance.yaml").to_domain()
    assert latest_peak_delay(tol) <= tol.acceptance["time_to_peak_error"]


def test_the_named_column_reaches_the_band_and_a_longer_one_does_not():
    """The column the check names is the bisection's: the bound reaches the aimed band
    there, and not at a column 5 % longer (the band is closed, not loose)."""
    pr = load_problem(ROOT / "problems" / "machine.yaml").to_domain()
    chk = check_peak(pr, {})
    L = float(re.search(r"a column of at most ([\d.]+) mm", chk.fix).group(1)) * 1e-3
    band = pr.acceptance["peak_error"] * (1 - pr.design.margin)
    assert best_peak_error(pr, {"oil_column": L}) >= -band - 2e-3
    assert best_peak_error(pr, {"oil_column": 1.05 * L}) < -band


@pytest.mark.slow
def test_a_design_with_the_named_column_holds_the_peak_band(tmp_path, run_cli):
    """The machine with the column the check names designs a part whose peak is inside
    the acceptance's band (the bound's promise, checked by the solve)."""
    import json

    import yaml

    pr = load_problem(ROOT / "problems" / "machine.yaml").to_domain()
    chk = check_peak(pr, {})
    L = re.search(r"a column of at most ([\d.]+) mm", chk.fix).group(1)
    raw = yaml.safe_load((ROOT / "problems" / "machine.yaml").read_text())
    raw["model"]["oil_column"] = f"{L} mm"
    if "target" in raw and isinstance(raw["target"], dict) and "file" in raw["target"]:
        raw["target"]["file"] = str(ROOT / "problems" / raw["target"]["file"])
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(raw))
    code, _, err = run_cli("design", path, "--no-pdf", "--quiet", "--out", tmp_path / "d")
    s = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert abs(s["verified"]["peak_error"]) <= pr.acceptance["peak_error"], s["verified"]


@pytest.mark.slow
def test_a_free_column_designs_a_part_and_a_column_that_meet(tmp_path, run_cli):
    """machine.yaml with design.free.oil_column in 40-120 mm: exit 0 (the acceptance met),
    the stroke within the chosen column less its margin, an independent simulation of the
    part at that column agrees within 0.2 point, and the report gives the column."""
    import json

    import yaml

    raw = yaml.safe_load((ROOT / "problems" / "machine.yaml").read_text())
    raw.setdefault("design", {})["free"] = {"oil_column": {"min": "40 mm", "max": "120 mm"}}
    path = tmp_path / "free.yaml"
    path.write_text(yaml.safe_dump(raw))
    code, _, err = run_cli("design", path, "--no-pdf", "--quiet", "--out", tmp_path / "d")
    assert code == 0, err
    s = json.loads((tmp_path / "d" / "summary.json").read_text())
    L = s["free_parameters"]["oil_column_m"]
    assert s["limits"]["column_stroke"]["ok"] and s["verified"]["max_stroke_m"] <= L - 0.01 + 1e-4
    assert (
        f"free parameter oil_column = {L * 1e3:.6g} mm"
        in (tmp_path / "d" / "report.md").read_text()
    )
    # report.html's free-parameter table: the column, its bounds and which one is active
    html = (tmp_path / "d" / "report.html").read_text()
    table = html[html.index('id="free-parameters"') :]
    row = table[table.index("<td>oil column at stroke 0</td>") :].split("</tr>")[0]
    cells = re.findall(r"<td>([^<]*)</td>", row)
    bound = s["free_parameter_bounds"]["oil_column"]["at"]
    assert cells == [
        "oil column at stroke 0",
        f"{L * 1e3:.6g} mm",
        "40 mm",
        "120 mm",
        bound or "none",
    ]
    raw["model"]["oil_column"] = L
    raw["design"].pop("free")
    raw["design"]["stroke_limit"] = L - 0.005  # the chamber of that column (the model's rule)
    again = tmp_path / "chosen.yaml"
    again.write_text(yaml.safe_dump(raw))
    out = tmp_path / "sim"
    code, _, err = run_cli(
        "simulate", again, "--profile", tmp_path / "d" / "profile.csv", "--out", out
    )
    sim = json.loads((out / "summary.json").read_text())["match"]
    assert abs(sim["nrmse"] - s["verified"]["nrmse"]) * 100 <= 0.2
    assert abs(sim["peak_error"] - s["verified"]["peak_error"]) * 100 <= 0.2
