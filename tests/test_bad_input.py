"""Bad input of every class: one message naming the file and the key, exit 2, no traceback,
no earlier result lost.  A generator (hypothesis) mutates real problem files; named tests
cover each class found by the mutation corpus of the verification issue."""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from shockopt.cli import main

ROOT = Path(__file__).parent.parent
BASES = {p.stem: yaml.safe_load(p.read_text()) for p in (ROOT / "problems").glob("*.yaml")}


def run(*args) -> tuple[int, str, str]:
    """The command in this process, its output captured (usable inside hypothesis)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def assert_contract(code, err, label):
    """Exit 0 (valid), 3 (valid but unattainable) or 2 with one line naming the file."""
    assert code in (0, 2, 3), (code, err)
    assert "Traceback" not in err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1, err
        assert lines[0].startswith("error: ") and label in lines[0], err
        assert len(lines[0]) < 700, len(lines[0])


# ------------------------------------------------------------------ generated mutations
def _paths(tree, prefix=()):
    yield prefix
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, (*prefix, k))


NASTY_TEXT = st.one_of(
    st.text(max_size=20),
    st.sampled_from(["1.2.3 mm", "1.5 mm)", "1 mm^", "mm 3", "(", "1e999 m", "-0 mm", "nan"]),
    st.builds(
        lambda n, u, junk: f"{n} {u}{junk}",
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from(["mm", "m/s", "kg", "N/m", "Pa*s^0.9", "ms", "MPa", "furlong", ""]),
        st.sampled_from(["", ")", "^", "**", " 3", "/", "*", "(", ".5"]),
    ),
)
VALUES = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(min_value=-(10**400), max_value=10**400),
        st.floats(allow_nan=True, allow_infinity=True),
        NASTY_TEXT,
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=6,
)


@st.composite
def mutated_problem(draw):
    doc = json.loads(json.dumps(BASES[draw(st.sampled_from(sorted(BASES)))]))
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(list(_paths(doc))[1:] or [()]))
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        if not isinstance(parent, dict) or not path:
            continue
        action = draw(st.sampled_from(["replace", "delete", "add", "rename"]))
        key = path[-1]
        if action == "replace":
            parent[key] = draw(VALUES)
        elif action == "delete":
            del parent[key]
        elif action == "add":
            parent[draw(st.text(min_size=1, max_size=10))] = draw(VALUES)
        else:
            parent[key + draw(st.sampled_from(["_", "s", "X"]))] = parent.pop(key)
    return doc


@settings(
    max_examples=120,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(doc=mutated_problem())
def test_mutated_problem_files_keep_the_contract(doc):
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "mutant.yaml"
        f.write_text(yaml.safe_dump(doc, allow_unicode=True))
        code, _, err = run("check", f)
    assert_contract(code, err, str(f))


@st.composite
def mutated_bytes(draw):
    text = ROOT / "problems" / draw(st.sampled_from(["reference.yaml", "codesign.yaml"]))
    data = bytearray(text.read_bytes())
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(data)))
        op = draw(st.sampled_from(["insert", "delete", "flip", "truncate"]))
        if op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=4))
        elif op == "delete":
            del data[i : i + draw(st.integers(1, 20))]
        elif op == "flip" and i < len(data):
            data[i] = draw(st.integers(0, 255))
        else:
            del data[i:]
    return bytes(data)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=mutated_bytes())
def test_byte_level_mutations_keep_the_contract(data):
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "bytes.yaml"
        f.write_bytes(data)
        code, _, err = run("check", f)
    assert_contract(code, err, str(f))


@st.composite
def mutated_csv(draw):
    rows = ["time_s,force_N"] + [f"{i * 1e-4:.6g},{1e6 * np.sin(i / 10):.6g}" for i in range(30)]
    for _ in range(draw(st.integers(1, 3))):
        i = draw(st.integers(0, len(rows) - 1))
        rows[i] = draw(
            st.one_of(
                st.text(max_size=15),
                st.sampled_from(["", "1,2,3", "nan,1", "1e999,2", ",", "t,F", "0,-5", "1;2"]),
            )
        )
    return "\n".join(rows)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(content=mutated_csv())
def test_mutated_target_csv_is_named_in_the_message(content):
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "target.csv").write_text(content)
        f = Path(d) / "p.yaml"
        f.write_text("target: {kind: csv, file: target.csv}\n")
        code, _, err = run("check", f)
    assert_contract(code, err, str(f))
    if code == 2:
        assert "target.file" in err and "target.csv" in err


# ------------------------------------------------------------------------ named classes
def _file(tmp_path, text, name="p.yaml", mode="w"):
    f = tmp_path / name
    f.write_bytes(text) if isinstance(text, bytes) else f.write_text(text)
    return f


@pytest.mark.parametrize(
    "data,expect",
    [
        ("model:\n  friction: 10500 N  # reibung, Grö\u00dfe\n".encode("latin-1"), "not UTF-8"),
        ("model: {friction: 1 N}\n".encode("utf-16"), "not UTF-8"),
        (bytes(range(256)) * 4, "not UTF-8"),
        (b"model: {friction: 1 N}\x00\n", "NUL"),
    ],
    ids=["latin-1", "utf-16", "binary", "nul"],
)
def test_files_that_are_not_utf8_text(tmp_path, data, expect):
    f = _file(tmp_path, data)
    code, _, err = run("check", f)
    assert code == 2 and str(f) in err and expect in err


def test_utf8_with_bom_and_non_ascii_comments_is_fine(tmp_path):
    f = _file(tmp_path, "\ufeff# Gr\u00f6\u00dfe: \u00b5m\nmodel: {friction: 10500 N}\n")
    assert run("check", f)[0] == 0


@pytest.mark.parametrize("shape", ["flow", "block"])
def test_yaml_nested_thousands_deep(tmp_path, shape):
    deep = (
        "[" * 5000 + "]" * 5000
        if shape == "flow"
        else "".join(" " * i + "a:\n" for i in range(3000))
    )
    f = _file(tmp_path, "model: " + deep + "\n" if shape == "flow" else deep)
    code, _, err = run("check", f)
    assert_contract(code, err, str(f))
    assert code == 2 and ("nested" in err or "not valid YAML" in err)


def test_alias_bomb_gives_a_short_message(tmp_path):
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for x, y in zip("bcdefghi", "abcdefgh", strict=True):
        lines.append(f"{x}: &{x} [{', '.join(['*' + y] * 9)}]")
    f = _file(tmp_path, "\n".join(lines) + "\nmodel: {friction: *i}\n")
    code, _, err = run("check", f)
    assert code == 2 and "aliases" in err and len(err) < 400


def test_duplicate_keys_are_refused_with_both_lines(tmp_path):
    f = _file(tmp_path, "model:\n  friction: 1 N\n  friction: 2 N\n")
    code, _, err = run("check", f)
    assert code == 2 and "duplicate key 'friction'" in err and "line 2" in err


@pytest.mark.parametrize("key", ["model.impact_velocity", "solver.intervals"])
def test_integers_too_large_for_a_float(tmp_path, key):
    block, name = key.split(".")
    f = _file(tmp_path, f"{block}:\n  {name}: {'9' * 400}\n")
    code, _, err = run("check", f)
    assert code == 2 and key in err and len(err) < 700


@pytest.mark.parametrize(
    "text", ["1.5 mm)", "1.2.3 mm", "15 m/s^", "mm 15", "15 m/s 3", "(15 m/s", "15 m//s"]
)
def test_malformed_unit_strings(tmp_path, text):
    f = _file(tmp_path, f'model:\n  impact_velocity: "{text}"\n')
    code, _, err = run("check", f)
    assert code == 2 and "model.impact_velocity" in err and "quantity" in err


@pytest.mark.parametrize(
    "doc,key",
    [
        ("solver: {degree: true}", "solver.degree"),
        ("solver: {continuation: 1}", "solver.continuation"),
        ("solver: {tol: false}", "solver.tol"),
        ("model: {impact_velocity: true}", "model.impact_velocity"),
        ("solver: {ipopt: {warm_start_init_point: true}}", "solver.ipopt"),
    ],
)
def test_booleans_are_not_numbers(tmp_path, doc, key):
    code, _, err = run("check", _file(tmp_path, doc + "\n"))
    assert code == 2 and key in err


@pytest.mark.parametrize(
    "doc,key,why",
    [
        (
            "design: {end_time: free, end_time_bounds: [12 ms, 8 ms]}",
            "design.end_time_bounds",
            "shortest < longest",
        ),
        (
            "design: {free: {moving_mass: {min: 100 kg, max: 7000 kg}}}",
            "design.free.moving_mass.max",
            "fixed_mass",
        ),
        (
            "design: {free: {pad_stiffness: {min: 0 N/m, max: 1e9 N/m}}}",
            "design.free.pad_stiffness.min",
            "greater than 0",
        ),
        (
            "design: {free: {land_length: {min: 0 mm, max: 200 mm}}}",
            "design.free.land_length.min",
            "greater than 0",
        ),
        ("design: {gap_max: 200 mm}", "design.gap_max", "orifice bore"),
        ("gap: 160 mm", "gap.constant", "orifice bore"),
    ],
)
def test_impossible_bounds_and_geometry(tmp_path, doc, key, why):
    code, _, err = run("check", _file(tmp_path, doc + "\n"))
    assert code == 2 and key in err and why in err, err


@pytest.mark.parametrize(
    "opts,why",
    [
        ("{max_iterations: 10}", "not an IPOPT option"),
        ("{mu_strategy: sometimes}", "Allowed: monotone, adaptive"),
        ("{tol: -1.0}", "Allowed range"),
        ("{max_iter: many}", "wrong type"),
    ],
)
def test_ipopt_options_are_checked_by_check(tmp_path, opts, why):
    code, _, err = run("check", _file(tmp_path, f"solver:\n  ipopt: {opts}\n"))
    assert code == 2 and "solver.ipopt." in err and why in err, err


def test_valid_ipopt_options_pass(tmp_path):
    f = _file(tmp_path, "solver:\n  ipopt: {mu_strategy: monotone, mu_init: 1.0e-3}\n")
    assert run("check", f)[0] == 0


def test_csv_errors_name_the_csv_file(tmp_path):
    (tmp_path / "target.csv").write_bytes("time_s,force_N\n0,0\n1e-3,\xe9\n".encode("latin-1"))
    code, _, err = run("check", _file(tmp_path, "target: {kind: csv, file: target.csv}\n"))
    assert code == 2 and "target.csv" in err and "not UTF-8" in err and "target.file" in err


@pytest.mark.parametrize("name", ["../escape", "a/b", "..", ".hidden", "x" * 100])
def test_problem_name_cannot_leave_the_results_folder(tmp_path, name):
    code, _, err = run("check", _file(tmp_path, f'name: "{name}"\n'))
    assert code == 2 and "name" in err


def test_output_step_that_would_hang(tmp_path):
    code, _, err = run("check", _file(tmp_path, "simulation: {output_step: 1 ns}\n"))
    assert code == 2 and "simulation.output_step" in err


@pytest.mark.parametrize("jobs", ["0", "-3", "two"])
def test_jobs_must_be_positive(jobs, capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", str(ROOT / "problems/studies/gap_width.yaml"), "--jobs", jobs])
    assert e.value.code == 2 and "--jobs" in capsys.readouterr().err


def test_unitless_gap_on_the_command_line_is_refused(tmp_path):
    code, _, err = run("simulate", ROOT / "problems/reference.yaml", "--gap", "1.5", "--out",
                       tmp_path / "o")  # fmt: skip
    assert code == 2 and "--gap" in err and "unit" in err and not (tmp_path / "o").exists()


def test_gap_wider_than_the_bore_on_the_command_line(tmp_path):
    code, _, err = run(
        "simulate", ROOT / "problems/reference.yaml", "--gap", "200 mm", "--out", tmp_path / "o"
    )
    assert code == 2 and "--gap" in err and "orifice bore" in err


def test_out_that_is_a_file_or_below_a_file(tmp_path):
    f = tmp_path / "afile"
    f.write_text("precious")
    for out in (f, f / "below"):
        code, _, err = run("simulate", ROOT / "problems/reference.yaml", "--gap", "1.2mm",
                           "--out", out)  # fmt: skip
        assert code == 2 and "--out" in err and "Traceback" not in err
    assert f.read_text() == "precious"


def test_unwritable_destination_is_refused_before_any_work(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    if subprocess.run(["chattr", "+i", str(ro)], capture_output=True).returncode != 0:
        ro.chmod(0o555)  # not root: the permission bits are enough
    try:
        with tempfile.TemporaryDirectory(dir=ro):
            pytest.skip("cannot make a folder unwritable here")
    except OSError:
        pass
    try:
        code, out, err = run("design", "--out", ro / "d")
        assert code == 2 and "--out" in err and "cannot write" in err
        assert "solving" not in out  # checked before the solve
    finally:
        subprocess.run(["chattr", "-i", str(ro)], capture_output=True)
        ro.chmod(0o755)


def test_result_folders_get_the_umask_permissions(tmp_path):
    out = tmp_path / "sim"
    old = os.umask(0o022)
    try:
        assert (
            run("simulate", ROOT / "problems/reference.yaml", "--gap", "1.2mm", "--out", out)[0]
            == 0
        )
    finally:
        os.umask(old)
    assert (out.stat().st_mode & 0o777) == 0o755


def test_broken_pipe_is_not_a_traceback_and_the_result_is_written(tmp_path):
    out = tmp_path / "sim"
    cmd = (
        f"{sys.executable} -c 'import sys; from shockopt.cli import main; sys.exit(main())' "
        f"simulate {ROOT / 'problems/reference.yaml'} --gap 1.2mm --out {out} | head -c 10"
    )
    proc = subprocess.run(["bash", "-c", f"set -o pipefail; {cmd}"], capture_output=True,
                          text=True)  # fmt: skip
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr, proc.stderr
    assert proc.returncode == 0 and (out / "summary.json").exists()


def test_check_runs_the_attainability_checks(tmp_path):
    code, out, err = run("check", _file(tmp_path, "target: {kind: breech, peak: 19 MN}\n"))
    assert code == 3 and "impulse: FAILS" in out and "to change:" in out and "unattainable" in err
    code, out, _ = run("check", ROOT / "problems/reference.yaml")
    assert code == 0 and "impulse: ok" in out and "rise: ok" in out


STUDY = yaml.safe_load((ROOT / "problems/studies/gap_width.yaml").read_text())


@st.composite
def mutated_study(draw):
    doc = json.loads(json.dumps(STUDY))
    doc["base"] = str(ROOT / "problems" / "reference.yaml")
    doc["vary"] = {"gap": ["1.0 mm", "1.3 mm"]}  # short, so valid mutants run quickly
    key = draw(st.sampled_from(["name", "base", "gap", "vary", "description", "extra"]))
    action = draw(st.sampled_from(["replace", "delete", "vary_key", "vary_values"]))
    if action == "replace":
        doc[key] = draw(VALUES)
    elif action == "delete":
        doc.pop(key, None)
    elif action == "vary_key":
        doc["vary"] = {draw(st.text(max_size=12)): ["1.0 mm", "1.3 mm"]}
    else:
        doc["vary"] = {"gap": draw(st.lists(VALUES, max_size=3))}
    return doc


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=mutated_study())
def test_mutated_study_files_keep_the_contract(doc):
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "study.yaml"
        f.write_text(yaml.safe_dump(doc, allow_unicode=True))
        code, _, err = run("sweep", f, "--out", Path(d) / "out")
    assert_contract(code, err, str(f))


ARGS = st.lists(
    st.one_of(
        st.sampled_from(["--gap", "--profile", "--schedule", "--out", "--jobs", "--quiet", "-x"]),
        st.sampled_from(["1.2mm", "1.5", "-1 mm", "1.5 mm)", "nan mm", "/dev/null", ".", ""]),
        st.text(max_size=10),
    ),
    max_size=4,
)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(args=ARGS)
@example(args=["--profile", "\x00"])  # found by hypothesis: was a ValueError traceback
@example(args=["--out", "a/\x00"])
def test_mutated_simulate_command_lines_keep_the_contract(args):
    """Bad options get argparse's usage error (exit 2) or one message; never a traceback."""
    with tempfile.TemporaryDirectory() as d:
        argv = ["simulate", str(ROOT / "problems/reference.yaml"), "--out", str(Path(d) / "o")]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv + args)
            except SystemExit as e:  # argparse: usage line and its error line
                code = e.code
                assert code == 2 and "error:" in err.getvalue()
    assert code in (0, 2, 3, 4), err.getvalue()
    assert "Traceback" not in err.getvalue()


# ------------------------------------------------------------- physical ranges (generated)
@settings(max_examples=25, deadline=None)
@given(
    value=st.floats(min_value=100.001, max_value=1e300, allow_nan=False),
    unit=st.sampled_from(["m/s", "km/s", "km/h"]),
)
def test_an_impact_velocity_beyond_any_launcher_is_refused(value, unit):
    """Any impact velocity above 100 m/s (in any unit): one message naming the key and
    the bound, exit 2, before anything is simulated."""
    factor = {"m/s": 1.0, "km/s": 1e3, "km/h": 1 / 3.6}[unit]
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "fast.yaml"
        f.write_text(f"name: fast\nmodel:\n  impact_velocity: {value / factor!r} {unit}\n")
        for cmd in ("check", "simulate"):
            code, _, err = run(cmd, f, *(["--gap", "1 mm"] if cmd == "simulate" else []))
            assert_contract(code, err, str(f))
            assert code == 2 and "model.impact_velocity" in err and "100" in err, err


@settings(max_examples=25, deadline=None)
@given(
    value=st.floats(min_value=1e-15, max_value=0.999e-6),
    unit=st.sampled_from(["m", "mm", "um", "nm"]),
)
def test_a_gap_below_a_micrometre_is_refused_at_once(value, unit):
    """A constant gap under 1 um, in the file or on the command line: exit 2 naming the
    key, instead of a simulation of a locked damper that runs for minutes."""
    factor = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9}[unit]
    text = f"{value / factor!r} {unit}"
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "tight.yaml"
        f.write_text(f"name: tight\ngap: {text}\n")
        code, _, err = run("simulate", f)
        assert_contract(code, err, str(f))
        assert code == 2 and "gap.constant" in err, err
        code, _, err = run("simulate", ROOT / "problems/reference.yaml", "--gap", text)
        assert code == 2 and "--gap" in err, err


@settings(max_examples=15, deadline=None)
@given(depth=st.integers(4, 9), fan=st.integers(6, 12))
def test_an_alias_bomb_of_any_shape_is_refused_naming_the_file(depth, fan):
    """Nested anchors that expand to more than 100000 values, of any depth and fan-out:
    refused, the file named, at once."""
    if fan**depth <= 100_000:
        depth = 8
    lines = [f"a0: &a0 [{', '.join(['1'] * fan)}]"]
    for i in range(1, depth):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * fan)}]")
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "bomb.yaml"
        f.write_text("\n".join(lines) + f"\nmodel: {{friction: *a{depth - 1}}}\n")
        code, _, err = run("check", f)
        assert_contract(code, err, str(f))
        assert code == 2 and "refused" in err and "aliases" in err, err
