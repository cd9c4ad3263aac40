"""The code stays easy to change: no module over 500 lines, no function over 80 lines, no import
inside a function except of an optional dependency, and no import cycle among the project's
packages. Every rule reads the repository's ``.py`` files with :mod:`ast` (nothing is imported
or run); each has a test showing that it catches a violation.

A file that another change is rewriting may be listed in :data:`TEMPORARY_ALLOWLIST` under the
rule it breaks, with the reason; the entry goes when that change lands. An optional dependency
imported where it is used goes in :data:`OPTIONAL_IMPORTS`.
"""

import ast
from pathlib import Path

import pytest

from test_no_dated_lines import REPO, python_files

MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
# The project's packages: the nodes of the import graph that must be acyclic.
PACKAGES = ("diagrams", "fileio", "maxq", "models", "scripts", "systems", "worlds")
# Modules that may be imported inside a function: optional dependencies only.
OPTIONAL_IMPORTS = (
    "playwright",  # the browser tests' driver (the ``test`` extra), skipped when missing
    "ray",  # the Ray batch backend (diagrams/batch_ray.py; the ``ray`` extra)
)
# TEMPORARY: files owned by a change in progress (the Taxi / learner rewrite of maxq/domains/
# taxi.py, maxq/flat_q.py, maxq/maxq_q.py, maxq/schedules.py, maxq/mdp.py and
# scripts/taxi_benchmark.py). Rule -> {file: what it breaks}. Remove an entry once it is fixed.
TEMPORARY_ALLOWLIST = {"functions": {}, "inner imports": {}}


def _rel(path: Path, root: Path) -> str:
    return path.relative_to(root).as_posix()


def long_modules(paths, root: Path = REPO, limit: int = MAX_MODULE_LINES) -> list[str]:
    """``file: N lines`` of each file of ``paths`` longer than ``limit`` lines."""
    out = []
    for p in paths:
        n = len(p.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append(f"{_rel(p, root)}: {n} lines")
    return out


def long_functions(tree: ast.AST, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """``line name: N lines`` of each function (or method, nested ones too) of ``tree`` longer
    than ``limit`` lines, decorators left out."""
    return [f"{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines"
            for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > limit]


def _imported_modules(node) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    return ["." * node.level + (node.module or "")]


def _is_optional(module: str) -> bool:
    return any(module == m or module.startswith(m + ".") for m in OPTIONAL_IMPORTS)


def inner_imports(tree: ast.AST) -> list[str]:
    """``line import ...`` of each import statement inside a function of ``tree`` that imports
    something other than an :data:`OPTIONAL_IMPORTS` module."""
    found = {}
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)) and not all(
                        _is_optional(m) for m in _imported_modules(node)):
                    found[node.lineno] = f"{node.lineno} {ast.unparse(node)}"
    return [found[k] for k in sorted(found)]


def module_name(path: Path, root: Path) -> str:
    """The dotted module name of a file under ``root`` (``pkg/__init__.py`` -> ``pkg``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _top_level_imports(tree: ast.AST):
    """The import statements run when the module is imported: all but those in functions."""
    todo = [tree]
    while todo:
        for child in ast.iter_child_nodes(todo.pop()):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child
            elif not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                todo.append(child)


def import_graph(root: Path = REPO, packages=PACKAGES) -> dict[str, set[str]]:
    """Module -> the project modules its top-level imports name. ``from a.b import c`` names
    ``a.b.c`` when that is a module, else ``a.b``; relative imports are resolved."""
    files = {module_name(p, root): p for pkg in packages for p in python_files(root / pkg)}
    graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges = set()
        for node in _top_level_imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    up = package.split(".")[:len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base
                           for a in node.names]
            edges.update(t for t in targets if t in files and t != name)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of ``graph`` as [m1, m2, ..., m1], or [] when it is acyclic."""
    state = {}  # module -> 1 while on the path being explored, 2 when done
    for start in sorted(graph):
        if start in state:
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif nxt not in state:
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return []


def _violations(rule: str, check) -> list[str]:
    allowed = TEMPORARY_ALLOWLIST.get(rule, {})
    out = []
    for path in python_files():
        rel = _rel(path, REPO)
        if rel not in allowed:
            out += [f"{rel}:{hit}" for hit in check(ast.parse(path.read_text(encoding="utf-8")))]
    return out


def test_no_module_is_over_500_lines():
    found = long_modules(python_files())
    assert not found, "split these modules by concern:\n" + "\n".join(found)


def test_no_function_is_over_80_lines():
    found = _violations("functions", long_functions)
    assert not found, "split these functions into helpers:\n" + "\n".join(found)


def test_imports_are_at_the_top_unless_optional():
    found = _violations("inner imports", inner_imports)
    assert not found, ("move these imports to the top of their module (if one dodges a cycle, "
                       "move the shared part to a module of its own):\n" + "\n".join(found))


def test_the_project_has_no_import_cycle():
    graph = import_graph()
    assert {"diagrams.mission", "systems.executive", "maxq.domains.usar.team"} <= set(graph)
    assert "systems.move_controller_config" in graph["systems.move_controller"]
    cycle = find_cycle(graph)
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_the_temporary_allowlist_names_files_that_exist():
    for rule, files in TEMPORARY_ALLOWLIST.items():
        for rel in files:
            assert (REPO / rel).is_file(), f"{rule}: {rel} is gone; drop its entry"


def _write(root: Path, rel: str, text: str) -> Path:
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_the_line_limits_catch_a_long_module_and_a_long_function(tmp_path):
    short = _write(tmp_path, "short.py", "x = 1\n" * 500)
    long = _write(tmp_path, "long.py", "x = 1\n" * 501)
    assert long_modules([short, long], root=tmp_path) == ["long.py: 501 lines"]
    body = "    x = 1\n"
    tree = ast.parse("def ok():\n" + body * 79 + "\n\ndef too_long():\n" + body * 80)
    assert long_functions(tree) == ["83 too_long: 81 lines"]


@pytest.mark.parametrize("source, expected", [
    ("import numpy\ndef f():\n    return 1\n", []),
    ("def f():\n    import numpy\n", ["2 import numpy"]),
    ("class A:\n    def f(self):\n        from a.b import c\n", ["3 from a.b import c"]),
    ("def f():\n    from playwright.sync_api import sync_playwright\n", []),
    ("def f():\n    import playwright, numpy\n", ["2 import playwright, numpy"]),
], ids=["top", "function", "method", "optional", "optional-and-required"])
def test_inner_imports_are_found_unless_optional(source, expected):
    assert inner_imports(ast.parse(source)) == expected


def test_the_import_graph_finds_a_cycle_and_resolves_packages(tmp_path):
    _write(tmp_path, "pa/__init__.py", "")
    _write(tmp_path, "pa/one.py", "from pa import two\n")
    _write(tmp_path, "pa/two.py", "from pa.three import f\n")
    _write(tmp_path, "pa/three.py", "import os\ndef f():\n    from pa import one\n")
    graph = import_graph(tmp_path, packages=("pa",))
    assert graph == {"pa": set(), "pa.one": {"pa.two"}, "pa.two": {"pa.three"},
                     "pa.three": set()}
    assert find_cycle(graph) == []
    _write(tmp_path, "pa/three.py", "if True:\n    from . import one\n")
    graph = import_graph(tmp_path, packages=("pa",))
    assert graph["pa.three"] == {"pa.one"}
    assert find_cycle(graph) == ["pa.one", "pa.two", "pa.three", "pa.one"]
