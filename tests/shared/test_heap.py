"""A service process keeps the memory its decisions free (`shared.heap`)."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from shared import heap

ROOT = Path(__file__).resolve().parents[2]


def _glibc() -> bool:
    return sys.platform.startswith("linux") and "glibc" in " ".join(__import__("platform").libc_ver())


@pytest.mark.skipif(not _glibc(), reason="mallopt's thresholds are glibc's")
def test_a_node_process_on_glibc_fixes_both_heap_thresholds():
    # in a child process: the thresholds are the process's for good once set
    code = textwrap.dedent("""
        from shared.heap import keep_freed_memory
        print(keep_freed_memory(), keep_freed_memory(1 << 20, 4 << 20))
    """)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "True"]


def test_a_process_whose_symbols_cannot_be_loaded_goes_on_with_the_default_heap(monkeypatch):
    def no_symbols(name):
        raise OSError("no such library")

    monkeypatch.setattr(heap.ctypes, "CDLL", no_symbols)
    assert heap.keep_freed_memory() is False
