"""summary.json of a design result (SI values, units in the key names)."""

from __future__ import annotations

import numpy as np

from shockopt.optimal.candidates import end_force
from shockopt.optimal.policy import SolvePolicy
from shockopt.physics.model import stroke
from shockopt.physics.parameters import free_key
from shockopt.simulation.metrics import match_metrics, prediction_difference


def design_summary(r) -> dict:
    """The summary of a :class:`~shockopt.jobs.design.DesignResult`, whatever its status,
    with the acceptance criteria it is judged by."""
    from shockopt.output.record import acceptance_of

    if r.status in ("failed", "unattainable"):
        out = _failure(r)
    elif r.method == "reverse":
        out = _reverse(r)
    else:
        out = _optimal(r)
    out["acceptance"] = acceptance_of(r.problem)
    out["verdict"] = r.verdict.as_dict()
    return out


def _failure(r) -> dict:
    out = {"status": r.status, "problem": r.problem.name, "message": r.message}
    if r.checks:
        out["attainability"] = [c.__dict__ for c in r.checks]
    if r.ocp is not None:
        out.update(
            {
                "return_status": r.ocp.return_status,
                "iterations": r.ocp.iterations,
                "solve_time_s": r.ocp.solve_time_s,
                "constraint_violations": dict(r.ocp.violations),
                "dual_infeasibility": r.ocp.dual_infeasibility,
                "stages": [st.as_dict() for st in r.log.stages],
                "fallback": r.log.fallback,
                "explored": r.log.explored,
            }
        )
    return out


def _verified(r) -> dict:
    ver = r.verified
    s = ver.trajectory.summary
    return {
        "verified": {**ver.metrics, **s.get("submodel_figures", {})},
        "verified_event": {
            k: s[k]
            for k in (
                "ended_by",
                "end_time_s",
                "closing_speed_zero_s",
                "pad_separation_s",
                "final_muzzle_force_N",
            )
        },
        "limits": s["limits"],
        "limit_violations": s["limit_violations"],
        "profile_reached_stroke_m": ver.profile.reached_m,
        "stroke_end_land": s.get("stroke_end_land"),
        "model": model_block(r.problem),
        "adequacy": s.get("adequacy"),
    }


def model_block(problem) -> dict:
    """The submodels a result used, with their values (SI): summary.json ``model``:
    the damping law, whether it is the paper's idealization, the active submodels and
    the values they (and the adequacy figures) read, by model key."""
    m = problem.model
    shock = m.shock
    return {
        "damping_law": m.damping_law,
        "paper_idealization": m.idealized,
        "submodels": list(shock.names),
        "values": {k: getattr(m, k) for k in submodel_keys(shock)},
        "description": m.describe_submodels(),
    }


def submodel_keys(shock) -> list[str]:
    """The model values of the submodel tables: each active submodel's, then those the
    adequacy figures read on every run, in the parameter table's order."""
    from shockopt.physics.parameters import PARAMETERS

    own = {k for s in shock.submodels for k in s.keys}
    return [p.key for p in PARAMETERS if p.key in own or p.figures]


def _reverse(r) -> dict:
    rd = r.reverse
    return {
        "status": r.status,
        "method": "reverse",
        "problem": r.problem.name,
        "damping_law": r.problem.model.damping_law,
        "run_time_s": r.elapsed_s,
        "moving_mass_kg": rd.moving_mass,
        "fixed_mass_kg": rd.fixed_mass,
        "recoil_impulse_Ns": rd.recoil_impulse,
        "notes": rd.notes,
        **_verified(r),
    }


def _optimal(r) -> dict:
    p, res = r.problem, r.ocp
    solve = r.log.as_dict()
    refinement = solve.pop("refinement")
    return {
        "status": r.status,
        "problem": p.name,
        "method": "optimal control (direct collocation, IPOPT)",
        "solve_time_s": res.solve_time_s,
        "iterations": res.iterations,
        "return_status": res.return_status,
        "damping_law": p.model.damping_law,
        "objective": p.design.objective,
        "mesh": {
            "transcription": p.solver.transcription,
            "scheme": p.solver.scheme,
            "degree": p.solver.degree,
            "intervals": p.solver.intervals,
            # the refinement (time transcription): tolerance, initial and final
            # intervals, the final predicted-vs-verified difference, how it ended
            "refinement": refinement,
            "final_interval_bounds": None if res.mesh is None else np.asarray(res.mesh).tolist(),
        },
        # how the first start was made; every stage (optimal.solve_log.Stage); the coarse
        # solution as the design and why; a poor fit's other start (solver.explore_above);
        # path limits tightened where the verified part broke them between the collocation
        # points: {factors: {pressure | gap_rate | stroke | recoil_travel: x}, ended}
        **solve,
        "free_parameters": {free_key(k): v for k, v in res.params.items()},
        # each with its bounds (SI) and which it is at (lower | upper | null)
        "free_parameter_bounds": free_parameter_rows(p, res.params),
        # per machine value held fixed: the optimal nrmse's and peak error's change
        # (fractions) per 1 % of it and per unit of its report unit (optimal/design_sensitivity)
        **sensitivity_block(r),
        "predicted": predicted_metrics(p, res),
        **_verified(r),
        "predicted_vs_verified_nrmse": predicted_vs_verified(p, res, r.verified),
        # the damper stopped at T (the NLP's end condition): predicted and verified
        "end_condition": end_condition(p, res, r.verified),
        "reverse_method": None
        if r.baseline is None
        else {
            "moving_mass_kg": r.reverse.moving_mass,
            "verified": r.baseline.metrics,
            "notes": r.reverse.notes,
        },
        "attainability": [c.__dict__ for c in r.checks],
        "max_constraint_violation": res.violations[0][1] if res.violations else 0.0,
        **_scenarios(r),
    }


def free_parameter_rows(problem, params: dict) -> dict:
    """Per free parameter (``design.free``): its chosen value, its bounds (SI) and which
    bound it is at (``lower`` | ``upper`` | None), within 1e-3 of the bounds' span."""
    rows = {}
    for name, b in problem.design.free.items():
        v, tol = params[name], 1e-3 * (b.max - b.min)
        at = "lower" if v <= b.min + tol else ("upper" if v >= b.max - tol else None)
        rows[name] = {"value": v, "min": b.min, "max": b.max, "at": at}
    return rows


def sensitivity_block(r) -> dict:
    """design_sensitivities and what_would_help (ranked on the criterion the verified
    part misses most), when the design has them."""
    from shockopt.optimal.design_sensitivity import what_helps
    from shockopt.output.record import acceptance_of

    sens = r.sensitivities
    if sens is None:
        return {}
    acc = acceptance_of(r.problem)
    helps = what_helps(sens, r.verified.metrics, acc)
    return {"design_sensitivities": sens, "what_would_help": helps}


def _scenarios(r) -> dict:
    """Per scenario: the prediction and the part verified with its values."""
    if not r.scenarios:
        return {}
    pred = {sc["name"]: sc["fit_nrmse"] for sc in r.ocp.scenarios}
    surrogate = {sc["name"]: sc.get("surrogate") for sc in r.ocp.scenarios}
    rows = [
        {
            "name": v["name"],
            "weight": v["weight"],
            "predicted_nrmse": pred.get(v["name"]),
            "verified": v["metrics"],
            "limit_violations": v["limit_violations"],
            # the free parameters set for this scenario alone (design.per_shot), SI
            "per_shot": {k: v["params"][k] for k in r.problem.design.per_shot},
        }
        for v in r.scenarios
    ]
    for row in rows:  # a yield design's estimates of the criteria, SI
        if surrogate.get(row["name"]) is not None:
            row["surrogate"] = surrogate[row["name"]]
    worst = max(rows, key=lambda row: row["verified"]["nrmse"])
    out = {
        "robust": r.problem.design.robust,
        "scenarios": rows,
        "worst_scenario": {"name": worst["name"], "nrmse": worst["verified"]["nrmse"]},
    }
    if r.problem.design.robust == "yield":
        out["yield"] = yield_block(r)
    if r.nominal_only:  # the part designed for the nominal values alone, same scenarios
        by = {v["name"]: v["metrics"]["nrmse"] for v in r.nominal_only}
        for row in rows:
            row["nominal_only_design_nrmse"] = by.get(row["name"])
        out["nominal_only_design_worst_nrmse"] = max(by.values())
    return out


def yield_block(r) -> dict:
    """A yield design's share of its samples (the nominal values among them) that meets:
    verified (each sample simulated with the part), the surrogate's at the solution, and
    the nominal-only part's verified share of the same samples.  The SRS criterion is not
    judged per sample (their histories are not kept), as for scenarios."""
    from shockopt.criteria import judged_rows, scenario_verdicts
    from shockopt.output.record import acceptance_of

    acc = acceptance_of(r.problem)

    def share(verified) -> tuple[int, int]:
        judged = scenario_verdicts(acc, judged_rows(verified), acc["corridor"])
        return sum(v.met for v in judged), len(judged)

    n_met, n = share(r.scenarios)
    out = {
        "samples": n,
        "met": n_met,
        "verified_share": n_met / n,
        "surrogate_share": r.ocp.yield_share,
    }
    if r.nominal_only:
        out["nominal_only_design_verified_share"] = share(r.nominal_only)[0] / n
    return out


def predicted_metrics(problem, res) -> dict:
    """The match of the collocation solution itself (over its own span [0, T])."""
    thr = problem.simulation.pulse_threshold
    return match_metrics(problem.curve, res.t, res.F_n, thr, stroke(res.x).max(), res.h.min())


def predicted_vs_verified(problem, res, ver) -> float:
    """RMS difference over the predicted span (:func:`prediction_difference`): the
    collocation knows nothing after its end time (the verified tail after T is in the
    verified nrmse)."""
    return prediction_difference(problem.curve, res.t, res.F_n, ver.trajectory)


def end_condition(problem, res, ver) -> dict | None:
    """The damper force at the solution's end time T, predicted and verified (the part
    simulated), and whether the part meets the end condition: at most the policy's
    ``end_slack`` x ``solver.mesh_tolerance`` of the target's peak (``SolvePolicy.end_met``).
    A part that keeps more stopped its damper on the mesh only.  None for a solution
    whose NLP has no such condition (the profile transcription, scenarios)."""
    share = end_force(problem, res, ver.trajectory)
    if share is None:
        return None
    policy = SolvePolicy.of(problem.solver)
    return {
        "end_time_s": float(res.t[-1]),
        "predicted_damper_force_N": float(res.F_DM[-1]),
        "verified_damper_force_N": share * problem.curve.peak,
        "verified_fraction_of_peak": share,
        "tolerance_fraction_of_peak": policy.end_tolerance(),
        "end_slack": policy.end_slack,
        "met": policy.end_met(share),
    }
