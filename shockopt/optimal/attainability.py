"""Can the simulator reproduce the target at all?  Checked before IPOPT runs.

Necessary conditions, each with its numbers (model.md, eqs. 47-49):

impulse   the cannon receives about m_C V_t + R, V_t = M V0 / (m_C + M) the
          common velocity and R the recoil impulse; the target's impulse must
          lie within ``design.impulse_tolerance`` of it;
rise      the pad force rises at most at about k_p V0 (+ the c_p V0 step):
          by the target's time to peak the pad must be able to reach
          ``RISE_FRACTION`` of the target's peak;
pressure  the damper carries about m_f / M of the peak force: its chamber
          pressure must stay under ``design.pressure_limit``;
stroke    the damper dissipates about E_d = M V0^2 / 2 - M V_f^2 / 2 - W_C - E_pad
          (V_f = V0 - I / M the shock mass's speed after the target's impulse I, W_C the
          work the target force does on the cannon, E_pad the pad damping's share); at
          most at the pressure limit's force p_max A_p, that takes a stroke of at least
          E_d / (p_max A_p), which must fit ``design.stroke_limit``;
peak      (a warning, :mod:`shockopt.optimal.peak_bound`) the machine as modelled, its
          column's compliance in series, its kinetic loss and its pad, with the gap
          held at ``design.gap_min`` all along: the highest muzzle force it reaches by
          the target's time to peak must reach the acceptance's peak band;
gap       the tightest gap must hold the damper's share of the peak at the highest
          closing speed there is, V0: the chamber pressure of V0 through
          ``design.gap_min`` (the gap law, kinetic loss included) must reach the
          pressure check's.  The widest gap has no such bound of its own: a gap that
          is too wide where the force must be low is no loss (the other checks and the
          solve decide).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shockopt.domain.problem import DesignProblem
from shockopt.physics.model import piston_area as annular_piston_area

RISE_FRACTION = 0.75


@dataclass
class Check:
    name: str
    ok: bool
    detail: str
    fix: str
    #: a check that warns instead of refusing: the design still runs (its best part and
    #: the advice are what the user needs), ``ok`` stays True
    warning: bool = False


def piston_area(m) -> float:
    """A_p = pi (R_c^2 - r_rod^2) [m^2] of the machine ``m``: its chamber pressure's area."""
    return float(annular_piston_area({"R_c": m.cylinder_radius, "r_rod": m.rod_radius}))


def recoil_impulse_estimate(problem: DesignProblem) -> float:
    """R ~ (F_rec + F_fr) T: the resistance at rest over the target's duration [N s]."""
    m = problem.model
    return (m.recuperator_force + m.friction) * problem.curve.duration


def check_target(problem: DesignProblem, params: dict | None = None) -> list[Check]:
    """The three checks, for the model values (or ``params`` overrides, SI)."""
    m = problem.model
    vals = {k: getattr(m, k) for k in ("impact_velocity", "moving_mass")}
    vals.update({k: getattr(m, k) for k in ("pad_stiffness", "pad_damping")})
    vals.update(params or {})
    checks = (check_impulse, check_rise, check_pressure, check_stroke, check_gap)
    out = [check(problem, vals) for check in checks]
    if all(c.ok for c in out):  # the machine's own bound, by a simulation (peak_bound)
        out.append(check_peak(problem, vals))
    return out


def check_impulse(problem: DesignProblem, vals: dict) -> Check:
    """The target's impulse against what the momentum gives (eqs. 47-49)."""
    m, d, c = problem.model, problem.design, problem.curve
    V0, M, m_C = vals["impact_velocity"], m.shock_mass, m.recoil_mass
    R = recoil_impulse_estimate(problem)
    V_t = M * V0 / (m_C + M)
    I_sim = m_C * V_t + R * M / (m_C + M)
    I_tgt = c.impulse
    rel = I_tgt / I_sim - 1.0
    ok = "impact_velocity" in d.free or abs(rel) <= d.impulse_tolerance
    V0_needed = (I_tgt - R * M / (m_C + M)) * (m_C + M) / (m_C * M)
    return Check(
        "impulse",
        ok,
        f"target impulse {I_tgt * 1e-3:.4g} kN s, the simulator gives about "
        f"{I_sim * 1e-3:.4g} kN s (m_C V_t + R, V_t = {V_t:.3f} m/s, R = {R * 1e-3:.3g} kN s): "
        f"{rel * 100:+.1f} % (allowed +-{d.impulse_tolerance * 100:g} %)",
        f"set impact_velocity to about {V0_needed:.3g} m/s, or change the shock or recoil "
        "mass, or scale the target",
    )


def check_rise(problem: DesignProblem, vals: dict) -> Check:
    """Can the pad reach the peak in time (k_p V0 t + c_p V0, the stiffest allowed pad)?"""
    d, c = problem.design, problem.curve
    V0 = vals["impact_velocity"]
    k = d.free["pad_stiffness"].max if "pad_stiffness" in d.free else vals["pad_stiffness"]
    c_p = d.free["pad_damping"].max if "pad_damping" in d.free else vals["pad_damping"]
    t_pk = c.time_to_peak
    reach = k * V0 * t_pk + c_p * V0
    return Check(
        "rise",
        reach >= RISE_FRACTION * c.peak,
        f"the pad can reach about {reach * 1e-6:.4g} MN by the target's peak time "
        f"{t_pk * 1e3:.4g} ms (k_p V0 t + c_p V0); the target peak is {c.peak * 1e-6:.4g} MN "
        f"(needed: {RISE_FRACTION * 100:g} % of it)",
        f"use a pad stiffer than {RISE_FRACTION * c.peak / (V0 * t_pk):.3g} N/m or a target "
        "with a slower rise",
    )


def damper_share(problem: DesignProblem, vals: dict, bound: str = "min") -> float:
    """(M - m_v) / M: the damper's share of the peak force, the moving mass m_v at its
    ``bound`` when the design frees it ("min" the largest share, "max" the least)."""
    m, d = problem.model, problem.design
    free = d.free.get("moving_mass")
    m_v = getattr(free, bound) if free is not None else vals["moving_mass"]
    return (m.shock_mass - m_v) / m.shock_mass


def check_pressure(problem: DesignProblem, vals: dict) -> Check:
    """The damper's share of the peak force as chamber pressure, against the limit."""
    m, d, c = problem.model, problem.design, problem.curve
    share = damper_share(problem, vals)
    p_need = share * c.peak / piston_area(m)
    return Check(
        "pressure",
        p_need <= d.pressure_limit,
        f"the damper must carry about {share * c.peak * 1e-6:.4g} MN, a chamber pressure of "
        f"{p_need * 1e-6:.4g} MPa; the limit is {d.pressure_limit * 1e-6:.4g} MPa",
        "raise design.pressure_limit, enlarge the piston area (cylinder_radius, rod_radius) "
        "or lower the target peak",
    )


def damper_energy(problem: DesignProblem, vals: dict) -> float:
    """E_d [J]: what the damper must dissipate for the muzzle force to follow the target
    (the stroke check of the module docstring).  The cannon under the target force
    against its resistance at rest (the recuperator's and friction's; the resistance
    grows as it recoils, so W_C is if anything overestimated and E_d under-), the pad's
    damping from the pad's rate F'/k_p."""
    m, c = problem.model, problem.curve
    V0, M, m_C = vals["impact_velocity"], m.shock_mass, m.recoil_mass
    t = c.fine_grid(4000)
    F = c.force(t)
    rest = m.recuperator_force + m.friction
    v1, work = 0.0, 0.0
    for k in range(1, len(t)):  # the cannon: m_C v1' = F - rest while it moves or is pushed
        dt, f = t[k] - t[k - 1], 0.5 * (F[k] + F[k - 1])
        v_new = max(0.0, v1 + (f - rest) * dt / m_C) if (v1 > 0 or f > rest) else 0.0
        work += f * 0.5 * (v1 + v_new) * dt
        v1 = v_new
    V_f = V0 - c.impulse / M
    pad = vals["pad_damping"] * float(
        np.trapezoid((np.gradient(F, t) / vals["pad_stiffness"]) ** 2, t)
    )
    return 0.5 * M * (V0**2 - V_f**2) - work - pad


def check_stroke(problem: DesignProblem, vals: dict) -> Check:
    """The least stroke the damper needs to dissipate E_d at the pressure limit's force."""
    m, d = problem.model, problem.design
    force = d.pressure_limit * piston_area(m)
    E_d = max(damper_energy(problem, vals), 0.0)
    need = E_d / force
    return Check(
        "stroke",
        need <= d.stroke_limit,
        f"the damper must dissipate about {E_d * 1e-3:.4g} kJ; at the pressure limit's "
        f"{force * 1e-6:.4g} MN that takes at least {need * 1e3:.3g} mm of stroke; the stroke "
        f"limit is {d.stroke_limit * 1e3:.4g} mm",
        f"allow a stroke of at least {need * 1e3:.3g} mm (design.stroke_limit), raise "
        "design.pressure_limit or enlarge the piston area, or lower the impact energy",
    )


def check_gap(problem: DesignProblem, vals: dict) -> Check:
    """The tightest gap at the highest closing speed against the damper's least share of
    the peak, as chamber pressures (the module docstring's "gap")."""
    from shockopt.physics.model import gap_holding, quasi_static_pressure

    m, d, c = problem.model, problem.design, problem.curve
    free_v = d.free.get("impact_velocity")
    V0 = free_v.max if free_v is not None else vals["impact_velocity"]
    p_vec = m.param_vector()  # the gap law's values: the oil's, the throttle's geometry
    p_need = damper_share(problem, vals, "max") * c.peak / piston_area(m)

    p_tight = quasi_static_pressure(V0, d.gap_min, p_vec, m.shock)
    fix = "lower design.gap_min"
    if p_tight < p_need:  # the gap that would hold it
        h = gap_holding(p_need, V0, p_vec, m.shock, 1e-7, d.gap_min)
        fix += f" to at most {h * 1e3:.3g} mm, or raise the impact velocity"
    return Check(
        "gap",
        p_tight >= p_need,
        f"the tightest gap {d.gap_min * 1e3:.4g} mm (design.gap_min) holds at most "
        f"{p_tight * 1e-6:.4g} MPa at the impact velocity {V0:.4g} m/s; the damper's share of "
        f"the peak needs about {p_need * 1e-6:.4g} MPa",
        fix,
    )


def check_peak(problem: DesignProblem, vals: dict) -> Check:
    """The machine as modelled bounds the peak (:mod:`shockopt.optimal.peak_bound`): a
    warning when the bound misses the band the design aims at, with the machine values
    that would close it."""
    from shockopt.criteria import bounds_of
    from shockopt.optimal.peak_bound import LEVERS, best_peak_error, latest_peak_delay, lever_value
    from shockopt.simulation.simulate import SimulationError

    bound = bounds_of(problem.acceptance).get("peak_error")
    if bound is None:
        return Check("peak", True, "no peak criterion", "")
    band = bound * (1.0 - problem.design.margin)
    delay = latest_peak_delay(problem)
    changes = {k: vals[k] for k in ("impact_velocity", "pad_stiffness", "pad_damping") if k in vals}
    try:
        best = best_peak_error(problem, changes, delay)
    except SimulationError as e:
        return Check("peak", True, f"the bound simulation failed ({e}); not estimated", "")
    when = (problem.curve.time_to_peak + delay) * 1e3
    detail = (
        f"with the gap held at design.gap_min the machine's muzzle force reaches at most "
        f"{(1 + best) * 100:.1f} % of the target's peak (a peak error of {best * 100:+.1f} %) "
        f"by {when:.3g} ms (its time to peak and the "
        f"{delay * 1e3:.2g} ms the acceptance lets the peak come later); the design aims at "
        f"+-{band * 100:.3g} %"
    )
    if best >= -band:
        return Check("peak", True, detail, "")
    fixes = []
    for key, way, farthest, words, unit, f in LEVERS:
        if key in ("oil_column", "bulk_modulus") and problem.model.bulk_modulus is None:
            continue
        today = float(getattr(problem.model, key))
        v = lever_value(problem.with_model(**changes), key, farthest, band, delay)
        if v is not None:
            change = abs(v / today - 1.0)
            now = f"model.{key} now {today * f:.4g} {unit}"
            fixes.append((change, f"{words} {way} {v * f:.3g} {unit} ({now})"))
    fixes.sort()
    fix = (
        "; or ".join(text for _, text in fixes)
        if fixes
        else ("no column, oil or pad within reach does: lower the target's peak or its rise")
    )
    limiting = (
        f"the machine limits it ({fixes[0][1].split(' (')[0]} would do)"
        if fixes
        else "the machine limits it"
    )
    return Check(
        "peak",
        True,
        f"NOT ATTAINABLE: best peak error about {best * 100:+.1f} %: {detail}; {limiting}",
        fix,
        warning=True,
    )
