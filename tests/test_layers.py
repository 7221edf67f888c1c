"""The package's structure: imports go one way, the optimal-control layer has short
functions, the parameter table and the problem schema agree, the README's Python
example runs."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PKG = Path(__file__).parent.parent / "shockopt"
#: lower layers may be imported by higher ones, never the other way round
LAYERS = {
    "errors": 0, "early_stop": 0, "plotting": 0, "folders": 0, "provenance": 0, "physics": 0,
    "progress": 0, "criteria": 0, "quantities": 0,
    "config": 1,
    "simulation": 2,
    "optimal": 3, "reverse": 3,
    "output": 4,
    "jobs": 5,
    "api": 6, "cli": 6, "supervise": 6,
    "__main__": 7,  # the entry point: the command line, Ctrl-C handled from its first line
}  # fmt: skip


def modules():
    for f in sorted(PKG.rglob("*.py")):
        rel = f.relative_to(PKG.parent).with_suffix("").parts
        yield ".".join(rel[:-1] if rel[-1] == "__init__" else rel), f


def imports(f: Path) -> set[str]:
    """Every shockopt module imported by f, at module level or inside functions."""
    out = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("shockopt"):
            out.add(node.module)
            out.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("shockopt"))
    return out


def layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.get(parts[1]) if len(parts) > 1 else None


def test_every_module_has_a_layer():
    for name, _ in modules():
        assert name == "shockopt" or layer(name) is not None, name


def test_imports_go_one_way_and_have_no_cycle():
    known = dict(modules())
    graph = {}
    for name, f in known.items():
        targets = {t for t in imports(f) if t in known and t != name and t != "shockopt"}
        graph[name] = targets
        for t in targets:
            if name != "shockopt":
                assert layer(t) <= layer(name), f"{name} (layer {layer(name)}) imports {t}"
    state = {}

    def visit(n, path):
        state[n] = 1
        for m in graph[n]:
            assert state.get(m) != 1, f"import cycle: {' -> '.join([*path, n, m])}"
            if m not in state:
                visit(m, [*path, n])
        state[n] = 2

    for n in graph:
        if n not in state:
            visit(n, [])


SOURCES = sorted(PKG.rglob("*.py"))


@pytest.mark.parametrize("f", SOURCES, ids=lambda f: str(f.relative_to(PKG)))
def test_no_function_is_longer_than_a_screen(f):
    """At most 60 lines a function, as ruff formats it: the package holds no
    ``fmt: skip`` that would keep a long function's lines packed (ruff format --check
    runs in CI, so the lines counted are the formatted ones)."""
    text = f.read_text()
    assert "fmt: " + "skip" not in text, f"{f.name}: a formatter skip"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            length = node.end_lineno - node.lineno + 1
            assert length <= 60, f"{f.name}: {node.name} has {length} lines"


def test_parameter_table_and_schema_agree():
    from shockopt.config.schema import ModelSpec
    from shockopt.physics.parameters import PARAMETERS

    # not in the table: the law's name, and the oil law's inputs, which set K in p
    fields = set(ModelSpec.model_fields) - {"damping_law", "oil_temperature", "oil"}
    assert fields == {p.key for p in PARAMETERS}


def test_readme_python_example_runs(tmp_path, monkeypatch):
    """The README's Python block, run as written (from the repository root)."""
    text = (PKG.parent / "README.md").read_text()
    block = re.search(r"<!-- test: python example -->\n```python\n(.*?)```", text, re.S)
    assert block, "README.md has no python example marked for this test"
    monkeypatch.chdir(PKG.parent)
    code = block.group(1).replace('"my-design"', repr(str(tmp_path / "my-design")))
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 - our own README
    assert (tmp_path / "my-design" / "profile.csv").exists()
    assert scope["result"].status == "converged"
