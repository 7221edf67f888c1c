"""The part as the workshop receives it: one machining table in report.md, report.html
and the drawing; a dimensioned DXF with the tolerance and a title block; the taper
limit held by the shipped designs; the first page says what limits a failing verdict."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import ezdxf
import numpy as np
import pytest

from shockopt.cli import main
from shockopt.output.advice import advice
from shockopt.output.machining import stations

ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def rebuilt(tmp_path_factory) -> Path:
    """The shipped reference design and its tolerance analysis, its report rebuilt."""
    base = tmp_path_factory.mktemp("part") / "reference"
    shutil.copytree(ROOT / "results/reference/design", base / "design")
    shutil.copytree(ROOT / "results/reference/tolerance", base / "tolerance")
    assert main(["report", str(base / "design"), "--no-pdf"]) == 0
    return base / "design"


def md_rows(text: str) -> list[list[str]]:
    block = text[text.index("<!-- machining:begin -->") : text.index("<!-- machining:end -->")]
    lines = [ln for ln in block.splitlines() if ln.startswith("| ") and "---" not in ln]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[1:]]


def html_rows(text: str) -> list[list[str]]:
    table = re.search(r'<table id="machining">(.*?)</table>', text, flags=re.S).group(1)
    rows = re.findall(r"<tr>(.*?)</tr>", table, flags=re.S)[1:]
    return [[c.strip() for c in re.findall(r"<td>(.*?)</td>", r, flags=re.S)] for r in rows]


def test_report_md_and_html_show_one_machining_table(rebuilt):
    md = md_rows((rebuilt / "report.md").read_text())
    html = html_rows((rebuilt / "report.html").read_text())
    assert md == html and len(md) > 10
    stations_mm = [float(r[0]) for r in md]
    assert stations_mm == sorted(set(stations_mm))  # each station once, in order
    assert stations_mm[-1] == pytest.approx(100.0)  # the land, out to the stroke limit
    assert "end of the land" in md[-1][4] and any("the land begins" in r[4] for r in md)
    summary = json.loads((rebuilt.parent / "tolerance/summary.json").read_text())
    lo, hi = summary["machining"]["diameter_m"]
    assert md[0][3] == f"{lo * 1e3:+.3f} / {hi * 1e3:+.3f}"  # the tolerance analysis' band
    # the diameters are the profile's, at 1 um
    prof = np.loadtxt(rebuilt / "profile.csv", delimiter=",", skiprows=1)
    for r in md:
        d = np.interp(float(r[0]) * 1e-3, prof[:, 0], prof[:, 2]) * 1e3
        assert float(r[2]) == pytest.approx(d, abs=1e-3)


def dimension_texts(msp) -> list[tuple[object, str]]:
    """(dimension, the text a CAD viewer draws for it: its block's MTEXT, plain)."""
    out = []
    for dim in msp.query("DIMENSION"):
        texts = [e.plain_text() for e in dim.get_geometry_block() if e.dxftype() == "MTEXT"]
        assert len(texts) == 1, texts
        out.append((dim, texts[0]))
    return out


def test_every_dimension_reads_as_the_machining_table(rebuilt):
    """The text drawn for every dimension is its measurement (DIMLFAC 1, or 1/k in the
    detail view) and the machining table's value to its decimals: a station's position
    from datum A, or a diameter (with the tolerance band); every key station is
    dimensioned, and the station table on the sheet is the machining table."""
    from shockopt.output.machining import key_stations

    doc = ezdxf.readfile(rebuilt / "shaft.dxf")
    assert doc.header["$INSUNITS"] == 4  # mm
    msp = doc.modelspace()
    md = md_rows((rebuilt / "report.md").read_text())
    stations_mm, diameters = {r[0] for r in md}, {r[2] for r in md}
    tol = json.loads((rebuilt.parent / "tolerance/summary.json").read_text())["machining"]
    lo, hi = tol["diameter_m"]
    shown_positions = []
    for dim, text in dimension_texts(msp):
        factor = dim.override().get("dimlfac") or dim.get_dim_style().dxf.dimlfac
        measured = dim.get_measurement()
        if dim.dimtype == 6 and dim.dxf.dimtype & 64:  # an ordinate in x: a position
            value = f"{abs(measured[0]) * factor:.3f}"
            assert text == value and value in stations_mm, (text, value)
            shown_positions.append(value)
            continue
        if dim.dimtype == 6:  # an ordinate in y: a diameter (DIMLFAC 2/k)
            measured = measured[1]
        value = f"{abs(measured) * factor:.3f}"
        number = re.match(r"Ø(\d+\.\d+)", text)
        assert number and number.group(1) == value and value in diameters, (text, value)
        if dim.dimtype == 0:  # the main view's diameters carry the tolerance band
            assert text.endswith(f"{hi * 1e3:+.3f}^{lo * 1e3:+.3f}"), text
    prof = np.loadtxt(rebuilt / "profile.csv", delimiter=",", skiprows=1)
    summary = json.loads((rebuilt / "summary.json").read_text())
    key = key_stations(prof[:, 0], prof[:, 1], summary["profile_reached_stroke_m"])
    assert {f"{k * 1e3:.3f}" for k in key} <= set(shown_positions)
    texts = [t.dxf.text for t in msp.query("TEXT")]
    table = list(zip(texts, texts[1:], strict=False))
    for r in md:  # each row drawn as (station, diameter)
        assert (r[0], r[2]) in table, r
    sha = __import__("hashlib").sha256((rebuilt / "profile.csv").read_bytes()).hexdigest()
    joined = " ".join(texts)
    for word in ("DATUM A", "CORE SHAFT: reference", "shockopt", sha, "UNITS: mm", "DETAIL B",
                 f"{lo * 1e3:+.3f} / {hi * 1e3:+.3f} mm", "date: 20"):  # fmt: skip
        assert word in joined, word


@pytest.fixture(scope="module", params=["reference", "robust", "codesign"])
def drawn(request, tmp_path_factory) -> Path:
    """A shipped design's drawing, made again by its report."""
    base = tmp_path_factory.mktemp("drawn") / "design"
    shutil.copytree(ROOT / f"results/{request.param}/design", base)
    assert main(["report", str(base), "--no-pdf"]) == 0
    return base


def test_no_two_texts_of_the_drawing_overlap(drawn):
    """The drawing rendered as a CAD viewer does (ezdxf.addons.drawing): the box of every
    text drawn, those in the dimensions included, overlaps no other's (the reference,
    the robust part with its 0.6 mm collar at the entry, the co-design)."""
    from ezdxf.addons.drawing import Frontend, RenderContext
    from ezdxf.addons.drawing.recorder import Recorder

    recorder = Recorder()

    class TextBoxes(Frontend):
        boxes: list = []

        def _boxed(self, draw, entity, properties):
            n = len(recorder.records)
            draw(entity, properties)
            new = recorder.records[n:]
            if new:
                box = new[0].bbox()
                for rec in new[1:]:
                    box.extend(rec.bbox())
                self.boxes.append((entity.dxftype(), box))

        def draw_text_entity(self, entity, properties):
            self._boxed(super().draw_text_entity, entity, properties)

        def draw_mtext_entity(self, entity, properties):
            self._boxed(super().draw_mtext_entity, entity, properties)

    doc = ezdxf.readfile(drawn / "shaft.dxf")
    front = TextBoxes(RenderContext(doc), recorder)
    front.boxes = []
    front.draw_layout(doc.modelspace())
    boxes = front.boxes
    assert len(boxes) > 60  # the table, the dimensions, the notes, the title
    for i, (_, a) in enumerate(boxes):
        for _, b in boxes[i + 1 :]:
            overlap = (
                min(a.extmax.x, b.extmax.x) - max(a.extmin.x, b.extmin.x),
                min(a.extmax.y, b.extmax.y) - max(a.extmin.y, b.extmin.y),
            )
            assert min(overlap) <= 0, (a, b)


def test_stations_are_each_once_to_a_micrometre():
    s = np.array([0.0, 0.0101, 0.0201, 0.05, 0.1])
    h = np.array([1.0, 0.9, 1.1, 1.1, 1.1]) * 1e-3
    pos = stations(s, h, 0.05)
    assert np.all(np.diff(pos) > 0) and pos[-1] == pytest.approx(0.1)
    assert 0.0101 in np.round(pos, 6)  # the turning point, between two whole millimetres


@pytest.mark.parametrize("folder", ["results/reference/design", "results/codesign/design"])
def test_the_shipped_designs_hold_the_default_taper_limit(folder):
    s = json.loads((ROOT / folder / "summary.json").read_text())
    taper = s["limits"]["taper"]
    assert taper["limit"] == 0.5 and taper["ok"] and taper["value"] <= 0.5 * 1.001
    prof = np.loadtxt(ROOT / folder / "profile.csv", delimiter=",", skiprows=1)
    assert np.max(np.abs(np.diff(prof[:, 1]) / np.diff(prof[:, 0]))) == pytest.approx(
        taper["value"]
    )


def test_the_taper_is_on_page_one():
    html = (ROOT / "results/reference/design/report.html").read_text()
    criteria = re.search(r'<table id="criteria">(.*?)</table>', html, flags=re.S).group(1)
    assert "taper" in criteria and "0.5 mm/mm" in criteria


def test_a_failing_verdict_says_what_limits_it():
    """The robust part: soft-pad scenarios peak low (the shipped summary)."""
    s = json.loads((ROOT / "results/robust/design/summary.json").read_text())
    from shockopt.output.document import verdict

    ok, criteria = verdict(s)
    lines = advice(s, criteria)
    low = [r for r in s["scenarios"] if r["verified"]["peak_error"] < -0.10]
    if ok:
        assert lines == []
        return
    assert low and any("peak" in a and "low" in a and "stiffer pad" in a for a in lines)
    assert any(f"{len(low)} scenarios" in a for a in lines)
    shared = set.intersection(*(set(re.findall(r"\S+ x[0-9.]+", r["name"])) for r in low))
    for factor in shared:  # what the failing scenarios share is named
        assert any(factor in a for a in lines)


def test_a_passing_verdict_needs_no_advice():
    s = json.loads((ROOT / "results/reference/design/summary.json").read_text())
    from shockopt.output.document import verdict

    ok, criteria = verdict(s)
    assert ok and advice(s, criteria) == []


def test_the_html_scenario_table_has_each_shots_impact_velocity():
    html = (ROOT / "results/robust/design/report.html").read_text()
    table = re.search(r'<table id="scenarios">(.*?)</table>', html, flags=re.S).group(1)
    assert "this shot [m/s]" in table
    s = json.loads((ROOT / "results/robust/design/summary.json").read_text())
    for r in s["scenarios"]:
        assert f"{r['per_shot']['impact_velocity']:.4g}" in table


def test_one_shots_low_peak_is_said_as_its_value():
    """machine.yaml's part (one shot, 18.6 % low): the sentence gives its value, not a
    range of one ("18.6-18.6 %")."""
    s = json.loads((ROOT / "results/machine/design/summary.json").read_text())
    from shockopt.output.document import verdict

    ok, criteria = verdict(s)
    shown = f"{abs(s['verified']['peak_error']) * 100:.1f} % low"
    lines = advice(s, criteria)
    assert not ok and any(f"the nominal shot peak {shown}" in a for a in lines), lines
    assert not any(re.search(r"(\d+\.\d)-\1 %", a) for a in lines), lines
