"""The documentation: it builds with mkdocs --strict (every link and every API page
resolves), the solver decisions give one entry per knob of the policy, and the README
stays a newcomer's page."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from shockopt.optimal.policy import SolvePolicy

ROOT = Path(__file__).resolve().parent.parent


def test_the_documentation_builds_strict(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "site" / "solver-decisions" / "index.html").is_file()
    api = (tmp_path / "site" / "api" / "index.html").read_text(encoding="utf-8")
    assert "SolvePolicy" in api and "load_problem" in api


def test_every_knob_of_the_policy_has_its_decision():
    """docs/solver-decisions.md: a heading naming each knob with its default value
    (``### `name` = value``, several knobs of one decision in one heading)."""
    text = (ROOT / "docs" / "solver-decisions.md").read_text(encoding="utf-8")
    given = {}
    for head in (h for h in text.splitlines() if h.startswith("### ")):
        for name, value in re.findall(r"`(\w+)` = (\([^)]*\)|[\w.+-]+)", head):
            given[name] = value
    for name, default, _, _ in SolvePolicy.knobs():
        assert name in given, f"no entry for {name}"
        value = given[name]
        if isinstance(default, bool):
            assert value == str(default).lower(), name
        elif isinstance(default, tuple):
            assert tuple(float(v) for v in value.strip("()").split(",")) == default, name
        else:
            assert float(value) == default, (name, value, default)


def test_the_readme_is_a_newcomers_page():
    """At most about 300 lines, the two commands, and every docs page it names exists."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    assert text.count("```bash") >= 2
    for page in re.findall(r"`(docs/[\w./-]+\.md)`", text):
        assert (ROOT / page).is_file(), page
