"""Human-readable output: the resolved problem and the design report (Markdown)."""

from __future__ import annotations

from .problem import Problem

# (key, label, unit, factor SI -> unit)
MODEL_ROWS = [
    ("impact_velocity", "impact velocity V0", "m/s", 1.0),
    ("recoil_mass", "recoil mass m_C", "kg", 1.0),
    ("moving_mass", "moving block m_v", "kg", 1.0),
    ("fixed_mass", "fixed block m_f", "kg", 1.0),
    ("pad_stiffness", "pad stiffness k_p", "N/m", 1.0),
    ("pad_damping", "pad damping c_p", "N s/m", 1.0),
    ("consistency", "consistency K (eta)", "Pa s^n", 1.0),
    ("flow_index", "flow index n", "-", 1.0),
    ("land_length", "land length L", "mm", 1e3),
    ("cylinder_radius", "cylinder radius R_c", "mm", 1e3),
    ("rod_radius", "rod radius r_rod", "mm", 1e3),
    ("gap_radius", "gap radius R_p", "mm", 1e3),
    ("recuperator_force", "recuperator force, eq. (5)", "N", 1.0),
    ("recuperator_length", "recuperator length, eq. (5)", "m", 1.0),
    ("recuperator_exponent", "recuperator exponent, eq. (5)", "-", 1.0),
    ("brake_coefficient", "recoil brake, eq. (8)", "N s/m", 1.0),
    ("friction", "friction, eq. (9)", "N", 1.0),
    ("recoil_length", "admissible recoil travel", "mm", 1e3),
    ("speed_smoothing", "smoothing speed of V^n", "m/s", 1.0),
]
DESIGN_ROWS = [
    ("gap_min", "gap min", "mm", 1e3),
    ("gap_max", "gap max", "mm", 1e3),
    ("gap_rate_limit", "gap rate limit |dh/dt|", "mm/ms", 1.0),
    ("stroke_limit", "stroke limit", "mm", 1e3),
    ("pressure_limit", "chamber pressure limit", "MPa", 1e-6),
]


def describe_problem(problem: Problem) -> str:
    m, d, c = problem.model, problem.design, problem.curve
    lines = [f"problem: {problem.name}  ({problem.source})"]
    if problem.description:
        lines.append(f"  {problem.description.strip()}")
    lines.append(f"damping law: {m.damping_law}")
    lines.append("model:")
    for key, label, unit, f in MODEL_ROWS:
        lines.append(f"  {label:<34} {getattr(m, key) * f:>12.6g} {unit}")
    lines.append(f"  {'shock mass m_v + m_f':<34} {m.shock_mass:>12.6g} kg")
    lines.append(f"target: {c.kind}")
    lines.append(f"  {'peak':<34} {c.peak * 1e-6:>12.6g} MN")
    lines.append(f"  {'time to peak':<34} {c.time_to_peak * 1e3:>12.6g} ms")
    lines.append(f"  {'duration':<34} {c.duration * 1e3:>12.6g} ms")
    lines.append(f"  {'impulse':<34} {c.impulse * 1e-3:>12.6g} kN s")
    if problem.gap is not None:
        from .simulate import Gap

        lines.append(f"gap: {Gap.from_spec(problem.gap).describe()}")
    lines.append("design bounds:")
    for key, label, unit, f in DESIGN_ROWS:
        lines.append(f"  {label:<34} {getattr(d, key) * f:>12.6g} {unit}")
    lines.append(f"  {'objective':<34} {d.objective:>12}")
    if d.free:
        lines.append("free parameters:")
        for name, b in d.free.items():
            lines.append(f"  {name:<34} {b.min:.6g} .. {b.max:.6g} (SI)")
    s = problem.solver
    lines.append(
        f"solver: {s.scheme} degree {s.degree}, {s.intervals} intervals, "
        f"IPOPT max_iter {s.max_iter}, tol {s.tol:g}, initial guess {s.initial_guess}"
    )
    return "\n".join(lines)
