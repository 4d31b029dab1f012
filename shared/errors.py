"""Errors about input files, shared by every reader (worlds, rules, truth labels)."""

from __future__ import annotations


class FileFieldError(ValueError):
    """A file that cannot be used: names the file, the field and the problem."""

    def __init__(self, path: str, field_name: str, problem: str):
        self.path = str(path)
        self.field = field_name
        self.problem = problem
        super().__init__(f"{self.path}: {field_name}: {problem}")
