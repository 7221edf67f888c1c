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
    "domain": 1,  # the design problem the inner layers read
    "config": 2,  # the problem files' grammar, which builds it
    "simulation": 3,
    "optimal": 4, "reverse": 4,
    "output": 5,
    "jobs": 6,
    "api": 7, "cli": 7, "supervise": 7,
    "__main__": 8,  # the entry point: the command line, Ctrl-C handled from its first line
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
    from shockopt.physics.submodels import switches

    # not in the table: the law's name, the oil law's inputs, which set K in p, and the
    # submodels' switches (model.heating, model.turbulent_gap)
    fields = set(ModelSpec.model_fields) - {"damping_law", "oil_temperature", "oil"}
    fields -= set(switches())
    assert fields == {p.key for p in PARAMETERS}


#: the problem files' grammar (pydantic): read by api, jobs and cli only
GRAMMAR = ("schema", "model_spec", "design_spec", "solver_spec", "scenarios_spec",
           "target_spec", "tolerances", "to_domain")  # fmt: skip
#: the layers that read the design problem (shockopt.domain), never the grammar
INNER = ("domain", "simulation", "optimal", "reverse", "output")


def test_the_inner_layers_read_the_design_problem_not_the_file_grammar():
    grammar = {f"shockopt.config.{m}" for m in GRAMMAR}
    for name, f in modules():
        if name.split(".")[1:2] and name.split(".")[1] in INNER:
            wrong = {t for t in imports(f) if any(t.startswith(g) for g in grammar)}
            assert not wrong, f"{name} imports the file grammar: {sorted(wrong)}"


def test_the_domain_problem_has_the_grammar_sections_fields():
    """Each section of the file grammar and its settings in the domain problem have the
    same fields (the grammar keeps units, defaults and allowed values; the domain the SI
    values the inner layers read), and the machine one per parameter-table row."""
    import dataclasses

    from shockopt.config.schema import DesignSpec, ModelSpec, SimulationSpec, SolverSpec
    from shockopt.domain.machine import Machine
    from shockopt.domain.settings import DesignSettings, SimulationSettings, SolverSettings

    pairs = [
        (DesignSpec, DesignSettings),
        (SolverSpec, SolverSettings),
        (SimulationSpec, SimulationSettings),
        (ModelSpec, Machine),
    ]
    for spec, settings in pairs:
        fields = [f.name for f in dataclasses.fields(settings) if f.name != "given"]
        assert set(fields) == set(spec.model_fields), settings.__name__


def test_readme_python_example_runs(tmp_path, monkeypatch):
    """The README's Python block, run as written (from the repository root)."""
    text = (PKG.parent / "README.md").read_text()
    block = re.search(r"<!-- test: python example -->\n```python\n(.*?)```", text, re.S)
    assert block, "README.md has no python example marked for this test"
    monkeypatch.chdir(PKG.parent)
    code = block.group(1).replace('"shockopt-runs/my-design"', repr(str(tmp_path / "my-design")))
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 - our own README
    assert (tmp_path / "my-design" / "profile.csv").exists()
    assert scope["result"].status == "converged"
