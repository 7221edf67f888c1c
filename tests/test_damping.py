"""The damping laws against quadrature of the paper's own velocity profile (35)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, optimize

from shockopt.physics.model import coefficient, gap_for_coefficient, unpack, velocity_profile


def quadrature_force(p_vec, h, V):
    """F_DM from profile (35) integrated over the annulus r in [R_p - h, R_p] (eqs. 39-42).

    The radius is written out here from the geometry of model.md: the shaft surface at
    R_p - h, the fixed bore at R_p, z measured from the mid-plane of the gap.
    """
    p = unpack(p_vec)
    K, n, L, R_p = p["K"], p["n"], p["L"], p["R_p"]
    A = p["R_c"] ** 2 - p["r_rod"] ** 2
    b = h / 2

    def flow(dp):
        f = lambda z: velocity_profile(z, h, dp, K, L, n) * 2 * np.pi * (R_p - b + z)  # noqa: E731
        q1, _ = integrate.quad(f, -b, 0.0, epsabs=0, epsrel=1e-13, limit=200)
        q2, _ = integrate.quad(f, 0.0, b, epsabs=0, epsrel=1e-13, limit=200)
        return q1 + q2

    # Q grows as dp^(1/n): the pressure that passes the displaced flow pi A V (42)
    dp = (np.pi * A * V / flow(1.0)) ** n
    return np.pi * A * dp


@pytest.mark.parametrize("n", [0.5, 0.9, 1.0, 1.4])
@pytest.mark.parametrize("h_mm", [0.5, 1.0, 2.0, 5.0])
def test_annular_law_equals_quadrature_of_profile(ref, n, h_mm):
    p = ref.model.param_vector(n=n)
    h, V = h_mm * 1e-3, 3.0
    C = coefficient(h, p, "annular")[0]
    assert C * V**n == pytest.approx(quadrature_force(p, h, V), rel=1e-8)


def test_annular_law_newtonian_limit_is_thin_annulus_formula(ref):
    p_vec = ref.model.param_vector(n=1.0, K=0.04)
    p = unpack(p_vec)
    A = p["R_c"] ** 2 - p["r_rod"] ** 2
    for h in (0.3e-3, 1e-3, 4e-3):
        R_m = p["R_p"] - h / 2
        classic = 6 * np.pi * p["K"] * p["L"] * A**2 / (R_m * h**3)  # 6 pi mu L A^2 V / (R_m h^3)
        assert coefficient(h, p_vec, "annular")[0] == pytest.approx(classic, rel=1e-12)


def test_paper_eq45_gives_about_twice_the_consistent_force(ref):
    """Documented fact (model.md): with the annulus inside the bore, eq. (45) gives
    1.93-1.99 x the consistent law at n = 0.9 for 0.5-5 mm (measured 1.926-1.992)."""
    p = ref.model.param_vector()
    h = np.linspace(0.5e-3, 5e-3, 19)
    ratio = coefficient(h, p, "paper") / coefficient(h, p, "annular")
    assert np.all((ratio > 1.925) & (ratio < 1.993))
    assert ratio[0] > 1.99 and ratio[-1] < 1.93  # the range is really this wide
    # and the ratio falls with h: the O(h/R_p) terms differ
    assert np.all(np.diff(ratio) < 0)


def test_force_scales_as_h_to_minus_2n_plus_1(ref):
    p = ref.model.param_vector()
    n = ref.model.flow_index
    h = np.array([1.0e-3, 1.001e-3])
    for law in ("paper", "annular"):
        C = coefficient(h, p, law)
        slope = np.log(C[1] / C[0]) / np.log(h[1] / h[0])
        assert slope == pytest.approx(-(2 * n + 1), rel=0.01)


def _fd_profile(nodes, h, dp, K, L, n):
    """Finite differences for (27)-(29): d tau/dz = -dp/L, tau = K |v'|^(n-1) v', v(h/2) = 0.

    Half gap z in [0, h/2], symmetry v'(0) = 0; unknowns v_0..v_{N-1}, v_N = 0.
    """
    z = np.linspace(0.0, h / 2, nodes + 1)
    dz = z[1] - z[0]
    G = dp / L

    def residual(v_inner):
        v = np.append(v_inner, 0.0)
        s = np.diff(v) / dz  # shear rate at the half nodes
        tau = K * np.sign(s) * np.abs(s) ** n
        # control volumes: [0, dz/2] at the symmetry plane, [z_i - dz/2, z_i + dz/2] inside
        r = np.empty(nodes)
        r[0] = tau[0] - (-G * dz / 2)
        r[1:] = tau[1:] - tau[:-1] + G * dz
        return r / (G * dz)

    v_guess = velocity_profile(z[:-1], h, dp, K, L, n) * 0.8
    sol = optimize.root(residual, v_guess, method="hybr", tol=1e-13)
    assert sol.success, sol.message
    return z, np.append(sol.x, 0.0)


@pytest.mark.parametrize("n", [0.9, 1.3])
def test_velocity_profile_35_matches_finite_differences(ref, n):
    K, L, h, dp = 0.55, 0.1, 1e-3, 5e6
    errors = []
    for nodes in (40, 80, 160):
        z, v = _fd_profile(nodes, h, dp, K, L, n)
        exact = velocity_profile(z, h, dp, K, L, n)
        errors.append(np.max(np.abs(v - exact)) / exact[0])
    assert errors[-1] < 1e-3
    # second order, except that v ~ z^(1 + 1/n) at the mid-plane limits it to 1 + 1/n
    order = np.log2(errors[-2] / errors[-1])
    assert order > min(2.0, 1.0 + 1.0 / n) - 0.1


@settings(deadline=None, max_examples=60)
@given(
    log_h=st.lists(st.floats(np.log(0.05e-3), np.log(8e-3)), min_size=1, max_size=40),
    n=st.floats(0.5, 1.4),
    law=st.sampled_from(["annular", "paper"]),
)
def test_the_gap_for_a_coefficient_inverts_the_law(ref, log_h, n, law):
    """The reverse method's inversion of C(h): a gap inside the bounds comes back from its
    own C; a coefficient beyond either bound's C gives that bound."""
    p = ref.model.param_vector(n=n)
    h_min, h_max = 0.1e-3, 5e-3
    h = np.exp(np.array(log_h))
    got = gap_for_coefficient(coefficient(h, p, law), p, law, h_min, h_max)
    want = np.clip(h, h_min, h_max)
    np.testing.assert_allclose(got, want, rtol=1e-9)
    edges = gap_for_coefficient([np.inf, 0.0], p, law, h_min, h_max)
    np.testing.assert_array_equal(edges, [h_min, h_max])
