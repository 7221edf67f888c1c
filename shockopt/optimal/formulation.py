"""The design problem as an optimal-control problem, apart from any transcription.

A :class:`Formulation` states what is designed, once, from a problem file:

- the **scenarios** it must hold for: the problem's own values ('nominal'), or
  the ``scenarios:`` block's oil temperatures, pad batches, ... that share one
  profile (the free static parameters are shared too);
- the **free static parameters** and their bounds, as scaled decision values
  P in [0, 1] mapped onto the parameter vector p (:meth:`params`);
- the **objective**: the tracked force against the target,
  nrmse^2 = integral_0^D (F - F_target)^2 dt / (D F_peak^2), plus
  ``regularization`` times the squared rate of ln h;
- the **named constraints**: path constraints (:data:`PATH_CONSTRAINTS`, each a
  scaled expression of the signals at a point, with its bounds), the terminal
  ones (the damper stopped: END_FORCE; the final stroke, an optional final cannon velocity), the gap
  bounds;
- the **end time**: the target's duration, or free within bounds.

A transcription (:mod:`shockopt.optimal.base`) discretizes it; it adds variables
and equations for its grid but decides nothing about the problem.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from shockopt.criteria import bounds_of
from shockopt.domain.problem import NO_ERROR, DesignProblem
from shockopt.physics.model import closing_speed, state, stroke
from shockopt.physics.parameters import BY_KEY, PARAM_NAMES, apply_free

INF = np.inf


@dataclass(frozen=True)
class PathConstraint:
    """lower <= value(signals) <= upper at every point of the grid (scaled, order 1)."""

    name: str
    lower: float
    upper: float
    doc: str


PATH_CONSTRAINTS = (
    PathConstraint("stroke", -INF, 1.0, "stroke / stroke limit"),
    PathConstraint("closing_speed", 0.0, INF, "V / V0: the blocks never draw apart"),
    PathConstraint("pad_force", 0.0, INF, "F_n / target peak: the pad only pushes"),
    PathConstraint("pressure", -INF, 1.0, "chamber pressure / pressure limit"),
    PathConstraint("recoil_travel", 0.0, 1.0, "x1 / admissible recoil travel"),
    PathConstraint("gap_rate", -1.0, 1.0, "dh/dt / gap rate limit"),
)


#: the event is over at T: the damper has stopped, 0 <= V(T) <= v_eps (the model's
#: smoothing speed, 1 mm/s), and carries at most END_FORCE x the target's peak.  Not
#: V(T) = 0: below v_eps the damping law is linear in V (physics.model.speed_power), V
#: decays to 0 only exponentially, and V(T) = 0 is not reachable by the dynamics.  The
#: collocation met it only through its discretization error (Radau is L-stable), less so
#: the finer the mesh: on 320 intervals its multiplier was 2.7e4 against an objective of
#: 2e-3, and 800 intervals did not converge from any start (issue 10).  The force bound:
#: at 1 mm/s and the smallest gap the damper still carries 0.2 MN, and with the speed
#: bound alone the optimum kept the muzzle loaded at T (0.23 MN on the reference, to
#: match the target's tail), a load the verified event carries on after the target's
#: end (3.05 % instead of 2.92 % verified on the co-design).  A speed bound of 10 um/s
#: instead made the gap close fast at the end of the stroke: the part broke the gap-rate
#: limit by 60 %
END_FORCE = 1e-3
#: the closing speed's guard in the taper constraint [m/s] (Formulation.taper)
TAPER_SPEED = 1e-5


@dataclass(frozen=True)
class Scenario:
    """One operating case the profile must hold for; ``problem`` carries its values,
    ``error`` the part's machining error in it (a yield design's samples)."""

    name: str
    weight: float
    problem: DesignProblem
    error: tuple = NO_ERROR


@dataclass(frozen=True)
class Formulation:
    problem: DesignProblem
    scenarios: tuple[Scenario, ...]
    free: tuple[str, ...]  # model keys of the free static parameters
    tracked: str  # 'F_n' (muzzle force) or 'F_DM' (damper force)
    T_bounds: tuple[float, float]  # equal bounds: the end time is fixed

    @classmethod
    def of(cls, problem: DesignProblem) -> Formulation:
        d = problem.design
        D = problem.curve.duration
        bounds = tuple(d.end_time_bounds) if d.end_time == "free" else (D, D)
        return cls(
            problem=problem,
            scenarios=tuple(Scenario(*case) for case in problem.scenario_list()),
            free=tuple(d.free),
            tracked="F_n" if d.objective == "muzzle_force" else "F_DM",
            T_bounds=bounds,
        )

    def nominal_index(self) -> int | None:
        """The scenario with the problem's own values and target, if there is one."""
        for i, sc in enumerate(self.scenarios):
            if sc.problem.model == self.problem.model and sc.problem.target == self.problem.target:
                return i
        return None

    # ---------------------------------------------------------------- what is fixed
    @property
    def free_end_time(self) -> bool:
        return self.T_bounds[0] != self.T_bounds[1]

    @property
    def T_guess(self) -> float:
        """The end time of initial guesses: the target's duration, within the bounds."""
        return float(np.clip(self.problem.curve.duration, *self.T_bounds))

    @property
    def F_ref(self) -> float:
        return self.problem.curve.peak

    def aimed_bounds(self) -> dict[str, float]:
        """The acceptance bounds a design aims at (``tolerances.acceptance``, else the
        defaults; :func:`shockopt.criteria.bounds_of`), each with ``design.margin`` of it
        kept in reserve."""
        keep = 1.0 - self.problem.design.margin
        return {k: b * keep for k, b in self.acceptance_bounds().items()}

    def acceptance_bounds(self) -> dict[str, float]:
        """The acceptance bounds (``tolerances.acceptance``, else the defaults)."""
        return bounds_of(self.problem.acceptance)

    @property
    def regularization(self) -> float:
        return self.problem.design.regularization

    # ---------------------------------------------------------------- free parameters
    def params(self, P, scenario: Scenario | None = None):
        """The parameter vector p (CasADi) for the scaled free parameters P in [0, 1],
        with the problem's values or a scenario's."""
        m = (self.problem if scenario is None else scenario.problem).model
        vals = dict(zip(PARAM_NAMES, (ca.SX(v) for v in m.param_vector()), strict=True))
        values = {name: self.bound(name, P[i]) for i, name in enumerate(self.free)}
        for key, v in apply_free(values, m.shock_mass).items():
            vals[BY_KEY[key].symbol] = v
        return ca.vertcat(*[vals[k] for k in PARAM_NAMES])

    def bound(self, name: str, unit_value):
        """A free parameter's value from its scaled value in [0, 1]."""
        b = self.problem.design.free[name]
        return b.min + (b.max - b.min) * unit_value

    def scaled(self, name: str, value: float) -> float:
        b = self.problem.design.free[name]
        return (value - b.min) / (b.max - b.min)

    # ---------------------------------------------------------------- constraints
    def stroke_limit_of(self, p=None):
        """The stroke the event may use: ``design.stroke_limit``, and with a free oil column
        (``design.free.oil_column``, ``p`` the parameter vector) at most the column less
        ``design.column_margin``: the shortest column a design may choose is the stroke it
        uses plus the margin."""
        d = self.problem.design
        if p is None or "oil_column" not in self.free:
            return d.stroke_limit
        column = p[PARAM_NAMES.index(BY_KEY["oil_column"].symbol)]
        return ca.fmin(d.stroke_limit, column - d.column_margin)

    def path_values(self, x, dh_dtau, T, out: dict, p=None) -> dict:
        """The scaled value of every path constraint at one point of the grid
        (``dh_dtau``: the gap's rate in normalized time t / T; ``p``: the parameter vector,
        for a free column's stroke limit)."""
        pr, d = self.problem, self.problem.design
        return {
            "stroke": stroke(x) / self.stroke_limit_of(p),
            "closing_speed": out["V"] / pr.model.impact_velocity,
            "pad_force": out["F_n"] / self.F_ref,
            "pressure": out["dp"] / d.pressure_limit,
            "recoil_travel": state(x, "x1") / pr.model.recoil_length,
            "gap_rate": self.gap_rate(dh_dtau, T),
        }

    def taper(self, dh_dtau, T, V, factor=1.0):
        """The machined part's taper |dh/ds| = |dh/dt| / V <= factor x taper limit, as two
        rows <= 0: +-dh/dt - factor x limit x sqrt(V^2 + TAPER_SPEED^2), over limit x V0.
        Multiplied out, not divided by the closing speed, which is 0 at impact and below
        the smoothing speed v_eps at the end (divided, the rows' derivatives reached
        1 / TAPER_SPEED there and starts that converge without the limit failed); guarded
        by V + v_eps instead of the root, the reference part's last chords were twice as
        steep as the limit.  ``factor``: the back-off's (an NLP parameter).  [] without
        a taper limit."""
        pr, d = self.problem, self.problem.design
        if d.taper_limit is None:
            return []
        dh_dt = dh_dtau / T
        allowed = factor * d.taper_limit * ca.sqrt(V**2 + TAPER_SPEED**2)
        scale = d.taper_limit * pr.model.impact_velocity
        return [(dh_dt - allowed) / scale, (-dh_dt - allowed) / scale]

    def recut(self, x, h):
        """The second cut (``design.recut_of``): ln h - ln h_old(s) >= 0 at the stroke of
        x, h_old the shot part's gap (linear, its end values held); [] without one."""
        if self._recut_of is None:
            return []
        old, lo, hi = self._recut_of
        return [ca.log(h) - old(ca.fmin(ca.fmax(stroke(x), lo), hi))]

    @cached_property
    def _recut_of(self):
        """(ln h_old as a linear interpolant of the stroke, its first and last stroke)."""
        tab = self.problem.design.recut_table
        if tab is None:
            return None
        tab = np.asarray(tab)
        ln_old = np.log(tab[:, 1]).tolist()
        old = ca.interpolant("recut_of", "linear", [tab[:, 0].tolist()], ln_old)
        return old, float(tab[0, 0]), float(tab[-1, 0])

    def gap_rate(self, dh_dtau, T):
        """The scaled gap-rate constraint value: dh/dt / rate limit, dh/dt = dh/dtau / T."""
        return dh_dtau / (T * self.problem.design.gap_rate_limit)

    def terminal(
        self, x_end, unloading: bool = True, damper_force=None, p=None
    ) -> list[tuple[str, object, float, float]]:
        """(name, scaled expression, lower, upper) at t = T; ``unloading``: the pad
        unloads after T (the time transcription, whose T is the target's end), and the
        damper has stopped (see END_FORCE; ``damper_force``: F_DM at T)."""
        pr, d = self.problem, self.problem.design
        V0 = pr.model.impact_velocity
        rows = [
            ("final closing speed", closing_speed(x_end) / V0, 0, pr.model.speed_smoothing / V0)
        ]
        if damper_force is not None:
            rows.append(("final damper force", damper_force / self.F_ref, -INF, END_FORCE))
        if d.final_cannon_velocity is not None:
            v1 = state(x_end, "v1") - d.final_cannon_velocity
            rows.append(("final cannon velocity", v1, 0.0, 0.0))
        rows.append(("final stroke", stroke(x_end) / self.stroke_limit_of(p), -INF, 1.0))
        # the pad unloads after T: the cannon is not slower than the moving block.  Without
        # it an event could end with the shock mass still faster than the cannon, and the
        # verified event went on into a second pulse (issue 10: a double exponential, 10.1 %
        # predicted, 14.2 % verified with a 1.4 MN pulse between 10 and 16 ms)
        if unloading:
            v_rel = (state(x_end, "v1") - state(x_end, "v2")) / pr.model.impact_velocity
            rows.append(("final pad unloading", v_rel, 0.0, INF))
        return rows
