"""The README's figures of the shipped results, written from results/ (never by hand).

    python benchmarks/readme_figures.py        # rewrite the README's block from results/

``benchmarks/regenerate_results.py`` runs it last; ``tests/test_readme_figures.py``
checks that the README's block is what results/ gives, so the two cannot drift.
The block lies between ``<!-- results:begin -->`` and ``<!-- results:end -->``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def _summary(root: Path, folder: str) -> dict:
    return json.loads((root / "results" / folder / "summary.json").read_text())


def _pct(x: float, spec: str = ".2f") -> str:
    return format(x * 100, spec)


def render(root: Path = ROOT) -> str:
    """The block, from results/ under ``root``."""
    ref, co = _summary(root, "reference/design"), _summary(root, "codesign/design")
    rev, rob = _summary(root, "reference/reverse"), _summary(root, "robust/design")
    tol = _summary(root, "reference/tolerance")
    mesh = co["mesh"].get("refinement")
    if mesh and mesh["final_intervals"] != mesh["initial_intervals"]:
        refined = (
            f" (mesh refined {mesh['initial_intervals']} -> {mesh['final_intervals']} intervals)"
        )
    elif co.get("fallback"):
        m = re.search(r"the (\d+)-interval solution", co["fallback"])
        refined = f" (its {m.group(1)}-interval part, see below)" if m else " (see below)"
    else:
        refined = ""

    def row(label, s, pv=True):
        v = s["verified"]
        pvv = _pct(s["predicted_vs_verified_nrmse"]) if pv else "-"
        return f"| {label} | {_pct(v['nrmse'])} | {_pct(v['peak_error'], '+.1f')} | {pvv} |"

    lim = rev["limits"]
    land = rev["stroke_end_land"]
    pressure = lim["chamber_pressure"]["value"] * 1e-6
    rate = lim["gap_rate"]["value"]
    reached = ref["profile_reached_stroke_m"] * 1e3
    held = ref["stroke_end_land"]["gap_m"] * 1e3
    rows = sorted(rob["scenarios"], key=lambda r: -r["verified"]["nrmse"])
    worst = rows[0]
    nominal = next(r for r in rob["scenarios"] if r["name"] == "K x1 k_p x1")
    low = [r for r in rob["scenarios"] if r["verified"]["peak_error"] < -0.10]
    d_lo, d_hi = (x * 1e6 for x in tol["machining"]["diameter_m"])
    nr = tol["metrics"]["nrmse"]
    pk = tol["metrics"]["peak_error"]
    lines = [
        BEGIN,
        "| reference target (9.5 MN haversine in 1.5 ms, decay 2.2 ms, 10 ms) | verified nrmse "
        "[% of peak] | peak error [%] | predicted vs verified [%] |",
        "|---|---:|---:|---:|",
        row("optimal h(t), the problem's 500/6400 kg split and pad", ref),
        row(f"co-design: h(t) + pad stiffness, pad damping, mass split{refined}", co),
        row("the paper's reverse method (rigid-pad idealization)", rev, pv=False),
        "",
        *(
            [f"The co-design's part is its coarse mesh's: {co['fallback']}.", ""]
            if co.get("fallback")
            else []
        ),
        "Every figure is of the whole pulse: the verified run goes on past the target's",
        "10 ms until the muzzle is unloaded, and the error after the target's end counts.",
        "Every limit is judged on the continuous run, between the output samples too",
        "(`simulation/extremes.py`). The reverse method's part locks the damper on its",
        f"{land['gap_m'] * 1e3:.1f} mm stroke-end land: the chamber reaches {pressure:.0f} MPa "
        f"against {lim['chamber_pressure']['limit'] * 1e-6:.0f} MPa",
        f"for about 2 us, and its near-vertical step into the land makes the gap change at "
        f"{rate:.3g} mm/ms",
        f"(limit {lim['gap_rate']['limit']:g} mm/ms). It is shown as the paper's baseline with "
        "`--allow-limit-violations`,",
        "flagged in its summary and report.",
        "",
        "The profile covers the whole usable stroke. The nominal event strokes to "
        f"{reached:.1f} mm;",
        f"from there to the {ref['limits']['stroke']['limit'] * 1e3:.0f} mm stroke limit the "
        f"shaft continues at the gap reached ({held:.3f} mm, a",
        "cylindrical land). That is shockopt's completion rule for the part no nominal event",
        "exercises, and the report says where it begins and that the damper does not lock on it.",
        "",
        "One part for nine operating scenarios (`problems/robust.yaml`: the oil consistency K",
        "and the pad stiffness each x {0.9, 1.0, 1.1}, worst case, the impact velocity chosen",
        "per shot within 14-16 m/s), verified with each scenario's values: the worst scenario",
        f"({worst['name']}) at {_pct(worst['verified']['nrmse'])} %, the nominal at "
        f"{_pct(nominal['verified']['nrmse'])} %; the part designed for the nominal values",
        f"alone reaches {_pct(rob['nominal_only_design_worst_nrmse'])} % on the same scenarios. "
        + (
            f"In {len(low)} scenarios the peak is "
            f"{_pct(-max(r['verified']['peak_error'] for r in low), '.1f')}-"
            f"{_pct(-min(r['verified']['peak_error'] for r in low), '.1f')} % low, outside the "
            "default +-10 %: the worst-case objective weighs the nrmse, not the peak."
            if low
            else "Every scenario's peak is within the default +-10 % (each scenario's peak "
            "is held in the band less design.margin by rows of the shared NLP), so the part "
            f"meets the criteria in all nine: verdict "
            f"{'MEETS' if rob['verdict']['met'] else 'DOES NOT MEET'}."
        ),
        "",
        f"Tolerance analysis of the reference part (`problems/tolerance.yaml`): yield "
        f"{_pct(tol['yield'], '.1f')} % of {tol['samples']} samples;",
        f"nrmse median {_pct(nr['median'])} %, 95th percentile {_pct(nr['p95'])} %; peak error "
        f"{_pct(pk['min'], '+.1f')} % to {_pct(pk['max'], '+.1f')} %. The diameter",
        f"tolerance that keeps the nominal shot within the criteria: {d_lo:+.0f} / {d_hi:+.0f} um.",
        "Sensitivities, per step of each input (the three largest in the peak error): "
        + "; ".join(
            f"{r['input']} per {r['per']}: peak error {_pct(r['d_peak_error_per_step'], '+.2f')}"
            f", nrmse {_pct(r['d_nrmse_per_step'], '+.2f')} points"
            for r in sorted(tol["sensitivities"], key=lambda r: -abs(r["d_peak_error_per_step"]))[
                :3
            ]
        )
        + ".",
        "",
        *yield_lines(root),
        "",
        *machine_lines(root, ref),
        "",
        *calibration_lines(root),
        "",
        *campaign_lines(root),
        END,
    ]
    return "\n".join(lines)


def calibration_lines(root: Path) -> list[str]:
    """From test shots to the machine: the worked example's fitted values."""
    from shockopt.physics.parameters import BY_KEY

    cal = _summary(root, "calibration/fit")
    true = _true_values(root)
    lines = [
        "From test shots (`results/calibration/shots`: three synthetic shots of a machine "
        "unlike the textbook,",
        "1 % noise, two parts, 12-15 m/s; `shockopt calibrate`, "
        f"{cal['elapsed_s']:.0f} s): the fitted values and their 95 % intervals.",
        "",
        "| value | textbook start | fitted | 95 % interval | the machine's | identified |",
        "|---|---:|---:|---|---:|---|",
    ]
    for key, p in cal["parameters"].items():
        row = BY_KEY[key]
        f = row.factor
        unit = "" if row.display == "-" else f" {row.display}"
        lo, hi = p["ci95"]
        lines.append(
            f"| {row.label} | {p['initial'] * f:.4g}{unit} | {p['value'] * f:.4g}{unit} | "
            f"{lo * f:.4g} to {hi * f:.4g} | {true[key] * f:.4g}{unit} | "
            f"{'yes' if p['identified'] else '**no**'} |"
        )
    worst = max(max(s["nrmse_after"].values()) for s in cal["shots"])
    before = max(max(s["nrmse_before"].values()) for s in cal["shots"])
    lines += [
        "",
        f"Every channel of every shot: nrmse {before * 100:.1f} % at the textbook values, "
        f"{worst * 100:.2f} % fitted (the noise is 1 %).",
        *(f"Not identified: {w}." for w in cal["not_identified"]),
        *([f"What the shots determine: {cal['identifiability'][0]}."] if cal["power_law"] else []),
        f"Intervals: {cal['interval_method']}; on these white-noise records they are the "
        "Gauss-Newton ones of independent errors (docs/calibrate.md gives their coverage on "
        "filtered, coloured records).",
        "",
        *recut_lines(root),
    ]
    return lines


def campaign_lines(root: Path) -> list[str]:
    """The test campaign: the worked example's plan and the synthetic hall's shares."""
    plan = _summary(root, "campaign/plan")
    demo = json.loads((root / "results/campaign/demo.json").read_text())
    n = plan["next_shot"]
    share = {}
    for r in demo["rows"]:
        met, judged = share.get(r["policy"], (0, 0))
        share[r["policy"]] = (met + r["judged_met"], judged + r["judged"])
    seeds = len({r["seed"] for r in demo["rows"]})

    def of(policy):
        met, judged = share[policy]
        return f"{met}/{judged}"

    met = sum(s["verdict"]["met"] for s in plan["shots"])
    return [
        f"A test campaign (`results/campaign`, docs/campaign.md): {len(plan['shots'])} shots of a "
        f"synthetic hall, {met} met; `shockopt campaign` learned the machine from them and plans",
        f"the next at {n['impact_velocity_m_s']:.2f} m/s (p_meet {n['p_meet']:.0%}). Over "
        f"{seeds} simulated campaigns of 10 shots (judged from shot {demo['from_shot']}), the "
        f"planner met {of('planner')}, the oracle that knows the true machine {of('oracle')}, "
        f"the operating chart {of('chart')} and the fixed 15 m/s {of('fixed')}.",
    ]


def recut_lines(root: Path) -> list[str]:
    """The corrected part: the shot part cut again for the calibrated machine."""
    cut = _summary(root, "calibration/recut")
    row = cut["limits"]["recut"]
    broken = cut["limit_violations"]
    limits = "every limit holds" if not broken else "it breaks: " + "; ".join(broken)
    return [
        "The corrected part (`results/calibration/recut`): the reference part, which the shots "
        "were made with,",
        "cut again for the calibrated machine (`design.recut_of`, the profile transcription): "
        f"verified {_pct(cut['verified']['nrmse'])} %, peak error "
        f"{_pct(cut['verified']['peak_error'], '+.1f')} %,",
        f"its gap nowhere below the shot part's (smallest ratio {row['value']:.4f}); {limits}. "
        "The machining table's notes give the diameter to remove per station.",
    ]


def _true_values(root: Path) -> dict:
    """The machine the example's shots come from (benchmarks/example_shots.py)."""
    return json.loads((root / "results/calibration/shots/truth.json").read_text())


def yield_lines(root: Path) -> list[str]:
    """The yield of the reference, robust and yield-designed parts under
    problems/tolerance.yaml's scatter, and the yield design's own figures."""
    parts = [
        ("the reference part", "reference"),
        ("the robust part (`problems/robust.yaml`, worst of nine scenarios)", "robust"),
        ("the yield part (`problems/yield.yaml`, design.robust: yield)", "yield"),
    ]
    tols = {k: _summary(root, f"{k}/tolerance") for _, k in parts}
    keys = list(tols["reference"]["failed_by"])
    labels = {"nrmse": "nrmse", "peak_error": "peak", "time_to_peak_error": "time to peak"}
    y = _summary(root, "yield/design")
    share = y["yield"]
    stage = y["stages"][-1]
    ref = tols["reference"]
    criteria = ", ".join(ref["acceptance"]["criteria"])
    alone = _pct(share["nominal_only_design_verified_share"], ".0f")
    return [
        f"Yield under `problems/tolerance.yaml`'s scatter ({ref['samples']} samples, "
        f"`shockopt tolerance`; {criteria}):",
        "",
        "| part | yield [%] | "
        + " | ".join(f"samples missing the {labels.get(k, k)}" for k in keys)
        + " |",
        "|---|---:|" + "---:|" * len(keys),
        *(
            f"| {label} | {_pct(tols[k]['yield'], '.1f')} | "
            + " | ".join(str(tols[k]["failed_by"][c]) for c in keys)
            + " |"
            for label, k in parts
        ),
        "",
        "The yield design maximizes a smooth share of its nominal values and "
        f"{share['samples'] - 1} samples of that scatter: "
        f"{_pct(share['surrogate_share'], '.0f')} % as designed, {share['met']} of "
        f"{share['samples']} meeting verified (the part for the nominal values alone: "
        f"{alone} %); its shared stage took {stage['iterations']} SQP iterations, "
        f"{stage['solve_time_s']:.0f} s.",
    ]


def machine_lines(root: Path, ref: dict) -> list[str]:
    """Beyond the paper: the reference part on the machine's model, beside the part
    designed with its kinetic loss and compressible column (problems/machine.yaml)."""
    mach = _summary(root, "machine/design")
    m, a = mach["model"]["values"], ref["adequacy"]
    on_machine = mach["compared"]["verified"]

    def row(label, on, v):
        return f"| {label} | {on} | {_pct(v['nrmse'])} | {_pct(v['peak_error'], '+.1f')} |"

    return [
        "Beyond the paper's damper (`problems/machine.yaml`: kinetic loss zeta = "
        f"{m['kinetic_loss']:g}, a compressible {m['oil_column'] * 1e3:.0f} mm oil column of",
        f"{m['bulk_modulus'] * 1e-9:g} GPa). The reference design is exact for the paper's "
        "idealized damper, and its report says so: on its",
        f"verified run the gap jet reaches {a['max_gap_flow_speed_m_s']:.0f} m/s (Reynolds "
        f"number {a['max_reynolds']:.0f}), its kinetic pressure is "
        f"{a['kinetic_pressure_ratio_at_peak']:.1f} times the viscous one",
        f"at the damper's peak ({a['max_kinetic_pressure_ratio']:.1f} at most), the oil "
        f"column's time constant is {a['compressibility_time_constant_s'] * 1e3:.2f} ms, and "
        f"{a['dissipated_energy_J'] * 1e-3:.0f} kJ heat the column by "
        f"{a['mean_temperature_rise_K']:.0f} K.",
        "",
        "| part | verified on | nrmse [% of peak] | peak error [%] |",
        "|---|---|---:|---:|",
        row(
            "the reference part (designed on the paper's model)",
            "the paper's model",
            ref["verified"],
        ),
        row("the reference part", "the machine's model", on_machine),
        row("the part designed with both effects", "the machine's model", mach["verified"]),
        "",
        "![the reference part and the machine's part on the machine's model]"
        "(results/machine/design/force.png)",
    ]


def block_of(text: str) -> str:
    m = re.search(re.escape(BEGIN) + r".*?" + re.escape(END), text, flags=re.S)
    if m is None:
        raise SystemExit(f"README.md has no {BEGIN} ... {END} block")
    return m.group(0)


def update(readme: Path = ROOT / "README.md") -> None:
    text = readme.read_text()
    readme.write_text(text.replace(block_of(text), render(readme.parent)))


if __name__ == "__main__":
    update()
    print("README.md: the results block rewritten from results/")
