"""Human-readable output: the resolved problem and the design report (Markdown)."""

from __future__ import annotations

import numpy as np

from shockopt.config.schema import Problem
from shockopt.config.transcription_kinds import kind_of
from shockopt.optimal.backoff import describe
from shockopt.optimal.transcriptions import transcription_class
from shockopt.physics.model import stroke
from shockopt.physics.parameters import BY_KEY, PARAMETERS, display
from shockopt.quantities import BY_KEY as LIMIT_QUANTITIES
from shockopt.quantities import METRICS

DESIGN_ROWS = [
    ("gap_min", "gap min", "mm", 1e3),
    ("gap_max", "gap max", "mm", 1e3),
    ("gap_rate_limit", "gap rate limit |dh/dt|", "mm/ms", 1.0),
    ("stroke_limit", "stroke limit", "mm", 1e3),
    ("pressure_limit", "chamber pressure limit", "MPa", 1e-6),
]


def describe_problem(problem: Problem) -> str:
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
    if getattr(problem.target, "treatment", None):
        lines.append(f"  measured curve: {problem.target.treatment}")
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


def scenario_lines(problem: Problem) -> list[str]:
    """The scenarios of a shared part, or a yield design's samples, as lines."""
    d, t = problem.design, problem.tolerances
    if d.robust == "yield":
        return [
            f"scenarios (yield): the nominal values and {d.yield_samples} samples of the "
            f"tolerances (seed {t.seed}: {', '.join(sorted(t.inputs))}); one shared part "
            "maximizing the smooth share that meets the acceptance, solved by single shooting"
        ]
    if problem.scenarios is None:
        return []
    how = f"{d.robust} of their fits; one shared part, solved by single shooting"
    lines = [f"scenarios ({how}):"]
    for name, weight, changes, target in problem.scenarios.expand(problem.model):
        what = ", ".join(f"{k} {display(k, v)}" for k, v in changes.items()) or "as above"
        own = f", own target {target.kind}" if target is not None else ""
        lines.append(f"  {name:<24} weight {weight:g}: {what}{own}")
    return lines


# ------------------------------------------------------------------- reports
def _metrics_rows(cols: list[tuple[str, dict | None]], threshold: float) -> str:
    """Every metric (:data:`shockopt.quantities.METRICS`) of each column; the corridor's
    excursion when a column has one."""
    head = "| metric | " + " | ".join(c for c, _ in cols) + " |"
    lines = [head, "|---|" + "---:|" * len(cols)]
    corridor = any(m is not None and m.get("corridor_excursion") is not None for _, m in cols)
    for q in METRICS:
        if q.key == "corridor_excursion" and not corridor:
            continue
        label = q.heading
        if q.key == "duration_s":
            label = f"{q.label}, force >= {threshold:.0%} of its peak [{q.unit}]"
        vals = ["n/a" if m is None or m.get(q.key) is None else q.number(m[q.key]) for _, m in cols]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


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


def scenarios_table(rows) -> str:
    """The part verified with every scenario's values."""
    if not rows:
        return ""
    shots = [BY_KEY[k] for k in rows[0].get("per_shot", {})]  # set per scenario
    lines = [
        "## Scenarios: the part verified with each scenario's values",
        "",
        "![every scenario](scenarios.png)",
        "",
        "| scenario | weight | "
        + "".join(f"{p.label} (this shot) [{p.display}] | " for p in shots)
        + "nrmse [%] | peak error [%] | nominal-only part: nrmse [%] | limits |",
        "|---|---:|" + "---:|" * len(shots) + "---:|---:|---:|---|",
    ]
    for r in rows:
        m = r["verified"]
        ok = "ok" if not r["limit_violations"] else "; ".join(r["limit_violations"])
        alone = r.get("nominal_only_design_nrmse")
        alone = "-" if alone is None else f"{alone * 100:.2f}"
        shot = "".join(f"{r['per_shot'][p.key] * p.factor:.4g} | " for p in shots)
        lines.append(
            f"| {r['name']} | {r['weight']:g} | {shot}{m['nrmse'] * 100:.2f} | "
            f"{m['peak_error'] * 100:+.2f} | {alone} | {ok} |"
        )
    return "\n".join(lines) + "\n"


def yield_text(y: dict | None) -> str:
    """report.md's section of a yield design's share (output/document.yield_sentence)."""
    from shockopt.output.document import yield_sentence

    text = yield_sentence(y)
    return f"## Yield on the design's samples\n\n{text}\n\n" if text else ""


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


def limits_table(limits: dict) -> str:
    """Every limit on the verified run: value, limit, margin [%], ok."""
    lines = [
        "Each value is the extreme of the continuous run, between the output samples too.",
        "",
        "| limit (verified run) | value | limit | margin [%] | holds |",
        "|---|---:|---:|---:|---|",
    ]
    for name, r in limits.items():
        q = LIMIT_QUANTITIES[name]
        label, unit, f = q.label.replace("|", "\\|"), q.unit, q.factor  # a Markdown cell
        lim = "-" if r["limit"] is None else f"{r['limit'] * f:.4g} {unit}"
        margin = "-" if r["margin"] is None else f"{r['margin'] * 100:+.2f}"
        ok = "-" if r["limit"] is None else ("yes" if r["ok"] else "**NO**")
        lines.append(f"| {label} | {r['value'] * f:.4g} {unit} | {lim} | {margin} | {ok} |")
    return "\n".join(lines)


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
    for name, b in d.free.items():
        v = res.params[name]
        tol = 1e-3 * (b.max - b.min)
        where = "inside its bounds"
        if v <= b.min + tol:
            where = "at its lower bound"
        elif v >= b.max - tol:
            where = "at its upper bound"
        if name in d.per_shot:
            where += " (the nominal scenario's; every shot's is in the scenario table)"
        lines.append(
            f"- free parameter {name} = {display(name, v)}: {where} "
            f"[{display(name, b.min)}, {display(name, b.max)}]"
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


def _stage_line(s: dict) -> str:
    """One solver stage: status (and whether it stalled), iterations, time, the
    predicted fit and, when converged, its part's verified fit."""
    status = s["return_status"]
    if s["status"] != "converged" and s.get("progress"):
        status += f" ({s['progress']})"
    if s.get("restarts"):
        status += f", restarted {s['restarts']}x from its last iterate"
    line = (
        f"- {s['stage']}: {status}, {s['iterations']} iterations, "
        f"{s['solve_time_s']:.2f} s, fit nrmse {s['fit_nrmse'] * 100:.2f} %"
    )
    if s.get("verified_nrmse") is not None:
        line += f" (its part verified: {s['verified_nrmse'] * 100:.2f} %"
        if s.get("predicted_vs_verified") is not None:
            line += f", predicted vs verified {s['predicted_vs_verified'] * 100:.3f} %"
        line += ")"
    return line


def refinement_text(mesh: dict | None) -> str:
    """One sentence on the mesh refinement, empty without one."""
    if not mesh:
        return ""
    pv = mesh.get("predicted_vs_verified")
    pv = "not verified" if pv is None else f"{pv * 100:.3f} %"
    end = ""
    if mesh.get("end_tolerance") is not None:
        end = f" and a verified damper force at T of at most {mesh['end_tolerance'] * 100:g} %"
    return (
        f" Mesh refinement to a predicted-vs-verified difference of at most "
        f"{mesh['tolerance'] * 100:g} % of the peak{end}: {mesh['initial_intervals']} -> "
        f"{mesh['final_intervals']} intervals, {pv} ({mesh['ended']})."
    )


def end_condition_text(end: dict | None) -> str:
    """The damper force left at T, predicted and verified, and the verdict (empty when
    the NLP has no such end condition)."""
    if end is None:
        return ""
    line = (
        f"End of the event at T = {end['end_time_s'] * 1e3:.3f} ms (the damper stopped): "
        f"damper force predicted {end['predicted_damper_force_N'] / 1e6:.3f} MN, verified "
        f"{end['verified_damper_force_N'] / 1e6:.3f} MN, "
        f"{end['verified_fraction_of_peak'] * 100:.2f} % of the target's peak"
    )
    if end["met"]:
        return f"{line} (at most {end['tolerance_fraction_of_peak'] * 100:g} %)."
    return (
        f"{line}: **above {end['tolerance_fraction_of_peak'] * 100:g} %, the damper stopped "
        "on the collocation mesh only** (the last intervals' discretization error; more "
        "intervals, or a smaller solver.mesh_tolerance)."
    )


def backoff_text(backoff: dict) -> str:
    """One sentence on the path limits backed off (optimal.backoff)."""
    kept = describe(backoff["factors"]) or "none kept"
    return (
        "Path limits backed off where the verified part broke them between the "
        f"collocation points (the collocation's limits scaled by): {kept} ({backoff['ended']})."
    )


def verdict_md(verdict: dict) -> str:
    """The verdict (summary.json's ``verdict``) and its criteria as a table."""
    head = (
        "**Verdict: MEETS every acceptance criterion and design limit.**"
        if verdict["met"]
        else "**Verdict: DOES NOT MEET** (" + "; ".join(verdict["missed"]) + ")."
    )
    from shockopt.output.document import criterion_rows

    rows = [
        f"| {r['what']} | {r['required'].replace('|', chr(92) + '|')} | {r['value']} | "
        f"{r['margin']} | {'yes' if r['ok'] else 'NO'} |"
        for r in criterion_rows(verdict)
    ]
    table = "| criterion | required | verified | margin | met |\n|---|---|---:|---:|---|\n"
    return f"{head}\n\n{table}" + "\n".join(rows) + "\n"


def design_report(problem, summary, res, ver, rd, rev) -> str:
    """report.md of a design: the verdict, the problem and its assumptions, the solve,
    the match with the target, the limits and the part."""
    return (
        _problem_md(problem, summary)
        + _solver_md(problem, summary, res)
        + _match_md(problem, summary, res, ver, rev)
        + _limits_md(problem, summary, ver)
    )


def _problem_md(problem, summary) -> str:
    m = problem.model
    return f"""# Design report: {problem.name}

Status: **{summary["status"]}**. Problem file: `{problem.source}`.

{verdict_md(summary["verdict"])}
## Problem

```
{describe_problem(problem)}
```

## Assumptions

- Damping law: **{m.damping_law}** ({
        "eq. (45) as printed in the paper"
        if m.damping_law == "paper"
        else "the annular law consistent with the velocity profile (35)"
    }); the two differ by a factor
  of about 2 in force (model.md), so a gap designed with one law is not valid for the other.
- Smooth V^n: V (V^2 + v_eps^2)^((n-1)/2), v_eps = {m.speed_smoothing:g} m/s, in the optimizer
  and the simulator alike.
- {pad_assumption(problem)} and the cannon's
  start from rest is smoothed over 1 mm/s; the verification simulates the unilateral pad and
  the exact stick/slip of the recoil resistance, eqs. (5), (8), (9).
- The verified event runs through the target's {problem.curve.duration * 1e3:g} ms and on
  until the muzzle is unloaded: the pad has separated, or its force is below
  {problem.simulation.unload_fraction * 100:g} % of the target's peak while the blocks no longer
  close (V <= {problem.simulation.end_speed:g} m/s; afterwards they only creep under the recoil
  resistance). The verified run ended by **{summary["verified_event"]["ended_by"]}** at
  {summary["verified_event"]["end_time_s"] * 1e3:.3f} ms. Every match metric compares force and
  target over both spans; the pulse duration is read from the first to the last time the force
  is at or above {problem.simulation.pulse_threshold * 100:g} % of its own peak.
- Geometry: the orifice bore in the moving block is fixed, radius R_p =
  {m.gap_radius * 1e3:g} mm; the core shaft passing through it has diameter 2 (R_p - h), the
  annular gap is r in [R_p - h, R_p].

{adequacy_section(problem, summary.get("adequacy"))}
"""


def _solver_md(problem, summary, res) -> str:
    free = (
        "".join(f"- {k} = {display(k, v)}\n" for k, v in res.params.items())
        or "- none (h(t) alone)\n"
    )
    checks = "\n".join(
        f"- {c['name']}: {'ok' if c['ok'] else 'FAILS'}: {c['detail']}"
        for c in summary["attainability"]
    )
    stages = "\n".join(_stage_line(s) for s in summary["stages"])
    if summary.get("fallback"):
        stages += f"\n- **Fallback**: {summary['fallback']}."
    if summary.get("explored"):
        stages += f"\n- **Another start**: {summary['explored']}."
    if summary.get("limits_backoff"):
        stages += f"\n- {backoff_text(summary['limits_backoff'])}"
    return f"""## Attainability

{checks}

## Solver

- {transcription_text(problem)}{refinement_text(summary["mesh"].get("refinement"))}
- Initial guess: {summary["initial_guess"]}.
{stages}
- Total: {summary["iterations"]} iterations, {summary["solve_time_s"]:.2f} s,
  largest constraint violation {summary["max_constraint_violation"]:.2g} (scaled).

Free parameters:
{free}
"""


def _match_md(problem, summary, res, ver, rev) -> str:
    pred, verf = summary["predicted"], summary["verified"]
    rev_m = None if rev is None else rev.metrics
    return f"""## Match with the target

{
        _metrics_rows(
            [
                ("optimal, predicted", pred),
                ("optimal, verified", verf),
                ("reverse method, verified", rev_m),
            ],
            problem.simulation.pulse_threshold,
        )
    }

Predicted vs verified (RMS difference / target peak):
{summary["predicted_vs_verified_nrmse"] * 100:.3f} %.

{end_condition_text(summary["end_condition"])}

Where the remaining mismatch sits (verified):
{mismatch_analysis(problem, ver.trajectory.t, ver.trajectory.F_n)}

Active constraints and bounds at the optimum:
{active_constraints(problem, res)}

{rise_limit_note(problem, res.params, ver.trajectory.t, ver.trajectory.F_n)}

"""


def _limits_md(problem, summary, ver) -> str:
    m, verf = problem.model, summary["verified"]
    return f"""## Limits on the verified run

{limits_table(summary["limits"])}

{_violations_text(summary)}
{land_note(summary.get("stroke_end_land"))}
{yield_text(summary.get("yield"))}{scenarios_table(summary.get("scenarios"))}
![muzzle force](force.png)

![gap](gap.png)

![states](states.png)

## Core shaft: machining table

Gap and shaft diameter along the land, from the land entry (stroke 0). The force goes as
h^-(2n+1): a gap error of 0.01 mm at {verf["min_gap_m"] * 1e3:.3f} mm changes the force by
about {(2 * m.flow_index + 1) * 0.01 / (verf["min_gap_m"] * 1e3) * 100:.1f} %.
The full profile is in `profile.csv`. {completion_note(problem, ver.profile)}

{machining_table(problem, ver.profile)}
"""


def land_note(land) -> str:
    """The stroke-end land's sentence (a warning when the damper locks on it)."""
    from shockopt.simulation.limits import describe_land

    text = describe_land(land)
    if text is None:
        return ""
    text = text[0].upper() + text[1:] + "."
    return f"\n**Stroke-end land: {text}**\n" if land["locks"] else f"\nStroke-end land: {text}\n"


def _violations_text(summary) -> str:
    broken = summary["limit_violations"]
    if not broken:
        return "Every limit holds on the verified run."
    head = (
        "**The verified run breaks these limits; this design is NOT accepted:**"
        if summary["status"] == "limit_violated"
        else "**The verified run breaks these limits (allowed by the user):**"
    )
    return head + "\n" + "\n".join(f"- {b}" for b in broken)


def adequacy_section(problem, adequacy: dict | None, what: str = "This fit") -> str:
    """'Model and its adequacy': the submodels with their values, the adequacy table of
    the verified run and its warnings (markdown)."""
    from shockopt.physics.parameters import BY_KEY, display
    from shockopt.simulation.adequacy import table_rows

    m = problem.model
    if m.is_paper:
        head = (
            f"**{what} is that of the paper's idealized damper**: laminar, viscous, "
            "incompressible oil, no kinetic loss of the gap jet (docs/model.md, 'Beyond the "
            "paper'). Where the rows below leave its assumptions, a real machine departs from it."
        )
    else:
        head = f"{what} is that of a model beyond the paper: {m.describe_submodels()}."
    keys = ["kinetic_loss", "oil_density", "oil_specific_heat"]
    if m.bulk_modulus is not None:
        keys[1:1] = ["bulk_modulus", "bulk_modulus_slope", "oil_column"]
    values = "\n".join(f"| {BY_KEY[k].label} | {display(k, getattr(m, k))} |" for k in keys)
    out = f"""## Model and its adequacy

{head}

| submodel value | value |
|---|---|
| damping law | {m.damping_law} |
| oil | {"compressible column" if m.bulk_modulus is not None else "incompressible"} |
{values}
"""
    if adequacy is None:
        return out
    rows = "\n".join(f"| {name} [{unit}] | {value} |" for name, value, unit in table_rows(adequacy))
    warnings = "\n".join(f"- **{w}**" for w in adequacy["warnings"]) or "- none"
    return (
        out
        + f"""
On the verified run (definitions and thresholds: docs/model.md, 'Adequacy'):

| quantity | value |
|---|---|
{rows}

Where the run leaves the model's assumptions:
{warnings}
"""
    )


def reverse_report(problem, rd, ver, status: str = "converged", judged=None) -> str:
    """report.md of the reverse method's profile (``judged``: summary.json's verdict)."""
    notes = "\n".join(f"- {n}" for n in rd.notes) or "- none"
    verdict = (
        "\n**The verified run breaks a limit: this profile is NOT accepted.**\n"
        if status == "limit_violated"
        else ""
    )
    judged = "" if judged is None else "\n" + verdict_md(judged)
    return f"""# Reverse method (paper Sec. 4): {problem.name}
{verdict}{judged}
Mass split from the target impulse and momentum, eqs. (47)-(49): moving block
{rd.moving_mass:.1f} kg, fixed block {rd.fixed_mass:.1f} kg (recoil impulse
{rd.recoil_impulse * 1e-3:.3f} kN s).

Where the idealization breaks:
{notes}

{adequacy_section(problem, ver.trajectory.summary.get("adequacy"), "This profile's fit")}
## Verified by the full model (pad, recoil resistance), profile h(s)

{_metrics_rows([("reverse method, verified", ver.metrics)], problem.simulation.pulse_threshold)}

![muzzle force](force.png)

## Limits on the verified run

{limits_table(ver.trajectory.summary["limits"])}

{_violations_text({"limit_violations": ver.limit_violations, "status": status})}
{land_note(ver.trajectory.summary.get("stroke_end_land"))}

## Core shaft

{completion_note(problem, ver.profile)}

{machining_table(problem, ver.profile)}
"""


def report_for(r, summary: dict | None = None) -> str:
    """The report of a :class:`~shockopt.jobs.design.DesignResult`, whatever its status."""
    if r.status in ("failed", "unattainable"):
        return (
            f"# {r.problem.name}: design {r.status.upper()}\n\n{r.message}\n\n"
            "No core-shaft profile was produced: this is not a design.\n"
        )
    if r.method == "reverse":
        return reverse_report(r.problem, r.reverse, r.verified, r.status, r.verdict.as_dict())
    summary = r.summary() if summary is None else summary
    return design_report(r.problem, summary, r.ocp, r.verified, r.reverse, r.baseline)
