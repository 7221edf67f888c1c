"""Where a result comes from: the commit a regular install knows (recorded by its build),
and the input paths a result records (relative to the working folder, not a machine's
folders)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from shockopt import provenance

ROOT = Path(__file__).parent.parent


def _head() -> str | None:
    run = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    return run.stdout.strip() if run.returncode == 0 else None


def test_the_build_records_the_commit_it_was_built_from(tmp_path):
    """setup.py's build_py writes shockopt/_build.py with the checkout's HEAD (the step
    pip install . runs), so that an installed copy knows its commit."""
    head = _head()
    if head is None:
        pytest.skip("not a git checkout")
    cmd = [sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(tmp_path)]
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    built = {}
    exec((tmp_path / "shockopt" / "_build.py").read_text(), built)
    assert built["COMMIT"].split("+")[0] == head


def test_an_installed_copy_reports_the_commit_its_build_recorded(monkeypatch):
    """Outside a checkout (pip install . into site-packages) git finds no repository of
    shockopt's; the commit comes from shockopt/_build.py."""
    import types

    monkeypatch.setattr(provenance, "_checkout_commit", lambda: None)
    monkeypatch.setitem(sys.modules, "shockopt._build", types.SimpleNamespace(COMMIT="abc123"))
    assert provenance.git_commit() == "abc123"
    assert provenance.stamp(type("P", (), {"files": []})())["git_commit"] == "abc123"


def test_input_paths_are_recorded_relative_to_the_working_folder(monkeypatch):
    monkeypatch.chdir(ROOT)
    entry = provenance.file_entry((ROOT / "problems" / "reference.yaml").resolve())
    assert entry["path"] == "problems/reference.yaml" and len(entry["sha256"]) == 64
    assert provenance.shown_path("<built-in reference problem>") == "<built-in reference problem>"


def _strings(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)
    elif isinstance(value, str):
        yield value


@pytest.mark.parametrize("summary", sorted(ROOT.glob("results/**/summary.json")), ids=str)
def test_the_shipped_results_name_no_machines_folders(summary):
    """No string of a shipped summary is an absolute path (the machine that made it)."""
    absolute = [s for s in _strings(json.loads(summary.read_text())) if s.startswith("/")]
    assert not absolute, absolute[:3]
