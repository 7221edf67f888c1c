"""Beyond the paper's damper: the kinetic loss and the compressible oil column against
closed forms and conservation laws, their incompressible limit, and adequacy."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shockopt.config.schema import reference_problem
from shockopt.domain.problem import as_domain
from shockopt.physics.model import (
    INDEX,
    coefficient,
    gap_law_function,
    unpack,
)
from shockopt.simulation.adequacy import estimate, flow_along
from shockopt.simulation.metrics import simulation_metrics
from shockopt.simulation.simulate import Gap, simulate

REFERENCE_PART = Path(__file__).parent.parent / "results/reference/design/profile.csv"
COLUMN = {"bulk_modulus": 1.6e9, "oil_column": 0.12}


def reference_part() -> Gap:
    data = np.loadtxt(REFERENCE_PART, delimiter=",", skiprows=1)
    return Gap.profile(data[:, 0], data[:, 1])


def with_settings(problem, model: dict, **simulation):
    """The problem with model values and simulation settings replaced."""
    return as_domain(problem).with_model(**model).with_simulation(**simulation)


def _metrics(problem, sim):
    return simulation_metrics(problem, sim)


# ---------------------------------------------------------------- the kinetic loss
@pytest.mark.parametrize("h_mm", [0.6, 1.2, 3.0])
def test_kinetic_loss_adds_its_closed_form_to_the_damper_force(ref, h_mm):
    """Incompressible: F_DM = C(h) V^n + zeta rho0 / 2 A_p (A_p V / (2 pi R_m h))^2."""
    zeta, h = 1.5, h_mm * 1e-3
    problem = ref.with_model(kinetic_loss=zeta)
    sim = simulate(problem, Gap.constant(h))
    p = unpack(problem.model.param_vector())
    A_p = np.pi * (p["R_c"] ** 2 - p["r_rod"] ** 2)
    fast = sim.closing_speed > 1.0  # where V^n and its smooth form agree to 1e-7
    V = sim.closing_speed[fast]
    jet = A_p * V / (2 * np.pi * (p["R_p"] - h / 2) * h)
    C = coefficient(h, problem.model.param_vector(), "paper")[0]
    closed = C * V ** p["n"] + zeta * p["rho0"] / 2 * jet**2 * A_p
    assert np.max(np.abs(sim.F_DM[fast] / closed - 1)) < 1e-6
    # and zeta = 0 is the paper's law, eq. (46)
    paper = simulate(ref, Gap.constant(h))
    V, ok = paper.closing_speed, paper.closing_speed > 1.0
    assert np.max(np.abs(paper.F_DM[ok] / (C * V[ok] ** p["n"]) - 1)) < 1e-6


@settings(max_examples=60, deadline=None)
@given(
    h=st.floats(0.2e-3, 12e-3),
    P=st.floats(1e3, 1e9),
    zeta=st.floats(0.0, 5.0),
    law=st.sampled_from(["paper", "annular"]),
)
def test_gap_flow_inverts_the_pressure_drop_and_meets_the_newtonian_root(h, P, zeta, law):
    """For n = 1, by hand: the flow is the root of a q + b q^2 = Ps at the rounded
    pressure Ps = sqrt(P^2 + P_eps^2), P_eps = a v_eps (the rounding through P = 0),
    scaled by P / Ps; the drop at a flow q is a q + b q sqrt(q^2 + v_eps^2) (the smooth
    odd jet loss).  Both to 1e-10, at every flow: no tolerance grows with the rounding."""
    problem = reference_problem().with_model(kinetic_loss=zeta, flow_index=1.0, consistency=0.05)
    p = problem.model.param_vector()
    f = gap_law_function(law)
    q = float(f(0.0, P, h, p)[1])
    par = unpack(p)
    A_p = np.pi * (par["R_c"] ** 2 - par["r_rod"] ** 2)
    a = coefficient(h, p, law)[0] / A_p
    b = zeta * par["rho0"] / 2 * (A_p / (2 * np.pi * (par["R_p"] - h / 2) * h)) ** 2
    Ps = np.hypot(P, a * par["v_eps"])
    root = 2 * Ps / (a + np.sqrt(a * a + 4 * b * Ps))  # of a q + b q^2 = Ps, stable form
    assert q == pytest.approx(P / Ps * root, rel=1e-10)
    drop = a * q + b * q * np.sqrt(q * q + par["v_eps"] ** 2)
    assert float(f(q, 0.0, h, p)[0]) == pytest.approx(drop, rel=1e-10)


# ---------------------------------------------------------- the compressible column
def _closed_gap_oscillation(pad: str, m_f=6400.0, u0=1e-3):
    """A rigid block (the fixed block) on the oil column with the gap closed: the other
    bodies held by their mass, the block given the closing speed u0."""
    problem = reference_problem().with_model(
        **COLUMN, fixed_mass=m_f, moving_mass=1e12, recoil_mass=1e12
    )
    model = problem.model.shock
    assert model.has("compressible_column")
    p = problem.model.param_vector()
    x = ca.SX.sym("x", model.nx)
    xdot = model.function(pad)(x, 1e-6, p)[0]  # a 1 um gap: no flow to speak of
    par = unpack(p)
    A_p = np.pi * (par["R_c"] ** 2 - par["r_rod"] ** 2)
    omega = np.sqrt(par["beta0"] * A_p / (par["l_oil"] * m_f))
    t = np.linspace(0, 2 * np.pi / omega, 401)[1:]
    opts = {"abstol": 1e-14, "reltol": 1e-11}
    F = ca.integrator("block", "cvodes", {"x": x, "ode": xdot}, 0.0, t.tolist(), opts)
    x0 = np.zeros(model.nx)
    x0[INDEX["v3"]] = u0
    X = np.asarray(F(x0=x0)["xf"]).T
    s = X[:, INDEX["x3"]] - X[:, INDEX["x2"]]
    return np.append(0, t), np.append(0, s), omega, u0


def test_a_block_on_the_oil_column_oscillates_at_its_closed_form_frequency():
    """omega = sqrt(beta0 A_p / (column m)) for small amplitudes (model.md)."""
    t, s, omega, u0 = _closed_gap_oscillation("contact")
    exact = u0 / omega * np.sin(omega * t)
    assert np.max(np.abs(s - exact)) < 1e-3 * u0 / omega
    # the simulator's oil carries no tension: compressed for half a period, then free
    t, s, omega, u0 = _closed_gap_oscillation("unilateral")
    back = t[np.flatnonzero(s[1:] <= 0)[0] + 1]
    assert back == pytest.approx(np.pi / omega, rel=1e-2)  # the output grid's step


def test_the_oil_column_conserves_the_oil_mass(ref):
    """The oil that left the chamber, by an independent balance: a Newtonian oil (n = 1),
    so that the gap passes the closed-form flow q = 2P / (a + sqrt(a^2 + 4 b P)) of the
    recorded pressure (a = C(h) / A_p, b the jet loss), at Murnaghan's density of that
    pressure rho / rho0 = (1 + k P / beta0)^(1/k); its integral over the run is the
    model's state z, which no part of this computation reads."""
    problem = with_settings(
        ref, {**COLUMN, "kinetic_loss": 1.5, "flow_index": 1.0, "consistency": 0.05},
        output_step=1e-6,
    )  # fmt: skip
    sim = simulate(problem, reference_part())
    p_vec = problem.model.param_vector()
    par = unpack(p_vec)
    A_p = np.pi * (par["R_c"] ** 2 - par["r_rod"] ** 2)
    h, P = sim.h, np.maximum(sim.dp, 0.0)
    a = coefficient(h, p_vec, "paper") / A_p
    b = par["zeta"] * par["rho0"] / 2 * (A_p / (2 * np.pi * (par["R_p"] - h / 2) * h)) ** 2
    q = 2 * P / (a + np.sqrt(a * a + 4 * b * P))
    rate = (1 + par["k_beta"] * P / par["beta0"]) ** (1 / par["k_beta"]) * q
    left = np.concatenate([[0], np.cumsum(np.diff(sim.t) * (rate[1:] + rate[:-1]) / 2)])
    z, s = problem.model.shock.state(sim.x, "z"), sim.stroke
    assert np.max(np.abs(left - z)) < 1e-5 * z.max()  # 4e-7: the trapezoids on 1 us
    assert (s - z).max() > 1e-3  # the column took up millimetres of stroke


def test_the_energy_balance_holds_the_energy_stored_in_the_oil(ref):
    """Kinetic energy lost = dissipated + stored in the oil + pad + recoil work, and
    along the run: damper work = dissipated + stored."""
    problem = with_settings(ref, COLUMN, output_step=1e-6)
    sim = simulate(problem, reference_part())
    s = sim.summary
    assert abs(s["energy_residual"]) < 1e-6
    flow = flow_along(problem, sim.x, sim.h, problem.model.param_vector())
    k = int(np.argmax(sim.dp))  # the column's most compressed sample
    power = sim.F_DM * sim.closing_speed - flow["dissipation"]
    work = np.trapezoid(power[: k + 1], sim.t[: k + 1])
    assert flow["stored"][k] > 100.0  # [J]: the oil stores something to check
    assert work == pytest.approx(flow["stored"][k], rel=1e-3)


def test_an_infinitely_stiff_column_is_the_paper_model(ref):
    """beta0 -> infinity: the same verified metrics as the incompressible model, the
    difference falling as 1 / beta0 (the column's compliance)."""
    a = simulate(ref, reference_part())
    ma, gaps = _metrics(ref, a), []
    for beta0 in (1e13, 1e14):
        stiff = with_settings(ref, {"bulk_modulus": beta0}, rtol=1e-11, atol=1e-13)
        b = simulate(stiff, reference_part())
        mb = _metrics(stiff, b)
        for key in ("nrmse", "peak_error", "impulse_error"):
            assert mb[key] == pytest.approx(ma[key], abs=1e-4), key
        for key in ("max_stroke_m", "max_pressure_Pa", "impulse_Ns"):
            assert b.summary[key] == pytest.approx(a.summary[key], rel=1e-4), key
        gaps.append(abs(mb["peak_error"] - ma["peak_error"]))
    assert 5 < gaps[0] / gaps[1] < 20  # first order in 1 / beta0


# ------------------------------------------------------------------------ adequacy
def test_the_paper_model_warns_of_the_jet_and_the_turbulence(ref):
    """The reference part on the paper's model: the figures of docs/model.md."""
    a = simulate(ref, reference_part()).summary["adequacy"]
    assert 900 < a["max_gap_flow_speed_m_s"] < 1100
    assert a["max_reynolds"] > 5000
    assert a["kinetic_pressure_ratio_at_peak"] > 1.5
    assert a["max_kinetic_pressure_ratio"] > a["kinetic_pressure_ratio_at_peak"]
    assert 2e-4 < a["compressibility_time_constant_s"] < 6e-4
    assert 150e3 < a["dissipated_energy_J"] < 250e3
    text = " ".join(a["warnings"])
    assert "kinetic pressure" in text and "not laminar" in text and "time constant" in text
    # the quasi-static estimate of `shockopt check` says the same before any solving
    e = estimate(ref)
    assert e["kinetic_pressure_ratio_at_peak"] > 1 and e["max_reynolds"] > 2000


def test_a_model_with_the_effects_does_not_warn_of_them(ref):
    problem = ref.with_model(kinetic_loss=1.5, **COLUMN)
    a = simulate(problem, reference_part()).summary["adequacy"]
    text = " ".join(a["warnings"])
    assert "kinetic pressure" not in text and "time constant" not in text
    assert "not laminar" in text  # no turbulent friction law: the warning stays


# ------------------------------------------------------------------------- inputs
PROFILE = {"transcription": "profile"}
COLUMN_USES = [
    ({"scenarios": {"grid": {"bulk_modulus": [0.9, 1.1]}}, "solver": PROFILE}, "scenarios.grid"),
    (
        {
            "scenarios": {"cases": [{"name": "soft", "model": {"oil_column": 0.2}}]},
            "solver": PROFILE,
        },
        "scenarios.cases[0].model",
    ),
    ({"tolerances": {"inputs": {"bulk_modulus": {"rel_std": 0.1}}}}, "tolerances.inputs"),
]


@pytest.mark.parametrize("extra, where", COLUMN_USES)
def test_column_values_without_a_column_are_refused_by_name(tmp_path, run_cli, extra, where):
    """A scenario, free parameter or tolerance of the oil column on incompressible oil."""
    import yaml

    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(extra))
    code, out, err = run_cli("check", path)
    assert code == 2 and where in err and "model.bulk_modulus" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_a_column_shorter_than_the_stroke_is_refused(tmp_path, run_cli):
    path = tmp_path / "p.yaml"
    path.write_text("model: {bulk_modulus: 1.6 GPa, oil_column: 90 mm}\n")
    code, _, err = run_cli("check", path)
    assert code == 2 and "model.oil_column" in err and "stroke_limit" in err


# ------------------------------------------------------------------------ designs
MACHINE = Path(__file__).parent.parent / "problems/machine.yaml"


def _design(problem, **solver):
    """The design with other solver settings; the profile transcription with its own
    default of no taper limit (the time transcription's 0.5 mm/mm came with the file)."""
    from shockopt.jobs.design import design

    problem = as_domain(problem).with_solver(**solver)
    if solver.get("transcription") == "profile":
        problem = problem.with_design(taper_limit=None)
    return design(problem, baseline=False)


def _resimulated_nrmse(problem, r) -> float:
    """The part simulated again, independently: at a 5 us output step, tighter."""
    prof = r.profile
    again = with_settings(problem, {}, output_step=5e-6, rtol=1e-10, atol=1e-12)
    sim = simulate(again, Gap.profile(prof.stroke_m, prof.gap_m))
    return _metrics(again, sim)["nrmse"]


def test_the_machine_problem_designs_and_verifies_with_both_effects():
    """problems/machine.yaml (kinetic loss 1.5, 1.6 GPa, 120 mm), time transcription:
    at or below 6.7 %, predicted and verified within 0.1 point, re-simulated within 0.2."""
    from shockopt.config.schema import load_problem

    problem = load_problem(MACHINE)
    r = _design(problem)
    assert r.status == "converged", r.message
    v = r.verified.metrics["nrmse"]
    assert v <= 0.067 and abs(r.ocp.fit_nrmse - v) < 1e-3
    assert abs(_resimulated_nrmse(problem, r) - v) < 2e-3
    a = r.verified.trajectory.summary["adequacy"]
    assert not any("kinetic pressure" in w or "time constant" in w for w in a["warnings"])
    _the_unreachable_aim_is_not_solved(r)


def _the_unreachable_aim_is_not_solved(r):
    """machine.yaml's part is 18.6 % low against the aimed +-9 %, and the machine's peak
    bound is -16.1 %: the aim is recognized before a solve (it ran 100 iterations, 4.2 s
    of the 5.5 s solve, and failed).  The same part under a band the bound allows, or
    with a pad the design may stiffen, is aimed: the rule does not cost a band that may
    hold."""
    from shockopt.optimal.passes import AcceptanceAim
    from shockopt.optimal.policy import SolvePolicy
    from shockopt.optimal.transcriptions import transcribe

    aim = r.log.aim
    assert aim is not None and not aim.solved and not aim.kept
    assert "-16.1 %" in aim.ended and "gap at its minimum" in aim.ended
    assert all(st.phase != "aimed" for st in r.log.stages)
    pass_ = AcceptanceAim(SolvePolicy.of(r.problem.solver))

    def reason(problem):
        tr = transcribe(problem).on_mesh(r.ocp.mesh)
        assert pass_.applies(tr, r.ocp)
        return pass_.unreachable(tr, r.ocp)

    assert reason(r.problem) is not None
    from dataclasses import replace

    from shockopt.domain.settings import Bounds

    wide = replace(r.problem, acceptance={**r.problem.acceptance, "peak_error": 0.2})
    assert reason(wide) is None  # the band less its margin, +-18 %: the bound reaches it
    free = r.problem.with_design(free={"pad_stiffness": Bounds(5e8, 3e9)})
    assert reason(free) is None  # a 3000 MN/m pad reaches the band


@pytest.mark.slow
def test_the_profile_transcription_does_better_with_both_effects():
    from shockopt.config.schema import load_problem

    problem = load_problem(MACHINE)
    r = _design(problem, transcription="profile")
    assert r.status == "converged", r.message
    v = r.verified.metrics["nrmse"]
    assert v <= 0.067 and abs(r.ocp.fit_nrmse - v) < 1e-3
    assert abs(_resimulated_nrmse(problem, r) - v) < 2e-3


@pytest.mark.slow
def test_the_kinetic_loss_alone_designs_at_the_papers_quality(ref):
    """kinetic_loss 1.5: the part of h(s) at or below 4.6 % (measured 4.05 %)."""
    problem = ref.with_model(kinetic_loss=1.5)
    r = _design(problem, transcription="profile")
    assert r.status == "converged", r.message
    assert r.verified.metrics["nrmse"] <= 0.046
    assert abs(r.ocp.fit_nrmse - r.verified.metrics["nrmse"]) < 1e-3
