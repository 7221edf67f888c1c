"""The folder of a tolerance analysis: samples.csv, summary.json and the plots."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from shockopt.criteria import CRITERIA, bounds_of
from shockopt.folders import atomic_dir, write_json
from shockopt.physics.parameters import BY_KEY

#: the criteria whose spread is shown whether or not they are judged
ALWAYS_SHOWN = ("nrmse", "peak_error", "time_to_peak_error")
CORRIDOR = ("corridor_excursion", "outside the corridor [% of target peak]", 100.0, None)


def histograms(acceptance: dict) -> list[tuple]:
    """(metric key, axis label, factor to the label's unit, criterion or None) of every
    criterion judged by ``acceptance`` or always shown, and the corridor's excursion."""
    judged = bounds_of(acceptance)
    shown = [c for c in CRITERIA if c.key in judged or c.key in ALWAYS_SHOWN]
    return [(c.metric, c.axis_label, c.factor, c) for c in shown] + [CORRIDOR]


def input_label(key: str) -> tuple[str, float]:
    """(axis label with the unit, SI -> that unit) of a tolerance input."""
    if key == "oil_temperature":
        return "oil temperature [K]", 1.0
    if key in ("gap_offset", "gap_waviness"):
        return f"{key.replace('_', ' ')} [um]", 1e6
    if key == "gap_waviness_phase":
        return "waviness phase [rad]", 1.0
    p = BY_KEY[key]
    return f"{p.label} [{p.display}]", p.factor


def save_tolerance(result, summary: dict, folder: Path) -> Path:
    folder = Path(folder)
    with atomic_dir(folder) as tmp:
        _samples_csv(tmp / "samples.csv", result)
        write_json(tmp / "summary.json", summary)
        (tmp / "report.md").write_text(tolerance_report(result, summary))
        _histograms(tmp / "histograms.png", result)
        if result.inputs:
            _against_inputs(tmp / "inputs.png", result)
        if result.chart:
            _chart_csv(tmp / "operating_chart.csv", result.chart)
            _chart_plot(tmp / "operating_chart.png", result)
    return folder


def _samples_csv(path: Path, r) -> None:
    cols = ["sample", *r.inputs, *r.metrics, "ended_by", "accepted", "error"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([_si_name(c) for c in cols])
        for row in r.rows:
            out = []
            for c in cols:
                v = r.accepted(row) if c == "accepted" else row.get(c, "")
                out.append(f"{v:.9g}" if isinstance(v, float) else v)
            w.writerow(out)


def _si_name(key: str) -> str:
    """Column names carry their SI unit."""
    if key in ("gap_offset", "gap_waviness"):
        return f"{key}_m"
    if key == "gap_waviness_phase":
        return "gap_waviness_phase_rad"
    if key == "oil_temperature":
        return "oil_temperature_K"
    if key in BY_KEY:
        unit = BY_KEY[key].si.replace("*", "_").replace("/", "_per_")
        return f"{key}_{unit}" if unit else key
    return key


def _histograms(path: Path, r) -> None:
    from shockopt.plotting import figure

    ok = [row for row in r.rows if not row["error"]]
    a = bounds_of(r.spec.acceptance.model_dump())
    shown = [h for h in histograms(a) if h[0] in r.metrics]
    size = (3.7 * len(shown), 3.6)
    with figure(path, 1, len(shown), figsize=size, squeeze=False) as (fig, axes):
        for ax, (key, label, f, c) in zip(axes[0], shown, strict=True):
            v = np.array([row[key] for row in ok]) * f
            step = r.problem.simulation.output_step * f  # times are on the output grid
            on_grid = c is not None and c.shown == "ms"
            bins = np.arange(v.min() - step / 2, v.max() + step, step) if on_grid else 40
            ax.hist(
                v, bins=bins, histtype="stepfilled", color="tab:blue", alpha=0.8, label="samples"
            )
            ax.axvline(r.nominal[key] * f, color="k", lw=1.5, label="nominal values")
            limit = a.get(c.key) if c is not None else None
            if limit is not None:
                lo = -limit * f if c.two_sided else 0
                for x in {lo, limit * f} - {0}:
                    ax.axvline(x, color="r", ls="--", lw=1.2)
                ax.plot([], [], "r--", label="the acceptance's nrmse bound")
            ax.set_xlabel(label)
            ax.set_ylabel("samples")
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(
            f"{r.problem.name}: {len(r.rows)} samples, yield {r.yield_fraction * 100:.1f} %"
        )


def _against_inputs(path: Path, r) -> None:
    from shockopt.plotting import figure

    ok = [row for row in r.rows if not row["error"]]
    keys = r.inputs
    cols = min(3, len(keys))
    rows = -(-len(keys) // cols)
    acc = np.array([r.accepted(row) for row in ok])
    size = (3.8 * cols, 3.2 * rows)
    with figure(path, rows, cols, figsize=size, squeeze=False, dpi=90) as (fig, axes):
        y = np.array([row["nrmse"] for row in ok]) * 100
        for ax, key in zip(axes.ravel(), keys, strict=False):
            label, f = input_label(key)
            x = np.array([row[key] for row in ok]) * f
            ax.plot(x[acc], y[acc], ".", ms=3, color="tab:blue", label="accepted")
            ax.plot(x[~acc], y[~acc], ".", ms=3, color="tab:red", label="not accepted")
            ax.axhline(r.spec.acceptance.nrmse * 100, color="r", ls="--", lw=1)
            ax.set_xlabel(label)
            ax.set_ylabel("nrmse [% of target peak]")
            ax.grid(alpha=0.3)
        for ax in axes.ravel()[len(keys) :]:
            ax.set_visible(False)
        axes[0, 0].legend(fontsize=8)
        fig.suptitle(f"{r.problem.name}: the fit against each input")


def _pts(v) -> str:
    return "-" if v is None else f"{v * 100:+.4f}"


def tolerance_report(r, summary: dict) -> str:
    """report.md: the yield against the criteria, the spread of the metrics, the ranked
    sensitivities (engineering units in every column)."""
    crit = r.criteria()
    lines = [
        f"# Tolerance analysis: {r.problem.name}",
        "",
        f"{summary['samples']} samples (seed {summary['seed']}), the part simulated with each "
        f"sample's values. **Yield {summary['yield'] * 100:.1f} %** against "
        f"{', '.join(crit)}; not simulated: {summary['not_simulated']}, not ended: "
        f"{summary['not_ended']}.",
        "",
        "## Inputs",
        "",
        "| input | distribution | width |",
        "|---|---|---|",
    ]
    for key, s in r.spec.inputs.items():
        label, f = input_label(key)
        unit = label[label.rindex("[") + 1 : -1]
        unit = "" if unit == "-" else f" {unit}"
        width = f"{s.width * 100:g} % of nominal" if s.relative else f"{s.width * f:g}{unit}"
        kind = "std" if s.distribution == "normal" else "half width"
        lines.append(f"| {label} | {s.distribution} | {kind} {width} |")
    lines += ["", "## Metrics over the samples", ""]
    lines += ["| metric | nominal | 5 % | median | 95 % |", "|---|---:|---:|---:|---:|"]
    for key, label, f, _ in histograms(r.spec.acceptance.model_dump()):
        st = summary["metrics"].get(key)
        if key not in r.metrics:
            continue
        if st:
            lines.append(
                f"| {label} | {r.nominal[key] * f:.3f} | {st['p5'] * f:.3f} | "
                f"{st['median'] * f:.3f} | {st['p95'] * f:.3f} |"
            )
    lines += _sensitivity_lines(r)
    lines += _allocation_lines(summary)
    lines += chart_report(r)
    if r.chart:
        lines += ["", "![operating chart](operating_chart.png)"]
    lines += [
        "",
        "![histograms](histograms.png)",
        "",
        "![the fit against each input](inputs.png)",
        "",
    ]
    return "\n".join(lines)


def _allocation_lines(summary: dict) -> list[str]:
    """The tolerance allocation: each input's band, as a purchase specification."""
    alloc = summary.get("allocation")
    if not alloc:
        return []
    first = next(iter(alloc.values()))
    lines = [
        "",
        "## Tolerance allocation",
        "",
        f"For a yield of at least {first['floor'] * 100:.3g} % (its lower 95 % confidence "
        "bound over these samples), each input alone widened or narrowed, the others at "
        "their declared spreads, the same samples throughout:",
        "",
        "| input | band, times the declared | yield [%] | lower 95 % bound [%] |",
        "|---|---:|---:|---:|",
    ]
    for key, rec in alloc.items():
        lines.append(
            f"| {input_label(key)[0]} | {rec['scale_of_declared']:.3g} | "
            f"{rec['yield'] * 100:.1f} | {rec['yield_lower95'] * 100:.1f} |"
        )
    lines += ["", *(f"- {rec['sentence']}" for rec in alloc.values())]
    return lines


def _sensitivity_lines(r) -> list[str]:
    """report.md's table of the nominal run's sensitivities (none without them)."""
    lines = []
    if r.sensitivities:
        lines += [
            "",
            "## Sensitivities of the nominal run",
            "",
            "Change of each metric per step of the input (1 % of its nominal value, 1 um "
            "of the gap offset): central secants of whole simulations at +- one step. "
            "Linearity: how far the secants at +- half a step differ (largest of nrmse and "
            "peak error): the nrmse is at its minimum for the design, so its secants are "
            "small and far from linear; the Monte Carlo holds the whole effect. The peak "
            "error's local slope (CVODES forward sensitivities) checks its secant.",
            "",
            "| input | step | nrmse [% pts] | peak error [% pts] | peak error, local slope "
            "[% pts] | time to peak [ms] | impulse error [% pts] | linearity [%] | nrmse "
            "at spread [% pts] | peak error at spread [% pts] |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for row in r.sensitivities:
            label, _ = input_label(row["input"])
            at = [row.get(f"d_{m}_at_spread") for m in ("nrmse", "peak_error")]
            cells = [
                f"{row['d_nrmse_per_step'] * 100:+.4f}",
                f"{row['d_peak_error_per_step'] * 100:+.4f}",
                _pts(row["peak_error_local_slope_per_step"]),
                f"{row['d_time_to_peak_error_s_per_step'] * 1e3:+.4f}",
                f"{row['d_impulse_error_per_step'] * 100:+.4f}",
                f"{row['linearity'] * 100:.0f}",
                *("-" if v is None else f"{v * 100:+.3f}" for v in at),
            ]
            lines.append(f"| {label} | {row['per']} | " + " | ".join(cells) + " |")
    return lines


def _chart_csv(path: Path, rows) -> None:
    """The stand operator's table, engineering units in the column names."""
    cols = [
        "oil_temperature_degC",
        "consistency_Pa_s^n",
        "impact_velocity_m_per_s",
        "nrmse_percent",
        "peak_error_percent",
        "meets_acceptance",
        "nrmse_at_own_velocity_percent",
        "at_range_end",
        "limits_broken",
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            pct = [None if r[k] is None else r[k] * 100 for k in ("nrmse", "peak_error")]
            own = r["nrmse_at_own_velocity"]
            vals = [r["oil_temperature_K"] - 273.15, r["consistency"], r["impact_velocity"], *pct]
            cells = ["" if v is None else f"{v:.5g}" for v in vals]
            cells += [r["met"], "" if own is None else f"{own * 100:.5g}", r["at_range_end"]]
            cells.append("; ".join(r.get("limit_violations", [])))
            w.writerow(cells)


def _chart_plot(path: Path, r) -> None:
    from shockopt.plotting import figure

    rows = r.chart
    T = np.array([x["oil_temperature_K"] for x in rows]) - 273.15
    v = np.array([np.nan if x["impact_velocity"] is None else x["impact_velocity"] for x in rows])
    best = np.array([np.nan if x["nrmse"] is None else x["nrmse"] * 100 for x in rows])
    own = np.array(
        [
            np.nan if x["nrmse_at_own_velocity"] is None else x["nrmse_at_own_velocity"] * 100
            for x in rows
        ]
    )
    with figure(path, 2, 1, figsize=(7, 6), squeeze=False) as (fig, axes):
        ax = axes[0, 0]
        ax.plot(T, v, "o-", label="the chart's impact velocity")
        missed = np.array([not x["met"] for x in rows])
        if missed.any():
            ax.plot(T[missed], v[missed], "rx", ms=9, label="no velocity meets the acceptance")
        ax.axhline(
            r.problem.model.impact_velocity,
            color="k",
            ls="--",
            lw=1,
            label="the problem's impact velocity",
        )
        ax.set_xlabel("Oil temperature [degC]")
        ax.set_ylabel("Impact velocity V0 [m/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax = axes[1, 0]
        ax.plot(T, best, "o-", label="at the chart's impact velocity")
        ax.plot(T, own, "s--", label="at the problem's impact velocity")
        ax.axhline(
            r.spec.acceptance.nrmse * 100,
            color="r",
            ls="--",
            lw=1,
            label="the acceptance's nrmse bound",
        )
        ax.set_xlabel("Oil temperature [degC]")
        ax.set_ylabel("nrmse [% of target peak]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        axes[0, 0].set_title(f"{r.problem.name}: operating chart (the same part)")


def chart_report(r) -> list[str]:
    """The operating chart as a report table."""
    if not r.chart:
        return []
    lines = [
        "",
        "## Operating chart",
        "",
        "For each oil temperature, the impact velocity at which this part's run meets the "
        "acceptance with the least nrmse (the least-nrmse velocity when its run meets; else "
        "the nearest velocity at which it still does; a scan of the range, golden sections "
        "and bisections to 1 mm/s), every limit held on the continuous run. 'no' where no "
        "velocity of the range meets: the velocity is then the least-nrmse one, and the "
        "limits its run breaks are named.",
        "",
        "| oil temperature [degC] | K [Pa s^n] | impact velocity [m/s] | nrmse [%] | "
        "peak error [%] | meets | limits | least-nrmse velocity [m/s] | nrmse at the "
        "problem's velocity [%] |",
        "|---:|---:|---:|---:|---:|---|---|---:|---:|",
    ]
    for x in r.chart:
        f = [
            ("-" if x[k] is None else f"{x[k] * 100:.2f}")
            for k in ("nrmse", "peak_error", "nrmse_at_own_velocity")
        ]
        v = "-" if x["impact_velocity"] is None else f"{x['impact_velocity']:.3f}"
        if x["at_range_end"]:
            v += " (range end)"
        fitted = x["least_nrmse_velocity"]
        moved = "-" if fitted is None else f"{fitted:.3f}"
        broken = "; ".join(x.get("limit_violations", [])).replace("|", "\\|") or "hold"
        lines.append(
            f"| {x['oil_temperature_K'] - 273.15:.1f} | {x['consistency']:.4g} | "
            f"{v} | {f[0]} | {f[1]} | {'yes' if x['met'] else 'no'} | {broken} | {moved} | "
            f"{f[2]} |"
        )
    return lines
