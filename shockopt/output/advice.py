"""What limits a verdict that fails, and what would change it: one sentence per failing
criterion, for the report's first page (the test director reads it there).

Each sentence gives the numbers (which scenarios, by how much, what they share) and the
levers the model offers for that criterion; none is a promise, each is a direction.
"""

from __future__ import annotations

import re


def _shared(names: list[str]) -> str | None:
    """The factor every name shares ('k_p x0.9' of 'K x1.1 k_p x0.9', 'K x1 k_p x0.9')."""
    parts = [set(re.findall(r"\S+ x[0-9.]+", n)) for n in names]
    common = set.intersection(*parts) if parts else set()
    return " ".join(sorted(common)) or None


def _peak(rows: list[dict], limit: float) -> str:
    errs = [r["verified"]["peak_error"] for r in rows]
    low = all(e < 0 for e in errs)
    what = f"{len(rows)} scenario{'s' * (len(rows) > 1)}" if len(rows) > 1 else rows[0]["name"]
    shared = _shared([r["name"] for r in rows]) if len(rows) > 1 else None
    lo, hi = (f"{v * 100:.1f}" for v in (min(map(abs, errs)), max(map(abs, errs))))
    span = f"{lo} %" if lo == hi else f"{lo}-{hi} %"  # one shot: its value, not a range
    text = f"{what}{f' (all with {shared})' if shared else ''} peak {span} " + (
        "low" if low else "off"
    )
    lever = (
        "a stiffer pad raises an early peak (model.pad_stiffness, or design.free.pad_stiffness)"
        if low
        else "a softer pad or a wider gap lowers it"
    )
    return (
        f"{text}, outside +-{limit * 100:g} %: {lever}; the fit weighs the nrmse, not the "
        "peak: a corridor (target.corridor) holds the peak in the design's own criteria"
    )


def advice(summary: dict, criteria: list[dict]) -> list[str]:
    """One sentence per failing criterion (empty when the verdict passes)."""
    a, v = summary["acceptance"], summary["verified"]
    failing = {c["what"] for c in criteria if c["ok"] is False}
    out = []
    if "nrmse" in failing:
        out.append(
            f"the fit is {v['nrmse'] * 100:.2f} % against {a['nrmse'] * 100:g} %: the report's "
            "mismatch analysis says where it sits; freeing the pad or the mass split "
            "(design.free) or a finer mesh (solver.intervals) are the levers"
        )
    if "peak error" in failing:
        out.append(_peak([{"name": "the nominal shot", "verified": v}], a["peak_error"]))
    scen = [
        r
        for r in summary.get("scenarios") or []
        if f"scenario {r['name']}" in failing and abs(r["verified"]["peak_error"]) > a["peak_error"]
    ]
    if scen:
        out.append(_peak(scen, a["peak_error"]))
    others = [
        r
        for r in summary.get("scenarios") or []
        if f"scenario {r['name']}" in failing and r not in scen
    ]
    if others:
        names = ", ".join(r["name"] for r in others)
        out.append(f"scenarios {names} fit worse than {a['nrmse'] * 100:g} % or break a limit")
    for key, lim in summary["limits"].items():
        if lim["limit"] is not None and not lim["ok"]:
            out.append(
                f"the {key.replace('_', ' ')} is {abs(lim['margin']) * 100:.2f} % beyond its "
                "limit on the verified run: the design's limit (design:) or "
                "--allow-limit-violations to accept it"
            )
    return out
