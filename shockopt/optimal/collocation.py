"""Time-domain direct collocation of the design problem (``solver.transcription: time``).

The whole event t in [0, T] is one mesh of ``solver.intervals`` intervals with
Lagrange collocation of ``solver.degree`` (Radau or Legendre points,
``ca.collocation_coeff``).  The dynamics are
:func:`shockopt.physics.model.model_function` with the ``contact`` pad: the pad
law is linear and the formulation constrains the pad force to be >= 0, so
wherever the NLP is feasible it is the unilateral pad of the simulator.

Decision variables (all scaled to order one): the states of
:data:`shockopt.physics.model.STATES` divided by their scales, and ln(h / 1 mm),
at the interval starts and the collocation points (the force goes as
h^-(2n+1): ln h makes it near-linear); the control U, piecewise constant:
d ln h / d tau = LN_RATE U, so h(t) is continuous and the machined profile h(s)
has no steps; the scaled free parameters; the scaled end time when it is free.

Objective: the formulation's nrmse^2 by the collocation quadrature, plus
``regularization`` * integral_0^1 (d ln h / d tau)^2 d tau (under 0.1 % of the
objective at the reference optimum: it only decides the gap where the force
does not, for example while the closing speed is still ~0).  When the end time
is free and the event ends before the target does, the target's own tail after
T counts too (the muzzle force is then 0).

Constraints: the formulation's path constraints at every collocation point (the
gap rate also at interval starts: inside an interval h = exp(ln h) is monotone,
so |dh/dt| peaks at an end), its terminal constraints, x(0) = the impact state,
the gap bounds, the cannon never moving backward.  IPOPT (MUMPS, AMD ordering,
adaptive barrier) with the exact Hessian that CasADi derives.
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
    resample_guess,
    scaled_bounds,
    signals_on,
    solver_fields,
    stack_rows,
    violations_by_name,
)
from shockopt.optimal.candidates import with_params
from shockopt.optimal.formulation import PATH_CONSTRAINTS, Formulation
from shockopt.optimal.iterations import IterationReport
from shockopt.physics.model import (
    INDEX,
    closing_speed,
)
from shockopt.physics.shaft import strictly_increasing
from shockopt.simulation.simulate import Gap, SimulationError, simulate

H_SCALE = 1e-3  # m: the gap state is ln(h / H_SCALE)
LN_RATE = 10.0  # scale of the control: d ln h / d tau = LN_RATE * U
IPOPT_DEFAULTS = {
    # MX graph of mapped SX interval functions: building the expanded (all-SX)
    # NLP costs more here (0.8 s at 100 intervals) than it saves
    "expand": False,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.acceptable_iter": 0,  # never stop at a merely 'acceptable' point
    "ipopt.linear_solver": "mumps",
    "ipopt.mu_strategy": "adaptive",
    "ipopt.mumps_pivot_order": 0,  # AMD: half the time per iteration of the default here
}
#: this transcription's own: MUMPS's diagonal scaling (its NLP is scaled to order one
#: already; the automatic choice cost 2.5 x the IPOPT time over the tuning grid, and the
#: profile transcription keeps it: docs/solver-decisions.md)
IPOPT_TIME = {"ipopt.mumps_scaling": 1}
#: the retry of a failed start from a converged (coarser-mesh) solution: IPOPT's
#: inertia-free curvature test instead of regularizing the Hessian until the KKT matrix
#: has the right inertia, which damps the steps along flat directions.  The profile
#: transcription's breech at 200 intervals stalled so from its 80-interval solution (dual
#: infeasibility 8e-7 for 500 iterations) and converges in 160 with the test.  Not the
#: default: the reference's 100-interval stage from its coarse solution took 51
#: iterations with it instead of 25, its 40-interval stage from the guess 81 instead of 37.
#: Nor for this transcription's retries: over the targets x meshes grid they took 339
#: more iterations (3484 against 3145) and changed no design
NEAR_SOLUTION_OPTIONS = {"ipopt.neg_curv_test_tol": 1e-10}


class TimeCollocation(Transcription):
    """The collocation NLP for one formulation; build once, solve from any guess."""

    kind = kind_of("time")
    refinable, tightenable, aimable = True, True, True
    pad_text = "In the optimizer the pad stays in contact (its force is constrained >= 0)"

    def __init__(self, formulation: Formulation, solver, mesh=None, aim: dict | None = None):
        """``mesh``: the interval bounds in t / T, from 0 to 1 (default: ``solver.intervals``
        equal intervals; :mod:`shockopt.optimal.mesh` refines it).  ``aim``: the acceptance
        bounds (:meth:`Formulation.aimed_bounds`) whose peak band the NLP then holds as
        rows (:meth:`_aim_rows`)."""
        if len(formulation.scenarios) != 1:
            raise NotImplementedError("the time-domain transcription handles one scenario")
        self.formulation, self.solver = formulation, solver
        self.model = formulation.problem.model.shock  # the submodels, its states
        self.nx, self.scales = self.model.nx, self.model.scales
        self.nz = self.nx + 1  # scaled states and ln h
        N = solver.intervals if mesh is None else len(mesh) - 1
        self.mesh = np.arange(N + 1) / N if mesh is None else np.asarray(mesh, float)
        # equal intervals: exactly 1 / N (the solve is sensitive to the last bit, see below)
        self.dtau = np.full(N, 1.0 / N) if mesh is None else np.diff(self.mesh)
        self.N, self.deg, self.refined = N, solver.degree, mesh is not None
        self.aimed = aim
        tau = ca.collocation_points(self.deg, solver.scheme)
        self.tau = np.array([0.0, *tau])
        self.C, self.D, self.B = collocation_coefficients(self.tau)
        self.grid_tau = np.append(self.points().ravel(), 1.0)
        self._solvers = {}
        self._build()

    def points(self) -> np.ndarray:
        """(N, deg + 1): t / T of every interval's start and collocation points."""
        if not self.refined:
            return (np.arange(self.N)[:, None] + self.tau[None, :]) / self.N
        return self.mesh[:-1, None] + self.tau[None, :] * self.dtau[:, None]

    # ------------------------------------------------------------------ build
    def _interval(self) -> ca.Function:
        """One interval: collocation equations, end state, quadratures, path values."""
        f, deg, width = self.formulation, self.deg, ca.SX.sym("dtau")  # its width in t / T
        # equal intervals: the width as the constant it is (the same graph, the same path)
        dtau = width if self.refined else 1.0 / self.N
        model = self.model.function("contact")
        Xk, Xc = ca.SX.sym("Xk", self.nz), ca.SX.sym("Xc", self.nz, deg)
        U, P = ca.SX.sym("U"), ca.SX.sym("P", len(f.free))
        Ft, T = ca.SX.sym("Ft", deg), ca.SX.sym("T")  # target at the points [N], end time
        taper_factor = ca.SX.sym("taper_factor")  # the back-off's factor on the taper limit
        p = f.params(P)
        Z = ca.horzcat(Xk, Xc)
        eqs, paths, tapers, recuts, tracked, fit, reg = [], [], [], [], [], 0, 0
        for j in range(deg):
            xj = Xc[: self.nx, j] * self.scales
            hj = ca.exp(Xc[self.nx, j]) * H_SCALE
            xdot, F_n, F_DM, dp, _, V = model(xj, hj, p)
            out = {"F_n": F_n, "F_DM": F_DM, "dp": dp, "V": V}
            rhs = ca.vertcat(xdot * T / self.scales, LN_RATE * U)
            eqs.append(ca.mtimes(Z, ca.DM(self.C[:, j])) / dtau - rhs)
            tracked.append(out[f.tracked])
            fit += self.B[j] * dtau * ((out[f.tracked] - Ft[j]) / f.F_ref) ** 2
            reg += self.B[j] * dtau * (LN_RATE * U) ** 2  # (d ln h / d tau)^2
            values = f.path_values(xj, hj * LN_RATE * U, T, out, p)
            paths.append(ca.vertcat(*[values[c.name] for c in PATH_CONSTRAINTS]))
            tapers += f.taper(hj * LN_RATE * U, T, V, taper_factor)
            recuts += f.recut(xj, hj)
        h0 = ca.exp(Xk[self.nx]) * H_SCALE
        recuts += f.recut(Xk[: self.nx] * self.scales, h0)
        rate_start = f.gap_rate(h0 * LN_RATE * U, T)
        # the taper at the interval's start too: at impact V = 0, and the part's first chord
        # (from s = 0) is twice as steep as dh/dt / V at the first point
        tapers += f.taper(
            h0 * LN_RATE * U, T, closing_speed(Xk[: self.nx] * self.scales), taper_factor
        )
        return ca.Function(
            "interval",
            [Xk, Xc, U, P, Ft, T, width, taper_factor],
            [
                ca.vertcat(*eqs),
                ca.mtimes(Z, ca.DM(self.D)),
                fit,
                reg,
                ca.horzcat(*paths),
                rate_start,
                ca.vertcat(*tapers) if tapers else ca.DM.zeros(0, 1),
                ca.vertcat(*recuts) if recuts else ca.DM.zeros(0, 1),
                ca.vertcat(*tracked),
            ],
        )

    def _target(self):
        """(Tm, Ts, parameter symbol, target at the points, tail of the fit after T)."""
        f, deg, N = self.formulation, self.deg, self.N
        curve, D = f.problem.curve, f.problem.curve.duration
        t_unit = self.points()[:, 1:].T  # (deg, N), t / T
        if not f.free_end_time:
            self.Ft = curve.force(t_unit * D).ravel(order="F")
            Ft_all = ca.MX.sym("Ft", deg, N)
            return ca.MX(D), ca.MX.sym("Ts", 0), Ft_all, Ft_all, 0
        lo, hi = f.T_bounds
        Ts = ca.MX.sym("Ts")  # end time mapped to [0, 1] in its bounds
        Tm = lo + (hi - lo) * Ts
        F_of_t, G_of_t = _target_interpolants(curve, hi)
        Ft_all = ca.reshape(F_of_t.map(deg * N)(ca.vec(ca.DM(t_unit)).T * Tm), deg, N)
        self.Ft = np.zeros(0)
        tail = (G_of_t(D) - G_of_t(ca.fmin(Tm, D))) / (D * f.F_ref**2)
        return Tm, Ts, ca.MX.sym("p", 0), Ft_all, tail

    def _build(self):
        f, N, deg, nf = self.formulation, self.N, self.deg, len(self.formulation.free)
        Xk, Xc = ca.MX.sym("Xk", self.nz, N), ca.MX.sym("Xc", self.nz, deg * N)
        U, XN, P = ca.MX.sym("U", 1, N), ca.MX.sym("XN", self.nz), ca.MX.sym("P", nf)
        Tm, Ts, p_sym, Ft_all, tail = self._target()
        taper_factor = ca.MX.sym("taper_factor")
        eqs, x_end, fit, reg, path, rate0, taper, recut, tracked = self._interval().map(N)(
            Xk, Xc, U, P, Ft_all, Tm, ca.DM(self.dtau).T, taper_factor
        )
        # nrmse^2 over the target's duration D: the event's [0, T] and the tail after T
        D = f.problem.curve.duration
        fit_total = ca.sum2(fit) * Tm / D + tail
        Psx = ca.SX.sym("Ps", nf)
        self.pfun = ca.Function("params", [Psx], [f.params(Psx)])
        x0 = self.model.initial_state(self.pfun(P))
        xN, hN = XN[: self.nx] * self.scales, ca.exp(XN[self.nx]) * H_SCALE
        F_DM_end = self.model.function("contact")(xN, hN, self.pfun(P))[2]
        end_speed, *terminal = f.terminal(xN, damper_force=F_DM_end, p=self.pfun(P))
        rows = [  # this order is IPOPT's: it changes its path (pivoting), keep it
            ("collocation", ca.vec(eqs), 0.0, 0.0),
            ("continuity", ca.vec(ca.horzcat(Xk[:, 1:], XN) - x_end), 0.0, 0.0),
            ("initial state", Xk[: self.nx, 0] - x0 / ca.DM(self.scales), 0.0, 0.0),
            end_speed,
            ("path", ca.vec(path), *self._path_bounds()),
            ("gap_rate", ca.vec(rate0), -1.0, 1.0),
            *terminal,
        ]
        if f.problem.design.taper_limit is not None:  # the machined part's |dh/ds|
            rows.append(("taper", ca.vec(taper), -ca.inf, 0.0))
        if f.problem.design.recut_table is not None:  # the second cut: only removes material
            rows.append(("recut", ca.vec(recut), 0.0, ca.inf))
        if self.aimed:
            rows += self._aim_rows(ca.vec(tracked))
        self.g, self.g_names, self.lbg, self.ubg = stack_rows(rows)
        self._bounds0 = (self.lbg.copy(), self.ubg.copy())
        w = ca.vertcat(ca.vec(Xk), ca.vec(Xc), ca.vec(U), XN, P, Ts)
        J = fit_total + f.regularization * ca.sum2(reg)
        self.nlp = {"x": w, "p": ca.vertcat(ca.vec(p_sym), taper_factor), "f": J, "g": self.g}
        self.taper_factor = 1.0
        self.fit_fun = ca.Function("fit", [w, ca.vec(p_sym), taper_factor], [fit_total])
        self.sizes = (self.nz * N, self.nz * deg * N, N, self.nz, nf, int(f.free_end_time))
        self._variable_bounds()

    def _aim_rows(self, tracked) -> list:
        """The peak band less ``design.margin`` (issue 31), two row groups on the tracked
        force at the collocation points (``tracked``, interval by interval): at most
        (1 + band) x the target's peak at every point, and at least (1 - band) x it at the
        point nearest ``aimed["at_s"]`` of the end time ``aimed["end_s"]`` (the pass's
        choice: the part's own peak time, moved into the target's peak time +- the
        time-to-peak bound when there is one), a lower bound on the run's peak.
        Both linear in the force, so as smooth as the dynamics.  Not the nrmse (the
        objective) nor the time to peak (docs/solver-decisions.md: no smooth row held
        on the breech curve's flat peak)."""
        curve, band = self.formulation.problem.curve, self.aimed["peak_error"]
        points = self.points()[:, 1:].ravel()  # the collocation points, interval by interval
        T = self.aimed.get("end_s", self.formulation.T_guess)
        k = int(np.argmin(np.abs(points * T - self.aimed["at_s"])))
        low = tracked[k] / ((1.0 - band) * curve.peak)
        return [
            ("peak band", tracked / ((1.0 + band) * curve.peak), -ca.inf, 1.0),
            ("peak at its time", low, 1.0, ca.inf),
        ]

    def tighten(self, factors: dict) -> None:
        """Scale the bounds of the named path constraints (``PATH_CONSTRAINTS`` names:
        stroke, pressure, gap_rate) by their factors, at every collocation point (and the
        gap rate at the interval starts too), and the taper limit by its factor (an NLP
        parameter: its rows are bounded by 0); {} restores the problem's own limits."""
        names = [c.name for c in PATH_CONSTRAINTS]
        others = {k: v for k, v in factors.items() if k != "taper"}
        self.lbg, self.ubg = scaled_bounds(self.g_names, *self._bounds0, others, names)
        self.taper_factor = float(factors.get("taper", 1.0))

    def _path_bounds(self):
        lo = np.tile([c.lower for c in PATH_CONSTRAINTS], self.deg * self.N)
        hi = np.tile([c.upper for c in PATH_CONSTRAINTS], self.deg * self.N)
        if self.solver.scheme == "radau":
            # the last Radau point is t = T, where the terminal row bounds V(T) >= 0
            # already: a second, inequality constraint on the same V would violate LICQ
            names = [c.name for c in PATH_CONSTRAINTS]
            lo[(self.deg * self.N - 1) * len(names) + names.index("closing_speed")] = -np.inf
        return lo, hi

    def _variable_bounds(self):
        f, N, deg = self.formulation, self.N, self.deg
        d = f.problem.design
        zlo = np.array([-np.inf] * self.nx + [np.log(d.gap_min / H_SCALE)])
        zhi = np.array([np.inf] * self.nx + [np.log(d.gap_max / H_SCALE)])
        zlo[INDEX["v1"]] = 0.0  # the cannon never moves backward
        n_static = len(f.free) + int(f.free_end_time)
        lbx = [np.tile(zlo, N), np.tile(zlo, deg * N), -np.full(N, np.inf), zlo]
        ubx = [np.tile(zhi, N), np.tile(zhi, deg * N), np.full(N, np.inf), zhi]
        self.lbx = np.concatenate([*lbx, np.zeros(n_static)])
        self.ubx = np.concatenate([*ubx, np.ones(n_static)])

    # ------------------------------------------------------------------ solve
    def pack(self, guess: Guess) -> np.ndarray:
        f, N, deg = self.formulation, self.N, self.deg
        Z = np.column_stack([guess.x / self.scales, np.log(guess.h / H_SCALE)])  # (grid, self.nz)
        idx = np.arange(N * (deg + 1)).reshape(N, deg + 1)
        # ln h is linear inside an interval (d ln h/d tau = LN_RATE U): make the guess so
        lnh = Z[np.append(idx[:, 0], N * (deg + 1)), self.nx]
        Z[idx, self.nx] = lnh[:-1, None] + self.tau[None, :] * np.diff(lnh)[:, None]
        Xk = Z[idx[:, 0]].T
        Xc = np.concatenate([Z[idx[k, 1:]].T for k in range(N)], axis=1)
        U = np.diff(lnh) / self.dtau / LN_RATE if self.refined else np.diff(lnh) * N / LN_RATE
        P = [f.scaled(name, guess.params[name]) for name in f.free]
        if f.free_end_time:
            lo, hi = f.T_bounds
            P.append((guess.t[-1] - lo) / (hi - lo))
        return np.concatenate([Xk.ravel(order="F"), Xc.ravel(order="F"), U, Z[-1], P])

    def solve(
        self,
        guess: Guess | None,
        verbose: bool = False,
        max_iter: int | None = None,
        near_solution: bool = False,
        warm=None,
    ) -> OcpResult:
        """``warm``: a previous result's ``warm`` (its iterate and multipliers, and its last
        barrier parameter) to go on from where that solve stopped (see
        :func:`warm_options`); ``guess`` is then not read."""
        p = np.append(self.Ft, self.taper_factor)
        args = {"p": p, "lbx": self.lbx, "ubx": self.ubx, "lbg": self.lbg, "ubg": self.ubg}
        if warm is None:
            args["x0"] = self.pack(guess)
        run = (verbose, max_iter, warm, near_solution, IPOPT_TIME)
        sol, st, elapsed = run_ipopt("shock_ocp", self.nlp, self.solver, self._solvers, args, *run)
        return self._result(sol, st, elapsed)

    # ------------------------------------------------------------ the contract
    def on_mesh(self, mesh) -> TimeCollocation:
        """The same formulation on another mesh (t / T bounds: the refinement)."""
        return TimeCollocation(self.formulation, self.solver, mesh, self.aimed)

    def aiming(self, bounds: dict) -> TimeCollocation:
        """The same formulation and mesh, with the peak band as rows."""
        return TimeCollocation(self.formulation, self.solver, self._own_mesh(), bounds)

    def unaimed(self) -> TimeCollocation:
        return TimeCollocation(self.formulation, self.solver, self._own_mesh())

    def _own_mesh(self):
        return self.mesh if self.refined else None

    def guess_from(self, problem, start: Start) -> Guess:
        """The start's gap simulated: a dynamically consistent h(t) and its states."""
        sim = simulate(problem, start.gap)
        return resample_guess(self, sim.t, sim.x, sim.h, start.params)

    def continue_from(self, res: OcpResult, params: dict | None = None) -> Guess:
        params = res.params if params is None else params
        return resample_guess(self, res.t, res.x, res.h, params, T=res.t[-1])

    def refine_from(self, problem, res: OcpResult) -> Guess:
        """A coarse solution on this mesh: its gap schedule, the states re-simulated.

        The coarse gap as this mesh will hold it: ln h sampled at its points (the
        simulation interpolates h linearly between them), not the coarse table itself,
        whose h(t) differs from this mesh's (ln h linear in each of its intervals) where
        the gap moves fast.  The reference's fine stage took 33 iterations instead of 50
        (a Xeon).  The start's largest collocation residual is not what it changes: 1.19
        against 1.14 (scaled) on 800 intervals from 100, both set by the linear
        interpolation of the simulated states onto the fine points."""
        tf = np.unique(np.concatenate([self.grid_tau * res.t[-1], res.t]))
        hf = np.exp(np.interp(tf, res.t, np.log(res.h)))
        try:
            gap = Gap.schedule(*strictly_increasing(tf, hf, 1e-12))
            sim = simulate(with_params(problem, res.params), gap)
        except SimulationError:
            return self.continue_from(res)
        g = resample_guess(self, sim.t, sim.x, sim.h, res.params, T=res.t[-1])
        g.h = np.interp(g.t, res.t, res.h)
        late = g.t > sim.t[-1]  # after an event that ended early (bottoming out)
        for i in range(res.x.shape[1]):
            g.x[late, i] = np.interp(g.t[late], res.t, res.x[:, i])
        return g

    @classmethod
    def describe(cls, problem) -> str:
        s = problem.solver
        return (
            f"Direct collocation of h(t), {s.scheme} degree {s.degree}, {s.intervals} "
            f"intervals over {problem.curve.duration * 1e3:g} ms; IPOPT (MUMPS), exact Hessian."
        )

    def _unpack(self, w):
        """(t, scaled states and ln h on the grid (without duplicates), P, T)."""
        N, deg = self.N, self.deg
        n1, n2, n3, n4, nf, nT = self.sizes
        Xk = w[:n1].reshape(self.nz, N, order="F")
        Xc = w[n1 : n1 + n2].reshape(self.nz, deg * N, order="F")
        XN = w[n1 + n2 + n3 : n1 + n2 + n3 + n4]
        # IPOPT may relax the bounds by ~1e-8
        P = np.clip(w[n1 + n2 + n3 + n4 : n1 + n2 + n3 + n4 + nf], 0.0, 1.0)
        lo, hi = self.formulation.T_bounds
        T = lo + ((hi - lo) * float(np.clip(w[-1], 0.0, 1.0)) if nT else 0.0)
        cols = []
        for k in range(N):
            cols += [Xk[:, k : k + 1], Xc[:, k * deg : (k + 1) * deg]]
        Z = np.concatenate([*cols, XN[:, None]], axis=1).T  # (grid, self.nz)
        t = self.grid_tau * T
        unique = np.concatenate([[True], np.diff(t) > 0])  # Radau: last point = next start
        return t[unique], Z[unique], P, T

    def signals(self, w):
        """The iterate w on the grid (without duplicates): (t, x, h, P, T, the parameter
        vector, (F_n, F_DM, dp, F_res)), SI."""
        t, Z, P, T = self._unpack(w)
        x, h = Z[:, : self.nx] * self.scales, np.exp(Z[:, self.nx]) * H_SCALE
        pvec = np.asarray(self.pfun(P)).ravel()
        return t, x, h, P, T, pvec, signals_on(self.model, "contact", x, h, pvec)

    def fit_of(self, w) -> float:
        """The fit (nrmse^2, without the regularization) of the iterate w."""
        return float(self.fit_fun(w, self.Ft, self.taper_factor))

    def _result(self, sol, st, elapsed) -> OcpResult:
        f = self.formulation
        w, g = np.asarray(sol["x"]).ravel(), np.asarray(sol["g"]).ravel()
        t, x, h, P, T, pvec, (F_n, F_DM, dp, F_res) = self.signals(w)
        U = w[self.sizes[0] + self.sizes[1] : self.sizes[0] + self.sizes[1] + self.N]
        viol = violations_by_name(
            self.g_names,
            self.lbg,
            self.ubg,
            g,
            w,
            self.lbx,
            self.ubx,
            [c.name for c in PATH_CONSTRAINTS],
        )
        return OcpResult(
            **solver_fields(sol, st, elapsed, viol),
            fit_nrmse=float(np.sqrt(self.fit_of(w))),
            t=t,
            x=x,
            h=h,
            u=np.interp((self.mesh[:-1] + self.dtau / 2) * T, t, h) * LN_RATE * U / T,
            F_n=F_n,
            F_DM=F_DM,
            dp=dp,
            F_res=F_res,
            params={name: float(f.bound(name, P[i])) for i, name in enumerate(f.free)},
            param_vector=pvec,
            warm=warm_state(sol, st),
            nlp_state={
                "mesh": self._own_mesh(),
                "intervals": self.N,
                "aim": self.aimed,
                "lbg": self.lbg.copy(),
                "ubg": self.ubg.copy(),
                "taper_factor": self.taper_factor,
            },
        )


def warm_state(sol, st) -> dict:
    """Where a solve stopped: its iterate, multipliers and last barrier parameter."""
    return {
        "x": np.asarray(sol["x"]).ravel(),
        "lam_x": np.asarray(sol["lam_x"]).ravel(),
        "lam_g": np.asarray(sol["lam_g"]).ravel(),
        "mu": float((st.get("iterations", {}).get("mu") or [0.1])[-1]),
    }


def run_ipopt(
    name,
    nlp,
    spec,
    cache,
    args,
    verbose=False,
    max_iter=None,
    warm=None,
    near_solution=False,
    extra=None,
):
    """One IPOPT run of ``nlp`` with ``args`` (bounds, parameters, and ``x0`` unless
    ``warm``): IPOPT_DEFAULTS, then a transcription's ``extra`` options, the run's, the
    problem's ``solver.ipopt``.  A cold run reuses the solver of ``cache`` for its
    (verbose, max_iter, near_solution), built once per NLP; a warm one has options of its
    own (mu_init) and so a solver of its own; ``max_iter`` 0 evaluates the start only.
    (sol, stats, seconds in IPOPT); Ctrl-C, which CasADi turns into a solver status,
    raises KeyboardInterrupt."""
    opts = {
        **IPOPT_DEFAULTS,
        **(extra or {}),
        "ipopt.print_level": 5 if verbose else 0,
        "ipopt.max_iter": spec.max_iter if max_iter is None else max_iter,
        "ipopt.tol": spec.tol,
        **(NEAR_SOLUTION_OPTIONS if near_solution else {}),
        **warm_options(warm),
    }
    opts.update({f"ipopt.{k}": v for k, v in spec.ipopt.items()})
    if "iterations" not in cache:  # one per NLP, as its solvers
        cache["iterations"] = IterationReport(nlp, name)
    report = cache["iterations"]
    opts["iteration_callback"] = report  # each iteration as progress (optimal/iterations)
    if warm is not None:
        solver = ca.nlpsol(name, "ipopt", nlp, opts)
        args = {**args, "x0": warm["x"], "lam_x0": warm["lam_x"], "lam_g0": warm["lam_g"]}
    else:
        key = (verbose, opts["ipopt.max_iter"], near_solution)
        if key not in cache:
            cache[key] = ca.nlpsol(name, "ipopt", nlp, opts)
        solver = cache[key]
    report.start(name, args.get("lbg", []), args.get("ubg", []))
    t0 = time.perf_counter()
    sol = solver(**args)
    elapsed = time.perf_counter() - t0
    st = solver.stats()
    if st.get("return_status") == "User_Requested_Stop":
        raise KeyboardInterrupt
    return sol, st, elapsed


def warm_options(warm) -> dict:
    """IPOPT's options to go on from a stopped solve: its iterate and multipliers as they
    are (bounds and multipliers pushed inward by 1e-9 only, not the default 1e-2 that
    moves a point off its active bounds).  The adaptive barrier update (the default)
    then takes its first mu from the point's own complementarity, not a fresh 0.1 whose
    central path lies far from the point (the restarts of issue 10: cut anywhere in the
    reference's 100-interval solve, a restart from the iterate alone stalled from some
    cuts and went on from others).  ``mu_init`` = the last mu acts only with
    ``mu_strategy: monotone`` (IPOPT reads it in its monotone update alone)."""
    if warm is None:
        return {}
    return {
        "ipopt.warm_start_init_point": "yes",
        "ipopt.warm_start_bound_push": 1e-9,
        "ipopt.warm_start_bound_frac": 1e-9,
        "ipopt.warm_start_slack_bound_push": 1e-9,
        "ipopt.warm_start_slack_bound_frac": 1e-9,
        "ipopt.warm_start_mult_bound_push": 1e-9,
        "ipopt.mu_init": max(warm["mu"], 1e-11),
    }


def collocation_coefficients(tau):
    """(C, D, B) as ``ca.collocation_coeff(tau[1:])`` gives them: derivative at the d
    collocation points (d+1, d), continuity (d+1), quadrature weights (d).

    Evaluated here from the Lagrange basis in numpy.  ``ca.collocation_coeff`` gives
    the same to 2e-15, and that last-bit difference alone moves IPOPT on the 40-interval
    coarse reference solve from 46 to 322 iterations (the same optimum): the solve is
    that sensitive (see the solver-robustness issue).  Until it is not, these are kept
    so that the committed results reproduce; a test checks both agree to 1e-13.
    """
    d = len(tau) - 1
    C, D, B = np.zeros((d + 1, d)), np.zeros(d + 1), np.zeros(d)
    for j in range(d + 1):
        basis = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                basis *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = basis(1.0)
        C[j] = np.polyder(basis)(tau[1:])
        if j > 0:
            B[j - 1] = np.polyint(basis)(1.0)
    return C, D, B


def _target_interpolants(curve, t_max):
    """F_target(t) and G(t) = integral_0^t F_target^2 as linear CasADi interpolants."""
    t = np.union1d(curve.fine_grid(4000), [max(t_max, curve.duration) * 1.01])
    F = curve.force(t)
    G = np.concatenate([[0.0], np.cumsum(0.5 * (F[1:] ** 2 + F[:-1] ** 2) * np.diff(t))])
    return (
        ca.interpolant("F_target", "linear", [t.tolist()], F.tolist()),
        ca.interpolant("G_target", "linear", [t.tolist()], G.tolist()),
    )
