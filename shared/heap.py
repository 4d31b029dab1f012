"""The C heap of a service process: keep freed memory for the next decision.

A node decides in Zenoh's callback threads, and glibc gives each such thread its own arena. The
numpy temporaries of one decision (a few hundred kB to a few MB: the explorer's probes, the
advisors' free runs) then go to `mmap` and back to the kernel when freed, or the arena's top is
trimmed after each, so every decision faults its pages in again, zeroed by the kernel. In one
process, on the main thread, glibc's sliding thresholds learn to keep them; in the callback
threads they did not: the explorer's decision took 3.8-4.2 ms against 2.3-2.6 ms in one process,
and `bench decide --zenoh` on GCWorld list 3 took 23.1-23.2 s against 19.3-19.8 s with the
thresholds below (docs/eval/zenoh-profile.md). `keep_freed_memory` fixes them with `mallopt`:
blocks under `mmap_threshold` come from the heap, and up to `trim_threshold` of free memory at an
arena's top stays there. Elsewhere than glibc (musl, macOS) it does nothing.
"""

from __future__ import annotations

import ctypes
import logging

log = logging.getLogger("semaforr.heap")

M_TRIM_THRESHOLD = -1  # glibc's <malloc.h>
M_MMAP_THRESHOLD = -3

MMAP_THRESHOLD = 16 << 20  # bytes: glibc's ceiling for its own sliding threshold is 32 MiB
TRIM_THRESHOLD = 64 << 20


def keep_freed_memory(mmap_threshold: int = MMAP_THRESHOLD, trim_threshold: int = TRIM_THRESHOLD) -> bool:
    """Fix glibc's mmap and trim thresholds for this process; True when glibc took both."""
    try:  # the process's own symbols: libc is loaded already (find_library would run ldconfig)
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    took = mallopt(M_MMAP_THRESHOLD, mmap_threshold) == 1 and mallopt(M_TRIM_THRESHOLD, trim_threshold) == 1
    log.debug("heap thresholds: mmap %d B, trim %d B (%s)", mmap_threshold, trim_threshold,
              "set" if took else "not taken")
    return took
