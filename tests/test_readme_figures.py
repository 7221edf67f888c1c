"""The README's figures of the shipped results are what results/ holds: the block that
benchmarks/readme_figures.py writes from the summaries, word for word."""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).parent.parent


def _figures():
    spec = importlib.util.spec_from_file_location(
        "readme_figures", ROOT / "benchmarks" / "readme_figures.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_readme_shows_the_shipped_results():
    fig = _figures()
    shown = fig.block_of((ROOT / "README.md").read_text())
    assert shown == fig.render(ROOT), "run python benchmarks/readme_figures.py"


def test_the_block_follows_the_results(tmp_path):
    """A changed summary changes the block (the check can fail)."""
    import json
    import shutil

    fig = _figures()
    shutil.copytree(ROOT / "results", tmp_path / "results")
    f = tmp_path / "results/reference/design/summary.json"
    s = json.loads(f.read_text())
    s["verified"]["nrmse"] += 0.01
    f.write_text(json.dumps(s))
    assert fig.render(tmp_path) != fig.render(ROOT)
