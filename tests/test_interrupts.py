"""Ctrl-C and kills with real signals on the real command: stop within a second, exit 130
(143 for SIGTERM), leave the earlier result as it was, leave no process and no temporary
folder behind."""

from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent


def snapshot(folder: Path) -> dict:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def earlier(tmp_path):
    """An earlier result in place: the folder a new run would replace."""
    out = tmp_path / "runs" / "design"
    out.mkdir(parents=True)
    (out / "summary.json").write_text(
        '{"status": "converged", "earlier": true, "provenance": {}}\n'
    )
    (out / "profile.csv").write_text("stroke_m,gap_m\n0,1e-3\n0.1,1e-3\n")
    return out


@pytest.fixture
def long_problem(tmp_path):
    f = tmp_path / "long.yaml"
    f.write_text("name: long\nsolver: {intervals: 400}\n")  # IPOPT runs for tens of seconds
    return f


def _as_from_a_terminal() -> None:
    """SIGINT delivered, as to a command typed at a terminal, even when pytest itself was
    started in the background of a script (which ignores SIGINT, and the command keeps
    an ignored SIGINT ignored: ``shockopt.early_stop``)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "shockopt", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_as_from_a_terminal,
    )


def processes_mentioning(text: str) -> list[str]:
    ps = subprocess.run(["ps", "-eo", "pid,stat,args"], capture_output=True, text=True).stdout
    return [line for line in ps.splitlines()[1:] if text in line and " Z" not in line[:12]]


def interrupt_after(proc, delay, sig=signal.SIGINT):
    time.sleep(delay)
    assert proc.poll() is None, "the run ended before the signal"
    t0 = time.monotonic()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=10)
    return time.monotonic() - t0, out, err


def leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("delay", [0.15, 0.8, 2.5], ids=["imports", "building", "ipopt"])
def test_ctrl_c_stops_within_a_second_and_keeps_the_earlier_result(earlier, long_problem, delay):
    before = snapshot(earlier)
    proc = start("design", long_problem, "--out", earlier)
    elapsed, _, err = interrupt_after(proc, delay)
    assert proc.returncode == 130, err
    assert elapsed < 1.0, elapsed
    assert "interrupted" in err and "Traceback" not in err
    assert snapshot(earlier) == before
    assert leftovers(earlier.parent) == [] and not Path(str(earlier) + "-failed").exists()
    assert processes_mentioning(str(earlier)) == []


def test_sigterm_stops_too(earlier, long_problem):
    before = snapshot(earlier)
    proc = start("design", long_problem, "--out", earlier)
    elapsed, _, err = interrupt_after(proc, 1.5, signal.SIGTERM)
    assert proc.returncode == 143 and elapsed < 1.0
    assert snapshot(earlier) == before and processes_mentioning(str(earlier)) == []


def dask_workers(proc) -> set[int]:
    """The Dask workers of the command ``proc``: its descendants that are
    multiprocessing's spawned children (only its own: with the suite on several cores,
    another test's cluster may run beside it)."""
    import psutil

    try:
        kids = psutil.Process(proc.pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return set()
    out = set()
    for p in kids:
        try:
            cmd = " ".join(p.cmdline())
        except psutil.Error:
            continue
        if "spawn_main" in cmd or "resource_tracker" in cmd:
            out.add(p.pid)
    return out


def workers_appear(proc, timeout: float = 30.0) -> set[int]:
    """The command's Dask workers once two have started within ``timeout`` (empty if
    not: the command's imports and the cluster's start take 2-4 s, more on a loaded
    machine, so a fixed wait missed them there)."""
    deadline = time.monotonic() + timeout
    while len(found := dask_workers(proc)) < 2:
        if time.monotonic() > deadline:
            return set()
        time.sleep(0.05)
    return found


def alive(pids: set[int]) -> set[int]:
    """Those of the processes that still run (a zombie has ended)."""
    import psutil

    out = set()
    for pid in pids:
        try:
            if psutil.Process(pid).status() != psutil.STATUS_ZOMBIE:
                out.add(pid)
        except psutil.NoSuchProcess:
            pass
    return out


def test_ctrl_c_during_a_parallel_sweep_leaves_no_worker(tmp_path):
    gaps = ", ".join(f"{0.8 + 0.8 * i / 2999:.5f} mm" for i in range(3000))
    study = tmp_path / "many.yaml"
    study.write_text(
        f"name: many\nbase: {ROOT / 'problems/reference.yaml'}\nvary:\n  gap: [{gaps}]\n"
    )
    out = tmp_path / "sweep"
    proc = start("sweep", study, "--jobs", "2", "--out", out)
    try:
        workers = workers_appear(proc)
        assert workers  # its cluster runs
        elapsed, _, err = interrupt_after(proc, 0.0)
    finally:  # a failed check leaves no process behind (nor a warning in the next test)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate(timeout=10)
    assert proc.returncode == 130 and elapsed < 1.0, err
    assert not out.exists() and leftovers(tmp_path) == []
    deadline = time.monotonic() + 3.0
    while alive(workers):
        assert time.monotonic() < deadline, alive(workers)
        time.sleep(0.1)


def test_killing_the_command_kills_its_worker(earlier, long_problem):
    """kill -9 of the supervising process: the child dies with it (PR_SET_PDEATHSIG)."""
    before = snapshot(earlier)
    proc = start("design", long_problem, "--out", earlier)
    time.sleep(2.0)
    proc.kill()
    proc.communicate(timeout=10)
    deadline = time.monotonic() + 2.0
    while processes_mentioning(str(earlier)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert processes_mentioning(str(earlier)) == []
    assert snapshot(earlier) == before


def kill_when(proc, folder: Path, written: str | None = None, after: float | None = None):
    """SIGKILL of the whole run after ``after`` seconds, before it writes anything; or
    when its temporary result folder next to ``folder`` holds the file ``written`` (None:
    as soon as that folder appears).  Killed whatever a check says (a run left alive
    would leave its pipes to warn in a later test)."""
    t0 = time.monotonic()
    try:
        while True:
            assert proc.poll() is None, "the run ended before the moment"
            assert time.monotonic() - t0 < 60, "the moment never came"
            tmp = [p for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}.tmp-")]
            if after is not None and time.monotonic() - t0 >= after:
                assert tmp == [], "the run was already writing"
                break
            if after is None and tmp and (written is None or (tmp[0] / written).exists()):
                break
            time.sleep(0.002)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)  # the supervisor ...
        proc.communicate(timeout=10)
        time.sleep(0.1)  # ... and its child, by PR_SET_PDEATHSIG


@pytest.mark.parametrize(
    "written, after",
    [
        (None, 1.5),  # solving
        (None, None),  # its temporary folder appears
        ("trajectories.csv", None),  # the CSVs written, the plots being drawn
        ("report.html", None),  # headless Chromium prints the PDF
    ],
    ids=["solving", "writing-begins", "plots", "pdf"],
)
def test_a_kill_at_any_moment_leaves_a_whole_result(earlier, long_problem, written, after):
    """SIGKILL of the whole run at moments of a real reference design found by what it
    has written (not by the clock, which differs by machine): while it solves, as its
    temporary folder appears, while it draws, while Chromium prints.  The folder is the
    earlier result, file for file; the next run removes what the killed one left.  While
    it solves: the 400-interval problem (tens of seconds), since the reference itself
    solves in about a second and was once writing at the moment."""
    before = snapshot(earlier)
    proc = start("design", *([long_problem] if after is not None else []), "--out", earlier)
    kill_when(proc, earlier, written, after)
    assert earlier.is_dir() and snapshot(earlier) == before
    # the next run into the same place cleans up what the killed run left
    sim = start("simulate", ROOT / "problems/reference.yaml", "--gap", "1.2mm", "--out", earlier)
    _, err = sim.communicate(timeout=60)
    assert sim.returncode == 0, err
    assert leftovers(earlier.parent) == []


def test_leftovers_of_a_dead_run_are_cleaned_and_a_lost_result_restored(tmp_path):
    """A kill between the two fallback renames (no RENAME_EXCHANGE) leaves the result
    only as .<name>.old-<pid>-*: the next run restores it before it starts its own."""
    dead = subprocess.Popen(["true"])
    dead.wait()
    out = tmp_path / "sim"
    old = tmp_path / f".sim.old-{dead.pid}-0"
    old.mkdir()
    (old / "summary.json").write_text("{}")
    stale = tmp_path / f".sim.tmp-{dead.pid}-abc"
    stale.mkdir()
    from shockopt.folders import clean_leftovers

    clean_leftovers(out)
    assert (out / "summary.json").read_text() == "{}" and not stale.exists() and not old.exists()


def test_ctrl_c_during_a_tolerance_analysis_stops_its_dask_cluster(tmp_path):
    """Ctrl-C while the local Dask cluster simulates: exit 130 within a second, the
    earlier result as it was, no process of the cluster left."""
    f = tmp_path / "tol.yaml"
    f.write_text("name: tol\ntolerances:\n  samples: 20000\n  inputs:\n"
                 "    consistency: {rel_std: 5 %}\n")  # fmt: skip
    out = tmp_path / "tolerance"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true, "provenance": {}}\n')
    earlier = snapshot(out)
    profile = ROOT / "results" / "reference" / "design" / "profile.csv"
    proc = start("tolerance", f, "--profile", profile, "--out", out, "--workers", "2")
    try:
        workers = workers_appear(proc)
        assert workers  # the cluster runs
        time.sleep(0.5)  # and simulates
        elapsed, _, err = interrupt_after(proc, 0.0)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate(timeout=10)
    assert proc.returncode == 130 and elapsed < 1.0, err
    assert snapshot(out) == earlier and leftovers(tmp_path) == []
    deadline = time.monotonic() + 3.0
    while alive(workers):
        assert time.monotonic() < deadline, alive(workers)
        time.sleep(0.1)


def test_ctrl_c_while_chromium_prints_the_report_leaves_the_folder_and_no_browser(tmp_path):
    """``shockopt report`` of a copy of the shipped reference design, interrupted while
    headless Chromium prints the PDF: exit 130 within a second, the folder as it was, no
    browser process left (it runs in the command's worker's process group)."""
    import shutil

    from shockopt.output.pdf import browser

    if browser() is None:
        pytest.skip("Chromium is not installed (Debian: apt-get install chromium)")
    import psutil

    def browsers():  # psutil: ps cuts long command lines
        return [p for p in psutil.process_iter(["cmdline"])
                if "shockopt-chromium-" in " ".join(p.info["cmdline"] or [])]  # fmt: skip

    folder = tmp_path / "design"
    shutil.copytree(ROOT / "results" / "reference" / "design", folder)
    before = snapshot(folder)
    proc = start("report", folder)
    deadline = time.monotonic() + 20
    while not browsers() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert browsers(), "Chromium never started"
    elapsed, _, err = interrupt_after(proc, 0.1)
    assert proc.returncode == 130 and elapsed < 1.0, (elapsed, err)
    assert snapshot(folder) == before and leftovers(tmp_path) == []
    time.sleep(0.5)
    assert browsers() == []
