"""What a transcription of the design problem must provide (the contract).

A transcription turns a :class:`~shockopt.optimal.formulation.Formulation` into
one NLP on its own grid and solves it.  It decides how the dynamics, the
objective's quadrature and the constraints are discretized, never what they
are.  To add one (multiple shooting, pseudospectral, ...): subclass
:class:`Transcription` in its own module, implement the members below, and add
its row to :data:`shockopt.config.transcription_kinds.TRANSCRIPTION_KINDS` (what
it designs, whether ``solver.transcription`` may select it).  Nothing else asks
which transcription it holds: the strategy reads the capabilities below.  (The
pattern is scipy's ``OdeSolver``.)

Required
--------
``__init__(formulation, solver)``
    Build the NLP once; ``solver`` is the problem's ``solver:`` block.
``kind``
    Its registry row (:class:`~shockopt.config.transcription_kinds.TranscriptionKind`).
``grid_tau``
    The normalized times t / T in [0, 1] at which a :class:`Guess` gives the
    states and the gap (the transcription's own grid).
``solve(guess, verbose=False, max_iter=None, near_solution=False, warm=None)``
    Solve from a guess on that grid, at most ``max_iter`` iterations (default:
    ``solver.max_iter``).  Never raise on non-convergence: return
    ``status='failed'`` with the solver's return status, the iterations and the
    largest constraint violations by constraint name.  A solve that is stopped
    because of Ctrl-C raises KeyboardInterrupt.  A transcription that can go on from
    where a solve stopped (its iterate and multipliers) sets the result's
    ``warm`` and takes it back as ``solve(None, ..., warm=result.warm)``.
    ``near_solution``: the guess is a converged solution of another mesh (a
    transcription with ``curvature_retry`` then solves with IPOPT's inertia-free
    curvature test).
``guess_from(problem, start)``
    A :class:`Guess` on its grid from a :class:`Start` (a gap to simulate, and the
    same start as a profile h(s)): each transcription takes what it designs.
``continue_from(result, params=None)``
    A guess from a solution (of this or another transcription of the problem).
``refine_from(problem, result)``
    A guess from a converged solution of a coarser mesh (default: continue_from).
``describe(problem)``, ``pad_text``, ``settings_line(solver)``
    For the report: how the NLP was transcribed, how it models the pad, its own
    ``solver:`` settings (optional).

Capabilities (class attributes)
-------------------------------
``meshed``: solved on ``solver.intervals`` (mesh continuation applies);
``refinable``: has ``mesh``, ``deg`` and ``on_mesh(mesh)`` for the error-controlled
refinement; ``tightenable``: has ``tighten(factors)`` (the limits back-off);
``curvature_retry``: a failed start from a coarse solution is retried with
``near_solution``; ``aimed``: the acceptance bounds its NLP holds as rows (None: none),
``unaimed()`` the same transcription without them (a fallback when they cannot hold);
``aimable``: has ``aiming(bounds)``, the same transcription on the same mesh with the
acceptance rows (the acceptance pass of a one-scenario design).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shockopt.config.transcription_kinds import TranscriptionKind
from shockopt.optimal.formulation import Formulation


@dataclass
class Guess:
    """An initial guess on a transcription's grid (SI)."""

    t: np.ndarray  # the grid times
    x: np.ndarray  # (len(t), nx) states
    h: np.ndarray  # (len(t),) gap
    params: dict = field(default_factory=dict)  # free parameters (SI), by model key
    # the profile transcription: x (scenarios, len(t), nx), h (scenarios, len(t)) and
    # the profile (stroke [m], gap [m]) the states were simulated with
    profile: tuple | None = None


@dataclass(frozen=True)
class Verification:
    """A solution's part simulated with the problem's values: what a candidate is ranked
    by (:class:`~shockopt.optimal.policy.SolvePolicy`), made once and not changed."""

    nrmse: float  # the verified fit
    limits_ok: bool  # every limit holds on the continuous run
    pv: float | None  # RMS of predicted minus verified force over the predicted span / peak
    # the verified damper force at T / the target's peak: the end condition (the damper
    # stopped, formulation.END_FORCE) as the part meets it; None: the NLP has none
    end: float | None
    limits: dict = field(repr=False)  # simulation.limits.check_limits rows (SI), by name
    # every acceptance criterion the part's run can be judged on holds (the verdict's, the
    # SRS band aside: its spectra are computed by the reports); None: not judged
    criteria_met: bool | None = None
    peak_error: float | None = None  # the run's peak / the target's - 1


@dataclass
class OcpResult:
    """The solution of one NLP: status, statistics and the trajectories (SI)."""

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
    F_res: np.ndarray
    params: dict  # free parameters at the solution (SI)
    param_vector: np.ndarray
    violations: list  # [(constraint name, amount)] largest first, scaled units
    # the profile transcription: the optimized part (stroke [m], gap [m]) over the whole
    # stroke, and every scenario's prediction (name, weight, fit_nrmse, t, x, h, F_n, ...)
    profile: tuple | None = None
    scenarios: list = field(default_factory=list)
    yield_share: float | None = None  # a yield design's smooth share at the solution
    dual_infeasibility: float | None = None  # IPOPT's last (unscaled) inf_du
    solver: str = "IPOPT"  # which NLP solver gave it (the diagnosis names it)
    # the objective and the infeasibility at the start, 1/4, 1/2, 3/4 and the end of its
    # iterations, and what they say: converged | progressing | stalled | failed
    trend: dict = field(default_factory=dict)
    progress: str = ""
    # its part simulated (candidates.verify, set once by the solve strategy): frozen
    verification: Verification | None = field(default=None, repr=False)
    mesh: np.ndarray | None = None  # the time transcription's interval bounds, t / T
    # where the solve stopped, for ``solve(..., warm=)`` (transcriptions that can go on)
    warm: dict | None = field(default=None, repr=False)
    # the NLP it solved, as the design's sensitivities rebuild it (optimal/design_sensitivity):
    # its mesh (None: equal intervals) and intervals, aim, row bounds, taper factor
    nlp_state: dict | None = field(default=None, repr=False)

    # the candidate's verification as the policy and the reports read it (None: none)
    @property
    def verified_nrmse(self) -> float | None:
        return None if self.verification is None else self.verification.nrmse

    @property
    def verified_limits_ok(self) -> bool | None:
        return None if self.verification is None else self.verification.limits_ok

    @property
    def verified_pv(self) -> float | None:
        return None if self.verification is None else self.verification.pv

    @property
    def verified_end(self) -> float | None:
        return None if self.verification is None else self.verification.end

    @property
    def verified_limits(self) -> dict | None:
        return None if self.verification is None else self.verification.limits

    @property
    def verified_criteria_met(self) -> bool | None:
        return None if self.verification is None else self.verification.criteria_met

    @property
    def verified_peak_error(self) -> float | None:
        return None if self.verification is None else self.verification.peak_error


@dataclass(frozen=True)
class Start:
    """A start of the design: the gap to simulate (a schedule h(t) or a constant) and the
    same start as a part h(s) (stroke [m], gap [m]), with the free parameters (SI)."""

    gap: object  # shockopt.simulation.simulate.Gap
    profile: tuple
    params: dict
    how: dict  # for the log: how the start was made, by what a transcription designs


class Transcription:
    """Base class: see the module docstring for the contract."""

    kind: TranscriptionKind
    formulation: Formulation
    grid_tau: np.ndarray
    meshed: bool = True
    refinable: bool = False
    tightenable: bool = False
    curvature_retry: bool = False
    aimed: dict | None = None
    aimable: bool = False
    mesh: np.ndarray | None = None
    pad_text: str = ""

    def unaimed(self) -> Transcription:
        return self

    def aiming(self, bounds: dict) -> Transcription:
        raise NotImplementedError

    def __init__(self, formulation: Formulation, solver) -> None:
        raise NotImplementedError

    def solve(
        self,
        guess: Guess | None,
        verbose: bool = False,
        max_iter: int | None = None,
        near_solution: bool = False,
        warm=None,
    ) -> OcpResult:
        raise NotImplementedError

    def guess_from(self, problem, start: Start) -> Guess:
        raise NotImplementedError

    def continue_from(self, res: OcpResult, params: dict | None = None) -> Guess:
        raise NotImplementedError

    def refine_from(self, problem, res: OcpResult) -> Guess:
        return self.continue_from(res)

    @classmethod
    def describe(cls, problem) -> str:
        raise NotImplementedError

    @classmethod
    def settings_line(cls, solver) -> str | None:
        """Its own ``solver:`` settings for the problem's echo (None: only the common)."""
        return None


def resample_guess(tr: Transcription, t, x, h, params=None, T=None) -> Guess:
    """Put a trajectory (t, x(t), h(t)) on the transcription's grid over [0, T].

    T defaults to the formulation's initial end time; after the trajectory's end
    the bodies keep their final velocities.
    """
    f = tr.formulation
    T = f.T_guess if T is None else float(np.clip(T, *f.T_bounds))
    tg = tr.grid_tau * T
    return Guess(tg, states_on(tg, t, x), np.interp(tg, t, h), dict(params or {}))


def states_on(tg, t, x) -> np.ndarray:
    """States x(t) interpolated at the times tg; after t[-1] the bodies keep their
    final velocities (and a field state its final value)."""
    from shockopt.physics.states import BODIES, INDEX

    t = np.asarray(t)
    xg = np.column_stack([np.interp(tg, t, x[:, i]) for i in range(x.shape[1])])
    late = tg > t[-1]
    for b in BODIES:
        i, j = INDEX[b.position], INDEX[b.velocity]
        xg[late, i] = x[-1, i] + x[-1, j] * (tg[late] - t[-1])
    return xg


def signals_on(model, pad: str, x, h, pvec):
    """(F_n, F_DM, dp, F_res) of the model (a ShockModel) at the points x (len, nx),
    h (len)."""
    from shockopt.physics.model import model_function

    n = len(x)
    f = model_function(model, pad).map(n)
    _, F_n, F_DM, dp, F_res, _ = f(x.T, h[None, :], np.repeat(pvec[:, None], n, 1))
    return tuple(np.asarray(v).ravel() for v in (F_n, F_DM, dp, F_res))


def solver_fields(sol, stats: dict, elapsed: float, violations: list, tol: float = 1e-6) -> dict:
    """The OcpResult fields IPOPT decides: converged only when IPOPT succeeded and no
    constraint is violated by more than ``tol`` (scaled; the shooting SQP's rows, from
    CVODES at its rtol, their own tolerance)."""
    ok = bool(stats.get("success")) and (not violations or violations[0][1] <= tol)
    inf_du = stats.get("iterations", {}).get("inf_du") or [None]
    trend = iteration_trend(stats)
    return_status = str(stats.get("return_status"))
    return {
        "dual_infeasibility": None if inf_du[-1] is None else float(inf_du[-1]),
        "status": "converged" if ok else "failed",
        "return_status": return_status,
        "iterations": int(stats.get("iter_count", -1)),
        "solve_time_s": elapsed,
        "objective": float(sol["f"]),
        "violations": violations,
        "trend": trend,
        "progress": "converged" if ok else progress_of(return_status, trend),
    }


def iteration_trend(stats: dict) -> dict:
    """The objective and the primal infeasibility at the start, 1/4, 1/2, 3/4 and the
    end of the solver's iterations (CasADi's ``stats()['iterations']``)."""
    it = stats.get("iterations") or {}
    obj, inf = list(it.get("obj") or []), list(it.get("inf_pr") or [])
    n = min(len(obj), len(inf))
    if n == 0:
        return {}
    at = sorted({0, n // 4, n // 2, (3 * n) // 4, n - 1})
    return {
        "iteration": at,
        "objective": [float(obj[i]) for i in at],
        "inf_pr": [float(inf[i]) for i in at],
    }


def progress_of(return_status: str, trend: dict) -> str:
    """'progressing' | 'stalled' | 'failed' of a solve that did not converge, by the
    default policy (:meth:`shockopt.optimal.policy.SolvePolicy.progress`; the strategy
    judges again with its own)."""
    from shockopt.optimal.policy import DEFAULT

    return DEFAULT.progress(return_status, trend)


def scaled_bounds(names, lbg, ubg, factors: dict, path_names) -> tuple:
    """Copies of (lbg, ubg) of rows stacked by :func:`stack_rows` with the named path
    constraints' bounds x their factors: in the interleaved 'path' block (one row per
    name of ``path_names`` at each point) and in a block of the same name (the time
    transcription's 'gap_rate' rows at the interval starts).  Names in neither are left
    alone."""
    lbg, ubg, i = lbg.copy(), ubg.copy(), 0
    for block, n in names:
        for name, factor in factors.items():
            if block == "path" and name in path_names:
                at = slice(i + path_names.index(name), i + n, len(path_names))
            elif block == name:
                at = slice(i, i + n)
            else:
                continue
            lbg[at], ubg[at] = lbg[at] * factor, ubg[at] * factor
        i += n
    return lbg, ubg


def stack_rows(rows):
    """(g, [(name, count)], lbg, ubg) from (name, expression, lower, upper) rows."""
    import casadi as ca

    if not rows:
        return ca.MX(0, 1), [], np.zeros(0), np.zeros(0)
    g = ca.vertcat(*[r[1] for r in rows])
    names, lbg, ubg = [], [], []
    for name, expr, lo, hi in rows:
        n = expr.numel()
        names.append((name, n))
        lbg.append(np.broadcast_to(lo, (n,)))
        ubg.append(np.broadcast_to(hi, (n,)))
    return g, names, np.concatenate(lbg), np.concatenate(ubg)


def violations_by_name(names, lbg, ubg, g, w, lbx, ubx, path_names) -> list:
    """Largest violation of each named constraint (the 'path' rows split by
    ``path_names``, repeated names merged) and of the variable bounds, largest first."""
    out, i = {}, 0
    for name, n in names:
        v = np.maximum(lbg[i : i + n] - g[i : i + n], g[i : i + n] - ubg[i : i + n])
        parts = (
            [(pn, v[j :: len(path_names)]) for j, pn in enumerate(path_names)]
            if name == "path"
            else [(name, v)]
        )
        for key, vals in parts:
            out[key] = max(out.get(key, 0.0), float(np.max(vals, initial=0.0)))
        i += n
    out["variable bounds"] = float(np.max(np.maximum(lbx - w, w - ubx), initial=0.0))
    return sorted([(n, v) for n, v in out.items() if v > 0], key=lambda nv: -nv[1])
