"""The shared part for several scenarios in the reduced space (single shooting).

The decision variables are only the part's spline coefficients c (the profile
transcription's :class:`~shockopt.optimal.spline.StrokeSpline`, ln(h(s) / 1 mm))
and, for ``design.robust: worst``, the epigraph variable z.  Every scenario is
one CVODES integration of :func:`shockopt.physics.model.model_function` (the
``smooth`` pad) over HORIZON x the longest target duration with the gap
h = spline(s(t)), as machined in the scenario (a yield design's samples carry a
machining error, :func:`shockopt.simulation.simulate.machined`).  A yield design's
objective is the smooth share of its samples that meets
(:mod:`shockopt.optimal.yield_surrogate`), from each event's fit and its states at the
target's peak time.  Its quadratures are the fit (nrmse^2 against the scenario's
own target, 0 after the target's end, as the verification counts it) and, for a
path constraint (stroke, pressure, recoil travel) near its limit, the aggregate

    KS_j = m_j + (1/rho) ln( (1/tau) int exp(rho (g_j - 1 - m_j)) dt ) <= 0,

a smooth max of the scaled path value g_j over the event (m_j its maximum - 1 at
the start keeps the integral ~1; tau = KS_TAU x the horizon makes it
conservative for peaks wider than tau).  Gradients are CVODES adjoints; the NLP
(the coefficients, the free parameters, the bounds t on the mean fit and z on
every fit; a row per bound and per active path) is solved by CasADi's SQP with a
BFGS Hessian.  Free static parameters are variables
too: shared by all scenarios, or one per scenario for ``design.per_shot``.

Why (issue 9): collocating nine events with one shared part let IPOPT exploit
the collocation error (predicted 4.3 %, simulated 5.2 %) and the Lagrangian's
indefinite curvature made it crawl for hundreds of iterations; here the
optimizer sees the integrator's own error-controlled events, so the prediction
is the simulation up to the pad's 5 kN rounding and CVODES's tolerance.  It
starts from a converged part (the profile transcription's nominal design).
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from shockopt.config.transcription_kinds import kind_of
from shockopt.optimal.base import (
    Guess,
    OcpResult,
    Start,
    Transcription,
    signals_on,
    solver_fields,
    stack_rows,
    violations_by_name,
)
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.iterations import IterationReport
from shockopt.optimal.profile import PATHS, SMOOTHING, part_rows, roughness
from shockopt.optimal.spline import H_SCALE, StrokeSpline
from shockopt.optimal.yield_surrogate import YIELD_TIEBREAK, YIELD_TOL_DU, YieldSurrogate
from shockopt.physics.model import stroke
from shockopt.physics.parameters import NP
from shockopt.simulation.simulate import NHP, machined

HORIZON = 2.0  # x the longest target duration (1.2 cut a 15 ms event of soft oil)
KS_RHO = 200.0  # a plateau at its maximum is held about ln(horizon / tau) / rho low
KS_TAU = 1e-3
# exp(rho (g - 1 - m)) overflowed (NaN rows) at a trial step with 2.4x the pressure: the
# exponent is capped; such a step still reads as violated by more than KS_CLIP
KS_CLIP = 3.0
# a path far below its start (20 % lower: an integral ~1e-17) reads as CVODES's absolute
# error, which can be < 0 (NaN rows): the integral is floored, the row is then inactive
KS_FLOOR = 1e-30
PATH_MARGIN = 0.2  # paths this far below their limits at the start: checked, not rows
# the target over its duration as a cubic spline of the time: a piecewise-linear table
# (4001 samples) put a kink into the adjoint's forcing at every sample, and the backward
# sweep took 2021 steps against the forward's 266 (892 as a spline; the adjoint 2x cheaper)
TARGET_SAMPLES = 4001
OUTPUT_SAMPLES = 1201  # the result's trajectories
# CVODES in the optimization (the verification runs at simulation.rtol / atol); its
# adjoint failed (TOO_MUCH_WORK) from forward states interpolated between checkpoints,
# so every step is a checkpoint and the run has ADJOINT_CHUNKS output intervals
RTOL, ATOL = 1e-5, 1e-8
ADJOINT_CHUNKS = 20
# a yield design's events (and their derivatives) in one mapped call, on this many
# threads.  One: on two, a 6-sample design was 1.4x faster but not reproducible (the
# gradient's sum over the threads comes in any order; two runs took 157 and 159
# iterations to different parts); on one, the same part every run.  Not the scenarios of
# worst or mean: mapped (threads or not), robust.yaml's SQP took 105 iterations instead
# of 21 (204 s instead of 51): CasADi then differentiates the map as a whole
MAP_THREADS = 1
# The NLP's Jacobian by CVODES adjoints, one backward sweep per row of an event
# (AD_WEIGHT 1: reverse mode).  Left to CasADi's choice, a robust design's rows (36 path
# aggregates and 19 other rows over 51 variables) were taken forward: 43 directions of
# forward sensitivities through every event, 3.5 s a Jacobian on robust.yaml against 0.98 s.
# The adjoint's parameter quadratures (the gradient) stay in its error control, at the
# forward's tolerances: out of it (and at 100 x ATOL on its states) the backward sweep
# was 2x cheaper but its gradients 0.3-1.6 % off a tight-tolerance run's on the fits,
# against 4e-5 in it (the forward sensitivities: 1e-5 on the fits, up to 3x on a path
# aggregate far from its limit).  Not a yield design's: from the shipped start its SQP
# took a step into the share's plateau in reverse mode and stopped there (a share of 0
# after 31 iterations), against 0.891 in 44 in CasADi's mode (its rows forward, 19.8 s a
# Jacobian against 4.0 s), with gradients as accurate in both (its objective's 2 % off a
# tight run's in either, CVODES at RTOL): its path is that fragile, and the mode kept is
# the one known to reach the share
AD_WEIGHT = 1.0
ADJOINT_OPTIONS = {"quad_err_con": True, "abstol": ATOL}
# a yield design's adjoint gives only its objective's gradient (its rows are forward): there
# the error control doubled the Jacobian (20.1 s against 10.9 s at the shipped part) for an
# error that CVODES's forward rtol sets (2 % off a tight run's with it or without)
YIELD_ADJOINT_OPTIONS = {"quad_err_con": False, "abstol": 100.0 * ATOL}
# SQP with a BFGS Hessian and DAQP (a dual active-set QP solver CasADi ships).  IPOPT
# with a limited-memory Hessian jumped far from the start (steps of 2 in ln h) and lost
# the epigraph.  CasADi's own qrqp left the variable bounds by 1e-4 once the per-shot
# velocities met theirs (robust.yaml with its acceptance rows: "search direction too
# small" after 210 iterations, 146 s); DAQP converged there in 21 iterations (qpOASES and
# HiGHS too, but they print to the terminal).  A QP it cannot solve stops the SQP (a
# failed stage, with the QP's message): with error_on_fail off, the SQP once took such a
# QP's step, 6e4 in ln h, and CVODES failed on it; robust.yaml solves no failed QP
SQP_OPTIONS = {
    "hessian_approximation": "limited-memory",
    "qpsol": "daqp",
    "qpsol_options": {"error_on_fail": True},
    # the rows are scaled (limits 1) and evaluated by CVODES at RTOL: a violation below it
    # is the integrator's error.  At 1e-7 the SQP ended only when a step happened to land
    # that close: robust.yaml's iterate wandered between 1e-5 and 3e-4 for its last 20-60
    # iterations, and the iterations were 21, 44, 88 or 107 with the start or the machine
    "tol_pr": RTOL,
    # the fits are nrmse^2 ~ 3e-3: at 1e-4 a 1 % change of the gap anywhere changes
    # them by < 1e-6 (0.05 %); below it the steps chase CVODES's gradient error
    "tol_du": 1e-4,
    "print_time": False,
    # a trial step whose KS integral is not finite is refused by the line search; CasADi
    # would print "NaN detected" for it on the user's terminal
    "show_eval_warnings": False,
}
SQP_MAX_ITER = 150
# BFGS starts from the identity: with the fits x SQP_SCALE its first steps are of a useful
# size (robust.yaml: 38 iterations instead of 96; K x3: 19 instead of 50); x10 and x20
# stalled there once ("search direction too small"), so a solve that does not converge
# scaled goes on unscaled from where it stopped (the same tolerance on the unscaled fits)
SQP_SCALE = 30.0
# worst case: z + WORST_TIEBREAK x the mean, so that the scenarios below the worst (the
# nominal among them) are not left anywhere under it
WORST_TIEBREAK = 0.1


class ProfileShooting(Transcription):
    """One shared spline h(s), one CVODES event per scenario."""

    kind = kind_of("shooting")
    meshed = False  # no intervals: no mesh continuation
    pad_text = "In the optimizer the pad force is max(0, k d + c d') rounded over 5 kN"

    def __init__(self, formulation: Formulation, solver, aim: bool = True):
        self.formulation, self.solver = formulation, solver
        self.model = formulation.problem.model.shock  # the scenarios share its submodels
        durations = [sc.problem.curve.duration for sc in formulation.scenarios]
        self.horizon = max(solver.horizon, HORIZON) * max(durations)
        d = formulation.problem.design
        self.spline = StrokeSpline(solver.profile_knots, d.stroke_limit)
        self.ln_bounds = (np.log(d.gap_min / H_SCALE), np.log(d.gap_max / H_SCALE))
        several = len(formulation.scenarios) > 1
        self.worst = several and d.robust == "worst"
        # a yield design's objective is the smooth share of its samples that meets
        # (optimal/yield_surrogate.py), with the acceptance bounds as the file gives them
        self.surrogate = None
        if several and d.robust == "yield":
            bounds = formulation.acceptance_bounds()
            curve = formulation.problem.curve
            self.surrogate = YieldSurrogate(
                self.model, self.spline, formulation.tracked, curve, bounds
            )
        # else a part shared by scenarios aims at the acceptance criteria in each: its peak
        # in the band less design.margin (the peak force a path, the force at the target's
        # peak time a row); the objective aims at the nrmse
        # the NLP's Jacobian in reverse mode, its adjoint error-controlled; a yield
        # design's in CasADi's own mode (see AD_WEIGHT)
        self.reverse = self.surrogate is None
        aims = aim and several and self.surrogate is None
        self.aimed = formulation.aimed_bounds() if aims else None
        self.paths = PATHS + (("peak force",) if self.aimed else ())
        self.grid_tau = np.linspace(0.0, 1.0, OUTPUT_SAMPLES)
        weights = np.array([sc.weight for sc in formulation.scenarios])
        self.weights = weights / weights.sum()  # of the mean fit
        self._cache = {}
        self.per_shot = [k for k in formulation.free if k in d.per_shot]
        self.shared = [k for k in formulation.free if k not in d.per_shot]
        Psx = ca.SX.sym("P", len(formulation.free))
        self._pfun = [
            ca.Function("p", [Psx], [formulation.params(Psx, sc)]) for sc in formulation.scenarios
        ]

    # ------------------------------------------------------------------ events
    def _integrator(self, i: int, grid: bool):
        """(integrator, path values) of scenario i's event: the integrator's p is
        [c, model parameters, KS shifts m], its quadratures [fit, KS sums] at the
        end of each chunk, or (``grid``) its states at OUTPUT_SAMPLES times."""
        sc = self.formulation.scenarios[i]
        # the target spec object itself (the scenarios of a grid share the problem's; a
        # case with its own target has its own); problem.curve is built anew at each call
        key = (id(sc.problem.target), sc.problem.model.shock, grid)
        if key not in self._cache:
            self._cache[key] = _event_integrator(self, sc.problem, grid)
        return self._cache[key]

    def _param_vector(self, i, P) -> np.ndarray:
        return np.asarray(self._pfun[i](P)).ravel()

    def _scaled(self, Ps, Pi):
        """The scaled free parameters in the formulation's order from the shared ones
        and one scenario's own (``design.per_shot``)."""
        parts = {k: Ps[j] for j, k in enumerate(self.shared)}
        parts.update({k: Pi[j] for j, k in enumerate(self.per_shot)})
        return ca.vertcat(*[parts[k] for k in self.formulation.free])

    def _event(self, i, c, p):
        """Scenario i's states (OUTPUT_SAMPLES, nx) and path values (len(paths), ...)
        on the output grid for the coefficients c."""
        F, path, _ = self._integrator(i, True)
        x0 = np.append(self.model.initial_state(p), 0.0)
        hp = self.formulation.scenarios[i].error
        xf = np.asarray(F(x0=x0, p=np.concatenate([c, p, hp, np.zeros(len(self.paths))]))["xf"]).T
        x = np.vstack([x0[None, :-1], xf[:, :-1]])
        return x, np.asarray(path(x.T, c, p, hp))

    def _margins(self, c, Pv) -> tuple[np.ndarray, np.ndarray]:
        """The yield surrogate's (margins, estimates: the values the margins are of), each
        scenarios x criteria, for the coefficients c and each scenario's scaled free
        parameters Pv[i]: every event run once (:meth:`_runs`)."""
        S, none = len(self.formulation.scenarios), np.zeros(len(self.paths))
        ps = [self._param_vector(i, Pv[i]) for i in range(S)]
        margins, estimates = [], []
        for i, run in enumerate(self._runs(c, ps, [none] * S)):
            xp, fit = run["xf"][: self.model.nx, self._integrator(i, False)[2]], run["qf"][0, -1]
            args = (xp, c, ps[i], self.formulation.scenarios[i].error, fit)
            margins.append(np.asarray(self.surrogate.margins(*args)).ravel())
            estimates.append(np.asarray(self.surrogate.estimates(*args)).ravel())
        return np.array(margins), np.array(estimates)

    def _start(self, P, c0):
        """Per scenario the path maxima - 1 at c0, with the scaled free parameters P."""
        return [
            self._event(i, c0, self._param_vector(i, P))[1].max(axis=1) - 1.0
            for i in range(len(self.formulation.scenarios))
        ]

    # ------------------------------------------------------------------ NLP
    def _nlp(self, start, active, scale=1.0):
        """Per scenario its fit and the aggregates of its ``active`` paths
        {(scenario, path index)}; (nlp, names, lbg, ubg, fits), fits the unscaled fits
        as a function of (c, Ps, vec(Pi)).

        The objective is linear: the weighted mean of the fits is bounded by a variable
        t (and, for the worst case, each fit by z).  CasADi computes the objective's
        gradient and the rows' Jacobian in separate adjoint sweeps, and a sweep costs
        about the same for one direction as for three: with the fits in the objective
        every event was swept twice (1.2 s a Jacobian on robust.yaml instead of 0.7).
        Lifting each fit by an equality instead tripled the SQP's iterations."""
        f, n, S = self.formulation, self.spline.n, len(self.formulation.scenarios)
        c, fits, rows = ca.MX.sym("c", n), [], []
        Ps, Pi = ca.MX.sym("Ps", len(self.shared)), ca.MX.sym("Pi", len(self.per_shot), S)
        margins, ps = [], [self._pfun[i](self._scaled(Ps, Pi[:, i])) for i in range(S)]
        runs = self._runs(c, ps, start, mapped=False)  # (see AD_WEIGHT)
        for i, shift in enumerate(start):
            p, run, hp = ps[i], runs[i], f.scenarios[i].error
            js = [j for j in range(len(self.paths)) if (i, j) in active]
            at_peak = self._integrator(i, False)[2]
            qf = run["qf"][[0, *[1 + j for j in js]], -1]
            fits.append(qf[0] * scale)
            rows += [
                (
                    self.paths[j],
                    shift[j] + ca.log(ca.fmax(qf[1 + k], KS_FLOOR)) / KS_RHO,
                    -np.inf,
                    0.0,
                )
                for k, j in enumerate(js)
            ]
            xp = run["xf"][: self.model.nx, at_peak]
            if self.aimed:
                rows += self._criteria_rows(i, xp, c, p, hp)
            if self.surrogate is not None:
                margins.append(self.surrogate.margins(xp, c, p, hp, qf[0]))
        mean = ca.dot(self.weights, ca.vertcat(*fits))
        v, t = ca.vertcat(c, Ps, ca.vec(Pi)), ca.MX.sym("t")
        rows.append(("mean-fit bound", t - mean, 0.0, np.inf))
        J, w = t, ca.vertcat(v, t)
        if self.worst:
            z = ca.MX.sym("z")
            rows += [("worst-case bound", z - fi, 0.0, np.inf) for fi in fits]
            J, w = z + WORST_TIEBREAK * t, ca.vertcat(w, z)
        if self.surrogate is not None:  # the fits here x scale, as the tiebreak's t
            bound = self.formulation.acceptance_bounds()["nrmse"]
            tiebreak = YIELD_TIEBREAK * t / (scale * bound**2)
            J = self.surrogate.weight * (
                1.0 - self.surrogate.share(margins, self.weights) + tiebreak
            )
        rows += part_rows(self.spline, f.problem.design, c)
        # scale: see SQP_SCALE (to ~1 instead, the first step left the start by 1.8 in ln h)
        J = J + scale * f.regularization * SMOOTHING * roughness(c)
        g, names, lbg, ubg = stack_rows(rows)
        nlp = {"x": w, "f": J, "g": g}
        return nlp, names, lbg, ubg, ca.Function("fits", [v], [ca.vertcat(*fits) / scale])

    def _runs(self, c, ps, shifts, mapped=True) -> list[dict]:
        """Every scenario's event (the integrator's xf and qf) for the coefficients c, its
        parameter vector ps[i] and KS shifts; with ``mapped``, a yield design's samples
        that share an integrator (a target) in one call mapped over MAP_THREADS threads.
        Not in the NLP: a mapped call's reverse sweeps seed every event with every
        event's rows (a yield design with 75 path rows: 9.8 s a Jacobian)."""
        groups: dict[int, list[int]] = {}
        by_target = mapped and self.surrogate is not None  # (see MAP_THREADS)
        for i in range(len(ps)):
            groups.setdefault(id(self._integrator(i, False)[0]) if by_target else i, []).append(i)
        out = [None] * len(ps)
        for members in groups.values():
            F = self._integrator(members[0], False)[0]
            x0 = [self.model.initial_state(ps[i]) for i in members]
            P = [
                ca.vertcat(c, ps[i], self.formulation.scenarios[i].error, shifts[i])
                for i in members
            ]
            k = len(members)
            how = ("thread", min(k, MAP_THREADS)) if MAP_THREADS > 1 else ("serial",)
            mapped = F if k == 1 else F.map(k, *how)
            run = mapped(x0=ca.horzcat(*[ca.vertcat(x, 0.0) for x in x0]), p=ca.horzcat(*P))
            n_out = run["xf"].shape[1] // k
            for j, i in enumerate(members):
                cols = slice(j * n_out, (j + 1) * n_out)
                out[i] = {"xf": run["xf"][:, cols], "qf": run["qf"][:, cols]}
        return out

    def _criteria_rows(self, i, x, c, p, hp) -> list:
        """Scenario i's acceptance row (<= 0) from its states ``x`` at the target's peak
        time: the tracked force there at least (1 - band) of its peak, a lower bound on
        the peak (conservative: the run's peak may come at another time; the upper bound
        is the "peak force" path).  The nrmse has no row: the objective (the worst or
        mean fit) aims at it, and a bound row beside the epigraph left the SQP infeasible
        at the bound.  Nor has the time to peak (docs/solver-decisions.md: the four forms
        tried on robust.yaml, a 0.2 ms bound, were infeasible on the breech curve's flat
        peak, sent the SQP's steps out of bounds or made its first QP infeasible)."""
        curve = self.formulation.scenarios[i].problem.curve
        low = (1.0 - self.aimed["peak_error"]) * curve.peak
        h = self.spline.machined_gap(stroke(x), c, hp)
        out = self.model.function("smooth")(x, h, p)
        force = out[1] if self.formulation.tracked == "F_n" else out[2]
        return [("peak at the target's peak time", 1.0 - force / low, -np.inf, 0.0)]

    def prepared(self, P, c) -> tuple[list, set]:
        """(start, active) of a solve from the coefficients c with the scaled free
        parameters P: per scenario the path maxima - 1 (:meth:`_start`), and the
        (scenario, path) pairs within PATH_MARGIN of their limits, which the NLP takes as
        rows; a yield design's surrogate set to the start (its kernels' bandwidths and its
        objective's weight)."""
        S, start = len(self.formulation.scenarios), self._start(P, c)
        if self.surrogate is not None:
            self.surrogate.set_bandwidths(self._margins(c, [P] * S)[0])
            self.surrogate.weight = 1.0
            nlp, *_ = self._nlp(start, set(), 1.0)
            grad = ca.Function("grad", [nlp["x"]], [ca.gradient(nlp["f"], nlp["x"])])
            w0 = np.concatenate([c, P, [0.0]])
            self.surrogate.set_weight(np.asarray(grad(w0)).ravel()[: self.spline.n])
        active = {
            (i, j)
            for i, m in enumerate(start)
            for j in range(len(self.paths))
            if m[j] > -PATH_MARGIN
        }
        return start, active

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        guess: Guess | None,
        verbose: bool = False,
        max_iter: int | None = None,
        near_solution: bool = False,
        warm=None,
    ) -> OcpResult:
        """From the part guess.profile and the free parameters guess.params (every
        scenario's ``design.per_shot`` ones start there too).  ``max_iter``,
        ``near_solution`` and ``warm`` are not used: CasADi's SQP runs to its own
        limits, from the guess.  A path more than
        PATH_MARGIN below its limit at the start is left out of the NLP (each aggregate
        is one more adjoint sweep); should it pass its limit at the solution, the NLP is
        solved again with it."""
        f, S = self.formulation, len(self.formulation.scenarios)
        P = np.array([f.scaled(name, guess.params[name]) for name in f.free])
        c, t0, iters = self.spline.fit(*guess.profile, *self.ln_bounds), time.perf_counter(), 0
        start, active = self.prepared(P, c)
        Ps = np.array([P[f.free.index(k)] for k in self.shared])
        Pi = np.tile([P[f.free.index(k)] for k in self.per_shot], (S, 1)).T
        for _ in range(len(self.paths) + 1):
            first = 1.0 if self.surrogate is not None else SQP_SCALE  # (its own scaling)
            fields, w = self._sqp(start, active, (c, Ps, Pi), verbose, first)
            if fields["status"] != "converged" and first != 1.0:  # can stall: go on unscaled
                n_fast = fields["iterations"]
                fields, w = self._sqp(start, active, w, verbose, 1.0)
                fields["iterations"] += n_fast
            c, Ps, Pi = w
            iters += fields["iterations"]
            fields.update(iterations=iters, solve_time_s=time.perf_counter() - t0)
            Pv = [np.asarray(ca.evalf(self._scaled(Ps, Pi[:, i]))).ravel() for i in range(S)]
            events = [self._event(i, c, self._param_vector(i, Pv[i])) for i in range(S)]
            late = {
                (i, j)
                for i in range(S)
                for j in range(len(self.paths))
                if (i, j) not in active and events[i][1][j].max() > 1.0
            }
            if fields["status"] != "converged" or not late:
                break
            active |= late
        return self._result(fields, c, Pv, [x for x, _ in events])

    # ------------------------------------------------------------ the contract
    def unaimed(self) -> ProfileShooting:
        return ProfileShooting(self.formulation, self.solver, aim=False)

    def guess_from(self, problem, start: Start) -> Guess:
        return Guess(None, None, None, dict(start.params), start.profile)

    def continue_from(self, res: OcpResult, params: dict | None = None) -> Guess:
        return Guess(None, None, None, dict(res.params if params is None else params), res.profile)

    @classmethod
    def describe(cls, problem) -> str:
        return (
            "Single shooting of the part: the B-spline ln h(s), every scenario one CVODES "
            "run with adjoint gradients, CasADi's SQP with a BFGS Hessian."
        )

    def _sqp(self, start, active, w_start, verbose, scale):
        """One SQP solve from (c, Ps, Pi): (OcpResult fields, (c, Ps, Pi))."""
        nlp, names, lbg, ubg, fit_fun = self._nlp(start, active, scale)
        c0, Ps0, Pi0 = w_start
        lo, hi = self.ln_bounds
        n, nP = self.spline.n, Ps0.size + Pi0.size
        v0 = np.concatenate([c0, Ps0, Pi0.ravel(order="F")])
        fits0 = scale * np.asarray(fit_fun(v0)).ravel()
        w0 = np.append(v0, (self.weights @ fits0) * (1 + 1e-6))  # t
        lbx = np.concatenate([np.full(n, lo), np.zeros(nP + 1)])
        ubx = np.concatenate([np.full(n, hi), np.ones(nP), [np.inf]])
        if self.worst:
            w0 = np.append(w0, fits0.max() * (1 + 1e-6))
            lbx, ubx = np.append(lbx, 0.0), np.append(ubx, np.inf)
        opts = {
            **SQP_OPTIONS,
            "tol_du": (
                SQP_OPTIONS["tol_du"] * scale
                if self.surrogate is None
                else YIELD_TOL_DU * self.surrogate.weight
            ),
            "max_iter": min(self.solver.max_iter, SQP_MAX_ITER),
            "print_iteration": bool(verbose),
            "print_header": bool(verbose),
            "print_status": bool(verbose),
        }
        report = IterationReport(nlp, "shared SQP").start("shared SQP", lbg, ubg)
        opts["iteration_callback"] = report  # each iteration as progress (optimal/iterations)
        t0 = time.perf_counter()
        nlp = _reverse_mode(nlp) if self.reverse else nlp
        solver = ca.nlpsol("shock_shooting", "sqpmethod", nlp, opts)
        try:
            sol = solver(x0=w0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        except RuntimeError as e:  # a QP DAQP could not solve, an event CVODES could not
            return _stopped_by(str(e), time.perf_counter() - t0), w_start
        st = solver.stats()
        if st.get("return_status") == "User_Requested_Stop":
            raise KeyboardInterrupt  # CasADi turned Ctrl-C into a solver status
        w, g = np.asarray(sol["x"]).ravel(), np.asarray(sol["g"]).ravel()
        viol = violations_by_name(names, lbg, ubg, g, w, lbx, ubx, self.paths)
        w = np.clip(w, lbx, ubx)  # the QP may leave the bounds by ~1e-12
        Pi = w[n + Ps0.size : n + nP].reshape(Pi0.shape, order="F")
        fields = solver_fields(sol, st, time.perf_counter() - t0, viol, SQP_OPTIONS["tol_pr"])
        return fields, (
            w[:n],
            w[n : n + Ps0.size],
            Pi,
        )

    def _result(self, fields, c, Pv, xs) -> OcpResult:
        """Every scenario's event (states xs on the output grid) and its free parameters
        (SI); the nominal scenario's as the main ones."""
        f, scen = self.formulation, []
        t = self.grid_tau * self.horizon
        for i, sc in enumerate(f.scenarios):
            p, x = self._param_vector(i, Pv[i]), xs[i]
            h = machined(self.spline.gap(stroke(x), c), stroke(x), sc.error, np.sin)
            F_n, F_DM, dp, F_res = signals_on(self.model, "smooth", x, h, p)
            Ft = sc.problem.curve.force(t)
            fit = (
                np.sqrt(
                    np.trapezoid(({"F_n": F_n, "F_DM": F_DM}[f.tracked] - Ft) ** 2, t)
                    / sc.problem.curve.duration
                )
                / sc.problem.curve.peak
            )
            scen.append(
                {
                    "name": sc.name,
                    "weight": sc.weight,
                    "fit_nrmse": float(fit),
                    "t": t,
                    "x": x,
                    "h": h,
                    "F_n": F_n,
                    "F_DM": F_DM,
                    "dp": dp,
                    "F_res": F_res,
                    "param_vector": p,
                    "params": {k: float(f.bound(k, Pv[i][j])) for j, k in enumerate(f.free)},
                }
            )
        share = None
        if self.surrogate is not None:  # its estimates beside each scenario's verification
            margins, estimates = self._margins(c, Pv)
            share = float(self.surrogate.share(list(margins), self.weights))
            for sc, e in zip(scen, estimates, strict=True):
                sc["surrogate"] = dict(zip(self.surrogate.keys, map(float, e), strict=True))
        ref, s_part = scen[f.nominal_index() or 0], self.spline.samples(50)
        return OcpResult(
            **fields,
            solver="CasADi SQP (sqpmethod, BFGS)",
            fit_nrmse=ref["fit_nrmse"],
            t=t,
            x=ref["x"],
            h=ref["h"],
            u=np.diff(ref["h"]) / np.diff(t),
            F_n=ref["F_n"],
            F_DM=ref["F_DM"],
            dp=ref["dp"],
            F_res=ref["F_res"],
            params=dict(ref["params"]),
            param_vector=ref["param_vector"],
            profile=(s_part, self.spline.gap(s_part, c)),
            scenarios=scen,
            yield_share=share,
        )


def _reverse_mode(nlp: dict) -> dict:
    """The NLP with its objective and rows one call of a function whose derivatives are
    taken in reverse mode (AD_WEIGHT): the SQP's Jacobian is then that function's own
    (the nlpsol's generated functions do not take the mode from an NLP given as
    expressions or as a function with the option)."""
    rows = ca.Function("nlp_rows", [nlp["x"]], [nlp["f"], nlp["g"]], {"ad_weight": AD_WEIGHT})
    w = ca.MX.sym("w", nlp["x"].shape[0])
    f, g = rows(w)
    return {"x": w, "f": f, "g": g}


def _stopped_by(error: str, elapsed: float) -> dict:
    """The OcpResult fields of an SQP stopped by an error in a step: a QP its solver could
    not solve, or an event CVODES could not integrate (the solver keeps no statistics of
    a call that raised: its iterations are not known)."""
    why = error.strip().splitlines()[-1][-160:]
    return {
        "dual_infeasibility": None,
        "status": "failed",
        "return_status": f"Stopped_By_Error ({why})",
        "iterations": 0,
        "solve_time_s": elapsed,
        "objective": float("nan"),
        "violations": [],
        "trend": {},
        "progress": "failed",
    }


def _event_integrator(tr: ProfileShooting, problem, grid: bool):
    """CVODES over [0, horizon] for one target (see the module docstring)."""
    f, curve, H = tr.formulation, problem.curve, tr.horizon
    x, tau = ca.SX.sym("x", tr.model.nx), ca.SX.sym("t")
    c, p = ca.SX.sym("c", tr.spline.n), ca.SX.sym("p", NP)
    hp = ca.SX.sym("hp", NHP)  # the part's machining error in the scenario
    h = tr.spline.machined_gap(stroke(x), c, hp)
    xdot, F_n, F_DM, dp, _, V = problem.model.shock.function("smooth")(x, h, p)
    out = {"F_n": F_n, "F_DM": F_DM, "dp": dp, "V": V}
    tt = np.linspace(0.0, curve.duration, TARGET_SAMPLES)
    table = ca.interpolant("target", "bspline", [tt], curve.force(tt))
    target = ca.if_else(tau <= curve.duration, table(tau), 0.0)  # 0 after its end
    fit = ((out[f.tracked] - target) / curve.peak) ** 2 / curve.duration
    values = f.path_values(x, 0.0, H, out, p)
    if tr.aimed:  # the peak's upper bound, (1 + band) x the target's peak
        values["peak force"] = out[f.tracked] / ((1.0 + tr.aimed["peak_error"]) * curve.peak)
    g = ca.vertcat(*[values[name] for name in tr.paths])
    shift = ca.SX.sym("shift", len(tr.paths))
    ks = ca.exp(KS_RHO * ca.fmin(g - 1 - shift, KS_CLIP)) / (KS_TAU * H)
    dae = {
        "x": ca.vertcat(x, tau),
        "p": ca.vertcat(c, p, hp, shift),
        "ode": ca.vertcat(xdot, 1),
        "quad": ca.vertcat(fit, ks),
    }
    opts = {
        "abstol": ATOL,
        "reltol": RTOL,
        "max_num_steps": 200000,
        "steps_per_checkpoint": 1,
        "quad_err_con": True,
        "show_eval_warnings": False,
        "augmented_options": ADJOINT_OPTIONS if tr.reverse else YIELD_ADJOINT_OPTIONS,
    }
    out_t = (tr.grid_tau[1:] if grid else np.linspace(0, 1, ADJOINT_CHUNKS + 1)[1:]) * H
    if not grid:  # an output at the target's peak time: a criterion's row reads it
        out_t = np.union1d(out_t, [curve.time_to_peak])
    at_peak = int(np.searchsorted(out_t, curve.time_to_peak))
    path = ca.Function("path", [x, c, p, hp], [g]).map(len(tr.grid_tau))
    F = ca.integrator("shock_shooting_event", "cvodes", dae, 0.0, out_t.tolist(), opts)
    return F, path, at_peak
