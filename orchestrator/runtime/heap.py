"""Keep the memory of freed arrays in the process, so each fluid step's temporaries reuse it.

The particle side allocates a few dozen arrays of up to a few MB every fluid step. glibc hands
blocks above its mmap threshold (128 kB at start) back to the kernel when they are freed, and
the next step's arrays page-fault the same memory in again: on the seed case's 11,000 grains
that is about a third of the smoothed void fraction's time. Raising the mmap and trim thresholds
(``mallopt``) keeps freed blocks on the heap. Elsewhere than glibc this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
"""Blocks below this come from the heap (32 MB: glibc's largest on 64-bit)."""
TRIM_THRESHOLD_BYTES = 1024 * 1024 * 1024
"""Free memory at the heap's top kept up to this much (the steps' temporaries are far smaller)."""


def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds for this process; True if glibc took both."""
    name = ctypes.util.find_library("c")
    if name is None:
        return False
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
