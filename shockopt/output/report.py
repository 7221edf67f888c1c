"""Human-readable output: the resolved problem and the design report (Markdown)."""

from __future__ import annotations

import numpy as np

from shockopt.config.transcription_kinds import kind_of
from shockopt.domain.problem import DesignProblem
from shockopt.optimal.backoff import describe
from shockopt.optimal.transcriptions import transcription_class
from shockopt.output.summaries import free_parameter_rows, submodel_keys
from shockopt.physics.model import stroke
from shockopt.physics.parameters import PARAMETERS, display
from shockopt.quantities import BY_KEY as LIMIT_QUANTITIES
from shockopt.quantities import METRICS

DESIGN_ROWS = [
    ("gap_min", "gap min", "mm", 1e3),
    ("gap_max", "gap max", "mm", 1e3),
    ("gap_rate_limit", "gap rate limit |dh/dt|", "mm/ms", 1.0),
    ("stroke_limit", "stroke limit", "mm", 1e3),
    ("pressure_limit", "chamber pressure limit", "MPa", 1e-6),
]


def describe_problem(problem: DesignProblem) -> str:
    m, d, c = problem.model, problem.design, problem.curve
    lines = [f"problem: {problem.name}  ({problem.source})"]
    if problem.description:
        lines.append(f"  {problem.description.strip()}")
    lines.append(f"damping law: {m.damping_law}; {m.describe_submodels()}")
    lines.append("model:")
    for row in (r for r in PARAMETERS if r.used_by(m.shock)):
        value = getattr(m, row.key) * row.factor
        lines.append(f"  {row.label:<34} {value:>12.6g} {row.display}")
    lines.append(f"  {'shock mass m_v + m_f':<34} {m.shock_mass:>12.6g} kg")
    if m.oil_temperature is not None:
        o = m.oil
        lines.append(
            f"  oil at {m.oil_temperature - 273.15:.4g} degC: K = "
            f"{m.effective_consistency:.6g} Pa s^n (the consistency above holds at "
            f"{o.reference_temperature - 273.15:.4g} degC; ASTM D341 through "
            f"{o.viscosity_40C * 1e6:g} mm^2/s at 40 degC and {o.viscosity_100C * 1e6:g} "
            "mm^2/s at 100 degC)"
        )
    lines.append(f"target: {c.kind}")
    if problem.target.get("treatment"):
        lines.append(f"  measured curve: {problem.target['treatment']}")
    lines.append(f"  {'peak':<34} {c.peak * 1e-6:>12.6g} MN")
    lines.append(f"  {'time to peak':<34} {c.time_to_peak * 1e3:>12.6g} ms")
    lines.append(f"  {'duration':<34} {c.duration * 1e3:>12.6g} ms")
    lines.append(f"  {'impulse':<34} {c.impulse * 1e-3:>12.6g} kN s")
    if problem.gap is not None:
        from shockopt.simulation.simulate import Gap

        lines.append(f"gap: {Gap.from_spec(problem.gap).describe()}")
    lines.append("design bounds:")
    for key, label, unit, f in DESIGN_ROWS:
        lines.append(f"  {label:<34} {getattr(d, key) * f:>12.6g} {unit}")
    lines.append(f"  {'objective':<34} {d.objective:>12}")
    if d.free:
        lines.append("free parameters:")
        for name, b in d.free.items():
            each = " (set for every scenario)" if name in d.per_shot else ""
            lines.append(f"  {name:<34} {display(name, b.min)} .. {display(name, b.max)}{each}")
    s = problem.solver
    lines.append(
        f"solver: {s.transcription} transcription, {s.scheme} degree {s.degree}, "
        f"{s.intervals} intervals, IPOPT max_iter {s.max_iter}, tol {s.tol:g}, "
        f"initial guess {s.initial_guess}"
    )
    settings = transcription_class(s.transcription).settings_line(s)
    if settings:
        lines.append(f"  {settings}")
    return "\n".join(lines + scenario_lines(problem))


def scenario_lines(problem: DesignProblem) -> list[str]:
    """The scenarios of a shared part, or a yield design's samples, as lines."""
    d, t = problem.design, problem.scatter
    if d.robust == "yield":
        return [
            f"scenarios (yield): the nominal values and {d.yield_samples} samples of the "
            f"tolerances (seed {t['seed']}: {', '.join(t['inputs'])}); one shared part "
            "maximizing the smooth share that meets the acceptance, solved by single shooting"
        ]
    if not problem.scenarios:
        return []
    how = f"{d.robust} of their fits; one shared part, solved by single shooting"
    lines = [f"scenarios ({how}):"]
    for sc in problem.scenarios:
        changes = problem.changes_of(sc)
        what = ", ".join(f"{k} {display(k, v)}" for k, v in changes.items()) or "as above"
        own = f", own target {sc.target['kind']}" if sc.target is not None else ""
        lines.append(f"  {sc.name:<24} weight {sc.weight:g}: {what}{own}")
    return lines


# ------------------------------------------------------------------- reports
def machining_table(problem, prof) -> str:
    """report.md's machining table (output/machining.py; the report document writes it
    again between the markers, with the tolerance band once the part has one)."""
    from shockopt.output.document import MD_BEGIN, MD_END
    from shockopt.output.machining import land_sentence, machining_rows, markdown

    R = problem.model.gap_radius
    old = problem.design.recut_table
    rows = machining_rows(prof.stroke_m, prof.gap_m, R, prof.reached_m, None, old)
    land = land_sentence(prof.stroke_m, prof.gap_m, R, prof.reached_m)
    return f"{MD_BEGIN}\n{land}\n\n{markdown(rows)}\n{MD_END}"


def transcription_text(problem) -> str:
    """One line on how the NLP was transcribed (the transcription's own)."""
    return transcription_class(problem.solver.transcription).describe(problem)


def completion_note(problem, prof) -> str:
    """Which part of the shaft the nominal event exercises, and the rule for the rest."""
    lim = problem.design.stroke_limit
    if prof.reached_m >= lim * (1 - 1e-9):
        return "The nominal event uses the whole stroke."
    profile = kind_of(problem.solver.transcription).designs == "h(s)"
    events, verb = ("designed events", "stroke") if profile else ("nominal event", "strokes")
    return (
        f"The {events} {verb} to {prof.reached_m * 1e3:.2f} mm. From there to the stroke "
        f"limit {lim * 1e3:g} mm the shaft continues at the gap reached, "
        f"{prof.gap_m[-1] * 1e3:.4f} mm (a cylindrical land): the completion rule of shockopt; "
        f"that part is not exercised by the {events} and its fit is not verified."
    )


def mismatch_analysis(problem, t, F) -> str:
    """Where the squared force error sits in time, and the largest error."""
    from shockopt.simulation.metrics import on_compare_grid

    c = problem.curve
    tg, w, _, e = on_compare_grid(c, t, F)
    tp = c.time_to_peak
    edges = [0.0, tp, min(c.duration, 3 * tp), c.duration]
    names = ["rise (before the target's peak)", "around and after the peak", "decay tail"]
    if tg[-1] > c.duration:
        edges.append(float(tg[-1]))
        names.append("after the target's end")
    total = float(np.sum(w * e**2)) or 1.0
    lines = []
    for name, a, b in zip(names, edges[:-1], edges[1:], strict=True):
        m = (tg >= a) & (tg < b) if b < edges[-1] else (tg >= a)
        share = float(np.sum(w[m] * e[m] ** 2)) / total
        mean = float(np.sum(w[m] * e[m]) / np.sum(w[m])) if w[m].sum() > 0 else 0.0
        sign = "over" if mean > 0 else "under"
        lines.append(
            f"- {name}, {a * 1e3:.2f}-{b * 1e3:.2f} ms: {share * 100:.0f} % of the squared "
            f"error, on average {abs(mean) * 1e-6:.3f} MN {sign} the target"
        )
    i = int(np.argmax(np.abs(e)))
    lines.append(
        f"- largest error {e[i] * 1e-6:+.3f} MN at {tg[i] * 1e3:.3f} ms "
        f"(target {c.force(tg[i]) * 1e-6:.3f} MN)"
    )
    return "\n".join(lines)


def pad_assumption(problem) -> str:
    """How the optimizer models the pad (the transcriptions differ)."""
    return transcription_class(problem.solver.transcription).pad_text


def active_constraints(problem, res) -> str:
    d = problem.design
    s = stroke(res.x)
    rate_at_limit = 0.0  # a part designed as h(s) has a taper limit, not a rate limit
    if kind_of(problem.solver.transcription).designs == "h(t)":
        rate_at_limit = np.mean(np.abs(res.u) >= 0.999 * d.gap_rate_limit)
    items = [
        ("gap at its minimum", np.mean(res.h <= d.gap_min * 1.001)),
        ("gap at its maximum", np.mean(res.h >= d.gap_max * 0.999)),
        ("gap rate at its limit", rate_at_limit),
        ("stroke at its limit", np.mean(s >= 0.999 * d.stroke_limit)),
        ("pressure at its limit", np.mean(res.dp >= 0.999 * d.pressure_limit)),
        ("pad force at zero (about to lift off)", np.mean(res.F_n <= 1e-4 * problem.curve.peak)),
    ]
    lines = [f"- {name}: {frac * 100:.1f} % of the grid" for name, frac in items if frac > 0]
    for name, row in free_parameter_rows(problem, res.params).items():
        where = f"at its {row['at']} bound" if row["at"] else "inside its bounds"
        if name in d.per_shot:
            where += " (the nominal scenario's; every shot's is in the scenario table)"
        lines.append(
            f"- free parameter {name} = {display(name, row['value'])}: {where} "
            f"[{display(name, row['min'])}, {display(name, row['max'])}]"
        )
    return "\n".join(lines) or "- none"


def rise_limit_note(problem, params, t, F) -> str:
    """Which physics limits the match: the pad's rise, read off the verified force."""
    from shockopt.simulation.metrics import on_compare_grid

    m, c = problem.model, problem.curve
    k = params.get("pad_stiffness", m.pad_stiffness)
    V0 = params.get("impact_velocity", m.impact_velocity)
    m_v = params.get("moving_mass", m.moving_mass)
    tg, w, _, e = on_compare_grid(c, t, F)
    early = tg < 0.5 * c.time_to_peak
    over = float(np.sum(w[early] * e[early]) / np.sum(w[early]))
    window = max(0.02 * c.duration, 5 * problem.simulation.output_step)
    start, steepest, at = c.rise_rate(window)
    c_p = params.get("pad_damping", m.pad_damping)
    lines = [
        f"What limits the match: the pad. Its force starts rising at impact at about "
        f"k_p V0 = {k * V0 * 1e-9:.2f} MN/ms (after the step c_p V0 = "
        f"{c_p * V0 * 1e-6:.2f} MN), while the target ({c.kind}) rises at "
        f"{start * 1e-9:.2f} MN/ms over its first {window * 1e3:.2g} ms and at most "
        f"{steepest * 1e-9:.2f} MN/ms (over {window * 1e3:.2g} ms) around {at * 1e3:.2f} ms."
    ]
    if over > 0:
        lines.append(
            f"Over the first {c.time_to_peak * 500:.2f} ms the muzzle force runs on average "
            f"{over * 1e-6:.3f} MN above the target: the moving block ({m_v:.0f} kg) drives "
            "the pad by its own momentum and the damper can only add force, not take it away; "
            "a lighter moving block or a softer pad lowers this, but then the pad cannot "
            "follow the steep part and the peak is under-shot."
        )
    else:
        lines.append(
            f"Over the first {c.time_to_peak * 500:.2f} ms the muzzle force runs on average "
            f"{-over * 1e-6:.3f} MN below the target: the pad is too soft to follow the rise."
        )
    return " ".join(lines)


def report_for(r, summary: dict | None = None) -> str:
    """report.md of a :class:`~shockopt.jobs.design.DesignResult`, whatever its status:
    a jinja template (``output/templates``) rendered from its summary.json (``summary``)
    and the blocks of the result that summary.json does not keep (the problem's text,
    the mismatch in time, the active constraints, the machining table)."""
    summary = r.summary() if summary is None else summary
    p = r.problem
    if r.status in ("failed", "unattainable"):
        return _render_report("failed_report.md", s=summary, p=p, text={})
    text = {
        "completion": completion_note(p, r.verified.profile),
        "machining": machining_table(p, r.verified.profile),
    }
    if r.method == "reverse":
        return _render_report("reverse_report.md", s=summary, p=p, text=text)
    res, sim = r.ocp, r.verified.trajectory
    text |= {
        "problem": describe_problem(p),
        "pad": pad_assumption(p),
        "transcription": transcription_text(p),
        "free": [_free_line(k, row) for k, row in free_parameter_rows(p, res.params).items()],
        "mismatch": mismatch_analysis(p, sim.t, sim.F_n),
        "active": active_constraints(p, res),
        "rise": rise_limit_note(p, res.params, sim.t, sim.F_n),
    }
    return _render_report("report.md", s=summary, p=p, text=text)


def _free_line(key: str, row: dict) -> str:
    """'pad_stiffness = 494.8 MN/m in [100 MN/m, 3000 MN/m]: inside its bounds'."""
    where = f"at its {row['at']} bound" if row["at"] else "inside its bounds"
    bounds = f"[{display(key, row['min'])}, {display(key, row['max'])}]"
    return f"{key} = {display(key, row['value'])} in {bounds}: {where}"


def _render_report(template: str, /, **context) -> str:
    """A Markdown report of ``output/templates`` with the helpers its blocks call."""
    from shockopt.output.document import criterion_rows, yield_sentence
    from shockopt.output.templating import render
    from shockopt.simulation.adequacy import table_rows
    from shockopt.simulation.limits import describe_land

    helpers = {
        "METRICS": METRICS,
        "criterion_rows": criterion_rows,
        "yield_sentence": yield_sentence,
        "describe_land": describe_land,
        "describe_factors": describe,
        "adequacy_rows": table_rows,
        "limit_quantity": LIMIT_QUANTITIES.get,
        "submodel_keys": lambda m: submodel_keys(m.shock),
    }
    return render(template, **helpers, **context)
