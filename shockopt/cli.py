"""Command line: ``shockopt check | simulate | design | sweep``.

Exit codes: 0 ok; 2 bad input (one message naming the file, the key path and
what is allowed; no traceback); 3 the event could not be simulated, the target
is unattainable or the design failed; 4 the verified run breaks a design limit
(accept it with ``--allow-limit-violations``); 130 interrupted (Ctrl-C), 143
terminated: the earlier result is then unchanged (:mod:`shockopt.supervise`).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from shockopt.errors import Failure

#: 5: a design (converged, every limit holds) whose verified run misses an acceptance
#: criterion: its folder is written, its report says DOES NOT MEET
EXIT_OK, EXIT_INPUT, EXIT_FAILED, EXIT_LIMITS, EXIT_NOT_MET = 0, 2, 3, 4, 5


def _load(path: str | None):
    from shockopt.config.schema import load_problem, reference_problem

    return reference_problem() if path is None else load_problem(path)


def _gap_from_args(args, problem, option=None):
    """The gap of ``simulate``: from --gap/--schedule/--profile, else the file's; errors
    name ``option`` when given (another command's option that reads a profile)."""
    from shockopt.config.schema import ProblemError, checked_gap
    from shockopt.config.units import NUMBER
    from shockopt.simulation.simulate import Gap

    given = [k for k in ("gap", "schedule", "profile") if getattr(args, k) is not None]
    if len(given) > 1:
        raise ProblemError(f"give only one of --gap, --schedule, --profile (got {given})")
    if not given:
        if problem.gap is None:
            raise ProblemError(
                f"{problem.source}: gap: no gap given; add 'gap:' to the file "
                "or pass --gap 1.5mm, --schedule FILE or --profile FILE"
            )
        return Gap.from_spec(problem.gap)
    key = given[0]
    if key == "gap":
        import re

        if re.fullmatch(rf"\s*{NUMBER}\s*", args.gap):
            raise ProblemError(
                f"--gap: {args.gap!r} has no unit; give a length with its unit, e.g. 1.5mm"
            )
    raw = {"constant" if key == "gap" else key: getattr(args, key)}
    spec = checked_gap(raw, problem.model.gap_radius, option or f"--{key}")
    return Gap.from_spec(spec)


def _out(args, default: Path) -> Path:
    from shockopt.folders import DestinationError, check_destination
    from shockopt.output.writers import failed_dir

    out = Path(args.out) if args.out else default
    try:
        check_destination(out)
        check_destination(failed_dir(out))
    except DestinationError as e:
        from shockopt.config.schema import ProblemError

        raise ProblemError(str(e)) from None
    return out


def _print_adequacy(a: dict | None, how: str) -> None:
    """The model's adequacy on the terminal: one line, and a warning line each."""
    from shockopt.simulation.adequacy import one_line

    if a is None:
        return
    print(f"adequacy ({how}): {one_line(a)}")
    for w in a["warnings"]:
        print(f"warning: adequacy: {w}")


def cmd_check(args) -> int:
    from shockopt.optimal.attainability import check_target
    from shockopt.output.report import describe_problem
    from shockopt.simulation.adequacy import estimate

    problem = _load(args.problem).to_domain()
    print(describe_problem(problem))
    checks = check_target(problem)
    _print_adequacy(estimate(problem), "quasi-static: the target's peak at V0, before any solve")
    print("attainability (before any solve):")
    for c in checks:
        state = "WARNING" if c.warning else "ok" if c.ok else "FAILS"
        print(f"  {c.name}: {state}: {c.detail}")
        if not c.ok or c.warning:
            print(f"    to change: {c.fix}")
    if not all(c.ok for c in checks):
        print(f"unattainable: {problem.source}: see the failed checks above", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def cmd_simulate(args) -> int:
    from shockopt.api import simulate
    from shockopt.folders import atomic_dir, write_json
    from shockopt.simulation.simulate import SimulationError

    problem = _load(args.problem)
    gap = _gap_from_args(args, problem)
    out = _out(args, Path("shockopt-runs") / problem.name / "simulation")
    try:
        sim = simulate(problem, gap)
    except SimulationError as e:
        raise Failure(f"{problem.source}: the event could not be simulated: {e}") from None
    s, match = sim.summary, sim.metrics
    with atomic_dir(out) as tmp:
        summary = {"problem": problem.name, "gap": gap.describe(), **s, "match": match}
        write_json(tmp / "summary.json", summary)
        sim.to_csv(tmp / "trajectories.csv")
        title = f"{problem.name}: muzzle force ({ENDINGS[s['ended_by']]})"
        curve = problem.target.target_curve()
        sim.plot(tmp / "force.png", curve, f"simulation ({gap.describe()})", title)
    print(
        f"{problem.name}: {gap.describe()}: peak {s['peak_force_N'] * 1e-6:.3f} MN at "
        f"{s['time_to_peak_s'] * 1e3:.3f} ms, pulse {s['duration_s'] * 1e3:.3f} ms "
        f"(>= {s['pulse_threshold'] * 100:g} % of peak), impulse {s['impulse_Ns'] * 1e-3:.3f} "
        f"kN s, max stroke {s['max_stroke_m'] * 1e3:.2f} mm; event ended at "
        f"{s['end_time_s'] * 1e3:.3f} ms: {ENDINGS[s['ended_by']]}; against the target: "
        f"nrmse {match['nrmse'] * 100:.2f} %, peak error {match['peak_error'] * 100:+.2f} %"
    )
    if s["ended_by"] == "stroke_limit":
        print(
            f"warning: this gap bottoms out: the stroke reached the limit "
            f"{problem.design.stroke_limit * 1e3:g} mm at {s['end_time_s'] * 1e3:.3f} ms"
        )
    _land_warning(s.get("stroke_end_land"))
    _print_adequacy(s.get("adequacy"), f"on this run, {problem.model.describe_submodels()}")
    print(f"wrote {out}/")
    return limits_verdict(
        s["limit_violations"], args.allow_limit_violations, "flagged in summary.json"
    )


def _land_warning(land) -> None:
    """A terminal line when the part's stroke-end land locks the damper."""
    from shockopt.simulation.limits import describe_land

    if land is not None and land["locks"]:
        print(f"warning: {describe_land(land)}")


ENDINGS = {
    "pad_separation": "the pad separated after the pulse",
    "muzzle_unloaded": "the muzzle was unloaded (only creep left)",
    "stroke_limit": "the stroke limit was reached",
    "time_limit": "still loaded at the time limit",
}


def cmd_design(args) -> int:
    from shockopt.jobs.design import design

    problem = _load(args.problem)
    sub = "design" if args.method == "optimal" else "reverse"
    out = _out(args, Path("shockopt-runs") / problem.name / sub)
    # a part to compare, read and checked before the design: a bad file costs no solve
    compare = _part_file(args.compare, problem, "--compare") if args.compare else None
    if not args.quiet and args.method == "optimal":
        s = problem.solver
        print(
            f"{problem.name}: solving the collocation NLP "
            f"({s.intervals} intervals, degree {s.degree})...",
            flush=True,
        )
    with _progress_shown(quiet=args.quiet):
        result = design(problem, args.method, allow_violations=args.allow_limit_violations)
    if compare is not None and result.verified is not None:
        result.compare_profile(args.compare, compare)
    where = result.save(out, pdf=not args.no_pdf)
    code = _print_design(result, where)
    if result.document:
        _print_document(result.document, where)
    return code


def cmd_report(args) -> int:
    """Build report.html/report.pdf (and srs.*, shaft.dxf) of a design folder again."""
    import shutil

    from shockopt.config.schema import ProblemError
    from shockopt.folders import atomic_dir
    from shockopt.output.document import build_document

    folder = Path(args.result_dir)
    need = ("summary.json", "problem.json", "target.csv", "trajectories.csv", "profile.csv")
    missing = [f for f in need if not (folder / f).is_file()]
    if missing:
        raise ProblemError(
            f"{folder}: not a design folder of this shockopt version (missing "
            f"{', '.join(missing)}); run shockopt design again"
        )
    # the folder is replaced whole, or left as it was; the user's files in it carried over
    with atomic_dir(folder, keep=True) as tmp:
        shutil.copytree(folder, tmp, dirs_exist_ok=True)
        written = build_document(tmp, pdf=not args.no_pdf)
    _print_document(written, folder)
    return EXIT_OK


def _print_document(written: dict, folder: Path) -> None:
    pdf = "report.pdf" if written["pdf"] else f"no PDF ({written['pdf_note']})"
    print(f"report: {folder / 'report.html'}, {pdf}")


def _print_design(r, where: Path) -> int:
    """The few lines a user reads after ``design``; the exit code of the result."""
    src = r.problem.source
    if r.status in ("unattainable", "failed"):
        print(f"{r.status}: {src}: {r.message}\nwrote {where}/", flush=True)
        return EXIT_FAILED
    ver = r.verified
    if r.method == "reverse":
        _print_metrics("reverse method", ver.metrics, where)
        for note in r.reverse.notes:
            print(f"note: {note}")
    else:
        res = r.ocp
        print(
            f"{r.problem.name}: converged in {res.iterations} solver iterations, "
            f"{res.solve_time_s:.2f} s; predicted nrmse {res.fit_nrmse * 100:.2f} %"
        )
        _print_metrics("verified (h(s) simulated)", ver.metrics, where)
        if r.log.fallback:
            print(f"fallback: {r.log.fallback}")
        if r.log.explored:
            print(f"another start: {r.log.explored}")
        if r.log.aim:
            _print_aim(r.log.aim)
        from shockopt.output.summaries import end_condition

        end = end_condition(r.problem, res, ver)
        if end is not None and not end["met"]:
            print(
                f"end condition: the verified damper force at T is "
                f"{end['verified_fraction_of_peak'] * 100:.1f} % of the target's peak (at most "
                f"{end['tolerance_fraction_of_peak'] * 100:g} %): the damper stopped on the "
                "mesh only; try more solver.intervals"
            )
        mesh = r.log.mesh
        if mesh and mesh.final_intervals != mesh.initial_intervals:
            n0, n1 = mesh.initial_intervals, mesh.final_intervals
            print(f"mesh refined: {n0} -> {n1} intervals ({mesh.ended})")
        if r.scenarios:
            worst = max(r.scenarios, key=lambda v: v["metrics"]["nrmse"])
            print(
                f"worst scenario, verified: {worst['name']}, nrmse "
                f"{worst['metrics']['nrmse'] * 100:.2f} %"
            )
        if r.baseline is not None:
            print(f"reverse method, verified: nrmse {r.baseline.metrics['nrmse'] * 100:.2f} %")
    _land_warning(ver.trajectory.summary.get("stroke_end_land"))
    model = r.problem.model.describe_submodels()
    _print_adequacy(ver.trajectory.summary.get("adequacy"), f"on the verified run, {model}")
    return _verdict_code(r)


def _print_aim(a) -> None:
    """How the acceptance aim ended (or why it was not solved)."""
    if not a.solved:
        print(
            f"not aimed at the acceptance: peak error {a.peak_before * 100:+.2f} % outside "
            f"+-{a.band * 100:.3g} %: {a.ended}"
        )
        return
    after = "" if a.peak_after is None else f" -> {a.peak_after * 100:+.2f} %"
    kept = "kept" if a.kept else "not kept"
    print(
        f"aimed at the acceptance: peak error {a.peak_before * 100:+.2f} %{after} "
        f"(band +-{a.band * 100:.3g} %), {kept}: {a.ended}"
    )


def _verdict_code(r) -> int:
    """The limits' verdict, then the criteria's; a design that does not meet names the
    two machine values whose 1 % helps the missed criterion most (the design's
    sensitivities, summary.json ``what_would_help``), on stderr after the verdict."""
    from shockopt.optimal.design_sensitivity import help_line
    from shockopt.output.summaries import sensitivity_block

    ver, allowed = r.verified, r.status == "converged"
    code = limits_verdict(ver.limit_violations, allowed, "not accepted, written to <out>-failed")
    if code != EXIT_OK:
        return code
    code = criteria_verdict(r.verdict, bool(ver.limit_violations))
    helps = sensitivity_block(r).get("what_would_help") if code == EXIT_NOT_MET else None
    if helps and helps["rows"]:
        lines = "; ".join(help_line(row) for row in helps["rows"][:2])
        print(
            f"would help the {helps['criterion']} most (the design's sensitivities, linear): "
            f"{lines}",
            file=sys.stderr,
        )
    return code


def criteria_verdict(verdict, limits_allowed: bool = False) -> int:
    """Exit code of a design whose limits hold (or whose broken limits were allowed,
    ``--allow-limit-violations``): 0 when it meets every acceptance criterion (and in
    every scenario), else 5 with what it misses on stderr."""
    if verdict.met or (limits_allowed and verdict.criteria_met):
        allowed = " (broken limits allowed)" if not verdict.met else " and limit"
        print(f"verdict: MEETS every acceptance criterion{allowed}")
        return EXIT_OK
    for line in verdict.missed:
        print(f"does not meet: {line}", file=sys.stderr)
    print(
        "verdict: DOES NOT MEET the acceptance criteria (tolerances.acceptance); exit 5",
        file=sys.stderr,
    )
    return EXIT_NOT_MET


def limits_verdict(broken: list[str], allowed: bool, what: str = "not accepted") -> int:
    """Exit code for a verified run's limits (4 when one is broken and not allowed);
    the broken limits on stderr."""
    for line in broken:
        print(f"limit broken{' (allowed)' if allowed else ''}: {line}", file=sys.stderr)
    if broken and not allowed:
        print(
            f"the run breaks a limit: {what}; exit 4 (accept with --allow-limit-violations)",
            file=sys.stderr,
        )
        return EXIT_LIMITS
    return EXIT_OK


#: the metrics of the terminal's summary line (shockopt.quantities)
SHOWN = ("nrmse", "peak_error", "time_to_peak_error_s", "impulse_error", "max_stroke_m")


def _print_metrics(label, m, out):
    from shockopt.quantities import BY_KEY

    shown = ", ".join(f"{BY_KEY[k].label} {BY_KEY[k].show(m[k])}" for k in SHOWN)
    print(f"{label}: {shown}, ended by {m['ended_by']}")
    print(f"wrote {out}/")


def cmd_sweep(args) -> int:
    from shockopt.jobs.sweep import load_study, run_sweep

    study, base = load_study(args.study)
    out = _out(args, Path("shockopt-runs") / "studies" / study.name)
    with _progress_shown():
        result = run_sweep(
            study,
            base,
            args.study,
            jobs=args.jobs,
            progress=_counted(study.name, "points"),
            scheduler=args.scheduler,
        )
    result.save(out)
    rows = result.rows
    print(f"{study.name}: {len(rows)} points, {result.failed} failed or bottomed out; wrote {out}/")
    for row in rows:
        if row["failed"]:
            print(f"  {row['label']}: {row['ended_by']} {row['error'] or ''}".rstrip())
    return EXIT_OK


def _part_file(path, problem, option: str):
    """A machined part from a profile CSV (stroke_m, gap_m), checked as --profile is;
    errors name ``option``."""
    from types import SimpleNamespace

    from shockopt.physics.shaft import Profile

    gap = _gap_from_args(SimpleNamespace(gap=None, schedule=None, profile=path), problem, option)
    s, h = gap.table[:, 0], gap.table[:, 1]
    return Profile(s, h, reached_m=float(s[-1]))


def cmd_tolerance(args) -> int:
    from shockopt import progress
    from shockopt.config.schema import ProblemError
    from shockopt.jobs.tolerance import run_tolerance

    problem = _load(args.problem)
    if problem.tolerances is None:
        raise ProblemError(
            f"{problem.source}: tolerances: no tolerances: block (see "
            "docs/tolerance.md: inputs, acceptance, samples, seed)"
        )
    path = args.profile or str(Path("shockopt-runs") / problem.name / "design" / "profile.csv")
    if args.profile is None and not Path(path).is_file():
        raise ProblemError(
            f"--profile: no part given and {path} does not exist (run "
            "shockopt design first, or pass --profile FILE)"
        )
    part = _part_file(path, problem, "--profile")
    problem = problem.with_tolerances("--", samples=args.samples, seed=args.seed)
    out = _out(args, Path("shockopt-runs") / problem.name / "tolerance")
    with _progress_shown():
        progress.say(f"{problem.name}: starting the workers")
        counted = _counted(problem.name, "chunks of samples")
        result = run_tolerance(problem, part, args.workers, args.scheduler, progress=counted)
        result.part_file = path  # its hash in summary.json ties the analysis to the part
        summary = result.summary()
        progress.say(f"{problem.name}: writing {out}")
        result.save(out, summary)
    m = summary["metrics"].get("nrmse", {})
    print(
        f"{problem.name}: {summary['samples']} samples, yield {summary['yield'] * 100:.1f} % "
        f"({', '.join(result.criteria())}); nrmse median "
        f"{m.get('median', float('nan')) * 100:.2f} %, 95th percentile "
        f"{m.get('p95', float('nan')) * 100:.2f} %; not simulated: "
        f"{summary['not_simulated']}"
    )
    for row in result.sensitivities[:3]:
        print(
            f"  sensitivity to {row['input']} (per {row['per']}): nrmse "
            f"{row['d_nrmse_per_step'] * 100:+.3f}, peak error "
            f"{row['d_peak_error_per_step'] * 100:+.3f} points of %"
        )
    for rec in (summary["allocation"] or {}).values():
        print(f"  allocation: {rec['sentence']}")
    print(f"wrote {out}/")
    return EXIT_OK


def cmd_calibrate(args) -> int:
    from shockopt.config.shots import load_shots
    from shockopt.folders import atomic_dir
    from shockopt.jobs.calibrate import calibrate
    from shockopt.output import calibration

    path = Path(args.shots)
    spec, problem, shots = load_shots(path)
    out = _out(args, Path("shockopt-runs") / path.stem / "calibration")
    starts = f"{spec.starts} start{'s' * (spec.starts > 1)}"
    print(f"{path}: fitting {', '.join(spec.fit)} to {len(shots)} shots ({starts})...", flush=True)
    try:
        with _progress_shown():
            cal = calibrate(spec, problem, shots)
    except RuntimeError as e:
        raise Failure(f"{path}: the fit failed: {e}") from None
    with atomic_dir(out) as tmp:
        dom = problem.to_domain()
        s = calibration.write(tmp, cal, spec, dom, str(path), path.parent / spec.problem)
    for key, p in s["parameters"].items():
        lo, hi = p["ci95"]
        flag = "" if p["identified"] else "  (not identified)"
        interval = f"95 %: {lo:.5g} to {hi:.5g}"
        print(f"  {key}: {p['initial']:.5g} -> {p['value']:.5g} ({interval}) {p['unit']}{flag}")
    for line in s["not_identified"]:
        print(f"warning: {line}")
    if s["power_law"] is not None:
        print(f"  {s['identifiability'][0]}")
    if s["misfit"]["flagged"]:
        print(f"warning: {s['misfit']['sentence']}")
    worst = max(max(sh["nrmse_after"].values()) for sh in s["shots"])
    fit = f"residual rms {s['residual_rms'] * 100:.3g} %, worst channel nrmse {worst * 100:.2f} %"
    print(
        f"fit: {fit}, {s['elapsed_s']:.1f} s; wrote {out}/ (calibrated.yaml: the problem with "
        "the fitted values)"
    )
    return EXIT_OK


def cmd_campaign(args) -> int:
    import time

    from shockopt.config.campaign import load_campaign
    from shockopt.folders import atomic_dir
    from shockopt.jobs.campaign import FitError, judge_shot, learn
    from shockopt.jobs.campaign_plan import plan
    from shockopt.output import campaign as report

    path = Path(args.campaign)
    c = load_campaign(path)
    out = _out(args, Path("shockopt-runs") / path.stem / "campaign")
    dom = c.problem.to_domain()
    judged = [judge_shot(dom, shot) for shot in c.shots]
    for i, (m, v) in enumerate(judged):
        s = c.spec.shots[i]
        print(
            f"shot {i + 1} {c.shots[i].label}: {'met' if v.met else 'NOT MET'}: nrmse "
            f"{m['nrmse'] * 100:.2f} %, peak error {m['peak_error'] * 100:+.2f} %, time-to-peak "
            f"error {m['time_to_peak_error_s'] * 1e3:+.3f} ms ({s.impact_velocity:.2f} m/s, "
            f"batch {c.spec.batch_of(i)})" + ("" if v.met else f"; {'; '.join(v.missed)}"),
            flush=True,
        )
    t0 = time.perf_counter()
    try:
        with _progress_shown():
            learned = learn(c)
            t1 = time.perf_counter()
            planned = plan(c, learned)
    except FitError as e:
        raise Failure(f"{path}: the shots cannot be fitted: {e}") from None
    elapsed = {"learn": t1 - t0, "plan": time.perf_counter() - t1}
    with atomic_dir(out) as tmp:
        s = report.write(tmp, c, learned, judged, planned, elapsed)
    for name, v in s["machine"]["values"].items():
        unit = v["unit"]
        lo, hi = v["ci95"]
        print(f"  {name}: {v['value']:.5g} {unit} (95 %: {lo:.5g} to {hi:.5g})")
    for w in report.warnings(s):
        print(f"warning: {w}")
    for line in report.next_lines(s):
        print(line)
    for a in planned["advice"]:
        print(f"advice: {a}")
    print(f"wrote {out}/")
    return EXIT_OK


#: a plain progress line at most this often when stderr is no terminal (a log) [s]
LOG_EVERY = 2.0


def _progress_line():
    """The solve's progress on stderr: on a terminal one updating line (the stage, its
    iterations with the objective and the infeasibility, the best verified fit so far);
    else a plain line at most every LOG_EVERY seconds, and every finished stage."""
    import re
    import time

    from shockopt.progress import write_line
    from shockopt.supervise import report_status

    tty, best, last = sys.stderr.isatty(), [None], [-LOG_EVERY]

    def show(text):
        m = re.search(r"verified ([0-9.]+) %", text)
        if m:
            fit = float(m.group(1))
            best[0] = fit if best[0] is None else min(best[0], fit)
        head = f"best so far {best[0]:.2f} % | " if best[0] is not None else ""
        now = time.monotonic()
        shown = tty or bool(m) or now - last[0] >= LOG_EVERY  # a log: every 2 s
        report_status(head + text, shown)  # the supervising parent's heartbeat
        if shown:
            last[0] = now
            write_line(head + text, tty)

    return show


@contextlib.contextmanager
def _progress_shown(quiet: bool = False):
    """The job's progress (:func:`_progress_line`) within the block, nothing when
    ``quiet``; on a terminal the line gives way when the block ends."""
    from shockopt import progress
    from shockopt.supervise import report_status

    try:
        with progress.shown_by(None if quiet else _progress_line()):
            yield
    finally:
        report_status("")  # the phase is over: no heartbeat for it
    if not quiet and sys.stderr.isatty():
        print("\r\033[K", end="", file=sys.stderr, flush=True)


def _counted(what: str, of: str):
    """A job's ``progress(done, total)`` as progress lines (:func:`_progress_shown`)."""
    from shockopt import progress

    return lambda i, n: progress.say(f"{what}: {i} of {n} {of} done")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {v}")
    return v


def _allow(p):
    p.add_argument(
        "--allow-limit-violations",
        action="store_true",
        help="accept a verified run that breaks a design limit (flagged, exit 0)",
    )


class _OneLineParser(argparse.ArgumentParser):
    """argparse with one line on a usage error (naming the option and where to read
    more) instead of its usage block; exit 2 as for any bad input."""

    def error(self, message):
        print(f"error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    ap = _OneLineParser(
        prog="shockopt",
        description="Design the throttle core shaft of a hydraulic shock wave simulator.",
    )
    from shockopt.provenance import git_commit, version

    commit = git_commit()
    about = f"shockopt {version()}" + (f" (git {commit})" if commit else "")
    ap.add_argument("--version", action="version", version=about)
    sub = ap.add_subparsers(dest="command", required=True)
    _design_commands(sub)
    _study_commands(sub)
    return ap


def _design_commands(sub) -> None:
    """check, simulate, design, report."""
    p = sub.add_parser("check", help="validate a problem file, print it, check attainability")
    p.add_argument("problem", help="problem YAML file")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("simulate", help="forward-simulate the shock event for a given gap")
    p.add_argument("problem", help="problem YAML file")
    p.add_argument("--gap", help="constant gap with its unit, e.g. 1.5mm")
    p.add_argument("--schedule", help="CSV with columns time_s, gap_m")
    p.add_argument("--profile", help="CSV with columns stroke_m, gap_m [, shaft_diameter_m]")
    p.add_argument("--out", help="output folder (default shockopt-runs/<problem>/simulation)")
    _allow(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("design", help="design the gap: optimal control (default) or reverse")
    p.add_argument("problem", nargs="?", help="problem YAML file (default: the reference)")
    p.add_argument("--method", choices=("optimal", "reverse"), default="optimal")
    p.add_argument("--out", help="output folder (default shockopt-runs/<problem>/<design|reverse>)")
    p.add_argument("--quiet", action="store_true", help="no solver progress")
    p.add_argument(
        "--compare",
        metavar="PROFILE.csv",
        help="a part of yours (stroke_m, gap_m) verified beside the design",
    )
    p.add_argument(
        "--no-pdf", action="store_true", help="report.html without report.pdf (about 1 s less)"
    )
    _allow(p)
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("report", help="build a design folder's report.html/pdf again")
    p.add_argument("result_dir", help="a folder written by shockopt design")
    p.add_argument("--no-pdf", action="store_true", help="the HTML only")
    p.set_defaults(func=cmd_report)


def _study_commands(sub) -> None:
    """sweep, tolerance, calibrate, campaign."""
    p = sub.add_parser("sweep", help="run a parameter study at constant gap")
    p.add_argument("study", help="study YAML file")
    p.add_argument("--out", help="output folder (default shockopt-runs/studies/<study>)")
    jobs = "parallel workers of a local Dask cluster (default 1: no cluster)"
    p.add_argument("--jobs", type=_positive_int, default=1, help=jobs)
    p.add_argument("--scheduler", help="address of a running Dask scheduler to use instead")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("tolerance", help="Monte Carlo of a part over the tolerances: block")
    p.add_argument("problem", help="problem YAML file with a tolerances: block")
    p.add_argument(
        "--profile",
        help="the part: CSV with columns stroke_m, gap_m "
        "(default shockopt-runs/<problem>/design/profile.csv)",
    )
    p.add_argument("--samples", type=_positive_int, help="override tolerances.samples")
    p.add_argument("--seed", type=int, help="override tolerances.seed")
    p.add_argument("--workers", type=_positive_int, help="local Dask workers (default: cores)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler to use instead")
    p.add_argument("--out", help="output folder (default shockopt-runs/<problem>/tolerance)")
    p.set_defaults(func=cmd_tolerance)

    p = sub.add_parser("calibrate", help="fit model values to measured shots of known parts")
    p.add_argument("shots", help="shots YAML file (problem, fit, shots)")
    p.add_argument("--out", help="output folder (default shockopt-runs/<shots>/calibration)")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser(
        "campaign", help="judge measured shots, learn the machine, plan the next shot"
    )
    p.add_argument("campaign", help="campaign YAML file (problem, part, shots, next)")
    p.add_argument("--out", help="output folder (default shockopt-runs/<campaign>/campaign)")
    p.set_defaults(func=cmd_campaign)


def run(argv) -> int:
    """The command in this process (tests, notebooks); exceptions mapped to exit codes."""
    from shockopt.config.schema import ProblemError
    from shockopt.folders import DestinationError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ProblemError, DestinationError) as e:
        print(f"error: {_one_line(e)}", file=sys.stderr)
        return EXIT_INPUT
    except Failure as e:
        print(f"failed: {_one_line(e)}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as e:  # a disk that fills up or a folder removed under us
        print(f"failed: cannot write the result: {e}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted; the earlier result, if any, is unchanged", file=sys.stderr)
        return 130


def _one_line(err) -> str:
    """The message on one line: control characters from the input shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(err))


class _TolerantStream:
    """stdout that a closed pipe (``shockopt design | head -1``) cannot break: the
    run goes on and writes its result; further output is dropped."""

    def __init__(self, stream):
        self._s = stream
        self._dead = False

    def write(self, text):
        if not self._dead:
            try:
                return self._s.write(text)
            except BrokenPipeError:
                self._bury()
        return len(text)

    def flush(self):
        if not self._dead:
            try:
                self._s.flush()
            except BrokenPipeError:
                self._bury()

    def _bury(self):
        """Point fd 1 at /dev/null, so the interpreter's final flush cannot fail."""
        import os

        self._dead = True
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self._s.fileno())
        os.close(devnull)

    def __getattr__(self, name):
        return getattr(self._s, name)


def main(argv=None) -> int:
    """The ``shockopt`` command: supervised (Ctrl-C stops it at once, exit 130).

    With ``argv`` given (tests), the command runs in this process.
    """
    if argv is not None:
        return run(argv)
    from shockopt import early_stop

    early_stop.install()  # Ctrl-C while importing the supervisor: 130, no traceback
    from shockopt.supervise import run_supervised

    sys.stdout = _TolerantStream(sys.stdout)
    code = run_supervised(lambda: run(sys.argv[1:]))
    try:
        sys.stdout.flush()
    finally:
        sys.stdout = sys.stdout._s
    return code


if __name__ == "__main__":
    sys.exit(main())
