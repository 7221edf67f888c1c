"""Result folders of ``shockopt design`` (optimal and reverse) and their failures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shockopt.folders import atomic_dir, write_csv, write_json
from shockopt.physics.model import state, stroke
from shockopt.physics.shaft import strictly_increasing
from shockopt.physics.states import BODIES
from shockopt.plotting import MM, MN, MPA, MS, force_plot, panels_plot


def failed_dir(out: Path) -> Path:
    return Path(str(out) + "-failed")


def save_design(r, folder: Path, pdf: bool = True) -> Path:
    """Write a design result; a result that is not a design goes to ``<folder>-failed``.

    Failed or unattainable: summary.json and report.md with the diagnosis, no profile.
    A verified run that breaks a limit: the complete folder, marked NOT accepted.
    """
    from shockopt.output.record import write_record
    from shockopt.output.report import report_for
    from shockopt.provenance import stamp

    target = folder if r.status == "converged" else failed_dir(folder)
    with atomic_dir(target) as tmp:
        summary = r.summary()
        summary["provenance"] = stamp(r.problem)
        if r.compared is not None:
            summary["compared"] = {k: v for k, v in r.compared.items() if k != "trajectory"}
        write_json(tmp / "summary.json", summary)
        (tmp / "report.md").write_text(report_for(r, summary))
        if r.status in ("failed", "unattainable"):
            return target
        p, ver = r.problem, r.verified
        write_csv(tmp / "profile.csv", ver.profile.columns(p.model.gap_radius))
        write_csv(tmp / "trajectories.csv", ver.trajectory.columns())
        if r.method == "reverse":
            write_csv(tmp / "schedule.csv", gap_columns(r.reverse.t, r.reverse.h))
            force_plot(
                tmp / "force.png",
                p.curve,
                [
                    (
                        "reverse method, verified (h(s) simulated)",
                        ver.trajectory.t,
                        ver.trajectory.F_n,
                    )
                ],
                f"{p.name}: reverse method (m_v = {r.reverse.moving_mass:.0f} kg)",
            )
        else:
            write_csv(tmp / "schedule.csv", gap_columns(r.ocp.t, r.ocp.h))
            _design_plots(tmp, p, r.ocp, ver, r.baseline, r.compared)
            if r.scenarios:
                _scenario_plot(tmp / "scenarios.png", p, r.scenarios)
        write_record(tmp, p, None if r.method == "reverse" else (r.ocp.t, r.ocp.F_n))
        from shockopt.output.document import build_document

        r.document = build_document(tmp, pdf=pdf)
    return target


def gap_columns(t, h):
    t, h = strictly_increasing(t, h, min_step=1e-12)
    return {"time_s": t, "gap_m": h}


def _profile_lines(prof):
    """The exercised part of the profile solid, the rest to the stroke limit dashed (the
    gap held: the completion rule)."""
    s, h, r = prof.stroke_m, prof.gap_m, prof.reached_m
    used = s <= r
    lines = [("core-shaft profile h(s), exercised by the event", s[used] * MM, h[used] * MM, "-")]
    if not used.all():
        s_rest = np.concatenate([s[used][-1:], s[~used]])
        h_rest = np.concatenate([h[used][-1:], h[~used]])
        lines.append(
            ("to the stroke limit (gap held, not exercised)", s_rest * MM, h_rest * MM, "--")
        )
    return lines


def _scenario_plot(path: Path, problem, rows) -> None:
    """Every scenario's verified muzzle force against the target (drawn dashed); a yield
    design's samples under one legend entry."""
    lines = [(r["name"], r["verified"].trajectory.t, r["verified"].trajectory.F_n) for r in rows]
    if problem.design.robust == "yield":  # "_..." labels stay out of matplotlib's legend
        samples = f"the design's {len(rows) - 1} samples"
        lines = lines[:1] + [
            (samples if i == 0 else "_", t, F) for i, (_, t, F) in enumerate(lines[1:])
        ]
    force_plot(path, problem.curve, lines, f"{problem.name}: the part in every scenario")


def _design_plots(tmp: Path, problem, res, ver, rev, compared=None) -> None:
    sim = ver.trajectory
    lines = [  # the verified first: the predicted drawn dotted over it stays visible
        ("optimal, verified (h(s) simulated)", sim.t, sim.F_n),
        ("optimal, predicted (collocation)", res.t, res.F_n, ":"),
    ]
    if rev is not None:
        lines.append(("reverse method, verified", rev.trajectory.t, rev.trajectory.F_n))
    if compared is not None and "trajectory" in compared:
        sim_c = compared["trajectory"]
        lines.append((compared["label"], sim_c.t, sim_c.F_n, "-."))
    force_plot(tmp / "force.png", problem.curve, lines, f"{problem.name}: muzzle force")
    profile_design = res.profile is not None
    panels_plot(
        tmp / "gap.png",
        [
            {
                "xlabel": "Time [ms]",
                "ylabel": "Gap h [mm]",
                "lines": [
                    (
                        "optimal h(s(t)), predicted" if profile_design else "optimal h(t)",
                        res.t * MS,
                        res.h * MM,
                        "-",
                    ),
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
    _states_plot(tmp, problem, res, sim)


def _states_plot(tmp: Path, problem, res, sim) -> None:
    """states.png: the bodies' velocities, the stroke (and a field state measured as a
    length), the chamber pressure and the damper force, verified and predicted."""
    v_lines = []
    for b in BODIES:
        body = f"{b.name} {b.velocity}"
        v_lines.append((f"{body}, verified", sim.t * MS, state(sim.x, b.velocity), "-"))
        v_lines.append((f"{body}, predicted", res.t * MS, state(res.x, b.velocity), "--"))
    # field states measured as a length (the oil column's z) beside the stroke
    model = problem.model.shock
    fields = [st for st in model.field_states if st.unit == "m"]
    z_lines = []
    for st in fields:
        label = f"{st.name}: {st.label}, verified"
        z_lines.append((label, sim.t * MS, model.state(sim.x, st.name) * MM, "-."))
    panels_plot(
        tmp / "states.png",
        [
            {"xlabel": "Time [ms]", "ylabel": "Velocity [m/s]", "lines": v_lines},
            {
                "xlabel": "Time [ms]",
                "ylabel": "Stroke s [mm]",
                "lines": [
                    ("verified", sim.t * MS, sim.stroke * MM, "-"),
                    ("predicted", res.t * MS, stroke(res.x) * MM, "--"),
                    *z_lines,
                    (
                        "stroke limit",
                        np.array([0, sim.t[-1] * MS]),
                        np.full(2, problem.design.stroke_limit * MM),
                        "r:",
                    ),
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
