"""Regenerate everything under results/ that the README shows.

    python benchmarks/regenerate_results.py [--only designs calibration studies tolerance report
                                             campaign]

Runs, through the command line exactly as a user would (user runs without
``--out`` go to ``shockopt-runs/``; only this script writes the tracked ``results/``):
  shockopt design --out results/reference/design
  shockopt design problems/reference.yaml --method reverse --allow-limit-violations
      --out results/reference/reverse
  shockopt design problems/codesign.yaml --out results/codesign/design
  shockopt design problems/machine.yaml --compare results/reference/design/profile.csv
      --out results/machine/design
  shockopt design problems/robust.yaml --out results/robust/design
  shockopt design problems/yield.yaml --out results/yield/design
  python benchmarks/example_shots.py   (synthetic shots of a machine, 1 % noise)
  shockopt calibrate results/calibration/shots/shots.yaml --out results/calibration/fit
  shockopt design results/calibration/recut.yaml --out results/calibration/recut
      (the calibrated problem with design.recut_of: the reference part, cut again)
  shockopt sweep problems/studies/<study>.yaml --out results/studies/<study>
  shockopt tolerance problems/tolerance.yaml --profile results/reference/design/profile.csv
      --out results/reference/tolerance
  shockopt tolerance problems/tolerance.yaml --profile results/<robust|yield>/design/profile.csv
      --out results/<robust|yield>/tolerance
  shockopt report results/reference/design   (now with the tolerance analysis of its part)
  python benchmarks/example_campaign.py   (six shots of the synthetic hall, as planned)
  shockopt campaign results/campaign/shots/campaign.yaml --out results/campaign/plan
  python benchmarks/campaign_demo.py --seeds 0 1 2 --out results/campaign/demo.json --docs
  chromium --headless --screenshot: results/campaign/report-page.png (the campaign's report)
and renders the first page of results/reference/design/report.pdf to
results/reference/report-page1.png (poppler's pdftoppm) for the README, whose
results block it then writes from the summaries (benchmarks/readme_figures.py).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import yaml

from shockopt.cli import EXIT_NOT_MET, main

ROOT = Path(__file__).resolve().parent.parent


def run(*args):
    """A command as a user runs it; a design that misses its acceptance criteria (exit 5)
    is a result too: its folder is written and its report says DOES NOT MEET."""
    print("+ shockopt", " ".join(args), flush=True)
    code = main(list(args))
    if code == EXIT_NOT_MET:
        print(f"  (exit {code}: the design does not meet its acceptance criteria)", flush=True)
    elif code != 0:
        sys.exit(f"shockopt {' '.join(args)} failed with exit code {code}")


def designs() -> None:
    run("design", "--quiet", "--out", "results/reference/design")
    # the reverse method ignores the gap-rate limit: shown as the paper's baseline, flagged
    rev = ("--method", "reverse", "--allow-limit-violations", "--out", "results/reference/reverse")
    run("design", "problems/reference.yaml", *rev)
    run("design", "problems/codesign.yaml", "--quiet", "--out", "results/codesign/design")
    # beyond the paper: the machine's part, with the reference part verified beside it
    ref_part = ("--compare", "results/reference/design/profile.csv")
    run("design", "problems/machine.yaml", "--quiet", *ref_part, "--out", "results/machine/design")
    run("design", "problems/robust.yaml", "--quiet", "--out", "results/robust/design")
    run("design", "problems/yield.yaml", "--quiet", "--out", "results/yield/design")


def calibration() -> None:
    """From test shots to the machine: the worked example's shots, their calibration, and
    the corrected part (the shot part, the reference's, cut again for the calibrated
    machine; profile transcription, its own default: no taper limit)."""
    subprocess.run([sys.executable, "benchmarks/example_shots.py"], check=True)
    run("calibrate", "results/calibration/shots/shots.yaml", "--out", "results/calibration/fit")
    recut = Path("results/calibration/recut.yaml")
    problem = yaml.safe_load(Path("results/calibration/fit/calibrated.yaml").read_text())
    problem["name"] = "recut"
    problem.setdefault("design", {})["recut_of"] = "../reference/design/profile.csv"
    problem.setdefault("solver", {})["transcription"] = "profile"
    recut.write_text(
        "# written by benchmarks/regenerate_results.py: the calibrated machine, and the\n"
        "# second cut of the part its shots were made with\n" + yaml.safe_dump(problem)
    )
    run("design", str(recut), "--quiet", "--out", "results/calibration/recut")


def studies() -> None:
    for study in sorted((ROOT / "problems" / "studies").glob("*.yaml")):
        out = f"results/studies/{study.stem}"
        run("sweep", str(study.relative_to(ROOT)), "--jobs", "2", "--out", out)


def tolerance() -> None:
    part = ("--profile", "results/reference/design/profile.csv")
    run("tolerance", "problems/tolerance.yaml", *part, "--out", "results/reference/tolerance")
    # the robust and the yield parts under the same scatter (the README's yield table)
    for name in ("robust", "yield"):
        part = ("--profile", f"results/{name}/design/profile.csv")
        run("tolerance", "problems/tolerance.yaml", *part, "--out", f"results/{name}/tolerance")


def report() -> None:
    run("report", "results/reference/design")
    if shutil.which("pdftoppm") and Path("results/reference/design/report.pdf").is_file():
        page = ["pdftoppm", "-png", "-r", "70", "-f", "1", "-l", "1", "-singlefile"]
        subprocess.run([*page, "results/reference/design/report.pdf",
                        "results/reference/report-page1"], check=True)  # fmt: skip
    else:
        sys.exit("no report.pdf or no pdftoppm: install chromium and poppler-utils")


def campaign() -> None:
    """The test campaign: the worked example's shots and plan, and the synthetic hall fired
    by the planner, at a fixed velocity, by the chart and by the oracle (docs/campaign.md)."""
    subprocess.run([sys.executable, "benchmarks/example_campaign.py"], check=True)
    out = "results/campaign/plan"
    run("campaign", "results/campaign/shots/campaign.yaml", "--out", out)
    demo = ["--seeds", "0", "1", "2", "--out", "results/campaign/demo.json", "--docs"]
    subprocess.run([sys.executable, "benchmarks/campaign_demo.py", *demo], check=True)
    campaign_page()


def campaign_page() -> None:
    """The campaign's report as a reader sees it: Chromium's screenshot of report.html."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        sys.exit("no chromium: install it to render results/campaign/report-page.png")
    page = Path("results/campaign/plan/report.html").resolve()
    shot = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    out = Path("results/campaign/report-page.png").resolve()
    size = "--window-size=900,2400"
    cmd = [browser, *shot, size, f"--screenshot={out}", page.as_uri()]
    subprocess.run(cmd, check=True, capture_output=True)  # its D-Bus complaints are noise


#: in the order they build on each other (a later group reads an earlier one's results)
GROUPS = {
    "designs": designs,
    "calibration": calibration,
    "studies": studies,
    "tolerance": tolerance,
    "report": report,
    "campaign": campaign,
}

if __name__ == "__main__":
    import argparse
    import os

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--only",
        nargs="+",
        choices=list(GROUPS),
        help="regenerate these groups alone (default: all); the README block is always rewritten",
    )
    args = ap.parse_args()
    os.chdir(ROOT)
    for name, group in GROUPS.items():
        if args.only is None or name in args.only:
            group()
    # the README's figures of these results, written from them (tests check the block)
    subprocess.run([sys.executable, "benchmarks/readme_figures.py"], check=True)
