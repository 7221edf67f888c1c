"""Optimal control of the throttle gap: direct collocation in CasADi, IPOPT.

The whole event t in [0, T] (T = the target's duration) is one mesh of
``solver.intervals`` intervals with Lagrange collocation of ``solver.degree``
(Radau or Legendre points).  The dynamics are
:func:`shockopt.model.model_function` with ``contact=True``: the pad law is
linear and the transcription constrains the pad force to be >= 0, so wherever
the NLP is feasible it is the unilateral pad of the simulator.

Decision variables (all scaled to order one):
  states x1, v1, x2, v2, x3, v3 and ln(h / 1 mm), at the mesh and the
  collocation points (the force goes as h^-(2n+1): ln h makes it near-linear);
  the control U, piecewise constant: d ln h / d tau = LN_RATE U, so h(t) is
  continuous and the machined profile h(s) has no steps.

Objective  J = nrmse^2 + w * integral_0^1 (d ln h / d tau)^2 d tau  where
  nrmse^2 = integral_0^T (F - F_target)^2 dt / (T F_peak^2), F the muzzle force
  F_n (or the damper force F_DM: objective 'damper_force'), tau = t / T, and
  w = ``design.regularization`` (default 1e-6, under 0.1 % of J at the
  optimum; it only decides the gap where it does not change the force, for
  example while the closing speed is still ~0).

Constraints: x(0) = the impact state; stroke <= stroke limit; closing speed
V >= 0 and V(T) = 0; F_n >= 0; chamber pressure <= limit; 0 <= recoil travel
<= recoil length, cannon velocity >= 0; |dh/dt| <= rate limit (at every
collocation point and interval start: inside an interval h is monotone);
gap bounds; optional final cannon velocity; free static parameters within
their bounds.  IPOPT (MUMPS, AMD ordering, adaptive barrier) with the exact
Hessian that CasADi derives.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from shockopt.config.schema import Problem
from shockopt.physics.model import NP, PARAM_NAMES, model_function

SCALE_X = np.array([0.1, 15.0, 0.1, 15.0, 0.1, 15.0])  # m, m/s
H_SCALE = 1e-3  # m: the gap state is ln(h / H_SCALE)
LN_RATE = 10.0  # scale of the control: d ln h / d tau = LN_RATE * U
PATH_NAMES = ("stroke", "closing_speed", "pad_force", "pressure", "recoil_travel", "gap_rate")


@dataclass
class Guess:
    """An initial guess on the collocation grid (SI)."""

    t: np.ndarray  # the grid times, shape (N*(d+1)+1,)
    x: np.ndarray  # (len(t), 6)
    h: np.ndarray  # (len(t),)
    params: dict = field(default_factory=dict)  # free parameters (SI)


@dataclass
class OcpResult:
    status: str  # converged | failed
    return_status: str
    iterations: int
    solve_time_s: float
    objective: float
    fit_nrmse: float
    t: np.ndarray
    x: np.ndarray
    h: np.ndarray
    u: np.ndarray  # gap rate per interval [m/s]
    F_n: np.ndarray
    F_DM: np.ndarray
    dp: np.ndarray
    params: dict  # free parameters at the solution (SI)
    param_vector: np.ndarray
    violations: list  # [(name, amount)] largest first, scaled units


class Transcription:
    """The collocation NLP for one problem; build once, solve from any guess."""

    def __init__(self, problem: Problem):
        self.problem = problem
        s, d = problem.solver, problem.design
        self.N, self.deg = s.intervals, s.degree
        self.free = list(d.free)
        D = problem.curve.duration
        self.free_T = d.end_time == "free"
        self.T_bounds = tuple(d.end_time_bounds) if self.free_T else (D, D)
        self.T = float(np.clip(D, *self.T_bounds))  # the end time of the guesses
        tau = ca.collocation_points(self.deg, s.scheme)
        self.tau = np.array([0.0, *tau])
        self.C, self.D, self.B = _collocation_matrices(self.tau)
        # the grid: for each interval its start and d collocation points, then T
        k = np.arange(self.N)[:, None]
        self.grid_tau = np.append(((k + self.tau[None, :]) / self.N).ravel(), 1.0)
        self._solvers = {}
        self._build()

    # ------------------------------------------------------------------ build
    def _params(self, P):
        """Model parameter vector (SX) from the scaled free parameters P."""
        m = self.problem.model
        base = dict(zip(PARAM_NAMES, m.param_vector(), strict=True))
        vals = {k: ca.SX(v) for k, v in base.items()}
        V0 = ca.SX(m.impact_velocity)
        for i, name in enumerate(self.free):
            b = self.problem.design.free[name]
            val = b.min + (b.max - b.min) * P[i]
            if name == "moving_mass":
                vals["m_v"], vals["m_f"] = val, m.shock_mass - val
            elif name == "pad_stiffness":
                vals["k_p"] = val
            elif name == "pad_damping":
                vals["c_p"] = val
            elif name == "land_length":
                vals["L"] = val
            elif name == "impact_velocity":
                V0 = val
        return ca.vertcat(*[vals[k] for k in PARAM_NAMES]), V0

    def _build(self):
        pr, des = self.problem, self.problem.design
        law = pr.model.damping_law
        f = model_function(law, True)
        nf, deg, N = len(self.free), self.deg, self.N
        curve = pr.curve
        F_ref = curve.peak
        rate = des.gap_rate_limit

        # --- one interval, scaled variables -------------------------------
        Xk = ca.SX.sym("Xk", 7)
        Xc = ca.SX.sym("Xc", 7, deg)
        U = ca.SX.sym("U")
        P = ca.SX.sym("P", nf)
        Ft = ca.SX.sym("Ft", deg)  # target at the collocation points [N]
        T = ca.SX.sym("T")  # end time [s]
        p, _ = self._params(P)
        dtau = 1.0 / N
        Z = ca.horzcat(Xk, Xc)
        eqs, paths, fit, reg = [], [], 0, 0
        for j in range(1, deg + 1):
            xp = ca.mtimes(Z, ca.DM(self.C[:, j])) / dtau  # dX/dtau, scaled
            xj = Xc[:6, j - 1] * SCALE_X
            hj = ca.exp(Xc[6, j - 1]) * H_SCALE
            xdot, F_n, F_DM, dp, _, V = f(xj, hj, p)
            eqs.append(xp - ca.vertcat(xdot * T / SCALE_X, LN_RATE * U))
            F = F_n if des.objective == "muzzle_force" else F_DM
            fit += self.B[j] * dtau * ((F - Ft[j - 1]) / F_ref) ** 2
            reg += self.B[j] * dtau * (LN_RATE * U) ** 2  # (d ln h / d tau)^2
            paths.append(
                ca.vertcat(
                    (xj[4] - xj[2]) / des.stroke_limit,
                    V / pr.model.impact_velocity,
                    F_n / F_ref,
                    dp / des.pressure_limit,
                    xj[0] / pr.model.recoil_length,
                    hj * LN_RATE * U / (T * rate),  # dh/dt / rate limit
                )
            )
        x_end = ca.mtimes(Z, ca.DM(self.D))
        # h = exp(ln h) is monotone inside an interval: |dh/dt| peaks at an end, so the
        # rate limit is also imposed at the interval's start (its end is a Radau point)
        rate_start = ca.exp(Xk[6]) * H_SCALE * LN_RATE * U / (T * rate)
        interval = ca.Function(
            "interval",
            [Xk, Xc, U, P, Ft, T],
            [ca.vertcat(*eqs), x_end, fit, reg, ca.horzcat(*paths), rate_start],
        )
        imap = interval.map(N)

        # --- NLP over all intervals ----------------------------------------
        Xk_all = ca.MX.sym("Xk", 7, N)
        Xc_all = ca.MX.sym("Xc", 7, deg * N)
        U_all = ca.MX.sym("U", 1, N)
        XN = ca.MX.sym("XN", 7)
        Pm = ca.MX.sym("P", nf)
        t_unit = (np.arange(N)[None, :] + self.tau[1:, None]) / N  # (deg, N), t / T
        D = curve.duration
        if self.free_T:
            Ts = ca.MX.sym("Ts")  # end time mapped to [0, 1] in its bounds
            Tm = self.T_bounds[0] + (self.T_bounds[1] - self.T_bounds[0]) * Ts
            F_of_t, G_of_t = _target_interpolants(curve, self.T_bounds[1])
            Ft_all = ca.reshape(F_of_t.map(deg * N)(ca.vec(ca.DM(t_unit)).T * Tm), deg, N)
            p_sym = ca.MX.sym("p", 0)
            self.Ft = np.zeros(0)
        else:
            Ts = ca.MX.sym("Ts", 0)
            Tm = ca.MX(D)
            p_sym = Ft_all = ca.MX.sym("Ft", deg, N)
            self.Ft = curve.force(t_unit * D).ravel(order="F")
        eqs, x_end, fit, reg, path, rate0 = imap(Xk_all, Xc_all, U_all, Pm, Ft_all, Tm)
        # nrmse^2 over the target's duration D: the event's [0, T], and the target's
        # own tail after T when the event ends earlier (the muzzle force is then 0)
        fit_total = ca.sum2(fit) * Tm / D
        if self.free_T:
            fit_total += (G_of_t(D) - G_of_t(ca.fmin(Tm, D))) / (D * F_ref**2)
        cont = ca.horzcat(Xk_all[:, 1:], XN) - x_end
        Psx = ca.SX.sym("Ps", nf)
        p_sx, V0_sx = self._params(Psx)
        init_fun = ca.Function("init", [Psx], [ca.vertcat(0, 0, 0, V0_sx, 0, V0_sx) / SCALE_X])
        pfun = ca.Function("params", [Psx], [p_sx])
        g_init = Xk_all[:6, 0] - init_fun(Pm)
        V_end = (XN[5] - XN[3]) * SCALE_X[5] / pr.model.impact_velocity
        g_list = [ca.vec(eqs), ca.vec(cont), g_init, V_end, ca.vec(path), ca.vec(rate0)]
        names = [("collocation", eqs.numel()), ("continuity", cont.numel()), ("initial state", 6)]
        names += [("final closing speed", 1), ("path", path.numel()), ("gap_rate", N)]
        lbg = [np.zeros(eqs.numel() + cont.numel() + 7)]
        ubg = [np.zeros(eqs.numel() + cont.numel() + 7)]
        lo_p = np.array([-np.inf, 0.0, 0.0, -np.inf, 0.0, -1.0])
        hi_p = np.array([1.0, np.inf, np.inf, 1.0, 1.0, 1.0])
        lo_path = np.tile(lo_p, deg * N)
        if self.problem.solver.scheme == "radau":
            # the last Radau point is t = T, where V(T) = 0 holds as an equality: a
            # second, inequality constraint on the same V would violate LICQ
            lo_path[(deg * N - 1) * len(PATH_NAMES) + 1] = -np.inf
        lbg.append(lo_path)
        ubg.append(np.tile(hi_p, deg * N))
        lbg.append(-np.ones(N))
        ubg.append(np.ones(N))
        if des.final_cannon_velocity is not None:
            g_list.append(XN[1] * SCALE_X[1] - des.final_cannon_velocity)
            names.append(("final cannon velocity", 1))
            lbg.append([0.0])
            ubg.append([0.0])
        g_list.append(ca.vertcat((XN[4] - XN[2]) * SCALE_X[4] / des.stroke_limit))
        names.append(("final stroke", 1))
        lbg.append([-np.inf])
        ubg.append([1.0])

        w = ca.vertcat(ca.vec(Xk_all), ca.vec(Xc_all), ca.vec(U_all), XN, Pm, Ts)
        J = fit_total + des.regularization * ca.sum2(reg)
        self.nlp = {"x": w, "p": ca.vec(p_sym), "f": J, "g": ca.vertcat(*g_list)}
        self.fit_fun = ca.Function("fit", [w, ca.vec(p_sym)], [fit_total])
        self.pfun = pfun
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.g_names = names
        self.sizes = (7 * N, 7 * deg * N, N, 7, nf, int(self.free_T))
        # bounds on w
        lbx, ubx = [], []
        xlo = np.array([-np.inf] * 6 + [np.log(des.gap_min / H_SCALE)])
        xhi = np.array([np.inf] * 6 + [np.log(des.gap_max / H_SCALE)])
        xlo[1] = 0.0  # the cannon never moves backward
        for count in (N, deg * N):
            lbx.append(np.tile(xlo, count))
            ubx.append(np.tile(xhi, count))
        lbx.append(-np.full(N, np.inf))
        ubx.append(np.full(N, np.inf))
        lbx.append(xlo)
        ubx.append(xhi)
        lbx.append(np.zeros(nf + self.free_T))
        ubx.append(np.ones(nf + self.free_T))
        self.lbx, self.ubx = np.concatenate(lbx), np.concatenate(ubx)

    # ------------------------------------------------------------------ solve
    def pack(self, guess: Guess) -> np.ndarray:
        N, deg = self.N, self.deg
        X = np.column_stack([guess.x / SCALE_X, np.log(guess.h / H_SCALE)])  # (grid, 7)
        idx = np.arange(N * (deg + 1)).reshape(N, deg + 1)
        # ln h is linear inside an interval (d ln h/d tau = LN_RATE U): make the guess so
        lnh = X[np.append(idx[:, 0], N * (deg + 1)), 6]
        X[idx, 6] = lnh[:-1, None] + self.tau[None, :] * np.diff(lnh)[:, None]
        Xk = X[idx[:, 0]].T
        Xc = np.concatenate([X[idx[k, 1:]].T for k in range(N)], axis=1)
        U = np.diff(lnh) * N / LN_RATE
        P = []
        for name in self.free:
            b = self.problem.design.free[name]
            P.append((guess.params[name] - b.min) / (b.max - b.min))
        if self.free_T:
            lo, hi = self.T_bounds
            P.append((guess.t[-1] - lo) / (hi - lo))
        return np.concatenate([Xk.ravel(order="F"), Xc.ravel(order="F"), U, X[-1], P])

    def solve(self, guess: Guess, verbose: bool = False) -> OcpResult:
        s = self.problem.solver
        opts = {
            # MX graph of mapped SX interval functions: building the expanded
            # (all-SX) NLP costs more here (0.8 s at 100 intervals) than it saves
            "expand": False,
            "print_time": False,
            "ipopt.print_level": 5 if verbose else 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": s.max_iter,
            "ipopt.tol": s.tol,
            "ipopt.acceptable_iter": 0,  # never stop at a merely 'acceptable' point
            "ipopt.linear_solver": "mumps",
            "ipopt.mu_strategy": "adaptive",
            "ipopt.mumps_pivot_order": 0,  # AMD: half the time per iteration of the default here
        }
        opts.update({f"ipopt.{k}": v for k, v in s.ipopt.items()})
        if verbose not in self._solvers:  # built once per transcription, reused by every start
            self._solvers[verbose] = ca.nlpsol("shock_ocp", "ipopt", self.nlp, opts)
        solver = self._solvers[verbose]
        w0 = self.pack(guess)
        t0 = time.perf_counter()
        sol = solver(x0=w0, p=self.Ft, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        elapsed = time.perf_counter() - t0
        st = solver.stats()
        return self._result(sol, st, elapsed)

    def _result(self, sol, st, elapsed) -> OcpResult:
        N, deg = self.N, self.deg
        w = np.asarray(sol["x"]).ravel()
        g = np.asarray(sol["g"]).ravel()
        n1, n2, n3, n4, nf, nT = self.sizes
        Xk = w[:n1].reshape(7, N, order="F")
        Xc = w[n1 : n1 + n2].reshape(7, deg * N, order="F")
        U = w[n1 + n2 : n1 + n2 + n3]
        XN = w[n1 + n2 + n3 : n1 + n2 + n3 + n4]
        # IPOPT may relax the bounds by ~1e-8
        P = np.clip(w[n1 + n2 + n3 + n4 : n1 + n2 + n3 + n4 + nf], 0.0, 1.0)
        T_opt = self.T_bounds[0]
        if nT:
            T_opt += (self.T_bounds[1] - self.T_bounds[0]) * float(np.clip(w[-1], 0.0, 1.0))
        cols = []
        for k in range(N):
            cols.append(Xk[:, k : k + 1])
            cols.append(Xc[:, k * deg : (k + 1) * deg])
        cols.append(XN[:, None])
        X = np.concatenate(cols, axis=1).T  # (grid, 7)
        t = self.grid_tau * T_opt
        unique = np.concatenate([[True], np.diff(t) > 0])  # Radau: last point = next start
        t, X = t[unique], X[unique]
        x = X[:, :6] * SCALE_X
        h = np.exp(X[:, 6]) * H_SCALE
        params = {}
        for i, name in enumerate(self.free):
            b = self.problem.design.free[name]
            params[name] = float(b.min + (b.max - b.min) * P[i])
        pvec = np.asarray(self.pfun(P)).ravel()
        f = model_function(self.problem.model.damping_law, True).map(len(t))
        _, F_n, F_DM, dp, _, _ = f(x.T, h[None, :], np.repeat(pvec[:, None], len(t), 1))
        viol = self._violations(w, g)
        ok = bool(st.get("success")) and (not viol or viol[0][1] < 1e-6)
        return OcpResult(
            status="converged" if ok else "failed",
            return_status=str(st.get("return_status")),
            iterations=int(st.get("iter_count", -1)),
            solve_time_s=elapsed,
            objective=float(sol["f"]),
            fit_nrmse=float(np.sqrt(float(self.fit_fun(w, self.Ft)))),
            t=t,
            x=x,
            h=h,
            u=np.interp((np.arange(N) + 0.5) * T_opt / N, t, h) * LN_RATE * U / T_opt,
            F_n=np.asarray(F_n).ravel(),
            F_DM=np.asarray(F_DM).ravel(),
            dp=np.asarray(dp).ravel(),
            params=params,
            param_vector=pvec,
            violations=viol,
        )

    def _violations(self, w, g):
        """Largest violations of g and of the variable bounds, by constraint name."""
        out = []
        i = 0
        for name, n in self.g_names:
            gi, lo, hi = g[i : i + n], self.lbg[i : i + n], self.ubg[i : i + n]
            v = np.maximum(lo - gi, gi - hi)
            if name == "path":
                for j, pn in enumerate(PATH_NAMES):
                    vj = v[j :: len(PATH_NAMES)]
                    out.append((pn, float(np.max(vj, initial=0.0))))
            else:
                out.append((name, float(np.max(v, initial=0.0))))
            i += n
        vb = np.maximum(self.lbx - w, w - self.ubx)
        out.append(("variable bounds", float(np.max(vb, initial=0.0))))
        out = [(n, v) for n, v in out if v > 0]
        return sorted(out, key=lambda nv: -nv[1])


def _target_interpolants(curve, t_max):
    """F_target(t) and G(t) = integral_0^t F_target^2 as linear CasADi interpolants."""
    t = np.union1d(curve.fine_grid(4000), [max(t_max, curve.duration) * 1.01])
    F = curve.force(t)
    G = np.concatenate([[0.0], np.cumsum(0.5 * (F[1:] ** 2 + F[:-1] ** 2) * np.diff(t))])
    return (
        ca.interpolant("F_target", "linear", [t.tolist()], F.tolist()),
        ca.interpolant("G_target", "linear", [t.tolist()], G.tolist()),
    )


def _collocation_matrices(tau):
    """Derivative (C), continuity (D) and quadrature (B) coefficients."""
    d = len(tau) - 1
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    B = np.zeros(d + 1)
    for j in range(d + 1):
        p = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = p(1.0)
        dp = np.polyder(p)
        for r in range(d + 1):
            C[j, r] = dp(tau[r])
        B[j] = np.polyint(p)(1.0)
    return C, D, B


def resample_guess(tr: Transcription, t, x, h, params=None, T=None) -> Guess:
    """Put a trajectory (t, x(t), h(t)) on the transcription's grid over [0, T].

    T defaults to the transcription's initial end time; after the trajectory's
    end the bodies keep their final velocities.
    """
    T = tr.T if T is None else float(np.clip(T, *tr.T_bounds))
    tg = tr.grid_tau * T
    t = np.asarray(t)
    xg = np.column_stack([np.interp(tg, t, x[:, i]) for i in range(6)])
    late = tg > t[-1]
    for i in (0, 2, 4):
        xg[late, i] = x[-1, i] + x[-1, i + 1] * (tg[late] - t[-1])
    hg = np.interp(tg, t, h)
    return Guess(tg, xg, hg, dict(params or {}))


__all__ = ["Transcription", "Guess", "OcpResult", "resample_guess", "NP"]
