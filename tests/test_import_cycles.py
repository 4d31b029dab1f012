"""The project's import graph has no cycle, and the checker that says so reads imports right."""

from __future__ import annotations

from pathlib import Path

from tests.import_cycles import cycles, describe, import_graph


def test_the_project_modules_import_each_other_without_a_cycle():
    graph = import_graph()
    found = cycles(graph)
    assert found == [], "import cycles (python -m tests.import_cycles):\n" + "\n".join(
        describe(c, graph) for c in found)


def test_no_module_imports_from_the_command_line_module():
    graph = import_graph()  # STYLE 8: a command-line module only parses and dispatches
    importers = [f"{m}  ({', '.join(graph.edges[m, 'services.cli']['where'])})"
                 for m in sorted(graph.predecessors("services.cli"))]
    assert importers == [], "these import from services.cli:\n" + "\n".join(importers)


def write_tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_an_import_inside_a_function_still_closes_a_cycle(tmp_path):
    root = write_tree(tmp_path, {"pkg/__init__.py": "", "pkg/a.py": "from pkg.b import f\n",
                                 "pkg/b.py": "def f():\n    from .a import g\n"})
    graph = import_graph(root, ("pkg",))
    assert cycles(graph) == [["pkg.a", "pkg.b"]]
    assert "pkg.b -> pkg.a  (pkg/b.py:2)" in describe(["pkg.a", "pkg.b"], graph)


def test_a_package_init_that_imports_its_submodules_is_no_cycle_by_itself(tmp_path):
    root = write_tree(tmp_path, {"pkg/__init__.py": "from . import a\n", "pkg/a.py": "from .b import x\n",
                                 "pkg/b.py": "x = 1\n"})
    graph = import_graph(root, ("pkg",))
    assert set(graph.edges) == {("pkg", "pkg.a"), ("pkg.a", "pkg.b")}
    assert cycles(graph) == []


def test_a_name_taken_from_a_package_init_is_an_import_of_the_init(tmp_path):
    root = write_tree(tmp_path, {"pkg/__init__.py": "from .sub import a\nREGISTRY = {}\n",
                                 "pkg/sub/__init__.py": "", "pkg/sub/a.py": "from .. import REGISTRY\n"})
    assert cycles(import_graph(root, ("pkg",))) == [["pkg", "pkg.sub.a"]]
