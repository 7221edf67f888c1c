"""Nothing a user put in a folder is lost: ``--out`` against every kind of destination.

A generator (hypothesis) builds the destination (new, empty, the user's, one shockopt
wrote, one shockopt wrote where the user then added a file, '.', '..', a symbolic link
to each, a path through a file) with the user's files of random names and bytes, runs
a real command into it, and checks the contract: the user's files are byte-identical
afterwards, a refused destination gets one line naming ``--out`` and exit 2, an
accepted one holds the whole result and its record, and no temporary folder is left."""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shockopt.cli import main
from shockopt.folders import RECORD

ROOT = Path(__file__).parent.parent
PROBLEM = ROOT / "problems" / "reference.yaml"
KINDS = ("new", "empty", "foreign", "shockopt", "shockopt+user", "dot", "dotdot",
         "link-foreign", "link-empty", "link-shockopt", "through-file")  # fmt: skip
REFUSED = {"foreign", "shockopt+user", "dot", "dotdot", "link-foreign", "through-file"}

NAMES = st.text(
    st.characters(codec="utf-8", exclude_characters="/\\\0", exclude_categories=("Cs", "Cc")),
    min_size=1,
    max_size=12,
).filter(lambda n: n not in (".", "..") and not n.startswith(".") and len(n.encode()) < 200)
USER_FILES = st.dictionaries(NAMES, st.binary(max_size=64), min_size=1, max_size=3)


def run(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def simulate_into(out) -> tuple[int, str, str]:
    return run("simulate", PROBLEM, "--gap", "1.2 mm", "--out", out)


def snapshot(folder: Path) -> dict:
    """Every file below ``folder`` (links not followed) with its bytes."""
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_file() and not p.is_symlink():
            out[p.relative_to(folder).as_posix()] = p.read_bytes()
    return out


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> Path:
    """A folder shockopt wrote (simulate's result), copied for each example."""
    folder = tmp_path_factory.mktemp("written") / "sim"
    code, _, err = simulate_into(folder)
    assert code == 0, err
    return folder


def build(kind: str, base: Path, files: dict, written: Path) -> tuple[Path, Path]:
    """(the --out value, the user's folder whose files must survive)."""
    import shutil

    user = base / "user"
    user.mkdir()
    for name, data in files.items():
        (user / name).write_bytes(data)
    target = base / "out"
    if kind == "empty":
        target.mkdir()
    elif kind == "foreign":
        target = user
    elif kind in ("shockopt", "shockopt+user"):
        shutil.copytree(written, target)
        if kind == "shockopt+user":
            for name, data in files.items():
                (target / name).write_bytes(data)
            user = target
    elif kind == "dot":
        target = Path(".")
    elif kind == "dotdot":
        target = Path("..")
    elif kind.startswith("link-"):
        real = {"foreign": user, "empty": base / "empty", "shockopt": base / "copy"}[kind[5:]]
        if kind == "link-empty":
            real.mkdir()
        if kind == "link-shockopt":
            shutil.copytree(written, real)
        target.symlink_to(real, target_is_directory=True)
    elif kind == "through-file":
        (base / "afile").write_text("the user's file\n")
        target = base / "afile" / "out"
    return target, user


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(kind=st.sampled_from(KINDS), files=USER_FILES)
def test_out_never_loses_a_users_file(tmp_path_factory, written, kind, files):
    base = tmp_path_factory.mktemp("case")
    target, user = build(kind, base, files, written)
    before_user = snapshot(user)
    before_base = snapshot(base)
    cwd = os.getcwd()
    # '.' and '..' are relative to the working folder: the user's
    os.chdir(user if kind in ("dot", "dotdot") else base)
    try:
        code, _, err = simulate_into(target)
    finally:
        os.chdir(cwd)
    assert "Traceback" not in err
    after_user = snapshot(user)
    for name, data in before_user.items():  # byte-identical, whatever happened
        assert after_user.get(name) == data, (kind, name)
    if kind in REFUSED:
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and "--out" in lines[0], (kind, err)
        assert snapshot(base) == before_base  # nothing written anywhere
    else:
        assert code == 0, (kind, err)
        final = target.resolve()
        record = json.loads((final / RECORD).read_text())
        assert "summary.json" in record["files"] and (final / "summary.json").is_file()
        if kind.startswith("link-"):
            assert target.is_symlink()  # the link stays, its folder has the result
    leftovers = [p for p in base.rglob(".*") if ".tmp-" in p.name or ".old-" in p.name]
    assert not leftovers


def test_report_keeps_the_users_files_in_a_design_folder(tmp_path, written):
    """``shockopt report DIR`` rebuilds a folder in place: a file the user put there is
    carried over, and the record does not claim it (a later --out still refuses)."""
    import shutil

    folder = tmp_path / "design"
    shutil.copytree(ROOT / "results" / "reference" / "design", folder)
    (folder / "notes.txt").write_text("pad batch 7, oil 35 C\n")
    code, _, err = run("report", folder, "--no-pdf")
    assert code == 0, err
    assert (folder / "notes.txt").read_text() == "pad batch 7, oil 35 C\n"
    assert "notes.txt" not in json.loads((folder / RECORD).read_text())["files"]
    code, _, err = simulate_into(folder)
    assert code == 2 and "notes.txt" in err and (folder / "notes.txt").is_file()


def test_out_dot_is_refused_before_any_work(tmp_path, monkeypatch):
    """``--out .`` used to solve for minutes, then crash with a traceback."""
    monkeypatch.chdir(tmp_path)
    code, out, err = run("design", "--out", ".")
    assert code == 2 and err.startswith("error: --out") and "working folder" in err
    assert out == "" and list(tmp_path.iterdir()) == []
