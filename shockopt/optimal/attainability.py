"""Can the simulator reproduce the target at all?  Checked before IPOPT runs.

Three necessary conditions, each with its numbers (model.md, eqs. 47-49):

impulse   the cannon receives about m_C V_t + R, V_t = M V0 / (m_C + M) the
          common velocity and R the recoil impulse; the target's impulse must
          lie within ``design.impulse_tolerance`` of it;
rise      the pad force rises at most at about k_p V0 (+ the c_p V0 step):
          by the target's time to peak the pad must be able to reach
          ``RISE_FRACTION`` of the target's peak;
pressure  the damper carries about m_f / M of the peak force: its chamber
          pressure must stay under ``design.pressure_limit``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shockopt.domain.problem import DesignProblem
from shockopt.physics.model import annulus_area

RISE_FRACTION = 0.75


@dataclass
class Check:
    name: str
    ok: bool
    detail: str
    fix: str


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
    return [check_impulse(problem, vals), check_rise(problem, vals), check_pressure(problem, vals)]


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


def check_pressure(problem: DesignProblem, vals: dict) -> Check:
    """The damper's share of the peak force as chamber pressure, against the limit."""
    m, d, c = problem.model, problem.design, problem.curve
    M = m.shock_mass
    m_v = d.free["moving_mass"].min if "moving_mass" in d.free else vals["moving_mass"]
    share = (M - m_v) / M
    A = annulus_area({"R_c": m.cylinder_radius, "r_rod": m.rod_radius})
    p_need = share * c.peak / (np.pi * A)
    return Check(
        "pressure",
        p_need <= d.pressure_limit,
        f"the damper must carry about {share * c.peak * 1e-6:.4g} MN, a chamber pressure of "
        f"{p_need * 1e-6:.4g} MPa; the limit is {d.pressure_limit * 1e-6:.4g} MPa",
        "raise design.pressure_limit, enlarge the piston area (cylinder_radius, rod_radius) "
        "or lower the target peak",
    )
