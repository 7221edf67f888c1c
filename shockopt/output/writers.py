"""Result folders of ``shockopt design`` (optimal and reverse) and their failures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shockopt.output.folders import atomic_dir, write_csv, write_json
from shockopt.output.plots import MM, MN, MPA, MS, force_plot, panels_plot
from shockopt.physics.model import state, stroke
from shockopt.physics.shaft import strictly_increasing


def failed_dir(out: Path) -> Path:
    return Path(str(out) + "-failed")


def write_failure(out: Path, problem, status: str, parts: dict, message: str) -> Path:
    """A failed/unattainable run: summary.json + report.md in <out>-failed, nothing else."""
    target = failed_dir(out)
    summary = {"status": status, "problem": problem.name, "message": message}
    if "checks" in parts:
        summary["attainability"] = [c.__dict__ for c in parts["checks"]]
    res = parts.get("ocp")
    if res is not None:
        summary.update(
            {
                "return_status": res.return_status,
                "iterations": res.iterations,
                "solve_time_s": res.solve_time_s,
                "constraint_violations": {n: v for n, v in res.violations},
                "stages": parts["info"]["stages"],
            }
        )
    with atomic_dir(target) as tmp:
        write_json(tmp / "summary.json", summary)
        (tmp / "report.md").write_text(
            f"# {problem.name}: design {status.upper()}\n\n{message}\n\n"
            "No core-shaft profile was produced: this is not a design.\n"
        )
    return target


def gap_columns(t, h):
    t, h = strictly_increasing(t, h, min_step=1e-12)
    return {"time_s": t, "gap_m": h}


def write_reverse(out: Path, problem, rd, ver, elapsed: float) -> None:
    from shockopt.output.report import reverse_report

    with atomic_dir(out) as tmp:
        write_csv(tmp / "schedule.csv", gap_columns(rd.t, rd.h))
        write_csv(tmp / "profile.csv", ver.profile.columns(problem.model.gap_radius))
        write_csv(tmp / "trajectories.csv", ver.sim.columns())
        write_json(
            tmp / "summary.json",
            {
                "method": "reverse",
                "problem": problem.name,
                "damping_law": problem.model.damping_law,
                "run_time_s": elapsed,
                "moving_mass_kg": rd.moving_mass,
                "fixed_mass_kg": rd.fixed_mass,
                "recoil_impulse_Ns": rd.recoil_impulse,
                "notes": rd.notes,
                "verified": ver.metrics,
                "limits": ver.sim.summary["limits"],
                "limit_violations": ver.sim.summary["limit_violations"],
                "profile_reached_stroke_m": ver.profile.reached_m,
            },
        )
        force_plot(
            tmp / "force.png",
            problem.curve,
            [("reverse method, verified (h(s) simulated)", ver.sim.t, ver.sim.F_n)],
            f"{problem.name}: reverse method (m_v = {rd.moving_mass:.0f} kg)",
        )
        (tmp / "report.md").write_text(reverse_report(problem, rd, ver))


def write_design(out: Path, problem, summary: dict, res, ver, rd, rev) -> None:
    """The design folder (or ``<out>-failed`` for a verified run that breaks a limit)."""
    from shockopt.output.report import design_report

    with atomic_dir(out) as tmp:
        write_json(tmp / "summary.json", summary)
        write_csv(tmp / "schedule.csv", gap_columns(res.t, res.h))
        write_csv(tmp / "profile.csv", ver.profile.columns(problem.model.gap_radius))
        write_csv(tmp / "trajectories.csv", ver.sim.columns())
        _design_plots(tmp, problem, res, ver, rev)
        (tmp / "report.md").write_text(design_report(problem, summary, res, ver, rd, rev))


def _profile_lines(prof):
    """The exercised part of the profile solid, the completion (gap held) dashed."""
    s, h, r = prof.stroke_m, prof.gap_m, prof.reached_m
    used = s <= r
    lines = [("core-shaft profile h(s), exercised by the event", s[used] * MM, h[used] * MM, "-")]
    if not used.all():
        lines.append(
            (
                "completion to the stroke limit (gap held, not exercised)",
                np.array([r, s[-1]]) * MM,
                np.array([h[used][-1], h[-1]]) * MM,
                "--",
            )
        )
    return lines


def _design_plots(tmp: Path, problem, res, ver, rev) -> None:
    sim = ver.sim
    lines = [
        ("optimal, predicted (collocation)", res.t, res.F_n),
        ("optimal, verified (h(s) simulated)", sim.t, sim.F_n),
    ]
    if rev is not None:
        lines.append(("reverse method, verified", rev.sim.t, rev.sim.F_n))
    force_plot(tmp / "force.png", problem.curve, lines, f"{problem.name}: muzzle force")
    s_pred = stroke(res.x)
    panels_plot(
        tmp / "gap.png",
        [
            {
                "xlabel": "Time [ms]",
                "ylabel": "Gap h [mm]",
                "lines": [
                    ("optimal h(t)", res.t * MS, res.h * MM, "-"),
                    ("h(s(t)) in the verification", sim.t * MS, sim.h * MM, ":"),
                ],
            },
            {
                "xlabel": "Stroke s [mm]",
                "ylabel": "Gap h [mm]",
                "lines": _profile_lines(ver.profile),
                "legend": True,
            },
        ],
        f"{problem.name}: throttle gap",
    )
    v_lines = []
    for name, body in (("v1", "cannon v1"), ("v2", "moving block v2"), ("v3", "fixed block v3")):
        v_lines.append((f"{body}, verified", sim.t * MS, state(sim.x, name), "-"))
        v_lines.append((f"{body}, predicted", res.t * MS, state(res.x, name), "--"))
    panels_plot(
        tmp / "states.png",
        [
            {"xlabel": "Time [ms]", "ylabel": "Velocity [m/s]", "lines": v_lines},
            {
                "xlabel": "Time [ms]",
                "ylabel": "Stroke s [mm]",
                "lines": [
                    ("verified", sim.t * MS, sim.stroke * MM, "-"),
                    ("predicted", res.t * MS, s_pred * MM, "--"),
                ],
            },
            {
                "xlabel": "Time [ms]",
                "ylabel": "Chamber pressure [MPa]",
                "lines": [
                    ("verified", sim.t * MS, sim.dp * MPA, "-"),
                    ("predicted", res.t * MS, res.dp * MPA, "--"),
                    (
                        "limit",
                        np.array([0, sim.t[-1] * MS]),
                        np.full(2, problem.design.pressure_limit * MPA),
                        "r:",
                    ),
                ],
            },
            {
                "xlabel": "Time [ms]",
                "ylabel": "Damper force F_DM [MN]",
                "lines": [
                    ("verified", sim.t * MS, sim.F_DM * MN, "-"),
                    ("predicted", res.t * MS, res.F_DM * MN, "--"),
                ],
            },
        ],
        f"{problem.name}: velocities, stroke, pressure",
    )
