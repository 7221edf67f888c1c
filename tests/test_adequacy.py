"""The adequacy figures as physics: each against a hand computation on a simple case,
a constant gap through which the simulated closing speed V drives a known flow q = V
(incompressible oil, no kinetic loss), so that a figure off by any factor fails."""

from __future__ import annotations

import numpy as np
import pytest

from shockopt.config.schema import reference_problem
from shockopt.physics.model import coefficient, unpack
from shockopt.simulation.simulate import Gap, simulate

H = 1.0e-3  # the constant gap [m]
BETA = 1.6e9  # the textbook modulus the figures take for incompressible oil [Pa]


@pytest.fixture(scope="module")
def run():
    """The reference at a 1 mm gap, a power-law oil (n = 0.8), output every 1 us."""
    problem = (
        reference_problem()
        .to_domain()
        .with_model(flow_index=0.8, consistency=0.08)
        .with_simulation(output_step=1e-6)
    )
    sim = simulate(problem, Gap.constant(H))
    p_vec = problem.model.param_vector()
    p = unpack(p_vec)
    V = sim.closing_speed
    A_p = np.pi * (p["R_c"] ** 2 - p["r_rod"] ** 2)
    u = A_p * V / (2 * np.pi * (p["R_p"] - H / 2) * H)  # the mean gap speed
    C = coefficient(H, p_vec, "paper")[0]
    hand = {"V": V, "u": u, "C": C, "A_p": A_p, "viscous": C * np.abs(V) ** p["n"] / A_p}
    return problem, sim, p, hand, sim.summary["adequacy"]


def test_the_gap_flow_speed_is_the_piston_flow_over_the_gap_area(run):
    _, _, _, hand, a = run
    assert a["max_gap_flow_speed_m_s"] == pytest.approx(np.max(np.abs(hand["u"])), rel=1e-6)


def test_the_kinetic_ratio_is_the_jets_pressure_over_the_viscous_drop(run):
    """rho0 u^2 / 2 over C V^n / A_p, at the damper's peak force and at most while it
    carries over 5 % of its peak."""
    _, sim, p, hand, a = run
    i = int(np.argmax(sim.F_DM))
    loaded = sim.F_DM >= 0.05 * sim.F_DM[i]  # where V > 0
    ratio = p["rho0"] * hand["u"][loaded] ** 2 / 2 / hand["viscous"][loaded]
    at_peak = p["rho0"] * hand["u"][i] ** 2 / 2 / hand["viscous"][i]
    assert a["kinetic_pressure_ratio_at_peak"] == pytest.approx(at_peak, rel=1e-4)
    assert a["max_kinetic_pressure_ratio"] == pytest.approx(ratio.max(), rel=1e-4)


def test_the_reynolds_number_takes_the_power_laws_wall_shear_rate(run):
    """rho0 u h / (K gamma_w^(n-1)), gamma_w = (2n+1)/n 2u/h: for n = 0.8 the factor
    (2n+1)/n alone moves it by (3.25)^0.2 = 27 %."""
    _, _, p, hand, a = run
    n, u = p["n"], np.abs(hand["u"])
    u = u[u > 1e-3]  # at rest the number is 0 (the figure is the largest)
    gamma = (2 * n + 1) / n * 2 * u / H
    Re = p["rho0"] * u * H / (p["K"] * gamma ** (n - 1))
    assert a["max_reynolds"] == pytest.approx(Re.max(), rel=1e-6)


def test_the_jet_and_the_column_heat_as_energy_over_heat_capacity(run):
    """The jet: p / (rho0 c_p) at the largest chamber pressure; the column: the energy
    the gap dissipated (the trapezoidal rule of F_DM V here) over rho0 A_p column c_p."""
    _, sim, p, hand, a = run
    assert a["max_throttling_temperature_rise_K"] == pytest.approx(
        sim.dp.max() / (p["rho0"] * p["c_oil"]), rel=1e-6
    )
    dissipated = np.trapezoid(sim.F_DM * hand["V"], sim.t)
    assert a["dissipated_energy_J"] == pytest.approx(dissipated, rel=1e-4)
    capacity = p["rho0"] * hand["A_p"] * p["l_oil"] * p["c_oil"]
    assert a["mean_temperature_rise_K"] == pytest.approx(dissipated / capacity, rel=1e-4)


def test_the_compression_is_the_columns_quasi_static_squeeze(run):
    """The chamber of length column - s holds the oil of r (column - s) at rest, r =
    (1 + k p / beta)^(1/k) (Murnaghan): the stroke it takes up is (column - s)(r - 1),
    at most over the run."""
    _, sim, p, _, a = run
    k = p["k_beta"]
    r = (1 + k * np.maximum(sim.dp, 0) / BETA) ** (1 / k)
    assert a["stroke_taken_by_compression_m"] == pytest.approx(
        np.max((p["l_oil"] - sim.stroke) * (r - 1)), rel=1e-6
    )


def test_the_time_constant_is_the_local_damping_over_the_columns_stiffness(run):
    """n C V^(n-1) (the slope of the damper force in V) over (beta + k p) A_p / (column
    - s), at the damper's peak force."""
    _, sim, p, hand, a = run
    i = int(np.argmax(sim.F_DM))
    damping = p["n"] * hand["C"] * hand["V"][i] ** (p["n"] - 1)
    stiffness = (BETA + p["k_beta"] * sim.dp[i]) * hand["A_p"] / (p["l_oil"] - sim.stroke[i])
    assert a["compressibility_time_constant_s"] == pytest.approx(damping / stiffness, rel=1e-4)
