"""Stroke-domain profile design (``solver.transcription: profile``): the decision variable
is the machined part itself, shared by every scenario.

ln(h(s) / 1 mm) over the whole usable stroke [0, ``design.stroke_limit``] is the
cubic B-spline of :mod:`shockopt.optimal.spline` with ``solver.profile_knots``
coefficients.  Each scenario (:attr:`Formulation.scenarios`) has its own states
on a Radau collocation mesh in time over the horizon [0, ``solver.horizon`` x
the target duration], graded towards the start (half of the intervals in the
first quarter of the target, where the force rises; pitfall 7); at every
collocation point the gap is the spline at that scenario's own stroke s(t), so
the part that is verified is exactly the part that was optimized.

Per scenario: the model of :func:`shockopt.physics.model.model_function` with
the ``smooth`` pad (pitfall 4), x(0) the impact state, the path constraints
stroke, pressure and recoil travel at every collocation point, the formulation's
terminal rows but V(T) = 0 (one part cannot end nine events at one instant), and
its nrmse^2 against its own target by the collocation quadrature.  Over the
horizon after the target's end the target is 0: the tail of the event counts.

Objective: with one scenario its fit; ``design.robust: mean`` the weighted mean;
``worst`` an epigraph variable z >= fit_i, each fit_i accumulated by a chain of
quadrature equalities (one sparse row each; pitfall 5).  Plus
``design.regularization`` x SMOOTHING x the squared second differences of the
coefficients: it decides the part where no scenario's force does (the end of the
stroke, the flat direction at 2-10 mm) and keeps it smooth.

The machining limits act on the part, at eight points per knot span:
|dh/ds| <= ``design.taper_limit`` and |d2h/ds2| <= ``design.curvature_limit``
(each when given).  The time-domain gap-rate limit does not apply to a part.

Several scenarios: the transcription accepts them, but the design strategy solves a
shared part by single shooting (:mod:`shockopt.optimal.shooting`): collocated, nine
events let IPOPT exploit the collocation error and crawl (issue 9).

Locality (pitfall 3): the points of one interval see only a window of W
coefficients around the strokes of the guess; their stroke is constrained to the
window's exact range.  Should a window bound be active at the solution, the
windows are placed again around the solution and it is solved once more.  Each
interval's window is a variable of its own, tied to c by linear rows, so that the
Lagrangian's Hessian has no block coupling every interval through c: its
evaluation took 65 ms an iteration at 100 intervals, 38 ms so (the reference's
profile design 15 s -> 11 s, EPYC), and the mapped intervals run on
:data:`MAP_THREADS` threads (11 -> 9 s).
"""

from __future__ import annotations

import os
import time

import casadi as ca
import numpy as np

from shockopt.config.transcription_kinds import kind_of
from shockopt.optimal.base import (
    Guess,
    OcpResult,
    Start,
    Transcription,
    scaled_bounds,
    signals_on,
    solver_fields,
    stack_rows,
    states_on,
    violations_by_name,
)
from shockopt.optimal.candidates import with_params
from shockopt.optimal.collocation import collocation_coefficients, run_ipopt, warm_state
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.spline import H_SCALE, StrokeSpline
from shockopt.physics.model import closing_speed, stroke
from shockopt.physics.parameters import PARAM_NAMES
from shockopt.simulation.simulate import Gap, simulate

GRADING = 0.25  # half of the intervals over this fraction of the target's duration
SMOOTHING = 1.0  # weight of the coefficients' second differences, x regularization
PATHS = ("stroke", "pressure", "recoil_travel")  # path constraints on the event
PATH_BOUNDS = {
    "stroke": (-np.inf, 1.0),
    "pressure": (-np.inf, 1.0),
    "recoil_travel": (0.0, 1.0),  # its lower bound is degenerate at t = 0, but dropping it
}  # made the reference fail (605 iterations against 175): see issue 9
IPOPT_PROFILE = {"ipopt.mu_strategy": "monotone", "ipopt.mu_init": 1e-3}  # pitfall 6
MAX_REWINDOW = 3
# knot spans a point's stroke may move past the guess's, each way; 3 made two identical
# scenarios converge but the reference's fine stage 3x slower (issue 9)
WINDOW_MARGIN = 1
# the intervals (and their derivatives) are evaluated on this many threads: on the
# 2-core EPYC the reference's profile solve takes 9.0-9.8 s instead of 11.0-11.6 s,
# the same iterates.  The time transcription's intervals are serial:
# threaded, its reference solve took 1.60 s against 1.50 s (median of 5 each; its
# interval function is too small for the threads' overhead)
MAP_THREADS = max(1, min(4, os.cpu_count() or 1))


def graded_mesh(N: int, grading: float) -> np.ndarray:
    """N + 1 interval edges in [0, 1]: N/2 intervals in [0, grading], N/2 after."""
    first = N // 2
    return np.concatenate(
        [np.linspace(0, grading, first + 1)[:-1], np.linspace(grading, 1.0, N - first + 1)]
    )


def roughness(c):
    """The squared second differences of the coefficients (the smoothing term)."""
    return ca.sumsqr(c[2:] - 2 * c[1:-1] + c[:-2])


#: points per knot span where the second cut's gap is held at least the shot part's
RECUT_POINTS = 16


def part_rows(spline: StrokeSpline, design, c) -> list:
    """Taper and curvature limits on the part, at 8 points per knot span (scaled rows)."""
    rows, s = [], spline.samples(8)
    A0 = ca.sparsify(ca.DM(spline.design_matrix(s)))
    A1 = ca.sparsify(ca.DM(spline.design_matrix(s, 1)))
    h = ca.exp(ca.mtimes(A0, c)) * H_SCALE
    d1 = ca.mtimes(A1, c)
    if design.taper_limit is not None:
        rows.append(("taper", h * d1 / design.taper_limit, -1.0, 1.0))
    if design.curvature_limit is not None:
        d2 = ca.mtimes(ca.sparsify(ca.DM(spline.design_matrix(s, 2))), c)
        rows.append(("curvature", h * (d1**2 + d2) / design.curvature_limit, -1.0, 1.0))
    if design.recut_table is not None:  # the second cut: ln h >= ln h_old at every station
        old = np.asarray(design.recut_table)[:, 0]
        at = np.union1d(spline.samples(RECUT_POINTS), old[old <= spline.samples(1)[-1]])
        ln_h = ca.mtimes(ca.sparsify(ca.DM(spline.design_matrix(at))), c)
        rows.append(("recut", ln_h - np.log(design.recut_gap(at) / H_SCALE), 0.0, np.inf))
    return rows


class ProfileCollocation(Transcription):
    """One shared spline h(s), one collocated event per scenario."""

    kind = kind_of("profile")
    tightenable = True
    pad_text = "In the optimizer the pad force is max(0, k d + c d') rounded over 5 kN"
    # measured: the breech at 200 intervals converges so (160 iterations) after its plain
    # start from the 80-interval solution stalled; none of its starts converged before
    curvature_retry = True

    def __init__(self, formulation: Formulation, solver):
        if formulation.free_end_time:
            raise NotImplementedError("the profile transcription runs over a fixed horizon")
        self.formulation, self.solver = formulation, solver
        self.model = formulation.problem.model.shock  # the scenarios share its submodels
        self.nx, self.scales = self.model.nx, self.model.scales
        self.N, self.deg = solver.intervals, solver.degree
        self.S = len(formulation.scenarios)
        tau = ca.collocation_points(self.deg, solver.scheme)
        self.tau = np.array([0.0, *tau])
        self.C, self.D, self.B = collocation_coefficients(self.tau)
        durations = [sc.problem.curve.duration for sc in formulation.scenarios]
        self.horizon = solver.horizon * max(durations)
        self.edges = graded_mesh(self.N, GRADING * min(durations) / self.horizon)
        dt = np.diff(self.edges)
        pts = self.edges[:-1, None] + dt[:, None] * self.tau[None, :]
        self.grid_tau = np.append(pts.ravel(), 1.0)
        d = formulation.problem.design
        self.spline = StrokeSpline(solver.profile_knots, d.stroke_limit)
        self.ln_bounds = (np.log(d.gap_min / H_SCALE), np.log(d.gap_max / H_SCALE))
        self.worst = self.S > 1 and d.robust == "worst"
        Psx = ca.SX.sym("Ps", len(formulation.free))
        self._pfun = [
            ca.Function("p", [Psx], [formulation.params(Psx, sc)]) for sc in formulation.scenarios
        ]
        self._built = {}
        self._factors = {}  # the path limits backed off (tighten)
        self._creep_held = False  # see _creeps; held at each scenario's end speed / V0
        self._creep_bounds = np.array(
            [
                sc.problem.simulation.end_speed / sc.problem.model.impact_velocity
                for sc in formulation.scenarios
            ]
        )

    # ------------------------------------------------------------------ build
    def _interval(self, W: int) -> ca.Function:
        """One interval of one scenario: collocation, end state, fit, path, strokes."""
        f, deg = self.formulation, self.deg
        model = self.model.function("smooth")
        Xk, Xc = ca.SX.sym("Xk", self.nx), ca.SX.sym("Xc", self.nx, deg)
        cw, k0, p = ca.SX.sym("cw", W), ca.SX.sym("k0"), ca.SX.sym("p", len(PARAM_NAMES))
        Ft, inv_F, dtau = ca.SX.sym("Ft", deg), ca.SX.sym("inv_F"), ca.SX.sym("dtau")
        Z, H = ca.horzcat(Xk, Xc), ca.SX.sym("T")
        eqs, paths, strokes, fit = [], [], [], 0
        for j in range(deg):
            xj = Xc[:, j] * self.scales
            hj = ca.exp(self.spline.window_value(stroke(xj), cw, k0)) * H_SCALE
            xdot, F_n, F_DM, dp, _, V = model(xj, hj, p)
            out = {"F_n": F_n, "F_DM": F_DM, "dp": dp, "V": V}
            eqs.append(ca.mtimes(Z, ca.DM(self.C[:, j])) / dtau - xdot * H / self.scales)
            fit += self.B[j] * dtau * ((out[f.tracked] - Ft[j]) * inv_F) ** 2
            values = f.path_values(xj, 0.0, H, out, p)
            paths.append(ca.vertcat(*[values[name] for name in PATHS]))
            strokes.append(stroke(xj))
        return ca.Function(
            "profile_interval",
            [Xk, Xc, cw, k0, p, Ft, inv_F, dtau, H],
            [
                ca.vertcat(*eqs),
                ca.mtimes(Z, ca.DM(self.D)),
                fit,
                ca.horzcat(*paths),
                ca.horzcat(*strokes),
            ],
        )

    def _scenario(self, i, interval, c, P, k0, W):
        """Variables, rows and the fit of scenario i."""
        f, N, deg = self.formulation, self.N, self.deg
        sc = f.scenarios[i]
        Xk, Xc = ca.MX.sym(f"Xk{i}", self.nx, N), ca.MX.sym(f"Xc{i}", self.nx, deg * N)
        XN = ca.MX.sym(f"XN{i}", self.nx)
        p = self._pfun[i](P)
        # each interval's window of coefficients is a variable of its own, tied to c by
        # linear rows: the Hessian is then block-diagonal but for those rows
        cw = ca.MX.sym(f"cw{i}", W, N)
        ties = ca.vec(cw - ca.horzcat(*[c[int(k) : int(k) + W] for k in k0]))
        curve, H = sc.problem.curve, self.horizon
        t_pts = (self.edges[:-1, None] + np.diff(self.edges)[:, None] * self.tau[None, 1:]).T
        Ft = ca.DM(curve.force(t_pts * H))  # 0 after the target's end: the tail counts
        eqs, x_end, fit, path, strokes = interval.map(N, "thread", MAP_THREADS)(
            Xk,
            Xc,
            cw,
            ca.DM(k0).T,
            ca.repmat(p, 1, N),
            Ft,
            1.0 / curve.peak,
            ca.DM(np.diff(self.edges)).T,
            H,
        )
        fit = fit * H / curve.duration  # nrmse^2 over the target's duration
        x0 = self.model.initial_state(p)
        # not V(T) = 0: see the module docstring; nor the pad unloading at the horizon's
        # end (1.2 x the target's duration, after it): it changed the nominal part that
        # robust.yaml's shooting starts from, and that took 53 SQP iterations instead of 14
        _, *terminal = f.terminal(XN * self.scales, unloading=False, p=p)
        # the closing speed at the horizon's end, held (see _hold_creep) only when a
        # solution's event goes on creeping after the horizon
        V_end = closing_speed(XN * self.scales) / sc.problem.model.impact_velocity
        terminal.append(("final creep", V_end, -np.inf, np.inf))
        lo, hi = self.spline.window_strokes(k0, W)
        lim = f.problem.design.stroke_limit
        rows = [
            ("collocation", ca.vec(eqs), 0.0, 0.0),
            ("continuity", ca.vec(ca.horzcat(Xk[:, 1:], XN) - x_end), 0.0, 0.0),
            ("initial state", Xk[:, 0] - x0 / ca.DM(self.scales), 0.0, 0.0),
            ("window coefficients", ties, 0.0, 0.0),
            *terminal,
            ("path", ca.vec(path), *self._path_bounds()),
            (
                "profile window",
                ca.vec(strokes) / lim,
                np.repeat(lo, deg) / lim,
                np.repeat(hi, deg) / lim,
            ),
        ]
        return [ca.vec(Xk), ca.vec(Xc), ca.vec(cw), XN], rows, fit

    def tighten(self, factors: dict) -> None:
        """Scale the bounds of the named path constraints (of PATHS; the others, such as
        the gap rate, are not this transcription's) by their factors, at every point of
        every scenario; {} restores the problem's own limits (strategy.back_off)."""
        self._factors = {k: v for k, v in factors.items() if k in PATHS or k == "taper"}

    def _bounds(self, built) -> tuple:
        """(lbg, ubg) of a built NLP with the backed-off path limits, and the closing
        speed at the horizon's end held at simulation.end_speed once a solution crept."""
        lbg, ubg = scaled_bounds(built["names"], built["lbg"], built["ubg"], self._factors, PATHS)
        if self._creep_held:
            i, ubg = 0, np.array(ubg, dtype=float)
            for name, n in built["names"]:
                if name == "final creep":
                    ubg[i : i + n] = self._creep_bounds
                i += n
        return lbg, ubg

    def _creeps(self, res) -> bool:
        """Whether a solution's events still close at the horizon's end, faster than the
        verification's end of the event (simulation.end_speed): they would go on creeping
        after it, where the fit does not see them.  The machine problem's part crept at
        0.45 m/s at 12 ms and on to 100 ms, 6.08 % predicted, 6.52 % verified; held, 6.13 %
        both.  Held from the start instead, the kinetic loss alone took another path to a
        part of 4.78 % instead of 4.05 %, whose own events do not creep."""
        if self._creep_held:
            return False
        ends = [closing_speed(sc["x"][-1]) for sc in res.scenarios]
        limits = [sc.problem.simulation.end_speed for sc in self.formulation.scenarios]
        return any(e > v for e, v in zip(ends, limits, strict=True))

    def _path_bounds(self):
        lo = np.tile([PATH_BOUNDS[n][0] for n in PATHS], self.deg * self.N)
        hi = np.tile([PATH_BOUNDS[n][1] for n in PATHS], self.deg * self.N)
        return lo, hi

    def _build(self, windows):
        """The NLP for one placement of the coefficient windows (cached)."""
        if windows in self._built:
            return self._built[windows]
        f, nf, K = self.formulation, len(self.formulation.free), self.spline.n
        k0, W = np.array(windows[0]), windows[1]
        c, P = ca.MX.sym("c", K), ca.MX.sym("P", nf)
        interval = self._interval(W)
        w, rows, fits, sizes = [], [], [], []
        for i in range(self.S):
            wi, ri, fit = self._scenario(i, interval, c, P, k0[i], W)
            w += wi
            rows += ri
            fits.append(fit)
            sizes.append(sum(v.numel() for v in wi))
        J, extra_w, extra_rows = self._objective(fits)
        rows += extra_rows + part_rows(self.spline, f.problem.design, c)
        J = J + f.regularization * SMOOTHING * roughness(c)
        wv = ca.vertcat(*w, *extra_w, c, P)
        g, names, lbg, ubg = stack_rows(rows)
        fit_fun = ca.Function("fits", [wv], [ca.vertcat(*fits)])  # (S, N)
        nlp = {"x": wv, "f": J, "g": g}
        built = dict(
            nlp=nlp,
            names=names,
            lbg=lbg,
            ubg=ubg,
            fit_fun=fit_fun,
            sizes=sizes,
            n_extra=sum(v.numel() for v in extra_w),
            k0=k0,
            W=W,
            solvers={},
        )
        self._built[windows] = built
        return built

    def _objective(self, fits):
        """(objective, extra variables, extra rows): one fit, the weighted mean, or the
        worst by an epigraph z >= q_i(N), q_i the fit's quadrature chain."""
        scs = self.formulation.scenarios
        if not self.worst:
            wsum = sum(sc.weight for sc in scs)
            return (
                sum(sc.weight * ca.sum2(q) for sc, q in zip(scs, fits, strict=True)) / wsum,
                [],
                [],
            )
        z, w, rows = ca.MX.sym("z"), [], []
        for i, q in enumerate(fits):
            Q = ca.MX.sym(f"q{i}", self.N)  # Q[k]: fit accumulated over intervals 0..k
            prev = ca.vertcat(0, Q[:-1])
            rows.append(("fit quadrature", Q - prev - q.T, 0.0, 0.0))
            rows.append(("worst-case bound", z - Q[-1], 0.0, np.inf))
            w.append(Q)
        return z, [*w, z], rows

    # ------------------------------------------------------------------ solve
    def windows_for(self, x) -> tuple:
        """Window placement for states x (S, grid, nx): hashable (k0 per scenario, W)."""
        N, deg = self.N, self.deg
        idx = np.arange(N)[:, None] * (deg + 1) + np.arange(deg + 2)[None, :]
        strokes = [stroke(xi)[idx] for xi in x]  # (N, deg + 2): the points and the next start
        W = max(self.spline.windows(st, margin=WINDOW_MARGIN)[1] for st in strokes)
        k0 = tuple(
            tuple(int(k) for k in self.spline.windows(st, W, WINDOW_MARGIN)[0]) for st in strokes
        )
        return k0, W

    def pack(self, built, guess: Guess) -> np.ndarray:
        f, N, deg = self.formulation, self.N, self.deg
        parts = []
        idx = np.arange(N * (deg + 1)).reshape(N, deg + 1)
        c = self.spline.fit(*guess.profile, *self.ln_bounds)
        W = built["W"]
        for xi, k0 in zip(guess.x, built["k0"], strict=True):
            X = xi / self.scales
            Xc = np.concatenate([X[idx[k, 1:]].T for k in range(N)], axis=1)
            cw = np.concatenate([c[int(k) : int(k) + W] for k in k0])
            parts += [X[idx[:, 0]].T.ravel(order="F"), Xc.ravel(order="F"), cw, X[-1]]
        P = [f.scaled(name, guess.params[name]) for name in f.free]
        w = np.concatenate([*parts, np.zeros(built["n_extra"]), c, P])
        if self.worst:  # the fits' quadrature chains and z, from the guess itself
            q = np.cumsum(np.asarray(built["fit_fun"](w)), axis=1)
            start = sum(built["sizes"])
            w[start : start + self.S * N] = q.ravel()
            w[start + self.S * N] = q[:, -1].max()
        return w

    def solve(
        self,
        guess: Guess | None,
        verbose: bool = False,
        max_iter: int | None = None,
        near_solution: bool = False,
        warm=None,
    ) -> OcpResult:
        """``warm``: a previous result's ``warm`` (its windows, iterate, multipliers and
        last barrier parameter, which the monotone update goes on from); ``guess`` is
        then not read."""
        windows = self.windows_for(guess.x) if warm is None else warm["windows"]
        t0, iters = time.perf_counter(), 0
        for _ in range(MAX_REWINDOW):
            built = self._build(windows)
            start = self.pack(built, guess) if warm is None else warm
            sol, st = self._ipopt(built, start, verbose, max_iter, near_solution)
            iters += int(st.get("iter_count", 0))
            res = self._result(built, sol, st, time.perf_counter() - t0)
            res.iterations = iters
            res.warm = {**warm_state(sol, st), "windows": windows}
            warm = None
            x_grid = np.stack([sc.pop("x_grid") for sc in res.scenarios])
            if res.status == "converged" and self._creeps(res):
                self._creep_held = True  # solved again from the solution, the speed held
                warm = {**res.warm}
                continue
            if res.status != "converged" or not self._window_active(built, sol):
                return res
            windows = self.windows_for(x_grid)
            tg = self.grid_tau * self.horizon
            guess = Guess(tg, x_grid, None, dict(res.params), res.profile)
        return res

    # ------------------------------------------------------------ the contract
    def guess_from(self, problem, start: Start) -> Guess:
        """Every scenario simulated with the start's profile."""
        return self.profile_guess(*start.profile, start.params)

    def continue_from(self, res: OcpResult, params: dict | None = None) -> Guess:
        return self.profile_guess(*res.profile, res.params if params is None else params)

    def profile_guess(self, s, h, params: dict) -> Guess:
        """Every scenario simulated with the profile (s, h): a dynamically consistent
        start on this grid."""
        tg, xs = self.grid_tau * self.horizon, []
        for sc in self.formulation.scenarios:
            sim = simulate(with_params(sc.problem, params), Gap.profile(s, h))
            xs.append(states_on(tg, sim.t, sim.x))
        return Guess(tg, np.stack(xs), None, dict(params), (s, h))

    @classmethod
    def settings_line(cls, solver) -> str:
        return (
            f"profile: {solver.profile_knots} B-spline coefficients, horizon {solver.horizon:g} x"
        )

    @classmethod
    def describe(cls, problem) -> str:
        s = problem.solver
        text = (
            f"Profile transcription: ln h(s) a cubic B-spline of {s.profile_knots} "
            f"coefficients over the whole stroke; Radau collocation ({s.scheme} degree "
            f"{s.degree}, {s.intervals} intervals graded towards the start) over "
            f"{s.horizon:g} x the target's duration; IPOPT (MUMPS), exact Hessian."
        )
        if problem.shared:
            text += (
                " That for the nominal values alone; the part shared by the scenarios then "
                "by single shooting from it: the same spline, every scenario one CVODES run "
                "with adjoint gradients, CasADi's SQP with a BFGS Hessian."
            )
        return text

    def _ipopt(self, built, start, verbose, max_iter=None, near_solution=False):
        """``start``: the packed guess, or a ``warm`` dict."""
        warm = start if isinstance(start, dict) else None
        lbx, ubx = self._variable_bounds(built)
        lbg, ubg = self._bounds(built)
        args = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if warm is None:
            args["x0"] = start
        how = (verbose, max_iter, warm, near_solution, IPOPT_PROFILE)
        nlp, solvers = built["nlp"], built["solvers"]
        sol, st, _ = run_ipopt("shock_profile", nlp, self.solver, solvers, args, *how)
        return sol, st

    def _variable_bounds(self, built):
        K, nf = self.spline.n, len(self.formulation.free)
        n = sum(built["sizes"]) + built["n_extra"]
        lo, hi = self.ln_bounds
        lbx = np.concatenate([np.full(n, -np.inf), np.full(K, lo), np.zeros(nf)])
        ubx = np.concatenate([np.full(n, np.inf), np.full(K, hi), np.ones(nf)])
        return lbx, ubx

    def _window_active(self, built, sol) -> bool:
        g = np.asarray(sol["g"]).ravel()
        i, active = 0, False
        for name, n in built["names"]:
            if name == "profile window":
                gi, lo, hi = g[i : i + n], built["lbg"][i : i + n], built["ubg"][i : i + n]
                active |= bool(np.any(gi - lo < 1e-6) or np.any(hi - gi < 1e-6))
            i += n
        return active

    def _unpack(self, built, w):
        """Per scenario the states on the whole grid (SI); the coefficients; P."""
        N, deg, out, i = self.N, self.deg, [], 0
        for size in built["sizes"]:
            Xk = w[i : i + self.nx * N].reshape(self.nx, N, order="F")
            Xc = w[i + self.nx * N : i + self.nx * N * (deg + 1)].reshape(
                self.nx, deg * N, order="F"
            )
            XN = w[i + size - self.nx : i + size]
            cols = []
            for k in range(N):
                cols += [Xk[:, k : k + 1], Xc[:, k * deg : (k + 1) * deg]]
            out.append(np.concatenate([*cols, XN[:, None]], axis=1).T * self.scales)
            i += size
        K, nf = self.spline.n, len(self.formulation.free)
        c = w[len(w) - K - nf : len(w) - nf]
        P = np.clip(w[len(w) - nf :], 0.0, 1.0)  # IPOPT may relax the bounds by ~1e-8
        return out, c, P

    def _result(self, built, sol, st, elapsed) -> OcpResult:
        f = self.formulation
        w, g = np.asarray(sol["x"]).ravel(), np.asarray(sol["g"]).ravel()
        xs, c, P = self._unpack(built, w)
        fits = np.sqrt(np.asarray(built["fit_fun"](w)).sum(axis=1))
        keep = np.concatenate([[True], np.diff(self.grid_tau) > 0])
        scen = []
        for i, sc in enumerate(f.scenarios):
            pvec = np.asarray(self._pfun[i](P)).ravel()
            x_grid = xs[i]
            x = x_grid[keep]
            h = self.spline.gap(stroke(x), c)
            F_n, F_DM, dp, F_res = signals_on(self.model, "smooth", x, h, pvec)
            scen.append(
                {
                    "name": sc.name,
                    "weight": sc.weight,
                    "fit_nrmse": float(fits[i]),
                    "t": self.grid_tau[keep] * self.horizon,
                    "x": x,
                    "h": h,
                    "F_n": F_n,
                    "F_DM": F_DM,
                    "dp": dp,
                    "F_res": F_res,
                    "param_vector": pvec,
                    "x_grid": x_grid,
                }
            )
        viol = violations_by_name(
            built["names"], *self._bounds(built), g, w, *self._variable_bounds(built), PATHS
        )
        ref = scen[self.reference_index()]
        s_part = self.spline.samples(50)
        return OcpResult(
            **solver_fields(sol, st, elapsed, viol),
            fit_nrmse=ref["fit_nrmse"],
            t=ref["t"],
            x=ref["x"],
            h=ref["h"],
            u=np.diff(ref["h"]) / np.diff(ref["t"]),
            F_n=ref["F_n"],
            F_DM=ref["F_DM"],
            dp=ref["dp"],
            F_res=ref["F_res"],
            params={name: float(f.bound(name, P[i])) for i, name in enumerate(f.free)},
            param_vector=ref["param_vector"],
            profile=(s_part, self.spline.gap(s_part, c)),
            scenarios=scen,
        )

    def reference_index(self) -> int:
        """The scenario the result's main trajectory shows: the nominal one, else the first."""
        i = self.formulation.nominal_index()
        return 0 if i is None else i
