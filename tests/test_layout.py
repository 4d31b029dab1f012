"""The tests' own structure: what one test module shares with another goes through
tests/helpers; conftest files hold only fixtures, and no test imports a conftest or a test module."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent


def _imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, last part of each module name) a file imports, relative imports included."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[-1]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.module:
                found.append((node.lineno, node.module.split(".")[-1]))
            found += [(node.lineno, alias.name) for alias in node.names]  # from . import test_x
    return found


def test_no_test_imports_a_conftest_or_another_test_module():
    offenders = [f"{path.relative_to(TESTS.parent)}:{line} imports {name}"
                 for path in sorted(TESTS.rglob("*.py"))
                 for line, name in _imported_modules(path)
                 if name == "conftest" or name.startswith("test_")]
    assert offenders == [], "move what they share to tests/helpers:\n" + "\n".join(offenders)
