"""Regenerate everything under results/ that the README shows.

    python benchmarks/regenerate_results.py

Runs, through the command line exactly as a user would:
  shockopt design                                   -> results/reference/design/
  shockopt design problems/reference.yaml --method reverse -> results/reference/reverse/
  shockopt design problems/codesign.yaml            -> results/codesign/design/
  shockopt sweep problems/studies/<study>.yaml      -> results/studies/<study>/
"""

from __future__ import annotations

import sys
from pathlib import Path

from shockopt.cli import main

ROOT = Path(__file__).resolve().parent.parent


def run(*args):
    print("+ shockopt", " ".join(args), flush=True)
    code = main(list(args))
    if code != 0:
        sys.exit(f"shockopt {' '.join(args)} failed with exit code {code}")


if __name__ == "__main__":
    import os

    os.chdir(ROOT)
    run("design", "--quiet")
    run("design", "problems/reference.yaml", "--method", "reverse")
    run("design", "problems/codesign.yaml", "--quiet")
    for study in sorted((ROOT / "problems" / "studies").glob("*.yaml")):
        run("sweep", str(study.relative_to(ROOT)), "--jobs", "2")
