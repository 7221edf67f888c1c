"""How the design NLP is solved: initial guess, mesh continuation, staging.

1. Initial guess: a forward simulation with the constant gap whose damper stroke
   lasts as long as the target (or ``solver.initial_gap``), or the reverse
   method's schedule (``solver.initial_guess: reverse``).  The profile
   transcription simulates every scenario with that constant (or the reverse
   method's) profile.
2. Mesh continuation: first on ``solver.coarse_fraction`` of the intervals, then
   on the full mesh from the coarse gap schedule (or profile) re-simulated (a
   dynamically consistent start).  When that fails, from it again with IPOPT's
   inertia-free curvature test (``NEAR_SOLUTION_OPTIONS``, the transcriptions with
   ``curvature_retry``: the profile one); when that fails too, or
   the part verifies worse than the coarse one's (a poor local optimum) or than
   ``solver.explore_above`` (a poor fit, where local optima differ by points), the full
   mesh from the guess (not when only the poor fit asks: the coarse solution came from
   it), then from the reverse method's start.  IPOPT runs at most RESTART_ITER
   iterations at a time and goes on from where it stopped (warm) while progressing.
   Every stage is kept in ``info``; the result is the best-verified converged fine
   solution (the limits held first, then the end condition at T met by the simulated
   part, ``candidates.meets_end``), refined (:func:`refine`,
   :mod:`shockopt.optimal.mesh`: the time transcription, until its predicted and
   verified force agree within ``solver.mesh_tolerance`` and its part meets the end
   condition), or the converged coarse one (``info['fallback']``) when no fine one
   converged or every one verifies worse than it, never a failure when a stage
   converged.  A coarse mesh above DIRECT_INTERVALS is itself solved so.
3. Staging: with free static parameters, first with them fixed at the problem's
   values (clipped into their bounds), then free from that solution.
4. Scenarios: the part for the problem's own values alone (1.-3., the free static
   parameters then freed by shooting that event), then the part
   shared by every scenario from it in the reduced space
   (:class:`~shockopt.optimal.shooting.ProfileShooting`).

``solve_optimal(problem) -> (OcpResult, info)``; ``info`` lists every stage.
"""

from __future__ import annotations

import numpy as np

from shockopt import progress
from shockopt.config.schema import Problem
from shockopt.optimal.backoff import MARGINS, describe, holds_better, tightened
from shockopt.optimal.base import Guess, OcpResult, Transcription, resample_guess, states_on
from shockopt.optimal.candidates import end_tolerance, meets_end, part_of, verify, with_params
from shockopt.optimal.collocation import TimeCollocation
from shockopt.optimal.formulation import Formulation
from shockopt.optimal.mesh import interval_errors, refined_mesh
from shockopt.optimal.profile import ProfileCollocation
from shockopt.optimal.shooting import ProfileShooting
from shockopt.optimal.transcriptions import transcribe
from shockopt.physics.shaft import machined_profile, strictly_increasing
from shockopt.simulation.simulate import Gap, SimulationError, simulate


def duration_matched_gap(problem: Problem) -> float:
    """The constant gap whose damper stroke (until the closing speed is back to ~0)
    lasts as long as the target."""
    d, D = problem.design, problem.curve.duration
    lo, hi = np.log(d.gap_min), np.log(d.gap_max)
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        try:
            s = simulate(problem, Gap.constant(np.exp(mid))).summary
        except SimulationError:
            hi = mid
            continue
        end = s["closing_speed_zero_s"]
        too_long = s["ended_by"] in ("stroke_limit", "time_limit") or end is None or end > D
        lo, hi = (lo, mid) if too_long else (mid, hi)
    return float(np.exp(0.5 * (lo + hi)))


def initial_guess(problem: Problem, tr: Transcription):
    """(guess on the transcription's grid, how it was made)."""
    s = problem.solver
    params = {k: getattr(problem.model, k) for k in problem.design.free}
    nominal = problem.nominal()
    if s.initial_guess == "reverse":
        from shockopt.reverse import reverse_design

        rd = reverse_design(nominal)
        if isinstance(tr, ProfileCollocation):
            prof = machined_profile(rd.stroke, rd.h, problem.design.stroke_limit)
            return profile_guess(tr, *prof.as_table(), params), "the reverse method's profile"
        sim = simulate(problem, Gap.schedule(rd.t, rd.h))
        how = "forward simulation of the reverse method's schedule h(t)"
    else:
        h0 = s.initial_gap or duration_matched_gap(nominal)
        how = f"forward simulation with a constant gap of {h0 * 1e3:.4g} mm"
        if s.initial_gap is None:
            how += " (the event then lasts as long as the target)"
        if isinstance(tr, ProfileCollocation):
            s_end = problem.design.stroke_limit
            return profile_guess(tr, np.array([0.0, s_end]), np.array([h0, h0]), params), how
        sim = simulate(problem, Gap.constant(h0))
    return resample_guess(tr, sim.t, sim.x, sim.h, params), how


def profile_guess(tr: ProfileCollocation, s, h, params: dict) -> Guess:
    """Every scenario simulated with the profile (s, h): a dynamically consistent
    start on the profile transcription's grid."""
    tg, xs = tr.grid_tau * tr.horizon, []
    for sc in tr.formulation.scenarios:
        sim = simulate(with_params(sc.problem, params), Gap.profile(s, h))
        xs.append(states_on(tg, sim.t, sim.x))
    return Guess(tg, np.stack(xs), None, dict(params), (s, h))


def continue_from(tr: Transcription, res: OcpResult, params=None) -> Guess:
    """A guess on another transcription's grid from a solution (the next stage)."""
    params = res.params if params is None else params
    if isinstance(tr, ProfileCollocation):
        return profile_guess(tr, *res.profile, params)
    return resample_guess(tr, res.t, res.x, res.h, params, T=res.t[-1])


def held_at_start(problem: Problem) -> tuple[Problem, dict]:
    """(the problem with its free static parameters fixed at their values clipped into
    their bounds, those values); the problem itself without free parameters."""
    free = problem.design.free
    if not free:
        return problem, {}
    start = {k: float(np.clip(getattr(problem.model, k), b.min, b.max)) for k, b in free.items()}
    fixed = with_params(problem, start)
    return fixed.model_copy(update={"design": fixed.design.model_copy(update={"free": {}})}), start


def solve_optimal(problem: Problem, verbose: bool = False) -> tuple[OcpResult, dict]:
    """Solve, in stages when static parameters are free, and with scenarios first for the
    problem's own values alone.  Returns (result, info)."""
    if problem.scenarios is not None:
        return _solve_scenarios(problem, verbose)
    info = {"stages": []}
    free = problem.design.free
    staged, start = held_at_start(problem)  # stage 1 when parameters are free
    holder = {}

    def first_guess(tr):
        guess, holder["how"] = initial_guess(staged, tr)
        return guess

    starts = [("", first_guess)]
    if problem.solver.initial_guess != "reverse":
        reverse = staged.model_copy(
            update={"solver": staged.solver.model_copy(update={"initial_guess": "reverse"})}
        )
        starts.append(
            (" from the reverse method's start", lambda tr: initial_guess(reverse, tr)[0])
        )
    name = "gap only" if free else "gap"
    res = solve_on_mesh(staged, starts, info, name, verbose, limits_backoff=not free)
    info["initial_guess"] = holder["how"]
    if free and res.status == "converged":
        prev = res
        res = solve_on_mesh(
            with_params(problem, start),
            [("", lambda tr: continue_from(tr, prev, start))],
            info,
            "gap and static parameters",
            verbose,
            limits_backoff=True,
        )
    return _with_totals(res, info)


def _with_totals(res: OcpResult, info: dict) -> tuple[OcpResult, dict]:
    """The result with the time and iterations of all its stages."""
    res.solve_time_s = sum(s["solve_time_s"] for s in info["stages"])
    res.iterations = sum(s["iterations"] for s in info["stages"])
    return res, info


#: a coarse mesh above this many intervals is itself solved by continuation (800 ->
#: 320 -> 128).  Measured on the reference at 800 intervals: 206 s for the whole design
#: with the 320-interval stage from the guess, 153 s with it from 128 intervals (the
#: 800-interval stage fails from every start either way; the 320 design is kept, 4.21 %)
DIRECT_INTERVALS = 200

#: the label of the retry from the coarse solution with NEAR_SOLUTION_OPTIONS
CURVATURE_TEST = "inertia-free curvature test"

# A poor fit (solver.explore_above): the part has the reverse method's start tried too,
# not the guess the coarse solution came from.  The sawtooth at 100 intervals reached
# 29.06 % from the coarse solution and the guess, 27.57 % from the reverse method's
# start.  Over the half sine, sawtooth and double exponential at 50-400 intervals the
# guess again too took 3232 iterations instead of 2694, and made one design 0.08 point
# better

#: a finer mesh's optimum whose part verifies worse than the coarse one's by more than
#: this (nrmse) is taken for a poor local optimum: the fine mesh is solved from the next start
WORSE_THAN_COARSE = 1e-3


def solve_on_mesh(
    problem: Problem, starts, info, name, verbose=False, limits_backoff=False
) -> OcpResult:
    """Solve on the problem's mesh, first on a coarser one (mesh continuation), keeping
    the best converged stage.  ``starts``: [(label, guess function of a transcription)].

    The fine mesh is solved from the coarse solution, then (when that fails, or its part
    verifies worse than the coarse one's, or worse than ``solver.explore_above``) from
    each start in turn (:func:`_attempt`).  The best converged fine solution
    (:func:`_rank`) is refined (:func:`refine`), then compared with the coarse one: when
    its part verifies worse (by WORSE_THAN_COARSE, or breaks a limit or the end
    condition the coarse part holds), or none converged, the converged coarse solution
    is the design (``info['fallback']``), else the fine one; with ``limits_backoff``
    either is backed off where its part breaks a path limit (:func:`back_off`; a fine part
    above a limit first, :func:`_backed_off_fine`).  With neither, the last failure.
    ``info['explored']``: a poor fit alone asked for another start (WORSE_THAN_COARSE)."""
    s, tr, rc, trc, fine = problem.solver, transcribe(problem), None, None, []
    coarse_n = max(10, round(s.coarse_fraction * s.intervals))
    if s.continuation and coarse_n < s.intervals:
        coarse = problem.model_copy(update={"solver": s.model_copy(update={"intervals": coarse_n})})
        if coarse_n > DIRECT_INTERVALS:  # the coarse mesh by continuation too (backed off)
            rc = solve_on_mesh(coarse, starts[:1], info, name, verbose, limits_backoff)
        else:
            trc = transcribe(coarse)
            label = f"{name}, coarse mesh ({coarse_n} intervals)"
            rc = _attempt(problem, trc, starts[0][1](trc), info, label, verbose)
        if rc.status == "converged":
            again, label = (lambda tr: refine_guess(problem, tr, rc)), " from the coarse solution"
            fine.append((label, again, False))
            if tr.curvature_retry:
                fine.append((f"{label}, {CURVATURE_TEST}", again, True))
    fine += [(label, fn, False) for label, fn in starts]
    best, last = None, None
    for label, fn, near in fine:
        exploring = best is not None and _good_enough(best, rc, s)  # only the poor fit asks
        if (near and last.status == "converged") or (exploring and fn is starts[0][1]):
            continue  # a retry after a failure only; not the coarse solution's own start
        if exploring:
            info.setdefault("explored", _why_explored(name, s, best, label))
        last = _attempt(problem, tr, fn(tr), info, f"{name}, {s.intervals} intervals{label}",
                        verbose, near)  # fmt: skip
        if last.status == "converged" and (best is None or _rank(last, s) < _rank(best, s)):
            best = last
        if best is not None and _good_enough(best, rc, s) and _fit(best) <= s.explore_above:
            break
    tr, best = (tr, None) if best is None else refine(problem, tr, best, info, name, verbose)
    if best is not None and _good_enough(best, rc, s):
        return back_off(problem, tr, best, info, name, verbose) if limits_backoff else best
    if best is not None and limits_backoff and best.verified_limits_ok is False:
        best, good = _backed_off_fine(problem, tr, best, rc, info, name, verbose)
        if good:
            return best
    info.pop("mesh", None)
    if rc is not None and rc.status == "converged":
        why = _why_fallback(s, best, rc)
        info["fallback"] = f"{name}: the {coarse_n}-interval solution is the design ({why})"
        if limits_backoff and trc is not None:  # (a continued coarse mesh was backed off)
            return back_off(coarse, trc, rc, info, f"{name}, {coarse_n} intervals", verbose)
        return rc
    return best or last


def _why_fallback(s, best, rc) -> str:
    if best is None:
        return f"on {s.intervals} intervals no start converged"
    worse = "breaks a limit" if best.verified_limits_ok is False else "verifies worse"
    fits = f"{_fit(best):.2%} at best, against {_fit(rc):.2%}"
    return f"every {s.intervals}-interval optimum {worse} ({fits})"


def _backed_off_fine(problem, tr, best, rc, info, name, verbose):
    """(the fine part backed off, whether it now beats the coarse one): a fine part that
    breaks a path limit between its points (judged on the continuous run) may hold them
    backed off and still fit better.  The co-design's 100-interval part verified at
    3.51 % above the gap-rate limit, against the coarse part's 3.59 %, and was left for
    the coarse one before this; backed off it holds them at 3.52 %."""
    backed = back_off(problem, tr, best, info, name, verbose)
    good = _good_enough(backed, rc, problem.solver)
    if not good:
        info.pop("backoff", None)
    return backed, good


def _why_explored(name: str, s, best: OcpResult, label: str) -> str:
    return (f"{name}: the best {s.intervals}-interval part verified at {_fit(best):.2%}, "
            f"above solver.explore_above ({s.explore_above:.0%}), so also{label}")  # fmt: skip


def _fit(res: OcpResult) -> float:
    return np.inf if res.verified_nrmse is None else res.verified_nrmse


def _rank(res: OcpResult, s) -> tuple:
    """Parts that hold every limit first, then those that meet the end condition
    (``candidates.meets_end``), then by the verified fit."""
    return (not res.verified_limits_ok, not meets_end(res, s), _fit(res))


def _good_enough(best: OcpResult, rc: OcpResult | None, s) -> bool:
    """No other start is needed: there is no converged coarse solution to compare with
    (nor one whose part meets the end condition: its fit is not the event the problem
    asks for), or the fine part is not worse than the coarse one's (fit, its limits and
    the end condition, ``candidates.meets_end``)."""
    if rc is None or rc.status != "converged" or not meets_end(rc, s):
        return True
    worse = (rc.verified_limits_ok and not best.verified_limits_ok) or not meets_end(best, s)
    return not worse and _fit(best) <= _fit(rc) + WORSE_THAN_COARSE


#: IPOPT runs at most this many iterations at a time; a run its limit stopped while still
#: progressing goes on from its last iterate and multipliers (IPOPT's warm start), within
#: ``solver.max_iter`` for the start; a stalled one gives way to the next start.  Over the
#: benchmark grid (6 target kinds x 50-400 intervals, time transcription) 100 took 3145
#: iterations in all against 3604 with 300, every design as good but for the trapezoid at
#: 200 intervals (8.53 % against 8.52 %): the sawtooth's 100- and 400-interval stages
#: from the coarse solution, and the half sine's at 400, stalled and were cut after 100
#: iterations instead of 300; no design that converged with 300 failed with 100.  The
#: profile transcription's breech at 200 intervals: 498 iterations, 113 s instead of 798,
#: 136 s (its plain start from the coarse solution cut after 200 instead of 500); 398, 59 s
#: since a feasible point's wandering infeasibility is no progress (base.FEASIBLE)
RESTART_ITER = 100


def _attempt(problem, tr, guess, info, name, verbose, near_solution=False, warm=None):
    """One start, one stage of ``info`` (with its restarts, see RESTART_ITER).  A
    converged one is verified (its part simulated).  ``near_solution``: the guess is a
    converged solution of another mesh (``Transcription.solve``); ``warm``: a solution's
    ``warm`` to start from (the guess is then not read)."""
    budget = problem.solver.max_iter
    near = {"near_solution": True} if near_solution else {}
    first = {"warm": warm} if warm is not None else {}
    res = tr.solve(guess, verbose=verbose, max_iter=min(budget, RESTART_ITER), **near, **first)
    used, elapsed, restarts = res.iterations, res.solve_time_s, 0
    while res.progress == "progressing" and used < budget:
        more = min(budget - used, RESTART_ITER)
        # warm: the solve goes on from res.warm and reads no guess (the profile
        # transcription's would cost a simulation of every scenario)
        guess = None if res.warm is not None else continue_from(tr, res)
        go_on = {"warm": res.warm} if res.warm is not None else {}
        res = tr.solve(guess, verbose=verbose, max_iter=more, **go_on, **near)
        used, elapsed, restarts = used + res.iterations, elapsed + res.solve_time_s, restarts + 1
    res.iterations, res.solve_time_s = used, elapsed
    res.mesh = getattr(tr, "mesh", None)
    if res.status == "converged":
        verify(problem, res)
    _record(info, {**_stage(name, res), "restarts": restarts})
    return res


#: a refinement pass splits the intervals whose error is within this factor of the
#: largest, or within (tolerance / predicted-vs-verified) of it when that is smaller
REFINE_FRACTION = 0.25


def refine(problem: Problem, tr, res: OcpResult, info: dict, name: str, verbose=False):
    """Error-controlled mesh refinement (:mod:`shockopt.optimal.mesh`) of a converged
    time-transcription solution, pass by pass, until its part's predicted-vs-verified
    difference is within ``solver.mesh_tolerance`` and the part meets the end condition
    (``candidates.meets_end``).  A pass's solution is kept only when it converged, holds
    the limits and the end condition the previous one held, and either comes nearer the
    end condition the previous one missed or verifies no worse than it by
    WORSE_THAN_COARSE and predicts better; else the refinement stops there
    (:func:`_rejected` says why).
    ``info['mesh']`` says how it ended."""
    s = problem.solver
    if not isinstance(tr, TimeCollocation) or res.status != "converged":
        return tr, res
    mesh = info["mesh"] = {"tolerance": s.mesh_tolerance, "initial_intervals": tr.N}
    for k in range(1, s.refine_passes + 1):
        pv = res.verified_pv
        if pv is None or (pv <= s.mesh_tolerance and meets_end(res, s)):
            mesh["ended"] = "within the tolerance" if pv is not None else "not verified"
            break
        errors = interval_errors(tr, res, part_of(problem, res), damper=not meets_end(res, s))
        local = errors.max() * min(REFINE_FRACTION, s.mesh_tolerance / pv)
        new = refined_mesh(tr.mesh, errors, local, tr.deg)
        if len(new) - 1 > s.max_intervals:
            mesh["ended"] = f"{len(new) - 1} intervals would exceed solver.max_intervals"
            break
        trk = TimeCollocation(tr.formulation, s, new)
        label = f"{name}, refined mesh {k} ({trk.N} intervals)"
        rk = _attempt(problem, trk, refine_guess(problem, trk, res), info, label, verbose)
        why = _rejected(rk, res, s)
        if why:
            mesh["ended"] = f"refinement {k} {why}; the previous mesh's design is kept"
            break
        tr, res = trk, rk
    else:
        mesh["ended"] = "solver.refine_passes reached" if s.refine_passes else "no refinement"
    mesh.update(
        final_intervals=tr.N,
        predicted_vs_verified=res.verified_pv,
        end_force=res.verified_end,
        end_tolerance=end_tolerance(s),
    )
    return tr, res


def back_off(problem: Problem, tr, res: OcpResult, info: dict, name: str, verbose=False):
    """Where the verified part of a converged solution breaks a path
    limit that the collocation holds at its points (the excursion between them), solve
    again on the same mesh with that limit tightened by the excursion
    (:mod:`shockopt.optimal.backoff`), warm, pass by pass (``solver.backoff_passes``).
    Each pass starts from the previous one, also when that one was no better (its part
    broke the limits by more): the trapezoid's part on its refined 104-interval mesh was
    0.10 % above the pressure limit; backed off, it held the pressure but went 0.35 %
    above the gap rate, which the next pass backs off too.  The result is the pass whose
    part holds the limits or breaks them by least (or ``res``).  ``info['backoff']``: its
    factors and how it ended."""
    s = problem.solver
    if (not hasattr(tr, "tighten") or res.status != "converged" or res.warm is None
            or res.verified_limits_ok is not False):  # fmt: skip
        return res
    best, kept, factors, previous = res, {}, {}, None
    ended = "solver.backoff_passes used up" if s.backoff_passes else "solver.backoff_passes is 0"
    for k in range(1, s.backoff_passes + 1):
        tries = [tightened(res, factors, margin, previous) for margin in MARGINS]
        if tries[0] is None:
            ended = "a limit that no back-off moves is broken"
            break
        for new in tries:
            rk = _backed_off(problem, tr, res, new, info, f"{name}, limits backed off {k}", verbose)
            if rk.status == "converged" and holds_better(rk, res):
                break  # else the wider margin: see MARGINS
        if rk.status != "converged":
            ended = f"pass {k} did not converge"
            break
        previous = (factors, res.verified_limits)
        res, factors = rk, new
        if holds_better(res, best):
            best, kept = res, factors
        if best.verified_limits_ok:
            ended = "the part holds the path limits"
            break
    tr.tighten(kept)
    info["backoff"] = {"factors": kept, "ended": ended}
    return best


def _backed_off(problem, tr, res, factors, info, label, verbose) -> OcpResult:
    """One back-off solve with the path limits x ``factors``, warm from ``res``, going on
    while it progresses (:func:`_attempt`).  Most take tens of iterations (at 100
    intervals the half sine's 19, the trapezoid's 10); the terminal-peak sawtooth's at
    100 intervals (pressure x0.973, gap rate x0.979) 110, with one warm restart (352 in
    one run): cut at 100 while progressing, as before, it left the part above both
    limits (limit_violated)."""
    tr.tighten(factors)
    return _attempt(problem, tr, None, info, f"{label} ({describe(factors)})", verbose,
                    warm=res.warm)  # fmt: skip


def _rejected(new: OcpResult, old: OcpResult, s) -> str | None:
    """Why a refined solution does not replace the previous one (see :func:`refine`);
    None when it does."""
    if new.status != "converged" or new.verified_pv is None:
        return "did not converge" if new.status != "converged" else "could not be verified"
    if old.verified_limits_ok and not new.verified_limits_ok:
        return "breaks a limit the previous part held"
    if meets_end(old, s) and not meets_end(new, s):
        return "misses the end condition the previous part met"
    if not meets_end(old, s) and new.verified_end < old.verified_end:
        return None  # nearer the event the problem asks for, even when it fits worse
    if _fit(new) > _fit(old) + WORSE_THAN_COARSE:
        return (f"verified worse ({_fit(new):.2%} against {_fit(old):.2%}: another local "
                "optimum)")  # fmt: skip
    if new.verified_pv >= old.verified_pv:
        return "did not predict better"
    return None


def refine_guess(problem: Problem, tr: Transcription, rc: OcpResult):
    """The coarse solution on the fine mesh: its gap schedule (or profile), states
    re-simulated."""
    if isinstance(tr, ProfileCollocation):
        return continue_from(tr, rc)
    pv = with_params(problem, rc.params)
    # the coarse gap as the fine mesh will hold it: ln h sampled at the fine points (the
    # simulation interpolates h linearly between them), not the coarse table itself,
    # whose h(t) differs from the fine mesh's (ln h linear in each of its intervals) where
    # the gap moves fast.  The reference's fine stage took 33 iterations instead of 50 (a
    # Xeon).  The start's largest collocation residual is not what it changes: 1.19
    # against 1.14 (scaled) on 800 intervals from 100, both set by the linear
    # interpolation of the simulated states onto the fine points
    tf = np.unique(np.concatenate([tr.grid_tau * rc.t[-1], rc.t]))
    hf = np.exp(np.interp(tf, rc.t, np.log(rc.h)))
    try:
        sim = simulate(pv, Gap.schedule(*strictly_increasing(tf, hf, 1e-12)))
    except SimulationError:
        return resample_guess(tr, rc.t, rc.x, rc.h, rc.params, T=rc.t[-1])
    g = resample_guess(tr, sim.t, sim.x, sim.h, rc.params, T=rc.t[-1])
    g.h = np.interp(g.t, rc.t, rc.h)
    # after a simulated event that ended early (bottoming out) keep the coarse states
    late = g.t > sim.t[-1]
    for i in range(rc.x.shape[1]):
        g.x[late, i] = np.interp(g.t[late], rc.t, rc.x[:, i])
    return g


def _record(info: dict, entry: dict) -> None:
    """A stage into ``info['stages']``, and to the progress display."""
    info["stages"].append(entry)
    progress.stage(entry)


def _stage(name, r: OcpResult) -> dict:
    return {
        "stage": name,
        "status": r.status,
        "return_status": r.return_status,
        "progress": r.progress,
        "iterations": r.iterations,
        "solve_time_s": r.solve_time_s,
        "fit_nrmse": r.fit_nrmse,
        "verified_nrmse": r.verified_nrmse,
        "verified_limits_ok": r.verified_limits_ok,
        "predicted_vs_verified": r.verified_pv,
        "verified_end_force": r.verified_end,
        "intervals": None if r.mesh is None else len(r.mesh) - 1,
        "trend": r.trend,
    }


def _solve_scenarios(problem: Problem, verbose: bool) -> tuple[OcpResult, dict]:
    """The part for the nominal values alone, then shared by every scenario from it in
    the reduced space (:mod:`shockopt.optimal.shooting`).  The nominal part is the
    profile transcription's with the free parameters fixed (1.-3.); with free ones, they
    are then freed by shooting that one event (4.2 s of collocation stages on
    robust.yaml, against under a second).  ``info['nominal_only']`` keeps the nominal
    part (the comparison of the report)."""
    nominal = problem.nominal()
    fixed, start = held_at_start(nominal)
    res0, info = solve_optimal(fixed, verbose)
    for st in info["stages"]:
        st["stage"] = f"nominal values only: {st['stage']}"
    if start and res0.status == "converged":
        tr0 = ProfileShooting(Formulation.of(nominal), problem.solver)
        res0 = tr0.solve(Guess(None, None, None, start, res0.profile), verbose)
        _record(info, _stage("nominal values only: with the static parameters, "
                                     "single shooting", res0))  # fmt: skip
    info["nominal_only"] = res0
    f = Formulation.of(problem)
    if res0.status != "converged" or (len(f.scenarios) == 1 and f.nominal_index() == 0):
        return _with_totals(res0, info)  # one scenario with the problem's own values
    tr = ProfileShooting(f, problem.solver)
    n, how = len(f.scenarios), problem.design.robust
    progress.say(f"one part for {n} scenarios ({how}), single shooting: solving ...")
    res = tr.solve(Guess(None, None, None, dict(res0.params), res0.profile), verbose)
    _record(info, _stage(f"one part for {n} scenarios ({how}), single shooting", res))
    return _with_totals(res, info)
