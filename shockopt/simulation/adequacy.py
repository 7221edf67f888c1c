"""How far the model's assumptions hold on a run: the ``adequacy`` block.

The paper's damper is laminar, viscous, incompressible and isothermal.  Along a
verified run (or, before any solving, at the quasi-static design point of the target's
peak: :func:`estimate`) this reports the gap-flow speed, its Reynolds number, the jet's
kinetic pressure against the viscous one, the oil column's time constant and the stroke
its compression takes up, and the heating; each quantity is a CasADi expression of the
model (:meth:`shockopt.physics.model.ShockModel.flow_function`).  ``warnings`` says, in
a sentence with the value and the threshold, which assumption the run leaves.

Each submodel says where a run leaves what the model holds (``Submodel.warnings``,
thresholds in docs/model.md, "Adequacy"): the kinetic pressure over 10 % of the viscous
one while the damper carries over 5 % of its peak force (when the model has no kinetic
loss); a gap Reynolds number over 2000 (when the gap has no turbulent friction); the
column's time constant over 10 % of the target's rise time (when the oil is
incompressible); a heating that changes the oil's consistency by over 10 % by its
Walther law (``model.oil``).
"""

from __future__ import annotations

import numpy as np

from shockopt.physics.heating import heat_capacity
from shockopt.physics.model import FLOW_OUTPUTS, INDEX, piston_area, unpack
from shockopt.physics.submodels import registered

LOADED = 0.05  # the damper carries over this fraction of its peak force


#: the block's rows as reports show them: (key, label, unit, factor from SI, format)
ROWS = (
    ("max_gap_flow_speed_m_s", "largest gap-flow speed u", "m/s", 1.0, ".4g"),
    ("max_reynolds", "largest gap Reynolds number", "-", 1.0, ".4g"),
    (
        "kinetic_pressure_ratio_at_peak",
        "kinetic / viscous pressure at the damper's peak",
        "-",
        1.0,
        ".3g",
    ),
    (
        "max_kinetic_pressure_ratio",
        "kinetic / viscous pressure, largest while loaded",
        "-",
        1.0,
        ".3g",
    ),
    ("compressibility_time_constant_s", "oil column's time constant", "ms", 1e3, ".3g"),
    ("stroke_taken_by_compression_m", "stroke taken by the oil's compression", "mm", 1e3, ".3g"),
    ("max_throttling_temperature_rise_K", "jet's throttling temperature rise", "K", 1.0, ".3g"),
    ("dissipated_energy_J", "energy dissipated", "kJ", 1e-3, ".4g"),
    ("mean_temperature_rise_K", "mean temperature rise of the oil column", "K", 1.0, ".3g"),
)


def table_rows(a: dict) -> list[tuple[str, str, str]]:
    """(label, value, unit) of every row of an adequacy block, for the reports."""
    return [(label, format(a[k] * f, fmt), unit) for k, label, unit, f, fmt in ROWS]


def one_line(a: dict) -> str:
    """The block in one line, for the terminal."""
    return (
        f"gap flow up to {a['max_gap_flow_speed_m_s']:.4g} m/s (Re {a['max_reynolds']:.4g}), "
        f"kinetic/viscous pressure {a['kinetic_pressure_ratio_at_peak']:.3g} at the peak "
        f"({a['max_kinetic_pressure_ratio']:.3g} at most), column time constant "
        f"{a['compressibility_time_constant_s'] * 1e3:.3g} ms, compression "
        f"{a['stroke_taken_by_compression_m'] * 1e3:.3g} mm of stroke, jet heating up to "
        f"{a['max_throttling_temperature_rise_K']:.3g} K, "
        f"{a['dissipated_energy_J'] * 1e-3:.4g} kJ dissipated "
        f"({a['mean_temperature_rise_K']:.3g} K over the column)"
    )


def flow_along(problem, x, h, p) -> dict:
    """FLOW_OUTPUTS of the problem's model at states x (N, nx) and gaps h (N)."""
    f = problem.model.shock.flow_function("unilateral").map(len(h))
    out = f(np.asarray(x).T, np.asarray(h)[None, :], np.repeat(np.asarray(p)[:, None], len(h), 1))
    return {k: np.asarray(v).ravel() for k, v in zip(FLOW_OUTPUTS, out, strict=True)}


def adequacy(problem, sim, p) -> dict:
    """The adequacy block of a simulated run with its balance (SI values, ``warnings``)."""
    flow = flow_along(problem, sim.x, sim.h, p)
    F = sim.F_DM
    i_pk = int(np.argmax(F))
    loaded = F >= LOADED * F[i_pk]
    ratio = flow["kinetic"] / np.maximum(flow["viscous"], 1e-30)
    tau = flow["damping"] / flow["stiffness"]
    dissipated = sim.summary["dissipated_energy_J"]  # the balance's quadrature
    out = {
        "max_gap_flow_speed_m_s": float(np.max(np.abs(flow["u"]))),
        "max_reynolds": float(np.max(flow["reynolds"])),
        "kinetic_pressure_ratio_at_peak": float(ratio[i_pk]),
        "max_kinetic_pressure_ratio": float(np.max(ratio[loaded])),
        "compressibility_time_constant_s": float(tau[i_pk]),
        "stroke_taken_by_compression_m": float(np.max(flow["compression"])),
        "max_throttling_temperature_rise_K": float(np.max(flow["jet_heating"])),
        "dissipated_energy_J": float(dissipated),
        "mean_temperature_rise_K": float(dissipated / column_heat_capacity(problem, p)),
    }
    out["warnings"] = warnings(problem, out)
    return out


def column_heat_capacity(problem, p) -> float:
    """rho0 A_p column c_p [J/K]: the oil column that takes up a shot's heat."""
    return float(heat_capacity(unpack(p)))


def estimate(problem) -> dict:
    """The adequacy figures at the quasi-static design point, before any solving: the
    damper carries the target's peak force at the impact velocity (the largest closing
    speed of the stroke) through the gap that passes it, at stroke 0, the column at rest
    (its modulus the problem's, else the textbook's).  The energy is what the momentum
    leaves to dissipate when the train ends at its common velocity (eqs. 47-49)."""
    from shockopt.physics.model import ShockModel, gap_holding

    m, d, curve = problem.model, problem.design, problem.curve
    p = m.param_vector()
    V, P = m.impact_velocity, curve.peak / float(piston_area(unpack(p)))
    # the model's gap terms, its field states at rest (no column pressure, no heating)
    stateless = tuple(s for s in m.shock.submodels if not s.states)
    incompressible = ShockModel(m.damping_law, stateless)
    h = gap_holding(P, V, p, incompressible, d.gap_min, d.gap_max)  # passes the peak at V
    x = np.zeros(incompressible.nx)
    x[INDEX["v3"]] = V  # the closing speed V = v3 - v2
    f = incompressible.flow_function("unilateral")
    flow = {k: float(v) for k, v in zip(FLOW_OUTPUTS, f(x, h, p), strict=True)}
    energy = 0.5 * m.shock_mass * V**2 * m.recoil_mass / (m.recoil_mass + m.shock_mass)
    out = {
        "gap_m": h,
        "max_gap_flow_speed_m_s": abs(flow["u"]),
        "max_reynolds": flow["reynolds"],
        "kinetic_pressure_ratio_at_peak": flow["kinetic"] / flow["viscous"],
        "max_kinetic_pressure_ratio": flow["kinetic"] / flow["viscous"],
        "compressibility_time_constant_s": flow["damping"] / flow["stiffness"],
        "stroke_taken_by_compression_m": flow["compression"],
        "max_throttling_temperature_rise_K": flow["jet_heating"],
        "dissipated_energy_J": float(energy),
        "mean_temperature_rise_K": float(energy / column_heat_capacity(problem, p)),
    }
    out["warnings"] = warnings(problem, out)
    return out


def warnings(problem, a: dict) -> list[str]:
    """The sentences of the adequacy block: each submodel's (active or not) where the
    run leaves what the model holds, with the value, the threshold and what would
    model it."""
    return [w for sub in registered() for w in sub.warnings(problem, a)]
