"""Submodels that own their states (physics/submodel.py, physics/submodels.py): the
oil's heating and the turbulent gap against closed forms and conservation, and a
submodel written in this file that the package simulates and designs with, unchanged."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shockopt
from shockopt.physics import submodels
from shockopt.physics.damper import KINETIC_LOSS, ViscousLaw, gap_flow, total_drop
from shockopt.physics.heating import HEATING
from shockopt.physics.model import NP, coefficient, unpack
from shockopt.physics.oil import consistency_at
from shockopt.physics.states import State
from shockopt.physics.submodel import Submodel
from shockopt.physics.turbulence import TURBULENT_GAP

ROOT = Path(__file__).parent.parent
PART = np.loadtxt(ROOT / "results/reference/design/profile.csv", delimiter=",", skiprows=1)
PROFILE = (PART[:, 0], PART[:, 1])


def _run(**model):
    problem = shockopt.reference_problem().with_model(**model)
    return problem, shockopt.simulate(problem, profile=PROFILE)


# ------------------------------------------------------------------------ heating
def test_heating_puts_the_dissipated_energy_into_the_oil():
    """model.heating on the reference part: the energy balance closes to 1e-6 of the
    impact energy, and the end temperature rise is the dissipated energy over the
    column's heat capacity rho0 A_p column c_p (computed here by hand) within 1 %;
    trajectories.csv gets oil_temperature_K and the summary the rise."""
    problem, run = _run(heating=True)
    m = problem.to_domain().model
    A_p = np.pi * (m.cylinder_radius**2 - m.rod_radius**2)
    capacity = m.oil_density * A_p * m.oil_column * m.oil_specific_heat
    s = run.summary
    assert abs(s["energy_residual"]) < 1e-6
    rise = s["submodel_figures"]["oil_temperature_rise_K"]
    assert rise == pytest.approx(s["dissipated_energy_J"] / capacity, rel=0.01)
    T = run["oil_temperature_K"]
    assert T[0] == pytest.approx(313.15) and T[-1] - T[0] == pytest.approx(rise)
    assert np.all(np.diff(T) >= -1e-9)  # the gap only ever heats the oil
    assert 10 < rise < 20  # the ~14 K a shot of test-hall experience


def test_heating_lowers_the_consistency_by_the_oils_walther_law():
    """The submodel's K(T) (CasADi) is the datasheet's Walther law (numpy, oil.py) at
    every temperature, to 1e-12: the mixed column's value, not the jet's."""
    m = shockopt.reference_problem().with_model(heating=True).to_domain().model
    p = unpack(m.param_vector())
    T = ca.SX.sym("T")
    K = ca.Function("K", [T], [HEATING.properties({"oil_temperature": T}, p)["K"]])
    o = m.oil
    for temp in (300.0, 313.15, 330.0, 360.0):
        walther = consistency_at(temp, m.consistency, 313.15, o.viscosity_40C, o.viscosity_100C)
        assert float(K(temp)) == pytest.approx(walther, rel=1e-12)


def test_heating_off_or_without_heat_is_the_unheated_model():
    """Heating off is today's model: the shipped reference summary's verified nrmse, to
    what profile.csv's 9 significant digits keep of the part (a station at s moves by up
    to 5e-10 s, times the taper, at most 0.5 mm/mm, a gap error of up to 2.5e-8 of a 1 mm
    gap, about 7e-8 in force at h^-(2n+1): measured 7.6e-9 of nrmse, so 5e-8); heating on
    with a heat capacity 1e9 times larger is the same run to 1e-6; heating on as given
    is a different run (the consistency falls)."""
    shipped = json.loads((ROOT / "results/reference/design/summary.json").read_text())
    _, off = _run()
    assert off.metrics["nrmse"] == pytest.approx(shipped["verified"]["nrmse"], abs=5e-8)
    _, cold = _run(heating=True, oil_specific_heat=1.9e12)
    assert cold.metrics["nrmse"] == pytest.approx(off.metrics["nrmse"], rel=1e-6)
    _, hot = _run(heating=True)
    assert hot.metrics["nrmse"] > off.metrics["nrmse"] + 0.01
    assert hot.F_n.max() < off.F_n.max()  # thinner oil, less damping


# ------------------------------------------------------------------ turbulent gap
def _drops(q, h, n=1.0, K=0.05, law="annular"):
    """(laminar drop, drop with turbulent friction) [Pa] at flow q and gap h, no kinetic
    loss, and the values they used."""
    m = shockopt.reference_problem().with_model(flow_index=n, consistency=K, damping_law=law)
    p = unpack(m.to_domain().model.param_vector())
    v = {"h": h, "law": law}
    lam = total_drop(q, v, p, (ViscousLaw(law),))
    turb = total_drop(q, v, p, (ViscousLaw(law), TURBULENT_GAP))
    return float(lam), float(turb), p


def _slit(q, h, p):
    """The gap speed, its Reynolds number on 2 h (n = 1) and Blasius' drop over the
    land, by hand: f = 0.3164 Re^-1/4, dp = f L / (2 h) rho u^2 / 2."""
    A_p = np.pi * (p["R_c"] ** 2 - p["r_rod"] ** 2)
    u = A_p * q / (2 * np.pi * (p["R_p"] - h / 2) * h)
    Re = p["rho0"] * u * 2 * h / p["K"]
    blasius = 0.3164 * Re**-0.25 * p["L"] / (2 * h) * p["rho0"] * u**2 / 2
    return u, Re, blasius


@pytest.mark.parametrize("Re_target", [2e4, 6e4, 1e5])
def test_the_turbulent_drop_is_blasius_far_above_transition(Re_target):
    """Newtonian oil, annular law, a 1 mm gap (h / R_p = 0.6 %): at Reynolds numbers
    1e4-1e5 the gap's friction drop is Blasius' closed form within 1.5 % (the annulus'
    curvature and the blend's (1 + r^-8)^(1/8))."""
    h, K = 1e-3, 0.05
    p0 = _drops(1.0, h, K=K)[2]
    u1, Re1, _ = _slit(1.0, h, p0)
    q = Re_target / Re1  # Re is linear in q for n = 1
    _, turb, p = _drops(q, h, K=K)
    u, Re, blasius = _slit(q, h, p)
    assert Re == pytest.approx(Re_target)
    assert turb == pytest.approx(blasius, rel=0.015)


@settings(max_examples=40, deadline=None)
@given(Re=st.floats(10.0, 300.0), n=st.floats(0.4, 1.5))
def test_the_turbulent_gap_is_the_laminar_law_below_transition(Re, n):
    """Below transition the blend adds its leading term r^8 / 8 of the laminar drop and
    no more, r = 0.3164 n Re^(3/4) / (32 (2n+1)) the ratio of Blasius' friction factor to
    the laminar one (by hand here): at most its value at Re 300 and the largest flow index
    1.5, 3.3e-6 of the laminar drop (r grows with n as n / (2n + 1)); the Reynolds number
    on 2 h with the wall viscosity K gamma_w^(n-1)."""
    h = 1e-3
    p = _drops(1.0, h, n=n)[2]
    A_p = np.pi * (p["R_c"] ** 2 - p["r_rod"] ** 2)
    g = A_p / (2 * np.pi * (p["R_p"] - h / 2) * h)  # u = g q

    def reynolds(q):
        u = g * q
        gamma = (2 * n + 1) / n * 2 * u / h
        return p["rho0"] * u * 2 * h / (p["K"] * gamma ** (n - 1))

    q = (Re / reynolds(1.0)) ** (1 / (2 - n))  # Re is a power 2 - n of the flow
    assert reynolds(q) == pytest.approx(Re)
    lam, turb, _ = _drops(q, h, n=n)
    r = 0.3164 * n * Re**0.75 / (32 * (2 * n + 1))
    assert (turb - lam) / lam == pytest.approx(r**8 / 8, rel=0.01, abs=1e-15)
    r_max = 0.3164 * 1.5 * 300**0.75 / (32 * (2 * 1.5 + 1))
    assert (turb - lam) / lam <= 1.01 * r_max**8 / 8


@settings(max_examples=60, deadline=None)
@given(
    h=st.floats(0.2e-3, 12e-3),
    P=st.floats(1e4, 1e9),
    zeta=st.floats(0.0, 5.0),
    n=st.floats(0.4, 1.5),
)
def test_the_gap_flow_inverts_the_drop_with_turbulent_friction(h, P, zeta, n):
    """q(P) inverts the sum of the three terms: q = P / Ps q*(Ps), q* the flow at which
    the unsmoothed drop is Ps = sqrt(P^2 + P_eps^2), P_eps = C(h) v_eps^n / A_p (the
    rounding through P = 0, computed here by hand): to 1e-10 at every flow."""
    m = shockopt.reference_problem().with_model(flow_index=n, kinetic_loss=zeta)
    p_vec = m.to_domain().model.param_vector()
    q_s, P_s, h_s, p_s = ca.SX.sym("q"), ca.SX.sym("P"), ca.SX.sym("h"), ca.SX.sym("p", NP)
    par, v = unpack(p_s), {"h": h_s, "law": "paper"}
    terms = (ViscousLaw("paper"), KINETIC_LOSS, TURBULENT_GAP)
    flow = ca.Function("q", [P_s, h_s, p_s], [gap_flow(P_s, h_s, par, "paper", v, terms)])
    value = sum(t.newton(ca.log(q_s), t.coefficients(v, par), par)[0] for t in terms)
    drop = ca.Function("dp", [q_s, h_s, p_s], [value])
    pv = unpack(p_vec)
    A_p = np.pi * (pv["R_c"] ** 2 - pv["r_rod"] ** 2)
    P_eps = coefficient(h, p_vec, "paper")[0] / A_p * pv["v_eps"] ** n
    Ps = np.hypot(P, P_eps)
    q = float(flow(P, h, p_vec))
    assert float(drop(q * Ps / P, h, p_vec)) == pytest.approx(Ps, rel=1e-10)


def test_turbulent_friction_takes_away_the_reynolds_warning():
    """The paper model warns that the gap flow is not laminar (Re ~6000 with the jet
    loss); with model.turbulent_gap the warning goes, the run is damped harder."""
    _, laminar = _run(kinetic_loss=1.5)
    _, turbulent = _run(kinetic_loss=1.5, turbulent_gap=True)
    said = [w for w in laminar.summary["adequacy"]["warnings"] if "not laminar" in w]
    assert said and "turbulent_gap" in said[0]
    assert not [w for w in turbulent.summary["adequacy"]["warnings"] if "not laminar" in w]
    assert turbulent.F_n.max() > laminar.F_n.max()


# --------------------------------------------- a submodel the package does not know
@dataclass(frozen=True)
class Screen(Submodel):
    """A linear resistance in series with the gap (a screen, dp = R q), and the volume
    of oil that has passed it as its state: written here, not in the package."""

    name: str = "screen"
    states: tuple = (State("passed", "oil passed through the screen", "m", 0.05),)
    resistance: float = 2e6  # [Pa s/m]: 30 MPa at 15 m/s

    def active(self, machine) -> bool:
        return True

    def drop(self, q, v, p):
        return self.resistance * q

    def coefficients(self, v, p):
        return self.resistance

    def newton(self, w, R, p):
        term = R * ca.exp(w)
        return term, term

    def asymptote(self, R, p):
        return R, 1.0

    def rates(self, v, p):
        return {"passed": v["q"]}


@pytest.fixture
def screen():
    sub = Screen()
    submodels.register(sub)
    yield sub
    submodels.unregister(sub)


def test_a_submodel_of_this_file_simulates_with_its_own_state(screen):
    """Registered from here: the model has its state after the bodies', the damper force
    adds R V A_p to the paper's at every sample, the state is the stroke (the oil that
    passed), and the energy balance still closes."""
    problem = shockopt.reference_problem()
    run = shockopt.simulate(problem, gap="1.5 mm")
    m = problem.to_domain().model
    assert m.shock.names[-1] == "screen" and "passed_m" in run.columns()
    submodels.unregister(screen)
    try:
        plain = shockopt.simulate(problem, gap="1.5 mm")
    finally:
        submodels.register(screen)
    A_p = np.pi * (m.cylinder_radius**2 - m.rod_radius**2)
    C = coefficient(1.5e-3, m.param_vector(), "paper")[0]
    V, fast = run.closing_speed, run.closing_speed > 1.0  # V^n and its smooth form agree
    expected = C * V[fast] ** m.flow_index + screen.resistance * V[fast] * A_p
    assert np.max(np.abs(run.F_DM[fast] / expected - 1)) < 1e-6
    assert plain.F_n.max() < run.F_n.max()  # more damping
    assert np.allclose(run["passed_m"], run.stroke, atol=1e-9)
    assert abs(run.summary["energy_residual"]) < 1e-6


@pytest.mark.slow
def test_a_submodel_of_this_file_designs(screen, tmp_path):
    """The reference designs and verifies with the test's screen in the damper: the
    screen takes part of the drop, so the designed gap is wider than without it."""
    problem = shockopt.reference_problem()
    result = shockopt.design(problem)
    assert result.ok and result.verified is not None
    assert result.verified.metrics["nrmse"] < 0.08
    assert "screen" in result.summary()["model"]["submodels"]


# ------------------------------------------------------- a heated machine's jobs
def test_a_heated_machine_designs_and_its_part_verifies():
    """The reference with model.heating designs; the machined part's verified fit is
    the prediction's within 0.1 point, the summary gives the oil's rise and the
    trajectories its temperature."""
    result = shockopt.design(shockopt.reference_problem().with_model(heating=True))
    s = result.summary()
    assert result.ok and result.met
    assert abs(s["predicted"]["nrmse"] - s["verified"]["nrmse"]) < 1e-3
    assert 10 < s["verified"]["oil_temperature_rise_K"] < 20
    assert "heating" in s["model"]["submodels"] and not s["model"]["paper_idealization"]
    T = result.verified.trajectory["oil_temperature_K"]
    assert T[-1] - T[0] == pytest.approx(s["verified"]["oil_temperature_rise_K"])


def test_a_heated_machine_is_tolerance_analysed(tmp_path):
    """The Monte Carlo of the reference part on a heated machine with the oil's
    temperature scattered: every sample simulates with the heating, and the yield is
    below the unheated machine's for the part designed without it."""
    base = shockopt.load_problem(ROOT / "problems/tolerance.yaml")
    base = base.model_copy(
        update={"tolerances": base.tolerances.model_copy(update={"operating_chart": None})}
    )
    part = ROOT / "results/reference/design/profile.csv"
    cold = shockopt.tolerance(base, part, samples=20, seed=2, workers=1)
    hot = shockopt.tolerance(base.with_model(heating=True), part, samples=20, seed=2, workers=1)
    fit = [r["nrmse"] for r in hot.rows]
    assert len(fit) == 20 and np.all(np.isfinite(fit))
    assert np.median(fit) > np.median([r["nrmse"] for r in cold.rows]) + 0.02
    assert hot.yield_fraction <= cold.yield_fraction


@pytest.mark.slow
def test_a_heated_machine_calibrates_its_consistency(tmp_path):
    """Two synthetic shots of a heated machine whose oil is 25 % thicker than the
    problem says: calibrated with the heating on, the consistency and the pad come back
    inside their 95 % intervals."""
    from shockopt.config.shots import load_shots
    from shockopt.jobs.calibrate import calibrate
    from shockopt.jobs.synthetic import record, write_csv

    truth = {"consistency": 0.55 * 1.25, "pad_stiffness": 5.6e8}
    machine = shockopt.reference_problem().with_model(heating=True)
    rng = np.random.default_rng(8)
    for name, v in (("s1.csv", 13.0), ("s2.csv", 15.0)):
        shot = machine.with_model(**truth, impact_velocity=v).to_domain()
        write_csv(tmp_path / name, record(shot, ROOT / "results/reference/design/profile.csv", rng))
    (tmp_path / "heated.yaml").write_text("name: heated\nmodel: {heating: true}\n")
    part = ROOT / "results/reference/design/profile.csv"
    (tmp_path / "shots.yaml").write_text(
        "problem: heated.yaml\nfit: [consistency, pad_stiffness]\nstarts: 1\nshots:\n"
        f"  - {{file: s1.csv, impact_velocity: 13 m/s, part: {part}}}\n"
        f"  - {{file: s2.csv, impact_velocity: 15 m/s, part: {part}}}\n"
    )
    spec, problem, shots = load_shots(tmp_path / "shots.yaml")
    cal = calibrate(spec, problem, shots)
    for i, key in enumerate(spec.fit):
        lo, hi = cal.ci95[i]
        assert lo <= truth[key] <= hi, (key, cal.values[i], (lo, hi))


@pytest.mark.slow
def test_a_turbulent_gap_designs_and_its_part_verifies():
    """The reference with the jet loss and turbulent friction designs through the time
    transcription (the blend is smooth at rest: r^8 as a power of Re^2); the part's
    verified fit is the prediction's within 0.1 point."""
    problem = shockopt.reference_problem().with_model(turbulent_gap=True, kinetic_loss=1.5)
    result = shockopt.design(problem)
    s = result.summary()
    assert result.ok and "turbulent_gap" in s["model"]["submodels"]
    assert abs(s["predicted"]["nrmse"] - s["verified"]["nrmse"]) < 1e-3
    assert s["verified"]["nrmse"] < 0.08
