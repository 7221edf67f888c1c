"""The design report as a document: report.html (self-contained: figures embedded, no
network at view time) and report.pdf (the same page printed by headless Chromium),
with srs.png/srs.csv (shock response spectra) and shaft.dxf (the workshop's drawing).

Built from the files of a design folder alone (summary.json, problem.json, target.csv,
trajectories.csv, predicted.csv, profile.csv and the plots; record.py), so ``shockopt
design`` and ``shockopt report DIR`` give the same document.  A tolerance analysis in
the sibling folder ``../tolerance`` is included when it was run on this folder's part
(the hash of its profile matches)."""

from __future__ import annotations

import base64
import csv
import json
from pathlib import Path

import numpy as np

from shockopt.criteria import verdict_of
from shockopt.output.pdf import print_pdf
from shockopt.quantities import BY_KEY, KEY_METRICS


def _csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(rows[0])}


def _img(path: Path) -> str | None:
    if not path.is_file():
        return None
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode()


def verdict(summary: dict) -> tuple[bool, list[dict]]:
    """Whether the verified run meets every acceptance criterion and design limit (and,
    for a part designed for several scenarios, in every scenario): summary.json's
    ``verdict`` (judged again by :mod:`shockopt.criteria` for a folder written before
    it had one), and one row per criterion (what, required, value, margin, ok)."""
    v = summary.get("verdict") or _judged_again(summary)
    return bool(v["met"]), criterion_rows(v) + _limit_rows(summary["limits"])


def criterion_rows(v: dict) -> list[dict]:
    """A verdict block's rows (what, required, value, margin, ok): each criterion, then
    each scenario of a part shared by several (which must meet them too)."""
    rows = [
        {
            "what": j["label"],
            "required": j["required"],
            "value": j["shown_value"],
            "margin": j["shown_margin"],
            "ok": j["ok"],
        }
        for j in v["criteria"]
    ]
    for sc in v["scenarios"]:
        rows.append(
            {
                "what": f"scenario {sc['name']}",
                "required": "the criteria above, limits",
                "value": ", ".join(j["shown_value"] for j in sc["criteria"]),
                "margin": "-",
                "ok": sc["met"],
            }
        )
    return rows


def yield_sentence(y: dict | None) -> str:
    """A yield design's share of its samples that meets, verified and as designed ("" for
    another design); report.md's and report.html's."""
    if not y:
        return ""
    alone = y.get("nominal_only_design_verified_share")
    alone = (
        "" if alone is None else f"; the part designed for the nominal values alone: {alone:.0%}"
    )
    return (
        f"Of the nominal values and the design's {y['samples'] - 1} samples of the "
        f"tolerances, {y['met']} meet every criterion verified ({y['verified_share']:.0%}; "
        f"the smooth share the design maximized: {y['surrogate_share']:.0%}{alone}). The "
        "yield of the whole scatter is measured by shockopt tolerance, on its own samples."
    )


def _judged_again(summary: dict) -> dict:
    a = summary["acceptance"]
    scenarios = [
        (sc["name"], sc["verified"], sc["limit_violations"])
        for sc in summary.get("scenarios") or []
    ]
    judged = verdict_of(a, summary["verified"], summary["limits"], scenarios, a.get("corridor"))
    return judged.as_dict()


#: limits shown on page one even when the design holds none: their row says so (ok None,
#: kept out of the verdict); a profile part's taper has no default limit (schema.py)
SHOWN_UNHELD = {"taper": "not held: no design.taper_limit (the profile transcription's default)"}


def _limit_rows(limits: dict) -> list[dict]:
    rows = []
    for key, lim in limits.items():
        q = BY_KEY[key]
        label, f, unit = q.label, q.factor, q.unit
        if lim["limit"] is None:
            if key in SHOWN_UNHELD:
                value = f"{lim['value'] * f:.4g} {unit}"
                rows.append(
                    {
                        "what": label,
                        "required": SHOWN_UNHELD[key],
                        "value": value,
                        "margin": "-",
                        "ok": None,
                    }
                )
            continue
        sign = "<=" if lim["kind"] == "max" else ">="
        rows.append(
            {
                "what": label,
                "required": f"{sign} {lim['limit'] * f:.4g} {unit}",
                "value": f"{lim['value'] * f:.4g} {unit}",
                "margin": f"{lim['margin'] * 100:+.1f} %",
                "ok": bool(lim["ok"]),
            }
        )
    return rows


def target_metrics(target: dict, threshold: float = 0.1) -> dict:
    """The target's own peak, time to peak, impulse and pulse duration (target.csv)."""
    from shockopt.physics.targets import pulse_window

    t, F = target["time_s"], target["target_force_N"]
    start, end = pulse_window(t, F, threshold)
    i = int(np.argmax(F))
    return {
        "peak_force_N": float(F[i]),
        "time_to_peak_s": float(t[i]),
        "impulse_Ns": float(np.trapezoid(F, t)),
        "duration_s": end - start,
    }


def _metric_rows(cols: list[tuple[str, dict | None]]) -> list[list[str]]:
    out = []
    for q in KEY_METRICS:
        cells = ["-" if m is None or m.get(q.key) is None else q.number(m[q.key]) for _, m in cols]
        out.append([q.heading, *cells])
    return out


def scenario_table(summary: dict) -> tuple[list[str], list[list[str]]] | None:
    """(header, rows) of the per-scenario table: the values set for each shot (the impact
    velocity, design.per_shot) beside the fit; None without scenarios."""
    from shockopt.physics.parameters import BY_KEY

    rows = summary.get("scenarios")
    if not rows:
        return None
    shots = [BY_KEY[k] for k in rows[0].get("per_shot", {})]
    head = [
        "scenario",
        "weight",
        *[f"{p.label}, this shot [{p.display}]" for p in shots],
        *("nrmse [%]", "peak error [%]", "time-to-peak error [ms]", "limits"),
    ]
    out = []
    for r in rows:
        m = r["verified"]
        shot = [f"{r['per_shot'][p.key] * p.factor:.4g}" for p in shots]
        fit = [f"{m['nrmse'] * 100:.2f}", f"{m['peak_error'] * 100:+.2f}"]
        late = f"{m['time_to_peak_error_s'] * 1e3:+.3f}"
        limits = ", ".join(r["limit_violations"]) or "all hold"
        out.append([r["name"], f"{r['weight']:g}", *shot, *fit, late, limits])
    return head, out


def _part_documents(folder, summary, problem, profile, part_hash, machining) -> dict:
    """The workshop's documents of the part: the drawing (shaft.dxf) written, and the
    machining table's rows and the land's sentence for the reports (output/machining.py)."""
    from shockopt.output.drawing import shaft_dxf
    from shockopt.output.machining import HEADER, key_stations, land_sentence, machining_rows

    prov, name = summary.get("provenance", {}), problem["name"]
    reached = summary.get("profile_reached_stroke_m") or float(profile["stroke_m"][-1])
    radius = float(problem["model"]["gap_radius"]["value"])
    band = machining.get("diameter_m") if machining else None
    s, h, d = profile["stroke_m"], profile["gap_m"], profile["shaft_diameter_m"]
    title = [
        f"CORE SHAFT: {name}",
        f"problem: {problem.get('source', name)}",
        f"date: {prov.get('date_utc', '-')}",
        f"shockopt {prov.get('shockopt_version', '?')}, commit {prov.get('git_commit') or '-'}",
        f"profile.csv SHA-256: {part_hash}",
    ]
    rows = machining_rows(s, h, radius, reached, band, problem["design"].get("recut_table"))
    table = [(float(r[0]) * 1e-3, float(r[2]) * 1e-3) for r in rows]  # the rows' digits
    key = key_stations(s, h, min(reached, float(s[-1])))
    shaft_dxf(folder / "shaft.dxf", s, d, title, table, key, band)
    return {
        "machining_rows": rows,
        "machining_header": HEADER,
        "land_text": land_sentence(s, h, radius, reached),
    }


def _machining_into_markdown(path: Path, rows, land_text: str) -> None:
    """report.md's machining table, the same rows as report.html's (between its
    markers; a report.md without them is left as it is)."""
    from shockopt.output.machining import markdown

    if not path.is_file():
        return
    text = path.read_text()
    a, b = text.find(MD_BEGIN), text.find(MD_END)
    if a < 0 or b < a:
        return
    block = f"{MD_BEGIN}\n{land_text}\n\n{markdown(rows)}\n"
    path.write_text(text[:a] + block + text[b:])


#: report.md's machining table lies between these (output/report.py writes them)
MD_BEGIN, MD_END = "<!-- machining:begin -->", "<!-- machining:end -->"


def _tolerance(folder: Path, profile_hash: str) -> dict | None:
    """The sibling tolerance analysis, when it was run on this folder's part."""
    tol = folder.parent / "tolerance"
    try:
        s = json.loads((tol / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    hashes = [f["sha256"] for f in (s.get("provenance") or {}).get("input_files", [])]
    if profile_hash not in hashes:
        return None
    names = {"histograms": "histograms", "chart": "operating_chart", "inputs": "inputs"}
    images = {k: _img(tol / f"{f}.png") for k, f in names.items()}
    return {"summary": s, **images}


def build_document(folder: Path, pdf: bool = True) -> dict:
    """Write report.html (and report.pdf, srs.png, srs.csv, shaft.dxf) into the design
    folder; returns what was written and, for a missing PDF, why."""
    from shockopt.output.srs_plot import srs_figure
    from shockopt.provenance import sha256

    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text())
    problem = json.loads((folder / "problem.json").read_text())
    target = _csv(folder / "target.csv")
    traj = _csv(folder / "trajectories.csv")
    profile = _csv(folder / "profile.csv")
    predicted = _csv(folder / "predicted.csv") if (folder / "predicted.csv").is_file() else None
    srs_rows = srs_figure(folder, target, traj, predicted)
    name = problem["name"]
    prov = summary.get("provenance", {})
    part_hash = sha256(folder / "profile.csv")
    tol = _tolerance(folder, part_hash)
    machining = tol["summary"].get("machining") if tol else None
    part = _part_documents(folder, summary, problem, profile, part_hash, machining)
    ok, criteria = verdict(summary)
    from shockopt.output.advice import advice
    from shockopt.output.templating import render
    from shockopt.simulation.limits import describe_land

    context = {
        "name": name,
        "problem": problem,
        "summary": summary,
        "ok": ok,
        "criteria": criteria,
        "advice": advice(summary, criteria),
        "scenario_table": scenario_table(summary),
        "yield_sentence": yield_sentence(summary.get("yield")),
        **_metric_tables(summary, target_metrics(target, problem.get("pulse_threshold", 0.1))),
        "images": {
            k: _img(folder / f"{k}.png") for k in ("force", "gap", "states", "scenarios", "srs")
        },
        "srs": srs_rows,
        "tolerance": tol,
        "machining": machining,
        "adequacy_rows": adequacy_rows(summary.get("adequacy")),
        **part,
        "provenance": prov,
        "land": describe_land(summary.get("stroke_end_land")),
        "files": {
            "profile.csv": part_hash,
            "shaft.dxf": sha256(folder / "shaft.dxf"),
            "summary.json": sha256(folder / "summary.json"),
        },
    }
    html = render("report.html", **context)
    (folder / "report.html").write_text(html)
    _machining_into_markdown(folder / "report.md", part["machining_rows"], part["land_text"])
    written = {"html": folder / "report.html", "pdf": None, "pdf_note": "not asked for"}
    if pdf:
        written["pdf"], written["pdf_note"] = print_pdf(
            folder / "report.html", folder / "report.pdf"
        )
    return written


def _metric_tables(summary: dict, own: dict) -> dict:
    """The metrics table (target, predicted, verified) and the candidates' (the design
    predicted and verified, the reverse method's part, a compared part of the user's)."""
    cols = [("target", own), ("verified", summary["verified"])]
    if summary.get("predicted"):
        cols.insert(1, ("predicted", summary["predicted"]))
    rev = (summary.get("reverse_method") or {}).get("verified")
    candidates = [
        ("optimal, predicted", summary.get("predicted")),
        ("optimal, verified", summary["verified"]),
        ("reverse method, verified", rev),
    ]
    cmp = summary.get("compared") or {}
    if cmp.get("verified"):
        candidates.append((cmp["label"], cmp["verified"]))
    cols = [c for c in cols if c[1] is not None]
    candidates = [c for c in candidates if c[1] is not None]
    return {
        "metrics": _metric_rows(cols),
        "metric_heads": [c[0] for c in cols],
        "candidates": _metric_rows(candidates),
        "candidate_heads": [c[0] for c in candidates],
    }


def adequacy_rows(adequacy: dict | None) -> list | None:
    from shockopt.simulation.adequacy import table_rows

    return None if adequacy is None else table_rows(adequacy)
