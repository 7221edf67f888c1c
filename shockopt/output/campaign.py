"""The folder of ``shockopt campaign``: summary.json, report.md and report.html, the
machine's values over the campaign (machine.png: the estimate after each shot with its
95 % interval), each shot's measured force against the target (shots.png) and the next
shot's probability over the velocity range (next_shot.png)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from shockopt.folders import write_json
from shockopt.physics.parameters import BY_KEY
from shockopt.plotting import MN, MS, PANEL_MARGINS, figure

SHOT_HEADS = [
    "shot",
    "pad batch",
    "oil temperature [degC]",
    "impact velocity [m/s]",
    "nrmse [%]",
    "peak error [%]",
    "time-to-peak error [ms]",
    "verdict",
]
VALUE_HEADS = ["value", "unit", "before the shots", "now", "95 % interval", "shots"]


def _shown(key: str, v: float) -> float:
    return v * BY_KEY[key].factor


def summary(c, learned, judged, planned, elapsed: dict) -> dict:
    """summary.json (SI values)."""
    from shockopt.criteria import rules
    from shockopt.provenance import stamp

    dom = c.problem.to_domain()
    values = _values(c, learned)
    files = [str(c.path.parent / c.spec.part)] + [str(c.path.parent / s.file) for s in c.spec.shots]
    corridor = dom.curve.corridor
    shots = _shots(c, learned, judged)
    return {
        "campaign_file": str(c.path),
        "problem": os.path.normpath(c.path.parent / c.spec.problem),
        "part": c.spec.part,
        "model": dom.model.describe_submodels(),
        "acceptance": rules(dom.acceptance, None if corridor is None else corridor.describe()),
        "fit": list(c.spec.fit),
        "filter": c.spec.filter,
        "shots": shots,
        "met": sum(s["verdict"]["met"] for s in shots),
        "machine": {
            "values": values,
            "pad_batches": _batches(c, learned, values),
            "history": _history(learned),
            "noise": learned.noise,
            "method": (
                "Laplace filter: each shot's MAP under the estimate so far; sandwich covariance"
            ),
        },
        "next_shot": planned,
        "elapsed_s": elapsed,
        "provenance": stamp(dom, [str(c.path), *files]),
    }


def _values(c, learned) -> dict:
    u, est, prior = learned.unknowns, learned.final, learned.history[0]
    return {
        name: {
            "key": u.keys[j],
            "pad_batch": u.batches[j],
            "value": float(est.mean[j]),
            "std_error": float(est.std[j]),
            "ci95": [float(x) for x in est.ci95()[j]],
            "unit": BY_KEY[u.keys[j]].si,
            "prior": {"value": float(prior.mean[j]), "ci95": [float(x) for x in prior.ci95()[j]]},
            "shots": _shots_on(c, u.batches[j]),
        }
        for j, name in enumerate(u.names)
    }


def _batches(c, learned, values) -> dict:
    u = learned.unknowns
    return {
        b: {
            "pad_stiffness_N_m": values[n]["value"],
            "ci95": values[n]["ci95"],
            "inspected_N_m": (
                c.spec.pad_batches[b].pad_stiffness if b in c.spec.pad_batches else None
            ),
            "shots": values[n]["shots"],
        }
        for n, b in zip(u.names, u.batches, strict=True)
        if b is not None
    }


def _history(learned) -> list[dict]:
    names = learned.unknowns.names
    return [
        {
            "after_shots": h.shots,
            "values": {
                n: {"value": float(h.mean[j]), "ci95": [float(x) for x in h.ci95()[j]]}
                for j, n in enumerate(names)
            },
        }
        for h in learned.history
    ]


def _shots(c, learned, judged) -> list[dict]:
    out = []
    for i, (shot, (metrics, verdict)) in enumerate(zip(c.shots, judged, strict=True)):
        s = c.spec.shots[i]
        fitted = learned.fitted[i]
        out.append(
            {
                "label": shot.label,
                "file": s.file,
                "impact_velocity_m_s": s.impact_velocity,
                "oil_temperature_K": s.oil_temperature,
                "pad_batch": c.spec.batch_of(i),
                "metrics": {k: v for k, v in metrics.items() if not isinstance(v, list | dict)},
                "verdict": verdict.as_dict(),
                "model_nrmse": _model_nrmse(shot, fitted),
                "misfit": fitted["misfit"],
                "misfit_sentence": misfit_sentence(shot.label, fitted["misfit"]),
            }
        )
    return out


def misfit_sentence(label: str, tests: list[dict]) -> str | None:
    """The warning for a shot the learned model does not explain (None when it does)."""
    flagged = [m for m in tests if m["flagged"]]
    if not flagged:
        return None
    worst = max(flagged, key=lambda m: m["ratio"])
    return (
        f"{label}: the learned model does not explain this shot: its {worst['channel']} "
        f"residual is {worst['ratio']:.2g} times the record's noise in the signal's band: a "
        "value not learned is off, or the shot's record or velocity is wrong; the plan "
        "rests on the other shots as much as on it"
    )


def _shots_on(c, batch) -> int:
    if batch is None:
        return len(c.shots)
    return sum(c.spec.batch_of(i) == batch for i in range(len(c.shots)))


def _model_nrmse(shot, fitted: dict) -> float:
    meas = shot.channels["muzzle_force_N"]
    return float(np.sqrt(np.mean((fitted["muzzle_force_N"] - meas) ** 2)) / np.max(np.abs(meas)))


def shot_rows(s: dict) -> list[list[str]]:
    rows = []
    for sh in s["shots"]:
        m, T = sh["metrics"], sh["oil_temperature_K"]
        rows.append(
            [
                sh["label"],
                sh["pad_batch"],
                "-" if T is None else f"{T - 273.15:.1f}",
                f"{sh['impact_velocity_m_s']:.2f}",
                f"{m['nrmse'] * 100:.2f}",
                f"{m['peak_error'] * 100:+.2f}",
                f"{m['time_to_peak_error_s'] * 1e3:+.3f}",
                "met" if sh["verdict"]["met"] else "NOT MET: " + "; ".join(sh["verdict"]["missed"]),
            ]
        )
    return rows


def value_rows(s: dict) -> list[list[str]]:
    rows = []
    for name, v in s["machine"]["values"].items():
        p = BY_KEY[v["key"]]
        lo, hi = (_shown(v["key"], x) for x in v["ci95"])
        rows.append(
            [
                name,
                p.display,
                f"{_shown(v['key'], v['prior']['value']):.4g}",
                f"{_shown(v['key'], v['value']):.4g}",
                f"{lo:.4g} to {hi:.4g}",
                str(v["shots"]),
            ]
        )
    return rows


def next_lines(s: dict) -> list[str]:
    """The next-shot card, as the terminal and both reports say it."""
    n = s["next_shot"]
    pr = n["predicted"]
    T = n["oil_temperature_K"]
    where = f"oil {T - 273.15:.1f} degC, " if T is not None else ""
    lines = [
        f"next shot: fire at {n['impact_velocity_m_s']:.2f} m/s ({where}pad batch "
        f"{n['pad_batch']}): p_meet {n['p_meet']:.0%} ({n['samples']} draws)",
    ]
    if pr["nrmse"] is not None:
        lines.append(
            f"predicted: nrmse {pr['nrmse'] * 100:.2f} %, peak error "
            f"{pr['peak_error'] * 100:+.2f} %, time-to-peak error "
            f"{pr['time_to_peak_error_s'] * 1e3:+.3f} ms"
        )
    for v in pr["limit_violations"]:
        lines.append(f"warning: the predicted shot breaks a limit: {v}")
    return lines


def machine_figure(path: Path, s: dict) -> None:
    """One panel per learned value: the estimate after each shot with its 95 % interval."""
    names = list(s["machine"]["values"])
    hist = s["machine"]["history"]
    with figure(path, len(names), 1, figsize=(7, 2.1 * len(names) + 0.6), squeeze=False) as (
        _,
        axes,
    ):
        for ax, name in zip(axes[:, 0], names, strict=True):
            key = s["machine"]["values"][name]["key"]
            p = BY_KEY[key]
            x = [h["after_shots"] for h in hist]
            y = np.array([_shown(key, h["values"][name]["value"]) for h in hist])
            ci = np.array([[_shown(key, c) for c in h["values"][name]["ci95"]] for h in hist])
            ax.fill_between(
                x, ci[:, 0], ci[:, 1], color="C0", alpha=0.2, lw=0, label="95 % interval"
            )
            ax.plot(x, y, "o-", color="C0", label="estimate")
            ax.axhline(y[0], color="k", ls="--", lw=1, label="before the shots")
            ax.set_ylabel(f"{name}\n[{p.display}]", fontsize=8)
            ax.set_xlabel("Shots learned from")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="best")
        axes[0, 0].set_title("The machine over the campaign")


def shots_figure(path: Path, s: dict, curve, records: list) -> None:
    """Each shot's measured force (as judged: filtered as declared) against the target."""
    n = max(len(records), 1)
    cols = min(n, 3)
    rows = -(-n // cols)
    with figure(path, rows, cols, figsize=(3.2 * cols + 0.6, 2.5 * rows + 0.5), squeeze=False) as (
        _,
        axes,
    ):
        for k, ax in enumerate(axes.flat):
            if k >= len(records):
                ax.axis("off")
                continue
            t, F = records[k]
            sh = s["shots"][k]
            tt = np.linspace(0, curve.duration, 600)
            ax.plot(tt * MS, curve.force(tt) * MN, "k--", lw=1.2, label="target")
            ax.plot(
                t * MS, F * MN, "C3" if not sh["verdict"]["met"] else "C0", lw=1, label="measured"
            )
            verdict = "met" if sh["verdict"]["met"] else "not met"
            ax.set_title(f"{sh['label']} ({sh['pad_batch']}): {verdict}", fontsize=8)
            ax.set_xlabel("Time [ms]", fontsize=8)
            ax.set_ylabel("Muzzle force [MN]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6, loc="upper right")


def next_figure(path: Path, s: dict) -> None:
    n = s["next_shot"]
    curve = n["probability_curve"]
    with figure(path, figsize=(7, 3.2), margins=PANEL_MARGINS) as (_, ax):
        ax.plot(
            curve["impact_velocity_m_s"],
            np.array(curve["p_meet"]) * 100,
            "-",
            label="p_meet (interpolated)",
        )
        ax.axvline(
            n["impact_velocity_m_s"],
            color="C2",
            label=f"planned {n['impact_velocity_m_s']:.2f} m/s",
        )
        ax.plot(
            [n["impact_velocity_m_s"]],
            [n["p_meet"] * 100],
            "o",
            color="C2",
            label="p_meet, run directly",
        )
        ax.axhline(80, color="k", ls="--", lw=1, label="80 %")
        ax.set_xlabel("Aimed impact velocity [m/s]")
        ax.set_ylabel("Probability of meeting [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)


def warnings(s: dict) -> list[str]:
    return [sh["misfit_sentence"] for sh in s["shots"] if sh["misfit_sentence"]]


def report_md(s: dict) -> str:
    def table(heads, rows):
        lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
        return "\n".join([*lines, *("| " + " | ".join(r) + " |" for r in rows)])

    advice = "\n".join(f"- {a}" for a in s["next_shot"]["advice"]) or "- none needed"
    criteria = "; ".join(s["acceptance"])
    return f"""# Test campaign: {s["campaign_file"]}

Problem `{s["problem"]}` ({s["model"]}), part `{s["part"]}`. Acceptance: {criteria}.
{len(s["shots"])} shots, {s["met"]} met. Learned: {", ".join(s["fit"])}
({s["machine"]["method"]}).

## Next shot

{chr(10).join("- " + line for line in next_lines(s))}

Advice:

{advice}

![next shot](next_shot.png)

## Shots

{table(SHOT_HEADS, shot_rows(s))}

{chr(10).join("**Warning: " + w + ".**" for w in warnings(s))}

![shots](shots.png)

## The machine

{table(VALUE_HEADS, value_rows(s))}

![machine](machine.png)
"""


def report_html(folder: Path, s: dict) -> str:
    from shockopt.output.document import _img
    from shockopt.output.templating import render

    return render(
        "campaign.html",
        s=s,
        next_lines=next_lines(s),
        shot_heads=SHOT_HEADS,
        shot_rows=shot_rows(s),
        value_heads=VALUE_HEADS,
        value_rows=value_rows(s),
        warnings=warnings(s),
        images={k: _img(folder / f"{k}.png") for k in ("next_shot", "shots", "machine")},
    )


def write(folder: Path, c, learned, judged, planned, elapsed) -> dict:
    s = summary(c, learned, judged, planned, elapsed)
    write_json(folder / "summary.json", s)
    records = [(sh.t - sh.spec.t_offset, sh.channels["muzzle_force_N"]) for sh in c.shots]
    machine_figure(folder / "machine.png", s)
    shots_figure(folder / "shots.png", s, c.problem.to_domain().curve, records)
    next_figure(folder / "next_shot.png", s)
    (folder / "report.md").write_text(report_md(s))
    (folder / "report.html").write_text(report_html(folder, s))
    return s
