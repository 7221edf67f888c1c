"""The report document (issue 12): the SRS against an independent integration, the DXF
read back, the verdict, and the HTML and PDF as a browser shows them."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from shockopt.config.schema import Problem
from shockopt.output.document import verdict
from shockopt.output.pdf import browser, headless
from shockopt.simulation.srs import frequencies, srs

ROOT = Path(__file__).resolve().parent.parent


def test_srs_is_the_peak_response_of_an_independently_integrated_oscillator():
    """The breech target as base acceleration of an oscillator (Q = 10): the ramp-invariant
    filter's maximax response equals scipy's integration of z'' + 2 z w z' + w^2 z = -y
    (y linear between samples, free vibration after the pulse) to 0.1 %; far above the
    pulse's frequencies the response follows the input (SRS -> peak)."""
    c = Problem().to_domain().curve
    dt = 1e-5
    t = np.arange(0.0, c.duration + dt / 2, dt)
    y = c.force(t)
    for f in (50.0, 400.0, 3000.0):
        w, z = 2 * np.pi * f, 0.05
        end = c.duration + 2.0 / f

        def rhs(tt, u, w=w, z=z):
            return [u[1], -np.interp(tt, t, y, right=0.0) - 2 * z * w * u[1] - w * w * u[0]]

        sol = solve_ivp(rhs, (0, end), [0, 0], max_step=dt / 4, rtol=1e-10, atol=1e-6)
        absolute = np.abs(2 * z * w * sol.y[1] + w * w * sol.y[0])
        assert srs(t, y, [f])[0] == pytest.approx(absolute.max(), rel=1e-3), f
    assert srs(t, y, [20e3])[0] == pytest.approx(c.peak, rel=0.01)
    with pytest.raises(ValueError, match="uniformly"):
        srs(np.array([0, 1e-5, 3e-5]), np.zeros(3), [100.0])
    assert frequencies(10, 80, 1).tolist() == [10, 20, 40, 80]


def test_the_srs_free_vibration_in_closed_form_is_the_filter_run_on_zeros():
    """After the record the response is the free vibration: its closed form gives the
    same maximax as running the filter on two periods of zeros, at 10 Hz (where the
    largest response comes after a 10 ms pulse) and above."""
    c = Problem().to_domain().curve
    dt = 1e-5
    t = np.arange(0.0, c.duration + dt / 2, dt)
    y = c.force(t)
    f = frequencies(10, 1000, 3)
    padded = np.concatenate([y, np.zeros(int(2 / (f[0] * dt)) + 10)])
    tp = np.arange(len(padded)) * dt
    assert srs(t, y, f) == pytest.approx(srs(tp, padded, f, residual_periods=0.0), rel=1e-9)
    # the free vibration matters: without it the 10 Hz response is 45 % lower
    assert srs(t, y, f[:1], residual_periods=0.0)[0] < 0.6 * srs(t, y, f[:1])[0]


def test_the_drawing_is_the_profile_in_millimetres(tmp_path):
    """shaft.dxf read back: both flanks are (s, +-d/2) of the profile in mm, units mm,
    the datum and the stroke direction are marked."""
    ezdxf = pytest.importorskip("ezdxf")
    from shockopt.output.drawing import shaft_dxf

    s = np.linspace(0, 0.05, 11)
    d = 0.3 + 0.002 * np.sin(60 * s)
    path = tmp_path / "shaft.dxf"
    shaft_dxf(path, s, d, ["CORE SHAFT: test"], list(zip(s, d, strict=True)), [s[0], s[-1]])
    doc = ezdxf.readfile(path)
    assert doc.header["$INSUNITS"] == 4
    flanks = [
        e for e in doc.modelspace() if e.dxftype() == "LWPOLYLINE" and e.dxf.layer == "OUTLINE"
    ]
    pts = [np.array([p[:2] for p in e.get_points()]) for e in flanks]
    assert np.allclose(pts[0], np.column_stack([s * 1e3, d * 500]))
    assert np.allclose(pts[1], np.column_stack([s * 1e3, -d * 500]))
    texts = " ".join(e.dxf.text for e in doc.modelspace() if e.dxftype() == "TEXT")
    assert "DATUM A" in texts and "STROKE DIRECTION" in texts and "CORE SHAFT: test" in texts


def _summary(nrmse=0.04, peak=-0.05, pressure_ok=True, corridor=None, excursion=None):
    return {
        "acceptance": {"nrmse": 0.06, "peak_error": 0.10, "time_to_peak_error": None,
                       "corridor": corridor},
        "verified": {"nrmse": nrmse, "peak_error": peak, "time_to_peak_error_s": 1e-4,
                     "corridor_excursion": excursion},
        "limits": {"chamber_pressure": {"value": 2e8, "limit": 2.5e8, "kind": "max",
                                        "margin": 0.2, "ok": pressure_ok},
                   "taper": {"value": 1.0, "limit": None, "kind": "max", "margin": None,
                             "ok": True}},
    }  # fmt: skip


def test_a_part_for_several_scenarios_must_meet_the_criteria_in_each():
    s = _summary()
    s["scenarios"] = [
        {"name": "K x0.9", "verified": {"nrmse": 0.05, "peak_error": -0.14,
                                        "time_to_peak_error_s": 0.0}, "limit_violations": []},
        {"name": "K x1.1", "verified": {"nrmse": 0.05, "peak_error": -0.02,
                                        "time_to_peak_error_s": 0.0}, "limit_violations": []},
    ]  # fmt: skip
    ok, rows = verdict(s)
    assert not ok and [r["what"] for r in rows if r["ok"] is False] == ["scenario K x0.9"]


@pytest.mark.parametrize(
    "kw,failing",
    [({}, []), ({"nrmse": 0.07}, ["nrmse"]), ({"peak": 0.11}, ["peak error"]),
     ({"pressure_ok": False}, ["peak chamber pressure"]),
     ({"corridor": "+-10 % of the peak", "excursion": 0.01}, ["corridor"]),
     ({"corridor": "+-10 % of the peak", "excursion": 0.0}, [])],
)  # fmt: skip
def test_the_verdict_names_every_criterion_that_fails(kw, failing):
    ok, rows = verdict(_summary(**kw))
    assert ok == (not failing)
    assert [r["what"] for r in rows if r["ok"] is False] == failing
    taper = [r for r in rows if "taper" in r["what"]]  # no limit set: shown, not judged
    assert [r["ok"] for r in taper] == [None] and "not held" in taper[0]["required"]


def test_page_one_shows_the_profile_parts_taper_as_not_held(tmp_path, run_cli):
    """The robust part (profile transcription, no taper limit) MEETS, and page one says
    its taper is not held, with the part's true maximum |dh/ds|: summary.json's value is
    within 1 % of the steepest chord of profile.csv, read here independently."""
    folder = tmp_path / "robust"
    shutil.copytree(ROOT / "results" / "robust" / "design", folder)
    code, _, _ = run_cli("report", folder, "--no-pdf")
    assert code == 0
    html = (folder / "report.html").read_text()
    page = re.sub(r"<[^>]+>", " ", html[html.find('id="verdict"') : html.find("Criteria:")])
    assert "MEETS" in page and "DOES NOT MEET" not in page
    shown = r"maximum taper \|dh/ds\|\s+not held[^\n]*\s+([\d.]+) mm/mm\s+-\s+not held"
    row = re.search(shown, page)
    assert row, page
    s, h = np.loadtxt(folder / "profile.csv", delimiter=",", skiprows=1, usecols=(0, 1)).T
    steepest = np.max(np.abs(np.diff(h) / np.diff(s)))
    taper = json.loads((folder / "summary.json").read_text())["limits"]["taper"]["value"]
    assert taper == pytest.approx(steepest, rel=0.01)
    assert float(row.group(1)) == pytest.approx(steepest, rel=0.01)


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """The reference design, written by the command (its report included)."""
    from shockopt.cli import main

    out = tmp_path_factory.mktemp("doc") / "design"
    assert main(["design", "--out", str(out)]) == 0
    return out


def test_the_html_report_in_a_real_browser(designed, tmp_path):
    """Headless Chromium opens report.html: every figure decoded (force, SRS, states,
    gap), the verdict and the
    key numbers of summary.json on the page, a screenshot that is not blank."""
    if browser() is None:
        pytest.skip("Chromium is not installed (Debian: apt-get install chromium)")
    summary = json.loads((designed / "summary.json").read_text())
    uri = (designed / "report.html").resolve().as_uri()
    dom = headless(["--virtual-time-budget=5000", "--dump-dom", uri]).stdout
    loaded = re.search(r'data-figures-loaded="(\d+)/(\d+)"', dom)
    assert loaded and loaded.group(1) == loaded.group(2) and int(loaded.group(2)) >= 4, loaded
    nrmse = f"{summary['verified']['nrmse'] * 100:.2f} %"
    assert "MEETS the acceptance criteria" in dom and nrmse in dom
    assert f"{summary['verified']['peak_error'] * 100:+.2f} %" in dom
    shot = tmp_path / "page.png"
    headless(["--window-size=1000,1400", "--hide-scrollbars", f"--screenshot={shot}", uri])
    from PIL import Image

    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    assert img.shape == (1400, 1000) and img.std() > 20  # text and a plot, not blank


def test_the_pdf_pages_as_a_reader_sees_them(designed, tmp_path):
    """report.pdf (Chromium's print) rendered to PNG pages by pdftoppm: several pages,
    none blank; its text (pdftotext) has the verdict and the verified nrmse."""
    if browser() is None or shutil.which("pdftoppm") is None:
        pytest.skip("Chromium or poppler-utils (pdftoppm) is not installed")
    from PIL import Image

    pdf = designed / "report.pdf"
    subprocess.run(["pdftoppm", "-png", "-r", "40", str(pdf), str(tmp_path / "p")], check=True)
    pages = sorted(tmp_path.glob("p-*.png"))
    assert len(pages) >= 4
    for page in pages:
        assert np.asarray(Image.open(page).convert("L"), dtype=float).std() > 5, page
    text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True, text=True).stdout
    summary = json.loads((designed / "summary.json").read_text())
    assert "MEETS the acceptance criteria" in text
    assert f"{summary['verified']['nrmse'] * 100:.2f} %" in text


def test_report_builds_the_same_document_from_the_folder(designed, run_cli):
    """``shockopt report DIR`` from the folder's files alone: the same HTML as the design
    wrote; a folder that is not a design is named, exit 2, nothing written."""
    before = (designed / "report.html").read_text()
    code, out, _ = run_cli("report", designed, "--no-pdf")
    assert code == 0 and "report.html" in out
    assert (designed / "report.html").read_text() == before
    code, _, err = run_cli("report", designed.parent)
    assert code == 2 and "not a design folder" in err and "summary.json" in err


def test_version(run_cli, capsys):
    with pytest.raises(SystemExit) as e:
        run_cli("--version")
    assert e.value.code == 0 and re.match(r"shockopt \d+\.\d+", capsys.readouterr().out)


def test_a_part_of_yours_is_verified_beside_the_design(tmp_path, run_cli):
    """``design --compare PROFILE.csv``: the shipped reference part given back as "yours"
    verifies at the shipped design's own nrmse (the same part, the same values; its CSV
    rounds to 9 digits) and appears among the candidates of the report; a missing file
    is named as --compare before any solve."""
    shipped = ROOT / "results" / "reference" / "design"
    out = tmp_path / "d"
    code, _, err = run_cli("design", "--compare", shipped / "profile.csv", "--out", out,
                           "--quiet", "--no-pdf")  # fmt: skip
    assert code == 0, err
    s = json.loads((out / "summary.json").read_text())
    mine = json.loads((shipped / "summary.json").read_text())["verified"]["nrmse"]
    assert s["compared"]["verified"]["nrmse"] == pytest.approx(mine, abs=1e-6)
    assert s["compared"]["limit_violations"] == []
    assert "profile.csv, verified" in (out / "report.html").read_text()
    code, out_, err = run_cli("design", "--compare", tmp_path / "nope.csv", "--out", out)
    assert code == 2 and "--compare" in err and "not found" in err and "solving" not in out_


def test_report_md_says_what_summary_json_says(designed):
    """report.md is rendered from summary.json: its verdict, every criterion's value and
    margin, every limit's value in its unit and the verified fit are the file's."""
    from shockopt.quantities import BY_KEY

    summary = json.loads((designed / "summary.json").read_text())
    md = (designed / "report.md").read_text()
    assert "**Verdict: MEETS every acceptance criterion and design limit.**" in md
    for c in summary["verdict"]["criteria"]:
        assert f"| {c['shown_value']} | {c['shown_margin']} | yes |" in md, c["key"]
    for key, lim in summary["limits"].items():
        q = BY_KEY[key]
        assert f"| {lim['value'] * q.factor:.4g} {q.unit} |" in md, key
    fit = [summary[k]["nrmse"] * 100 for k in ("predicted", "verified")]
    assert "| nrmse [% of target peak] | {:.2f} | {:.2f} |".format(*fit) in md
    assert f"Total: {summary['iterations']} iterations" in md


def test_report_md_is_rendered_from_the_summary_it_is_given():
    """The same result with a summary whose verdict misses: report.md says DOES NOT MEET
    and names the miss (the template reads the summary, not the result)."""
    from shockopt.jobs.design import design
    from shockopt.output.report import report_for

    r = design(Problem(), baseline=False)
    summary = r.summary()
    assert "MEETS every acceptance" in report_for(r, summary)
    summary["verdict"] = {**summary["verdict"], "met": False, "missed": ["nrmse 9.99 %"]}
    assert "**Verdict: DOES NOT MEET** (nrmse 9.99 %)." in report_for(r, summary)
