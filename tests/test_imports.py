"""Who imports whom inside `hcp_bench`: no circle, and the leaderboard never reaches the trainer.

The graph is read from the source with `ast`: every `import hcp_bench...` and
`from hcp_bench... import ...` (and relative imports), at module level and inside functions
alike, since a function-level import that closes a circle only hides it until that function
runs. `from package import name` counts as an import of `package.name` where that is a module.
Importing `a.b.c` runs `a/__init__` and `a/b/__init__` first, so each import also reaches the
packages above its module, except those the importer is inside (they are already imported).
Imports under `if TYPE_CHECKING:` never run and are left out.
"""

import ast
import subprocess
import sys
from pathlib import Path

import hcp_bench

PACKAGE = Path(hcp_bench.__file__).parent
TRAINER = "hcp_bench.runner.train"
"""The training loop: the leaderboard reads run directories, never through it."""


def _modules() -> dict[str, Path]:
    """Every module of the package by its dotted name (a package by its own, for its `__init__`)."""
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _type_checking_only(tree: ast.AST) -> set[int]:
    """The ids of the import statements under `if TYPE_CHECKING:`."""
    skipped = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(inner) for statement in node.body for inner in ast.walk(statement))
    return skipped


def _imported(module: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of the package that `module` imports, anywhere in its file."""

    def within(name: str) -> str | None:  # the module `name` is, or the one it is an attribute of
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    skipped = _type_checking_only(tree)
    targets = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            targets.update(within(alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the package this module is in
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                source = f"{base}.{node.module}" if node.module else base
            else:
                source = node.module or ""
            for alias in node.names:
                targets.add(f"{source}.{alias.name}" if f"{source}.{alias.name}" in modules else within(source))
    reached = set()
    for target in targets - {None, module}:
        reached.add(target)
        parts = target.split(".")
        for length in range(1, len(parts)):  # the packages above it, run first
            above = ".".join(parts[:length])
            if above in modules and not (module == above or module.startswith(above + ".")):
                reached.add(above)
    return reached


def import_graph() -> dict[str, set[str]]:
    """Each module of `hcp_bench` and the modules of it that it imports."""
    modules = _modules()
    return {module: _imported(module, path, modules) for module, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), and modules that import themselves."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for after in sorted(graph.get(node, ())):
            if after not in index:
                visit(after)
                low[node] = min(low[node], low[after])
            elif after in on_stack:
                low[node] = min(low[node], index[after])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in graph.get(node, ()):
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def _reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for after in graph.get(todo.pop(), ()):
            if after not in seen:
                seen.add(after)
                todo.append(after)
    return seen


def test_the_graph_sees_function_level_and_from_package_imports():
    graph = import_graph()
    assert "hcp_bench.runner.pool_workers" in graph["hcp_bench.runner.train"]  # a function-level import
    assert "hcp_bench.runner.rundir" in graph["hcp_bench.leaderboard.build"]  # function-level too
    assert "hcp_bench.runner" in graph["hcp_bench.cli"]  # `from hcp_bench.runner import RunRequest`


def test_no_module_of_the_package_imports_itself_in_a_circle():
    circles = _cycles(import_graph())
    assert circles == [], "import circles: " + "; ".join(" <-> ".join(circle) for circle in circles)


def test_the_leaderboard_never_imports_the_trainer():
    graph = import_graph()
    for module in (name for name in graph if name.split(".")[:2] == ["hcp_bench", "leaderboard"]):
        path = _path_to(graph, module, TRAINER)
        assert path is None, f"{module} reaches {TRAINER}: {' -> '.join(path)}"


def _path_to(graph: dict[str, set[str]], start: str, goal: str) -> list[str] | None:
    """A chain of imports from `start` to `goal` (breadth first), if there is one."""
    if goal not in _reachable(graph, start):
        return None
    before, todo = {start: None}, [start]
    while todo:
        node = todo.pop(0)
        for after in sorted(graph.get(node, ())):
            if after not in before:
                before[after] = node
                todo.append(after)
    chain, node = [], goal
    while node is not None:
        chain.append(node)
        node = before[node]
    return chain[::-1]


def test_reading_run_directories_loads_no_trainer():
    """At run time as well: the leaderboard's modules and the run directory's, imported in a
    fresh interpreter, load neither the training loop nor torch."""
    code = (
        "import sys\n"
        "import hcp_bench.leaderboard, hcp_bench.leaderboard.build, hcp_bench.leaderboard.export\n"
        "import hcp_bench.runner.rundir, hcp_bench.runner.plan\n"
        f"print(sorted(name for name in sys.modules if name in ({TRAINER!r}, 'torch')))\n"
    )
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert loaded.strip() == "[]"
