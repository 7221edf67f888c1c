"""The folder of ``shockopt calibrate``: summary.json, calibrated.yaml, a figure per shot
(measured against fitted, each channel, with the residual), report.md and report.html."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from shockopt.folders import write_json
from shockopt.physics.parameters import BY_KEY
from shockopt.plotting import MS, panels_plot

#: how a channel is shown: (label, unit, factor from SI)
CHANNEL_DISPLAY = {
    "muzzle_force_N": ("muzzle force", "MN", 1e-6),
    "pressure_Pa": ("chamber pressure", "MPa", 1e-6),
    "stroke_m": ("stroke", "mm", 1e3),
}


def summary(cal, spec, problem, shots_file: str, files=()) -> dict:
    """summary.json (SI values, units in the keys' records); ``files``: the shots' and
    parts' files, hashed into the provenance."""
    from shockopt.provenance import stamp

    params = {}
    for i, key in enumerate(cal.fit):
        params[key] = {
            "value": float(cal.values[i]),
            "initial": float(cal.initial[i]),
            "std_error": float(cal.std[i]),
            # the Gauss-Newton standard error of independent errors, for comparison
            "std_error_independent": float(cal.std_white[i]),
            "ci95": [float(v) for v in cal.ci95[i]],
            "unit": BY_KEY[key].si,
            "bounds": list(spec.bounds_of(key)),
            "identified": cal.identified[i],
            "prior_rel_half_width": float(cal.prior_rel_half_width[i]),
            # the interval holds only if the values held fixed are right (misfit below)
            "conditional": cal.misfit_ratio is not None,
        }
    curves = ("t", "measured", "fitted")
    shots = [{k: v for k, v in rec.items() if k not in curves} for rec in cal.shots]
    return {
        "shots_file": shots_file,
        "problem": problem.source,
        "model": problem.model.describe_submodels(),
        "parameters": params,
        "correlation": {"names": cal.names, "matrix": cal.correlation.tolist()},
        "condition_number": cal.condition_number,
        "interval_method": cal.interval_method,
        "identified_rule": cal.identified_rule,
        "not_identified": cal.reasons,
        "directions": cal.directions,
        "power_law": cal.power_law,
        "identifiability": cal.identifiability,
        "noise": cal.noise,
        "misfit": {
            "flagged": cal.misfit_ratio is not None,
            "ratio": cal.misfit_ratio,
            "sentence": cal.misfit_text,
            "blocks": cal.misfit,
        },
        "shots": shots,
        # the rms over every shot's channels of their nrmse after the fit
        "residual_rms": _rms([v for sh in shots for v in sh["nrmse_after"].values()]),
        "degrees_of_freedom": cal.dof,
        "starts": cal.starts,
        "filter": spec.filter,
        "elapsed_s": cal.elapsed_s,
        "provenance": stamp(problem, [shots_file, *files]),
    }


def _rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def calibrated_problem(problem, cal, problem_path: Path) -> dict:
    """The problem file's own mapping with the fitted values (SI), complete: file
    references made absolute, so that it is read the same from any folder."""
    from shockopt.config.textfiles import read_yaml_mapping

    raw = read_yaml_mapping(problem_path, "name, model, ...")
    raw["name"] = f"{problem.name}_calibrated"
    raw["description"] = (
        f"{problem.name} with {', '.join(cal.fit)} fitted to measured shots "
        f"(shockopt calibrate); {raw.get('description', '')}".strip()
    )
    model = dict(raw.get("model") or {})
    model.update({k: float(v) for k, v in zip(cal.fit, cal.values, strict=True)})
    raw["model"] = model
    target = raw.get("target")
    if isinstance(target, dict) and "file" in target:
        target["file"] = str((problem_path.parent / target["file"]).resolve())
    return raw


def shot_figure(path: Path, record: dict) -> None:
    """Measured (dashed) and fitted, per channel, with the residual below each."""
    t = record["t"] * MS
    panels = []
    for name, meas in record["measured"].items():
        label, unit, f = CHANNEL_DISPLAY[name]
        fit = record["fitted"][name]
        lines = [("measured", t, meas * f, "k--"), ("fitted model", t, fit * f, "-")]
        residual = [("fitted - measured", t, (fit - meas) * f, "r-")]
        panels.append({"xlabel": "Time [ms]", "ylabel": f"{label} [{unit}]", "lines": lines})
        panels.append(
            {
                "xlabel": "Time [ms]",
                "ylabel": f"residual [{unit}]",
                "lines": residual,
                "legend": True,
            }
        )
    panels_plot(path, panels, f"{record['label']}: measured and fitted")


def write(folder: Path, cal, spec, problem, shots_file: str, problem_path: Path) -> dict:
    """Every file of the calibration into ``folder``; returns the summary."""
    base = Path(shots_file).parent
    files = sorted({str(base / f) for sh in spec.shots for f in (sh.file, sh.part)})
    s = summary(cal, spec, problem, shots_file, files)
    write_json(folder / "summary.json", s)
    text = yaml.safe_dump(calibrated_problem(problem, cal, problem_path), sort_keys=False)
    (folder / "calibrated.yaml").write_text(
        "# written by shockopt calibrate: the problem with the fitted values (SI)\n" + text
    )
    for i, record in enumerate(cal.shots):
        shot_figure(folder / f"shot{i + 1}.png", record)
    (folder / "report.md").write_text(report_md(s))
    (folder / "report.html").write_text(report_html(folder, s))
    return s


def parameter_rows(s: dict) -> list[list[str]]:
    rows = []
    for key, p in s["parameters"].items():
        row = BY_KEY[key]
        f, unit = row.factor, row.display
        lo, hi = p["ci95"]
        interval = f"[{lo * f:.5g}, {hi * f:.5g}]"
        values = [f"{p['initial'] * f:.5g}", f"{p['value'] * f:.5g}", f"{p['std_error'] * f:.3g}"]
        rows.append([row.label, *values, interval, unit, "yes" if p["identified"] else "NO"])
    return rows


HEADS = ["value", "start", "fitted", "std error", "95 % interval", "unit", "identified"]


def shot_rows(s: dict) -> list[list[str]]:
    rows = []
    for shot in s["shots"]:
        for ch, before in shot["nrmse_before"].items():
            after = shot["nrmse_after"][ch]
            speed = f"{shot['impact_velocity_m_s']:.4g}"
            name = CHANNEL_DISPLAY[ch][0]
            rows.append([shot["label"], speed, name, f"{before * 100:.2f}", f"{after * 100:.2f}"])
    return rows


SHOT_HEADS = ["shot", "impact velocity [m/s]", "channel", "nrmse before [%]", "after [%]"]


def report_md(s: dict) -> str:
    def table(heads, rows):
        lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
        return "\n".join([*lines, *("| " + " | ".join(r) + " |" for r in rows)])

    lacking = "\n".join(f"- **{w}**" for w in s["not_identified"]) or "- none: every value is"
    if not s["not_identified"]:
        lacking += " identified by these shots"
    misfit = s["misfit"]["sentence"]
    misfit = f"**Misfit: {misfit}.**" if misfit else "The residual is the records' noise."
    determined = "\n".join(f"- {line}" for line in s["identifiability"])
    return (
        f"""# Calibration from measured shots: {s["shots_file"]}

Problem: `{s["problem"]}` ({s["model"]}). {len(s["shots"])} shots; every channel
normalized by its own peak; residual rms {s["residual_rms"] * 100:.3g} % of the peaks
({s["degrees_of_freedom"]} degrees of freedom); condition number of the normal equations
{s["condition_number"]:.3g}.

## Fitted values

{table(HEADS, parameter_rows(s))}

## What the shots could not separate

{lacking}

Intervals: {s["interval_method"]}. Identified: {s["identified_rule"]}.

{misfit}

### What the shots determine

{determined}

## Shots

{table(SHOT_HEADS, shot_rows(s))}

"""
        + "\n".join(f"![shot {i + 1}](shot{i + 1}.png)" for i in range(len(s["shots"])))
        + "\n"
    )


def report_html(folder: Path, s: dict) -> str:
    from shockopt.output.document import _img
    from shockopt.output.templating import render

    images = [_img(folder / f"shot{i + 1}.png") for i in range(len(s["shots"]))]
    rows = parameter_rows(s)
    return render(
        "calibration.html",
        s=s,
        heads=HEADS,
        rows=rows,
        shot_heads=SHOT_HEADS,
        shot_rows=shot_rows(s),
        images=images,
    )
