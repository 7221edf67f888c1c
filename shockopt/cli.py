"""Command line: ``shockopt check | simulate | design | sweep``.

Exit codes: 0 ok, 2 bad input (one message naming the file, the key path and
what is allowed; no traceback), 3 the event could not be simulated or the
design failed / the target is unattainable.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

EXIT_OK, EXIT_INPUT, EXIT_FAILED = 0, 2, 3


class Failure(RuntimeError):
    """A run that could not produce a result (exit 3); the message says why."""


def _load(path: str | None):
    from .problem import load_problem, reference_problem

    return reference_problem() if path is None else load_problem(path)


def _gap_from_args(args, problem):
    """The gap of ``simulate``: from --gap/--schedule/--profile, else the file's."""
    from pydantic import ValidationError

    from .problem import GapSpec, ProblemError, format_error
    from .simulate import Gap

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
    raw = {"constant": args.gap} if key == "gap" else {key: str(Path(getattr(args, key)).resolve())}
    try:
        spec = GapSpec.model_validate(raw, context={"base_dir": Path(".")})
    except ValidationError as e:
        raise ProblemError(format_error(f"--{key}", e)) from None
    return Gap.from_spec(spec)


def cmd_check(args) -> int:
    from .report import describe_problem

    problem = _load(args.problem)
    print(describe_problem(problem))
    return EXIT_OK


def cmd_simulate(args) -> int:
    from .plots import force_plot
    from .results import atomic_dir, write_csv, write_json
    from .simulate import SimulationError, simulate

    problem = _load(args.problem)
    gap = _gap_from_args(args, problem)
    out = Path(args.out) if args.out else Path("results") / problem.name / "simulation"
    try:
        sim = simulate(problem, gap)
    except SimulationError as e:
        raise Failure(f"{problem.source}: the event could not be simulated: {e}") from None
    with atomic_dir(out) as tmp:
        summary = {"problem": problem.name, "gap": gap.describe(), **sim.summary}
        write_json(tmp / "summary.json", summary)
        write_csv(tmp / "trajectories.csv", sim.columns())
        force_plot(
            tmp / "force.png",
            problem.curve,
            [(f"simulation ({gap.describe()})", sim.t, sim.F_n)],
            f"{problem.name}: muzzle force, ended by {sim.summary['ended_by']}",
        )
    s = sim.summary
    print(
        f"{problem.name}: {gap.describe()}: peak {s['peak_force_N'] * 1e-6:.3f} MN at "
        f"{s['time_to_peak_s'] * 1e3:.3f} ms, duration {s['duration_s'] * 1e3:.3f} ms, "
        f"impulse {s['impulse_Ns'] * 1e-3:.3f} kN s, max stroke {s['max_stroke_m'] * 1e3:.2f} mm, "
        f"ended by {s['ended_by']}"
    )
    if s["ended_by"] == "stroke_limit":
        print(
            f"warning: the design bottoms out: the stroke reached the limit "
            f"{problem.design.stroke_limit * 1e3:g} mm at {s['duration_s'] * 1e3:.3f} ms"
        )
    print(f"wrote {out}/")
    return EXIT_OK


def cmd_design(args) -> int:
    from .design import run_design

    problem = _load(args.problem)
    return run_design(problem, method=args.method, out=args.out, quiet=args.quiet)


def cmd_sweep(args) -> int:
    from .sweep import run_sweep

    return run_sweep(args.study, out=args.out, jobs=args.jobs)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="shockopt",
        description="Design the throttle core shaft of a hydraulic shock wave simulator.",
    )
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("check", help="validate a problem file and print it with units")
    p.add_argument("problem", help="problem YAML file")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("simulate", help="forward-simulate the shock event for a given gap")
    p.add_argument("problem", help="problem YAML file")
    p.add_argument("--gap", help="constant gap, e.g. 1.5mm (SI number = metres)")
    p.add_argument("--schedule", help="CSV with columns time_s, gap_m")
    p.add_argument("--profile", help="CSV with columns stroke_m, gap_m")
    p.add_argument("--out", help="output folder (default results/<problem>/simulation)")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("design", help="design the gap: optimal control (default) or reverse")
    p.add_argument("problem", nargs="?", help="problem YAML file (default: the reference)")
    p.add_argument("--method", choices=("optimal", "reverse"), default="optimal")
    p.add_argument("--out", help="output folder (default results/<problem>/<design|reverse>)")
    p.add_argument("--quiet", action="store_true", help="no solver progress")
    p.set_defaults(func=cmd_design)

    p = sub.add_parser("sweep", help="run a parameter study at constant gap")
    p.add_argument("study", help="study YAML file")
    p.add_argument("--out", help="output folder (default results/studies/<study>)")
    p.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    p.set_defaults(func=cmd_sweep)
    return ap


def main(argv=None) -> int:
    from .problem import ProblemError

    args = build_parser().parse_args(argv)
    try:
        code = args.func(args)
    except ProblemError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_INPUT
    except Failure as e:
        print(f"failed: {e}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted; no result was written", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
