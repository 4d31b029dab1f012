"""The import graph among the project's own modules (shared, services, worlds), and its cycles.

    python -m tests.import_cycles      # prints every cycle; exits 1 if there is one

Every `import` and `from ... import` in a module counts, wherever it stands: at the top, inside
a function (a deferred import hides a cycle, it does not remove it) or under `if TYPE_CHECKING:`.
So does `importlib.import_module("a.literal.name")`.

An edge goes to the module named, not to the packages around it: `import services.advisors.greedy`
is an edge to `services.advisors.greedy` only. Python runs `services/advisors/__init__.py` first,
but a parent package is always initialised before its children, so that alone cannot leave a
module half-built. A package's `__init__` is a node like any other module when it is named:
`from services.advisors import load_advisors`, `import services.advisors` and
`from . import load_advisors` are edges to `services.advisors`, and the imports that `__init__.py`
itself makes are its edges. `from a.b import c` is an edge to `a.b.c` when that is a module, else
to `a.b` (c is a name defined there).
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("shared", "services", "worlds")


@dataclass(frozen=True)
class Edge:
    importer: str
    imported: str
    where: str  # path:line of the import statement


def project_modules(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of the project's packages."""
    modules = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join(parts)] = path
    return modules


def _base_of(module: str, is_package: bool, level: int) -> str:
    """The package a relative import of `level` dots starts from."""
    parts = module.split(".")
    if not is_package:
        parts.pop()
    return ".".join(parts[:len(parts) - level + 1])


def _targets(node: ast.AST, module: str, is_package: bool, modules: dict[str, Path]) -> list[str]:
    """The project modules one import statement (or import_module call) names."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom):
        base = node.module or ""
        if node.level:
            prefix = _base_of(module, is_package, node.level)
            base = f"{prefix}.{base}" if base else prefix
        return [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
    if (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
            and (isinstance(node.func, ast.Attribute) and node.func.attr == "import_module"
                 or isinstance(node.func, ast.Name) and node.func.id == "import_module")):
        return [node.args[0].value]
    return []


def import_edges(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> list[Edge]:
    modules = project_modules(root, packages)
    edges = []
    for module, path in modules.items():
        is_package = path.name == "__init__.py"
        where = path.relative_to(root)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            for target in _targets(node, module, is_package, modules):
                if target in modules:
                    edges.append(Edge(module, target, f"{where}:{node.lineno}"))
    return edges


def import_graph(root: Path = ROOT, packages: tuple[str, ...] = PACKAGES) -> nx.DiGraph:
    graph = nx.DiGraph()
    graph.add_nodes_from(project_modules(root, packages))
    for e in import_edges(root, packages):
        if graph.has_edge(e.importer, e.imported):
            where = graph.edges[e.importer, e.imported]["where"]
            if e.where not in where:  # `from a import b, c` is one statement
                where.append(e.where)
        else:
            graph.add_edge(e.importer, e.imported, where=[e.where])
    return graph


def cycles(graph: nx.DiGraph | None = None) -> list[list[str]]:
    """For every module that lies on a cycle, the shortest cycle through it (each cycle once,
    starting from its smallest name). Every import that closes a cycle lies in a strongly
    connected component; this lists enough cycles to name every module of every component,
    where listing all simple cycles could run to thousands."""
    graph = import_graph() if graph is None else graph
    found: set[tuple[str, ...]] = set()
    for component in nx.strongly_connected_components(graph):
        sub = graph.subgraph(component)
        for node in sorted(component):
            if len(component) == 1 and not sub.has_edge(node, node):
                continue
            back = min((nx.shortest_path(sub, succ, node) for succ in sub.successors(node)), key=len)
            cycle = [node, *back[:-1]] if back[0] != node else [node]
            k = cycle.index(min(cycle))
            found.add(tuple(cycle[k:] + cycle[:k]))
    return sorted(list(c) for c in found)


def describe(cycle: list[str], graph: nx.DiGraph) -> str:
    """One cycle: its modules in order, then each import that makes it and where it stands."""
    hops = list(zip(cycle, cycle[1:] + cycle[:1]))
    lines = [" -> ".join([*cycle, cycle[0]])]
    lines += [f"    {a} -> {b}  ({', '.join(graph.edges[a, b]['where'])})" for a, b in hops]
    return "\n".join(lines)


def main() -> int:
    graph = import_graph()
    found = cycles(graph)
    for cycle in found:
        print(describe(cycle, graph))
    print(f"{len(found)} import cycle(s) among {graph.number_of_nodes()} modules "
          f"({', '.join(PACKAGES)}), {graph.number_of_edges()} imports between them")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
