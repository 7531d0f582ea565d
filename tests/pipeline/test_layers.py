"""The layering of ``pipeline/``, read from its source with :mod:`ast` (nothing is imported):
no import cycle, no import of the package hidden inside a function, no module over 500
lines, ``report/`` on the leaves, ``compose`` and ``naming`` only (and never the solver),
processes started by the run stage only, ``load_study`` on one screen.

Run it alone to check a change: ``python -m pytest tests/pipeline/test_layers.py``.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

from pipeline.layout import PROJECT_ROOT

PACKAGE = PROJECT_ROOT / "pipeline"
#: The leaves: they import no module of the package but each other's, in this order.
LEAVES = ("layout", "errors", "schema_ship", "schema", "tables", "analysis", "fsio")
#: What ``pipeline.report`` may import of the package (besides itself).
REPORT_MAY_IMPORT = {f"pipeline.{m}" for m in (*LEAVES, "compose", "naming")}
#: The run stage: the only modules that may start processes.
RUN_STAGE = {"pipeline.runner", "pipeline.run"}
PROCESS_MODULES = ("joblib", "multiprocessing", "concurrent", "subprocess", "dask", "loky")
MAX_LINES = 500


def _modules() -> dict[str, Path]:
    """Module name -> file, for every ``.py`` file of the package (``__init__`` is the
    package's own name)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PROJECT_ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _package_of(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]


@functools.cache
def _imports(name: str) -> list[tuple[str, bool, int]]:
    """``(imported module, at module level, line)`` of every import statement of module
    ``name``: absolute names as written, relative ones resolved; ``from X import y`` counts
    as an import of ``X.y`` when that is a module of the package, else of ``X``."""
    tree = ast.parse(MODULES[name].read_text())
    top = set(map(id, tree.body))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in top, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = _package_of(name)
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.append((sub if sub in MODULES else mod, id(node) in top, node.lineno))
    return out


@functools.cache
def _graph() -> dict[str, set[str]]:
    return {
        name: {m for m, _, _ in _imports(name) if m in MODULES and m != name} for name in MODULES
    }


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph`` as a path (first node repeated at the end), or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_the_cycle_finder_finds_a_cycle_and_accepts_a_dag():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_import_walker_sees_the_package():
    # the walker must see the imports it is meant to police, or the checks below prove nothing
    graph = _graph()
    assert len(MODULES) > 20
    assert {"pipeline.config", "pipeline.expand", "pipeline.runner"} <= graph["pipeline.run"]
    assert "pipeline.report.data" in graph["pipeline.report.build"]


def test_no_import_cycle_in_the_package():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_no_module_of_the_package_is_imported_inside_a_function():
    hidden = [
        f"{name}:{line} imports {mod}"
        for name in MODULES
        for mod, at_top, line in _imports(name)
        if not at_top and (mod == "pipeline" or mod.startswith("pipeline."))
    ]
    assert not hidden, hidden


@pytest.mark.parametrize("leaf", LEAVES)
def test_a_leaf_imports_only_the_leaves_before_it(leaf):
    before = {f"pipeline.{m}" for m in LEAVES[: LEAVES.index(leaf)]}
    assert _graph()[f"pipeline.{leaf}"] <= before


def test_the_report_imports_only_the_leaves_compose_and_naming_and_never_the_solver():
    graph = _graph()
    report = {m for m in MODULES if m.startswith("pipeline.report")}
    used = set().union(*(graph[m] for m in report)) - report
    assert used <= REPORT_MAY_IMPORT, used - REPORT_MAY_IMPORT
    reach, todo = set(), list(report)
    while todo:
        for m in graph[todo.pop()]:
            if m not in reach:
                reach.add(m)
                todo.append(m)
    solver = [
        f"{m} imports {mod}"
        for m in report | reach
        for mod, _, _ in _imports(m)
        if mod == "shipmodel" or mod.startswith("shipmodel.")
    ]
    assert not solver, solver


def test_only_the_run_stage_starts_processes():
    starters = [
        f"{name} imports {mod}"
        for name in MODULES
        for mod, _, _ in _imports(name)
        if mod.split(".")[0] in PROCESS_MODULES and name not in RUN_STAGE
    ]
    assert not starters, starters


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_is_over_500_lines(name):
    n = len(MODULES[name].read_text().splitlines())
    assert n <= MAX_LINES, f"{MODULES[name]}: {n} lines"


def test_load_study_fits_on_one_screen():
    tree = ast.parse(MODULES["pipeline.config"].read_text())
    (fn,) = [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "load_study"]
    assert fn.end_lineno - fn.lineno + 1 <= 60
