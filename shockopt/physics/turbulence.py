"""Turbulent friction in the gap (``model.turbulent_gap: true``), docs/model.md.

The damping laws are laminar.  Above transition the wall friction of a channel
follows a turbulent friction factor instead; for a smooth channel Blasius' law
(H. Blasius, "Das Aehnlichkeitsgesetz bei Reibungsvorgaengen in Fluessigkeiten",
Forschungsheft 131, VDI 1913; 4e3 < Re < 1e5)

    f_t = 0.3164 Re^(-1/4),   on the hydraulic diameter D_h = 2 h of the gap.

The laminar law has, on the same diameter and with the power law's viscosity at the
wall's shear rate gamma_w = (2n+1)/n 2u/h, f_l = 32 (2n+1) / (n Re) (96 / Re for a
Newtonian oil: plane Poiseuille flow), Re = rho0 u D_h / (K gamma_w^(n-1)).  So the
turbulent friction is the laminar law's drop scaled by the ratio of the factors,
r = f_t / f_l = 0.3164 n Re^(3/4) / (32 (2n+1)), blended across transition:

    dp_friction = dp_laminar (1 + r^m)^(1/m),   m = BLEND

(Churchill's form of a smooth maximum; for n = 1 the factors cross at Re = 2036, and
the blend adds 2^(1/m) - 1 there).  The submodel's term of the gap's drop is the
excess over the laminar law, dp_laminar ((1 + r^m)^(1/m) - 1): below transition it
vanishes as r^m / m, far above it the drop is Blasius'.  Applying Blasius' Newtonian
law to a power-law oil at its wall viscosity is an approximation (Dodge and Metzner,
AIChE J. 5, 1959, give n-dependent coefficients); the kinetic loss stays its own term.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from shockopt.physics.damper import damping_coefficient, gap_speed, piston_area, reynolds_squared
from shockopt.physics.submodel import Submodel

BLASIUS = 0.3164
#: the exponent of the blend's smooth maximum (2^(1/8) - 1 = 9 % at the crossing)
BLEND = 8.0
#: laminar below (plane channel flow, ~2000-3000): the adequacy warning's threshold
REYNOLDS = 2000.0


def ratio_power(u, h, p: dict):
    """r^m = (f_t / f_l)^BLEND at the gap speed u, r = 0.3164 n Re^(3/4) / (32 (2n+1))
    (the module docstring), written as a power of Re^2 so that it is smooth at rest."""
    n = p["n"]
    c = BLASIUS * n / (32 * (2 * n + 1))
    return c**BLEND * reynolds_squared(u, h, p) ** (0.375 * BLEND)


@dataclass(frozen=True)
class TurbulentGap(Submodel):
    """Blasius' turbulent friction in the gap above transition, as a drop term."""

    name: str = "turbulent_gap"
    switch: str = "turbulent_gap"
    #: its Newton steps beyond the gap flow's own (the blend bends ln dp): the residual
    #: of ln dp is at most 4e-8 after 4 steps and 7e-15 after 5 (2e4 random cases, n
    #: 0.3-1.6, K over 5 decades, h 10 um-20 mm, P over 8 decades)
    newton_steps: int = 1

    def describe(self, machine) -> str:
        return "turbulent gap friction (Blasius, blended above transition)"

    def _laminar(self, q, v, p):
        from shockopt.physics.damper import viscous_drop

        return viscous_drop(q, v["h"], p, v["law"])

    def drop(self, q, v: dict, p: dict):
        rm = ratio_power(gap_speed(q, v["h"], p), v["h"], p)
        return self._laminar(q, v, p) * ((1 + rm) ** (1 / BLEND) - 1)

    def coefficients(self, v: dict, p: dict):
        """(a = C(h) / A_p, r^m at q = 1, d ln r^m / d ln q): r^m is a power of q."""
        h, n = v["h"], p["n"]
        a = damping_coefficient(h, p, v["law"]) / piston_area(p)
        return a, ratio_power(gap_speed(1.0, h, p), h, p), 0.75 * (2 - n) * BLEND

    def newton(self, w, c, p: dict):
        a, rm_1, slope = c
        lam = a * ca.exp(p["n"] * w)
        rm = rm_1 * ca.exp(slope * w)
        blend = (1 + rm) ** (1 / BLEND)
        dblend = blend * rm / (1 + rm) * slope / BLEND  # d blend / d ln q
        return lam * (blend - 1), p["n"] * lam * (blend - 1) + lam * dblend

    def asymptote(self, c, p: dict):
        a, rm_1, slope = c  # far above transition: lam r = a r_1 q^(n + slope / m)
        return a * rm_1 ** (1 / BLEND), p["n"] + slope / BLEND

    def warnings(self, problem, a: dict) -> list[str]:
        if self.active(problem.model) or a["max_reynolds"] <= REYNOLDS:
            return []
        return [
            f"the gap flow is not laminar: its Reynolds number reaches {a['max_reynolds']:.4g} "
            f"(laminar below about {REYNOLDS:g}); the damping laws assume laminar flow "
            "(model.turbulent_gap: true adds Blasius' turbulent friction)"
        ]


TURBULENT_GAP = TurbulentGap()
