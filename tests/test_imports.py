"""The package's import graph, read from its sources, has no cycle: every module can be read bottom-up (imports
inside functions count too: a lazy import that closes a loop is still a loop between two modules)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "marine_formation"


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    modules = {_module(p): p for p in PACKAGE.rglob("*.py")}
    graph = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = package
                for _ in range(node.level - 1):
                    base = base.rpartition(".")[0]
                base = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
                targets = [f"{base}.{a.name}" for a in node.names] + [base]
            for target in targets:
                while target and target not in modules:  # "pkg.mod.attr" -> "pkg.mod"
                    target = target.rpartition(".")[0]
                # a package's __init__ re-exports its modules: importing it is not importing them back
                if target and target != name and not name.startswith(target + "."):
                    graph[name].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    found, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node)
    return found


def test_the_package_has_no_import_cycle():
    assert cycles(import_graph()) == []


def test_the_cycle_finder_finds_a_planted_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_exports_a_kernel_python_cannot_call():
    """A kernel compiled without its CPython wrapper (the loop's inner kernels) crashes the interpreter when called
    from Python; none is in any module's ``__all__`` (an exported kernel has its wrapper: a bad call is a
    TypeError, not a segfault)."""
    import importlib

    from numba.core.registry import CPUDispatcher

    exported = []
    for name in import_graph():
        if name.endswith("__main__"):
            continue
        try:
            module = importlib.import_module(name)
        except ImportError:  # an optional extra's integration
            continue
        for attr in getattr(module, "__all__", []):
            value = getattr(module, attr, None)
            if isinstance(value, CPUDispatcher):
                exported.append((name, attr, value.targetoptions.get("no_cpython_wrapper", False)))
    assert exported and not [e for e in exported if e[2]], [e for e in exported if e[2]]
