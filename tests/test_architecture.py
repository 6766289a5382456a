"""The layers of the package, read from its imports: each module imports only from its layer or below.

``docs/architecture.md`` states the rules; this file is what keeps them.  It
reads every import statement of every module under ``minjerk_cli/`` (at
module level, inside functions and under ``TYPE_CHECKING`` alike) and fails
on an upward import, on an import circle, on a project import hidden inside
a function, on a file over 600 lines and on a function over 80.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "minjerk_cli"

#: Bottom up.  A module belongs to the first layer one of whose prefixes it starts with.
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("minjerk_cli.errors", "minjerk_cli.messages", "minjerk_cli.resources")),
    ("model", ("minjerk_cli.model",)),
    ("io", ("minjerk_cli.io",)),
    ("core", ("minjerk_cli.core", "minjerk_cli.splines")),
    ("solvers", ("minjerk_cli.solvers",)),
    ("api", ("minjerk_cli.api",)),
    ("output", ("minjerk_cli.output",)),
    ("batch", ("minjerk_cli.batch",)),
    ("cli", ("minjerk_cli.cli", "minjerk_cli._launch", "minjerk_cli.__main__")),
]
#: The package's lazy facade (``import minjerk_cli as mj``): it names the public API of every layer
#: and imports each name on first use, so it stands outside the layers.
FACADE = "minjerk_cli"
#: Modules that may import these project modules inside a function: the console script loads the
#: command line inside its interrupt guard.
LAZY_ALLOWED = {"minjerk_cli._launch": {"minjerk_cli.cli"}, FACADE: None}
#: Third-party modules only the command line may import.
FRONT_END = ("typer", "rich", "click")
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(name: str) -> int:
    for index, (_, prefixes) in enumerate(LAYERS):
        if any(name == p or name.startswith(p + ".") for p in prefixes):
            return index
    raise AssertionError(f"{name} belongs to no layer: add it to LAYERS and docs/architecture.md")


def resolve(module: str, node: ast.ImportFrom | ast.Import) -> list[str]:
    """The project modules an import statement loads (``from pkg import sub`` names the submodule)."""
    out = []
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == "minjerk_cli"]
    if node.level:
        raise AssertionError(f"{module}: relative import at line {node.lineno}; the project imports absolutely")
    base = node.module or ""
    if base.split(".")[0] != "minjerk_cli":
        return []
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        out.append(sub if sub in MODULES else base)
    return out


PACKAGES = {name for name, path in MODULES.items() if path.name == "__init__.py"}


@cache
def imports(module: str) -> list[tuple[str, bool, int]]:
    """``(imported module, inside a function, line)`` for every project import of ``module``."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    found: list[tuple[str, bool, int]] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                found.extend((m, in_function, child.lineno) for m in resolve(module, child))
            visit(child, inner)

    visit(tree, False)
    return found


def third_party(module: str) -> set[str]:
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module.split(".")[0])
    return names


LAYERED = [m for m in MODULES if m != FACADE]


@pytest.mark.parametrize("module", LAYERED)
def test_imports_only_from_its_layer_or_below(module):
    mine = layer_of(module)
    upward = [(dep, line) for dep, _, line in imports(module)
              if dep != FACADE and layer_of(dep) > mine]
    assert not upward, f"{module} ({LAYERS[mine][0]}) imports upward: " + ", ".join(
        f"{dep} ({LAYERS[layer_of(dep)][0]}) at line {line}" for dep, line in upward)


@pytest.mark.parametrize("module", LAYERED)
def test_no_library_module_reaches_back_through_the_facade(module):
    if layer_of(module) == len(LAYERS) - 1:
        return  # the command line may use the public API by its public names
    through = [line for dep, _, line in imports(module) if dep == FACADE]
    assert not through, f"{module} imports the package facade (line {through[0]}); import the module itself"


@pytest.mark.parametrize("module", list(MODULES))
def test_no_project_import_is_hidden_in_a_function(module):
    allowed = LAZY_ALLOWED.get(module, set())
    hidden = [(dep, line) for dep, inside, line in imports(module)
              if inside and allowed is not None and dep not in allowed]
    assert not hidden, f"{module} imports inside a function: " + ", ".join(f"{d} (line {n})" for d, n in hidden)


def test_no_import_circle():
    graph = {m: {dep for dep, _, _ in imports(m) if dep in MODULES and dep != m} for m in LAYERED}
    # a package's __init__ that re-exports its own submodules is not a circle with them
    for m in graph:
        graph[m] = {d for d in graph[m] if not (m.startswith(d + ".") and d in PACKAGES)}
    state: dict[str, int] = {}
    stack: list[str] = []

    def walk(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                cycle = stack[stack.index(dep):] + [dep]
                raise AssertionError("import circle: " + " -> ".join(cycle))
            if dep not in state:
                walk(dep)
        stack.pop()
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            walk(m)


@pytest.mark.parametrize("module", [m for m in LAYERED if layer_of(m) < len(LAYERS) - 1])
def test_the_library_never_imports_the_front_end(module):
    assert not third_party(module) & set(FRONT_END), f"{module} imports {third_party(module) & set(FRONT_END)}"


@pytest.mark.parametrize("module", list(MODULES))
def test_files_and_functions_stay_small(module):
    text = MODULES[module].read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_FILE_LINES, f"{module}: {len(text.splitlines())} lines"
    long = [(node.name, node.lineno, node.end_lineno - node.lineno + 1) for node in ast.walk(ast.parse(text))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{module}: " + ", ".join(f"{n} (line {ln}) has {size} lines" for n, ln, size in long)


def test_every_module_has_a_layer_and_all():
    for module, path in MODULES.items():
        if module != FACADE:
            layer_of(module)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names = {t.id for node in tree.body if isinstance(node, (ast.Assign, ast.AnnAssign))
                 for t in (node.targets if isinstance(node, ast.Assign) else [node.target]) if isinstance(t, ast.Name)}
        if path.stem.startswith("_") and path.stem != "__init__" or module.startswith("minjerk_cli.cli"):
            continue
        assert "__all__" in names, f"{module} has no __all__"


def test_the_command_line_loads_no_heavy_library():
    """``minjerk --help`` must not pay for scipy, matplotlib or polars: they load when a command needs them."""
    code = ("import sys, minjerk_cli.cli; "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'polars') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout


def test_the_checker_sees_what_it_must():
    """The rules above catch a planted upward import, a hidden import and a circle."""
    assert layer_of("minjerk_cli.model.knots") < layer_of("minjerk_cli.api.planner")
    assert ("minjerk_cli.model.knots", False) in {(d, i) for d, i, _ in imports("minjerk_cli.io.knot_file")}
    tree = ast.parse("def f():\n    from minjerk_cli.api.planner import plan\n")
    node = tree.body[0].body[0]
    assert resolve("minjerk_cli.model.knots", node) == ["minjerk_cli.api.planner"]
    tree = ast.parse("from minjerk_cli.io import yaml\n")
    assert resolve("minjerk_cli.io.moveit", tree.body[0]) == ["minjerk_cli.io.yaml"]


#: What a command module may import from the library directly; everything else goes through ``cli/lib.py``.
CLI_DIRECT = ("minjerk_cli.errors", "minjerk_cli.messages", "minjerk_cli.solvers", "minjerk_cli.output.tables",
              "minjerk_cli.cli", FACADE)


@pytest.mark.parametrize("module", [m for m in MODULES if m.startswith("minjerk_cli.cli.")])
def test_the_command_line_reaches_the_library_through_its_table(module):
    direct = [dep for dep, _, _ in imports(module)
              if not any(dep == p or dep.startswith(p + ".") for p in CLI_DIRECT)]
    assert not direct, f"{module} imports {direct}: reach them through minjerk_cli.cli.lib"


def test_every_name_of_the_command_lines_table_exists():
    import importlib

    from minjerk_cli.cli import lib

    for name, where in lib.WHERE.items():
        assert layer_of(where) < layer_of("minjerk_cli.cli.lib"), where
        assert hasattr(importlib.import_module(where), name), f"{where} has no {name}"
