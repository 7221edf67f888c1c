"""Forward simulation of the shock event with CVODES (variable step, BDF).

``simulate(problem, gap)`` integrates the model of :mod:`shockopt.physics.model`
with a constant gap, a schedule h(t) or a core-shaft profile h(s) and returns a
:class:`~shockopt.simulation.trajectory.Trajectory`: time histories on a fine
output grid, the end of the event, the pulse as a test engineer reads it, the
momentum and energy balance, and every design limit checked on the run
(:mod:`shockopt.simulation.limits`).

The event runs through the target's whole duration and on until the muzzle is
unloaded (:class:`EndRule`); ``ended_by`` says how it ended:
``pad_separation``   the pad has lost contact after the pulse;
``muzzle_unloaded``  the pad force has fallen below ``simulation.unload_fraction``
                     of the target's peak and the blocks no longer close: only
                     the slow creep under the recoil resistance is left;
``stroke_limit``     the stroke reached ``design.stroke_limit``: this gap
                     bottoms out (the event is cut there);
``time_limit``       still loaded at ``simulation.max_time``.
The event is cut where it ended, between the output samples (integrated again from
the last sample to the crossing), so its end and the states there do not depend on
``simulation.output_step``.
The closing speed returning to ~0 (the end of the damper's stroke, paper Sec. 3)
is reported as ``closing_speed_zero_s`` but does not end the event.

The pulse duration is read the way test engineers read a shock pulse: from the
first to the last time the force is at or above ``simulation.pulse_threshold``
(default 10 %) of its own peak (:func:`shockopt.physics.targets.pulse_window`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from shockopt.domain.problem import DesignProblem
from shockopt.physics.model import (
    BODIES,
    FLOW_OUTPUTS,
    ShockModel,
    closing_speed,
    pad_compression,
    state,
    stroke,
)
from shockopt.physics.parameters import NP, PARAM_NAMES
from shockopt.physics.targets import zero_fraction
from shockopt.simulation.adequacy import adequacy
from shockopt.simulation.compiled import library
from shockopt.simulation.extremes import (
    SUBSTEPS,
    TV_SIGNALS,
    GapTable,
    Stretch,
    continuous_extremes,
    schedule_rate,
)
from shockopt.simulation.limits import check_limits, limit_extremes, stroke_end_land, violations
from shockopt.simulation.metrics import pulse_window
from shockopt.simulation.trajectory import Trajectory

CHUNK_SAMPLES = 600  # output samples per CVODES call (12 ms at the default step)


class SimulationError(RuntimeError):
    """The event could not be integrated (exit code 3)."""


@dataclass(frozen=True)
class Gap:
    """The throttle gap as the simulator sees it: 'constant', 'schedule' or 'profile'."""

    mode: str
    value: float | None = None  # constant [m]
    table: np.ndarray | None = None  # (time_s or stroke_m, gap_m) rows
    # a profile's machining error: (offset [m], waviness amplitude [m], wavenumber
    # [1/m], phase [rad]); the integrator is the part's, whatever the error
    error: tuple = (0.0, 0.0, 0.0, 0.0)

    @classmethod
    def constant(cls, h: float) -> Gap:
        return cls("constant", value=float(h))

    @classmethod
    def schedule(cls, t, h) -> Gap:
        return cls("schedule", table=np.column_stack([t, h]).astype(float))

    @classmethod
    def profile(cls, s, h, error=(0.0, 0.0, 0.0, 0.0)) -> Gap:
        table = np.column_stack([s, h]).astype(float)
        return cls("profile", table=table, error=tuple(float(e) for e in error))

    def key(self) -> bytes | None:
        """The table as bytes: the cache key of the integrators built for it."""
        return None if self.table is None else np.ascontiguousarray(self.table).tobytes()

    def parameters(self) -> np.ndarray:
        """The event's gap parameters hp (NHP): the constant gap, or the profile's error."""
        if self.mode == "constant":
            return np.array([self.value, 0.0, 0.0, 0.0])
        return np.array(self.error, dtype=float)

    @classmethod
    def from_spec(cls, spec) -> Gap:
        if spec.mode == "constant":
            return cls.constant(spec.constant)
        return cls(spec.mode, table=np.asarray(spec.table, dtype=float))

    def describe(self) -> str:
        if self.mode == "constant":
            return f"constant gap {self.value * 1e3:.4g} mm"
        lo, hi = self.table[:, 1].min() * 1e3, self.table[:, 1].max() * 1e3
        return f"{self.mode} h({'t' if self.mode == 'schedule' else 's'}), {lo:.3g}-{hi:.3g} mm"


#: the gap parameters hp of an event: the constant gap, or a profile's machining error
#: (offset [m], waviness amplitude [m], its wavenumber 2 pi / wavelength [1/m], phase)
NHP = 4


def gap_expression(gap_mode: str, table, x, tau, hp=None):
    """h as a CasADi expression of the state (profile), time (schedule) or a parameter.

    A profile with ``hp`` is the part with a machining error:
    h(s) + offset + amplitude sin(wavenumber s + phase) (all 0: the part itself)."""
    if gap_mode == "constant":
        return hp[0]
    grid, vals = table[:, 0], table[:, 1]
    arg = tau if gap_mode == "schedule" else stroke(x)
    arg = ca.fmin(ca.fmax(arg, grid[0]), grid[-1])  # hold the end values
    interp = ca.interpolant("h_of", "linear", [grid.tolist()], vals.tolist())
    h = interp(arg)
    return machined(h, arg, hp) if gap_mode == "profile" and hp is not None else h


def machined(h, s, hp, sin=ca.sin):
    """The part's gap h at the stroke s as machined with the error hp (offset,
    waviness amplitude, wavenumber, phase): h + offset + amplitude sin(wavenumber s +
    phase).  ``sin``: np.sin for numbers."""
    return h + hp[0] + hp[1] * sin(hp[2] * s + hp[3])


@lru_cache(maxsize=32)
def _event_function(model: ShockModel, gap_mode: str, tab) -> ca.Function:
    """The model with its gap: (x, t, p, h_param) -> (xdot, h, F_n, F_DM, dp, F_res, V,
    rates), ``rates`` the time derivatives of the signals of
    :data:`~shockopt.simulation.extremes.TV_SIGNALS` and, last, dh/dt.

    ``tab`` is the gap table as bytes (schedule or profile), None for a constant gap.
    """
    table = None if tab is None else np.frombuffer(tab).reshape(-1, 2)
    x = ca.SX.sym("x", model.nx)
    tau = ca.SX.sym("t")
    p = ca.SX.sym("p", NP)
    hp = ca.SX.sym("hp", NHP)
    h = gap_expression(gap_mode, table, x, tau, hp)
    xdot, F_n, F_DM, dp, F_res, V = model.function("unilateral")(x, h, p)
    signals = ca.vertcat(dp, F_DM, V, stroke(x), state(x, "x1"), h)  # TV_SIGNALS, then h
    rates = ca.jtimes(signals, ca.vertcat(x, tau), ca.vertcat(xdot, 1))
    return ca.Function("event", [x, tau, p, hp], [xdot, h, F_n, F_DM, dp, F_res, V, rates])


def _quadratures(model, gap_mode, tab, x, tau, p, hp, balance: bool, extremes: bool):
    """The integrands CVODES integrates beside the states: with ``balance`` the work
    and impulse of the momentum and energy balance, with ``extremes`` the total
    variation of every limited signal (:mod:`shockopt.simulation.extremes`)."""
    xdot, h, F_n, F_DM, _, F_res, V, rates = _event_function(model, gap_mode, tab)(x, tau, p, hp)
    quad = []
    if balance:
        quad += [
            F_DM * V,  # damper work
            model.dissipation_function("unilateral")(x, h, p),  # the part the gap dissipates
            F_n * (state(x, "v2") - state(x, "v1")),  # work absorbed by the pad (stored + lost)
            F_res * state(x, "v1"),  # recoil work
            F_res,  # impulse of the recoil resistance
            F_n,  # impulse on the muzzle
        ]
    if extremes:
        quad.append(ca.fabs(rates[: len(TV_SIGNALS)]))
    return xdot, ca.vertcat(*quad)


_CVODES = {"max_num_steps": 200000, "print_stats": False, "show_eval_warnings": False}


@lru_cache(maxsize=32)
def _integrator(
    model, gap_mode, samples, dt, rtol, atol, tab, balance=True, extremes=False
) -> ca.Function:
    """CVODES integrator over one chunk, with outputs at ``samples`` times; the
    quadratures of :func:`_quadratures` beside the states.

    The balance's quadratures alone are error-controlled.  The total variations only
    steer the search for the extremes (their values come from the states): they are
    integrated on the steps the states' error control chooses.  Under error control
    CVODES resolved every jump of |dg/dt| (at each profile point), 3 times slower on
    the reference part and 200 times on a part with a narrow dip."""
    x = ca.SX.sym("x", model.nx)
    tau = ca.SX.sym("t")
    p = ca.SX.sym("p", NP)
    hp = ca.SX.sym("hp", NHP)
    xdot, quad = _quadratures(model, gap_mode, tab, x, tau, p, hp, balance, extremes)
    dae = {"x": ca.vertcat(x, tau), "p": ca.vertcat(p, hp), "ode": ca.vertcat(xdot, 1)}
    if quad.numel():
        dae["quad"] = quad
    grid = (dt * np.arange(1, samples + 1)).tolist()
    opts = {"abstol": atol, "reltol": rtol, "quad_err_con": not extremes, **_CVODES}
    return ca.integrator("shock_sim", "cvodes", dae, 0.0, grid, opts)


@lru_cache(maxsize=32)
def _sub_integrator(model, gap_mode, substeps, rtol, atol, tab) -> ca.Function:
    """CVODES over a stretch of any duration (the last parameter) from any state, in
    ``substeps`` equal sub-steps, with the total variations: the refinement of
    :func:`shockopt.simulation.extremes.continuous_extremes`."""
    x = ca.SX.sym("x", model.nx)
    tau = ca.SX.sym("t")
    p = ca.SX.sym("p", NP)
    hp = ca.SX.sym("hp", NHP)
    duration = ca.SX.sym("duration")
    xdot, quad = _quadratures(model, gap_mode, tab, x, tau, p, hp, False, True)
    dae = {
        "x": ca.vertcat(x, tau),
        "p": ca.vertcat(p, hp, duration),
        "ode": duration * ca.vertcat(xdot, 1),  # in the stretch's own time, 0 to 1
        "quad": duration * quad,
    }
    grid = (np.arange(1, substeps + 1) / substeps).tolist()
    opts = {"abstol": atol, "reltol": rtol, "quad_err_con": False, **_CVODES}
    return ca.integrator("shock_refine", "cvodes", dae, 0.0, grid, opts)


@lru_cache(maxsize=32)
def _output_function(model: ShockModel, gap_mode: str, tab, n: int, compiled=False):
    """Gap, forces and |dh/dt| at n samples: (x[nx, n], t[n], p, h_param) -> 6 x n."""
    x = ca.SX.sym("x", model.nx)
    tau = ca.SX.sym("t")
    p = ca.SX.sym("p", NP)
    hp = ca.SX.sym("hp", NHP)
    _, h, F_n, F_DM, dp, F_res, _, rates = _event_function(model, gap_mode, tab)(x, tau, p, hp)
    out = ca.vertcat(h, F_n, F_DM, dp, F_res, ca.fabs(rates[len(TV_SIGNALS)]))
    each = ca.Function("outputs", [x, tau, p, hp], [out]).map(n)
    return library(each) if compiled else each


def _outputs(model, gap, tab, X, p, hp, compiled=False):
    """Forces and gap at every sample, through a map padded to whole chunks (a single
    sample, as at t = 0 or an interpolated end, through a map of one)."""
    n = len(X)
    size = n if n <= SUBSTEPS + 1 else -(-n // CHUNK_SAMPLES) * CHUNK_SAMPLES
    Xp = np.vstack([X, np.repeat(X[-1:], size - n, axis=0)])
    f = _output_function(model, gap.mode, tab, size, compiled and size > SUBSTEPS + 1)
    return np.asarray(f(Xp[:, :-1].T, Xp[:, -1][None, :], p, hp))[:, :n]


def simulate(
    problem: DesignProblem,
    gap: Gap,
    params=None,
    balance: bool = True,
    limits: bool = True,
    compiled: bool = False,
) -> Trajectory:
    """Integrate the event until the muzzle is unloaded (see module docstring).

    ``balance=False`` leaves out the quadratures of the momentum and energy balance
    (their summary entries are None): the Monte Carlo's samples need only the force,
    and the quadratures' error control set the step size (523 CVODES steps of the
    reference against 338, 3.0 ms against 1.3 ms a run at rtol 1e-5).
    ``limits=False`` leaves out the limits (summary ``limits`` empty) and with them
    the total variations that find each limit's extreme on the continuous run
    (:mod:`shockopt.simulation.extremes`); the summary's maxima are then the samples'.
    ``compiled``: the output map compiled (:mod:`shockopt.simulation.compiled`), for
    many runs of one part.
    """
    p = problem.model.param_vector() if params is None else np.asarray(params, dtype=float)
    nb = len(BALANCE_QUADRATURES) if balance else 0
    nq = nb + (len(TV_SIGNALS) if limits else 0)
    rule = EndRule.of(problem)
    X, Q, Y, k, ended_by = _integrate(problem, gap, p, nq, rule, balance, limits, compiled)
    states = problem.model.shock.states
    sim = Trajectory(X[:, -1], X[:, :-1], Y[0], Y[1], Y[2], Y[3], Y[4], states=states)
    ext = None
    if limits:
        stretch = _stretch(X, Q[:, nb:], Y, _gap_table(gap))
        refine, at_states = _refiner(problem, gap, p)
        ext = continuous_extremes(stretch, limit_extremes(problem, gap, p), refine, at_states)
        if gap.mode == "schedule":
            ext["gap_rate"] = schedule_rate(gap.table, float(sim.t[-1]))
    sim.summary = _summary(sim, Q[:, :nb] if balance else None, p, ended_by, problem, rule, ext)
    sim.summary["limits"] = check_limits(problem, sim, gap, p, ext) if limits else {}
    sim.summary["limit_violations"] = violations(sim.summary["limits"])
    if limits and gap.mode == "profile":
        sim.summary["stroke_end_land"] = stroke_end_land(problem, sim, gap, p)
    if balance and limits:  # a verified run: how far the model's assumptions hold
        sim.summary["adequacy"] = adequacy(problem, sim, p)
    return sim


def _integrate(problem, gap, p, nq, rule, balance, limits, compiled):
    """CVODES chunk by chunk until the end rule finds the event's end (or max_time): the
    states with the time (X), the quadratures (Q), the outputs (Y), cut where it ended
    between the samples, and how it ended."""
    sim_opts, model, tab = problem.simulation, problem.model.shock, gap.key()
    F = _integrator(
        model,
        gap.mode,
        CHUNK_SAMPLES,
        sim_opts.output_step,
        sim_opts.rtol,
        sim_opts.atol,
        tab,
        balance,
        limits,
    )
    hp = gap.parameters()
    pv = np.append(p, hp)
    x0 = np.append(model.initial_state(p), 0.0)
    xs, qs = [x0[None, :]], [np.zeros((1, nq))]
    outs = [_outputs(model, gap, tab, x0[None, :], p, hp)]
    q_acc = np.zeros(nq)
    while True:
        try:
            res = F(x0=x0, p=pv)
        except RuntimeError as e:
            raise SimulationError(f"CVODES failed at t = {x0[-1] * 1e3:.4g} ms: {e}") from None
        xc = np.asarray(res["xf"]).T
        qc = (np.asarray(res["qf"]).T if nq else np.zeros((len(xc), 0))) + q_acc
        if not np.all(np.isfinite(xc)):
            raise SimulationError(f"the integration diverged after t = {x0[-1] * 1e3:.4g} ms")
        xs.append(xc)
        qs.append(qc)
        outs.append(_outputs(model, gap, tab, xc, p, hp, compiled))
        X, Y = np.vstack(xs), np.hstack(outs)
        end = rule.find(X, Y[1])
        if end is not None or X[-1, -1] >= sim_opts.max_time:
            break
        x0, q_acc = xc[-1], qc[-1]
    Q = np.vstack(qs)
    if end is None:
        end = (min(int(np.searchsorted(X[:, -1], sim_opts.max_time)), len(X) - 1), "time_limit")
    k, ended_by = end
    X, Q, Y = X[: k + 1], Q[: k + 1], Y[:, : k + 1]
    if k > 0 and ended_by != "time_limit":  # cut where it ended, between the samples
        f = rule.fraction(X[k - 1 : k + 1], Y[1, k - 1 : k + 1], ended_by)
        refine, _ = _refiner(problem, gap, p)
        there = refine(X[k - 1], f * (X[k, -1] - X[k - 1, -1]), 1) if f < 1 else None
        X[k] = X[k - 1] + f * (X[k] - X[k - 1]) if there is None else there.x[-1]
        Q[k] = Q[k - 1] + f * (Q[k] - Q[k - 1])
        Y[:, k] = _outputs(model, gap, tab, X[k : k + 1], p, hp)[:, 0]
    return X, Q, Y, k, ended_by


def _stretch(X, TV, Y, table=None) -> Stretch:
    """The samples of a run (or of a refined stretch) as the extremes search reads them."""
    signals = {
        "pressure": Y[3],
        "damper_force": Y[2],
        "gap": Y[0],
        "closing_speed": closing_speed(X[:, :-1]),
        "stroke": stroke(X[:, :-1]),
        "recoil": state(X[:, :-1], "x1"),
        "gap_rate": Y[5],
    }
    return Stretch(t=X[:, -1], x=X, tv=TV, signals=signals, gap=table)


def _refiner(problem: DesignProblem, gap: Gap, p):
    """(refine, at_states): refine(x0, duration, substeps), the Stretch of a run
    integrated again from x0; at_states(X), the Stretch of the signals at states X."""
    so, model, tab = problem.simulation, problem.model.shock, gap.key()
    hp = gap.parameters()

    def refine(x0, duration, substeps):
        F = _sub_integrator(model, gap.mode, substeps, so.rtol, so.atol, tab)
        try:
            res = F(x0=x0, p=np.concatenate([p, hp, [duration]]))
        except RuntimeError:  # the stretch keeps its bound
            return None
        X = np.vstack([x0[None, :], np.asarray(res["xf"]).T])
        TV = np.vstack([np.zeros((1, len(TV_SIGNALS))), np.asarray(res["qf"]).T])
        return _stretch(X, TV, _outputs(model, gap, tab, X, p, hp))

    def at_states(X):
        X = np.atleast_2d(X)
        return _stretch(X, np.zeros((len(X), len(TV_SIGNALS))), _outputs(model, gap, tab, X, p, hp))

    return refine, at_states


def _gap_table(gap: Gap) -> GapTable | None:
    return None if gap.mode == "constant" else GapTable(gap.mode, gap.table, gap.error)


@dataclass(frozen=True)
class EndRule:
    """When the event is over (model.md; ``simulation:`` keys of the problem file).

    Not before the target's duration has passed; then at the first sample where the
    muzzle force is below ``unload_fraction`` of the target's peak while the blocks no
    longer close (V <= ``end_speed``, so the damper cannot load the pad again).  The
    creep that follows (the recoil resistance decelerates the whole train, the pad
    keeps a small load) is not part of the shock.  Bottoming out (stroke limit) ends
    it at once.
    """

    not_before: float  # [s]
    unload_force: float  # [N]
    end_speed: float  # [m/s]
    stroke_limit: float  # [m]

    @classmethod
    def of(cls, problem: DesignProblem) -> EndRule:
        curve, so = problem.curve, problem.simulation
        return cls(
            curve.duration,
            so.unload_fraction * curve.peak,
            so.end_speed,
            problem.design.stroke_limit,
        )

    def fraction(self, X2, F2, ended_by: str) -> float:
        """Where between the last two samples the event ended (0-1, linear): the
        stroke limit's crossing, or the last of the end conditions to come true."""
        if ended_by == "stroke_limit":
            s = stroke(X2[:, :-1]) - self.stroke_limit
            return zero_fraction(s[0], s[1])
        V = closing_speed(X2[:, :-1]) - self.end_speed
        t = X2[:, -1] - self.not_before
        F = F2 - self.unload_force
        parts = [zero_fraction(-t[0], -t[1]) if t[0] < 0 else 0.0]
        parts.append(zero_fraction(F[0], F[1]) if F[0] > 0 else 0.0)
        parts.append(zero_fraction(V[0], V[1]) if V[0] > 0 else 0.0)
        return max(parts)

    def find(self, X, F_n):
        """(k, reason) of the last sample of the event, or None while it goes on."""
        hit = np.flatnonzero(stroke(X[:, :-1]) >= self.stroke_limit)
        V = closing_speed(X[:, :-1])
        done = (X[:, -1] >= self.not_before) & (F_n <= self.unload_force) & (V <= self.end_speed)
        over = np.flatnonzero(done)
        if hit.size and (not over.size or hit[0] <= over[0]):
            return int(hit[0]), "stroke_limit"
        if over.size:
            k = int(over[0])
            return k, "pad_separation" if pad_compression(X[k, :-1]) <= 0 else "muzzle_unloaded"
        return None


def first_crossing_down(t, y, level):
    """First time y falls back to <= level after it has been above it; None if never."""
    above = np.flatnonzero(y > level)
    if not above.size:
        return None
    later = np.flatnonzero(y[above[0] :] <= level)
    if not later.size:
        return None
    k = above[0] + later[0]
    return float(t[k - 1] + (t[k] - t[k - 1]) * zero_fraction(y[k - 1] - level, y[k] - level))


def _summary(sim: Trajectory, Q, p, ended_by, problem, rule: EndRule, ext=None) -> dict:
    """The run's events and balances; its maxima on the continuous run when ``ext``
    (:func:`continuous_extremes`) has them, else on the samples."""
    W_dm, D, W_pad, W_res, I_res, I_n = [np.nan] * 6 if Q is None else Q[-1]
    masses = [p[PARAM_NAMES.index(b.mass)] for b in BODIES]
    model = problem.model.shock
    v0 = model.initial_state(p)
    v0, v_end = ([state(x, b.velocity) for b in BODIES] for x in (v0, sim.x[-1]))
    P0 = sum(m * v for m, v in zip(masses, v0, strict=True))
    P_end = sum(m * v for m, v in zip(masses, v_end, strict=True))
    KE0 = sum(0.5 * m * v**2 for m, v in zip(masses, v0, strict=True))
    KE_end = sum(0.5 * m * v**2 for m, v in zip(masses, v_end, strict=True))
    E_oil = float(stored_energy(problem, sim, p)) if Q is not None else np.nan
    d = pad_compression(sim.x)
    thr = problem.simulation.pulse_threshold
    start, end = pulse_window(sim.t, sim.F_n, thr)
    i_pk = int(np.argmax(sim.F_n))
    out = {
        "ended_by": ended_by,
        "end_time_s": float(sim.t[-1]),
        "bottomed_out": ended_by == "stroke_limit",
        "peak_force_N": float(sim.F_n[i_pk]),
        "time_to_peak_s": float(sim.t[i_pk]),
        "duration_s": end - start,
        "pulse_start_s": start,
        "pulse_end_s": end,
        "pulse_threshold": thr,
        "impulse_Ns": float(I_n),
        "max_stroke_m": _extreme(ext, "stroke", sim.stroke.max()),
        "max_pressure_Pa": _extreme(ext, "chamber_pressure", sim.dp.max()),
        "max_damper_force_N": _extreme(ext, "damper_force", sim.F_DM.max()),
        "max_recoil_m": _extreme(ext, "recoil_travel", state(sim.x, "x1").max()),
        "min_gap_m": _extreme(ext, "min_gap", sim.h.min()),
        "closing_speed_zero_s": first_crossing_down(sim.t, sim.closing_speed, rule.end_speed),
        "pad_separation_s": first_crossing_down(sim.t, d, 0.0),
        "final_muzzle_force_N": float(sim.F_n[-1]),
        **{
            f"final_{b.name.replace(' ', '_')}_velocity_m_s": float(v)
            for b, v in zip(BODIES, v_end, strict=True)
        },
        "recoil_impulse_Ns": float(I_res),
        "kinetic_energy_lost_J": float(KE0 - KE_end),
        "damper_work_J": float(W_dm),
        "dissipated_energy_J": float(D),
        "oil_stored_energy_J": E_oil,
        "pad_work_J": float(W_pad),
        "recoil_work_J": float(W_res),
        "momentum_residual": float((P_end + I_res - P0) / P0),
        "energy_residual": float((KE0 - KE_end - D - E_oil - W_pad - W_res) / KE0),
        # the submodels' figures of the run (the oil's temperature rise)
        "submodel_figures": {
            k: v for sub in model.submodels for k, v in sub.end_figures(sim.x, model, p).items()
        },
    }
    if Q is None:  # simulated without the balance
        out.update(dict.fromkeys(BALANCE_KEYS))
    return out


def stored_energy(problem: DesignProblem, sim: Trajectory, p, k: int = -1) -> float:
    """The energy the oil stores at sample k of a run [J] (0: incompressible)."""
    flow = problem.model.shock.flow_function("unilateral")
    out = flow(sim.x[k], sim.h[k], p)
    return float(out[FLOW_OUTPUTS.index("stored")])


def _extreme(ext, name, sampled) -> float:
    return float(ext[name][0] if ext else sampled)


#: the momentum and energy balance's quadratures (see _quadratures)
BALANCE_QUADRATURES = (
    "damper_work",
    "dissipation",
    "pad_work",
    "recoil_work",
    "recoil_impulse",
    "impulse",
)
#: the summary's entries that come from the quadratures (None without the balance)
BALANCE_KEYS = (
    "impulse_Ns",
    "recoil_impulse_Ns",
    "damper_work_J",
    "dissipated_energy_J",
    "oil_stored_energy_J",
    "pad_work_J",
    "recoil_work_J",
    "momentum_residual",
    "energy_residual",
)
