"""The paper's reverse method (Sec. 4, eqs. 47-49): the gap from the target curve.

1. Momentum (47)-(49) with the recoil impulse R: the fixed block loses the
   target impulse I, m_f (V0 - V_t) = I, and the cannon with the moving block
   gains it less R, so m_f = (m_C + M) I / (m_C V0 + R) for the shock mass M.
2. Idealized motion: the damper force equals the target, F_DM(t) = F(t); the
   pad is rigid, so the cannon and the moving block move as one body:
   (m_C + m_v) v' = F - F_r(x1, v),  m_f v3' = -F                (47), (48)
3. Invert F = C(h) V^n pointwise for h(t) (within the gap bounds), and map it
   through the stroke s(t) = integral of V to the core-shaft profile h(s).

The method keeps the paper's idealized damper: laminar, viscous, incompressible.  A
problem's kinetic loss and compressible oil column are left out of the inversion (a
note says so); the verification simulates them.

``reverse_design(problem)`` returns the schedule, the profile, the mass split
and the notes where the idealization breaks; the caller verifies the profile
with the full model (:func:`shockopt.simulation.simulate.simulate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from shockopt.domain.problem import DesignProblem
from shockopt.physics.model import (
    BODIES,
    INDEX,
    PAPER,
    ShockModel,
    closing_speed,
    gap_for_coefficient,
    rigid_pad_function,
    speed_power,
    unpack,
)
from shockopt.simulation.simulate import gap_expression

SAMPLES = 4001


@dataclass
class ReverseDesign:
    t: np.ndarray
    h: np.ndarray  # gap schedule h(t) [m]
    V: np.ndarray  # idealized closing speed [m/s]
    stroke: np.ndarray  # idealized stroke s(t) [m]
    moving_mass: float
    fixed_mass: float
    recoil_impulse: float
    notes: list[str] = field(default_factory=list)


def mass_split(problem: DesignProblem, recoil_impulse: float) -> tuple[float, float]:
    """(m_v, m_f) from the target impulse and momentum, eqs. (47)-(49)."""
    m = problem.model
    impulse = problem.curve.impulse
    momentum = m.recoil_mass * m.impact_velocity + recoil_impulse
    m_f = (m.recoil_mass + m.shock_mass) * impulse / momentum
    return m.shock_mass - m_f, m_f


def reverse_design(problem: DesignProblem, min_moving_mass: float = 10.0) -> ReverseDesign:
    m, d, curve = problem.model, problem.design, problem.curve
    t = np.linspace(0.0, curve.duration, SAMPLES)
    F = curve.force(t)
    notes = []
    x, p, m_v, m_f, R, ok_split = _motion_and_split(problem, t, F, min_moving_mass)
    impulse = curve.impulse
    if not m.idealized:
        beyond = [s.describe(m) for s in m.shock.submodels if not s.idealized(m)]
        notes.append(
            "the reverse method inverts the paper's idealized damper (laminar, viscous, "
            f"incompressible): the problem's {', '.join(beyond)} are left out of it (the "
            "verification simulates them)"
        )
    V_t = m.shock_mass * m.impact_velocity / (m.recoil_mass + m.shock_mass)
    if not ok_split:
        notes.append(
            f"impulse inconsistent with momentum: the target impulse {impulse * 1e-3:.4g} kN s "
            "needs "
            f"m_f = {mass_split(problem, R)[1]:.1f} kg of a shock mass of {m.shock_mass:.1f} kg; "
            f"the split was clamped to m_v = {m_v:.1f} kg, m_f = {m_f:.1f} kg"
        )
    V = closing_speed(x)
    n, v_eps = m.flow_index, m.speed_smoothing
    with np.errstate(divide="ignore", invalid="ignore"):
        # a target is never negative: its rounding at the end (a 9.99 ms half sine's last
        # sample is -1.2e-9 N) would ask for a negative coefficient
        C = (
            np.maximum(F, 0.0)
            / np.asarray(speed_power(ca.DM(np.maximum(V, 0.0)), n, v_eps)).ravel()
        )
    C = np.where(np.isfinite(C), C, np.inf)
    h = gap_for_coefficient(np.minimum(C, 1e300), p, m.damping_law, d.gap_min, d.gap_max)
    for bound, mask in (("gap_min", h <= d.gap_min * 1.0001), ("gap_max", h >= d.gap_max * 0.9999)):
        if mask.any():
            ts = t[mask]
            notes.append(
                f"gap bound hit: {bound} = {getattr(d, bound) * 1e3:g} mm on "
                f"{mask.mean() * 100:.1f} % of the event (t = {ts.min() * 1e3:.3f}-"
                f"{ts.max() * 1e3:.3f} ms)"
            )
    if V[-1] < -1e-3 or V[-1] > 0.05 * m.impact_velocity:
        notes.append(
            f"the idealized closing speed ends at {V[-1]:.3f} m/s instead of 0 "
            f"(common velocity V_t = {V_t:.3f} m/s)"
        )
    stroke = _cumtrapz(V, t)
    rise = curve.peak / (m.pad_stiffness * m.impact_velocity)
    if rise > 0.5 * curve.time_to_peak:
        notes.append(
            f"the pad delays the rise: at full closing speed it needs {rise * 1e3:.3f} ms to "
            f"reach the peak, the target peaks at {curve.time_to_peak * 1e3:.3f} ms; the "
            "idealization (rigid pad) ignores this"
        )
    return ReverseDesign(t, h, V, stroke, m_v, m_f, R, notes)


def _motion_and_split(problem, t, F, min_moving_mass):
    """(the idealized motion, the parameter vector, m_v, m_f, the recoil impulse R,
    whether the split needed no clamping): the fixed point of the mass split and the
    recoil resistance, which depends on the motion."""
    m = problem.model
    R, x = 0.0, None
    for _ in range(8):
        m_v, m_f = mass_split(problem, R)
        ok_split = min_moving_mass <= m_v < m.shock_mass
        if not ok_split:
            m_v = float(np.clip(m_v, min_moving_mass, m.shock_mass - min_moving_mass))
            m_f = m.shock_mass - m_v
        p = m.param_vector(m_v=m_v, m_f=m_f, zeta=0.0)  # the paper's damper
        x, Fr = _idealized_motion(t, F, x, p)
        R_new = float(np.trapezoid(Fr, t))
        converged = abs(R_new - R) < 1e-9 * problem.curve.impulse
        R = R_new
        if converged:
            break
    return x, p, m_v, m_f, R, ok_split


def rigid_start(p) -> np.ndarray:
    """The state just after impact on a rigid pad: the moving block's momentum is
    shared with the cannon at once (v1 = v2 = m_v V0 / (m_C + m_v))."""
    par = unpack(p)
    x = PAPER.initial_state(p)
    v = par["m_v"] * par["V0"] / (par["m_C"] + par["m_v"])
    x[INDEX["v1"]] = x[INDEX["v2"]] = v
    return x


def _idealized_motion(t, F, x_prev, p):
    """The rigid-pad model of :mod:`shockopt.physics.model` driven by the damper force
    F(t) = the target (eqs. 47-48), integrated on the grid t by the trapezoidal rule.

    The accelerations depend on the motion only through the recoil resistance, taken
    along the previous iterate ``x_prev`` (None: the cannon at rest).  Returns
    (the body states (N, nx), the recoil resistance along them).
    """
    x0 = rigid_start(p)
    if x_prev is None:
        x_prev = np.repeat(x0[None, :], t.size, axis=0)
    f = rigid_pad_function().map(t.size)
    xdot, F_res = f(x_prev.T, F[None, :], np.repeat(np.asarray(p)[:, None], t.size, 1))
    acc = np.asarray(xdot).T
    x = np.empty((t.size, PAPER.nx))
    for b in BODIES:
        i, j = INDEX[b.position], INDEX[b.velocity]
        x[:, j] = x0[j] + _cumtrapz(acc[:, j], t)
        x[:, i] = x0[i] + _cumtrapz(x[:, j], t)
    # the recoil resistance along the new motion (for R and the next iterate)
    _, F_res = f(x.T, F[None, :], np.repeat(np.asarray(p)[:, None], t.size, 1))
    return x, np.asarray(F_res).ravel()


def _cumtrapz(y, t):
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def simulate_idealized(problem: DesignProblem, t, h, m_v: float, m_f: float):
    """Forward-simulate the rigid-pad model with a gap schedule h(t) (CVODES).

    The model the reverse method inverts (the ``rigid`` pad of
    :mod:`shockopt.physics.model`), used to check it.  Returns (t, F_DM, V).
    """
    m = problem.model
    p = m.param_vector(m_v=m_v, m_f=m_f, zeta=0.0)  # the paper's damper
    ideal = ShockModel(m.damping_law)
    x = ca.SX.sym("x", ideal.nx)
    tau = ca.SX.sym("tau")
    grid = np.asarray(t, dtype=float)
    h_of = gap_expression("schedule", np.column_stack([grid, h]), x, tau, None)
    out = ideal.function("rigid")(x, h_of, ca.DM(p))
    ode = ca.vertcat(out[0], 1)
    sim = ca.integrator(
        "ideal",
        "cvodes",
        {"x": ca.vertcat(x, tau), "ode": ode},
        0.0,
        grid[1:].tolist(),
        {"abstol": 1e-10, "reltol": 1e-10},
    )
    x0 = np.append(rigid_start(p), 0.0)
    X = np.column_stack([x0, np.asarray(sim(x0=x0)["xf"])]).T
    fF = ca.Function("F", [x, tau], [out[2]]).map(len(grid))
    return grid, np.asarray(fF(X[:, :-1].T, X[:, -1])).ravel(), closing_speed(X[:, :-1])
