"""Process-level tuning of the C allocator for the solver's tensor sizes.

The solver allocates and frees tensors of a few hundred KB to a few MB thousands of times per
second. glibc's malloc serves such sizes by ``mmap`` and hands them back on ``free`` (its
threshold adapts only up to the size it last freed), and it trims the heap's top back to the OS:
every new tensor then page-faults its memory in again. On a CPU that costs more than the
arithmetic (measured: the dense clearances of 32 samples of Barrett's 10 spheres and 13 links
against 512 random points, 8.7 -> 3.0 ms).
:func:`tune_malloc` raises both thresholds, so freed memory is reused. The price is that the
process keeps its peak heap until it exits.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import logging
import sys

__all__ = ["tune_malloc", "malloc_tuned"]

_log = logging.getLogger(__name__)
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
_state = {"tuned": False}


def tune_malloc(mmap_threshold: int = 32 * 1024 * 1024, trim_threshold: int = 1 << 30) -> bool:
    """Set glibc's ``M_MMAP_THRESHOLD`` and ``M_TRIM_THRESHOLD`` (bytes) for this process.

    Args:
        mmap_threshold: allocations at least this large use ``mmap``.
        trim_threshold: free memory above this at the heap's top goes back to the OS.
    Returns:
        True when applied; False where the C library is not glibc (nothing is changed).
    """
    for name, v in (("mmap_threshold", mmap_threshold), ("trim_threshold", trim_threshold)):
        if not 0 < int(v) < 2 ** 31:
            raise ValueError(f"{name} must be in (0, 2**31) bytes (a C int), got {v!r}")
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # musl and others have no mallopt
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    ok = bool(mallopt(_M_MMAP_THRESHOLD, int(mmap_threshold))) and bool(mallopt(_M_TRIM_THRESHOLD, int(trim_threshold)))
    if ok:
        _state["tuned"] = True
    else:
        _log.debug("mallopt refused mmap_threshold=%s trim_threshold=%s", mmap_threshold, trim_threshold)
    return ok


def malloc_tuned() -> bool:
    """Whether :func:`tune_malloc` has been applied in this process."""
    return _state["tuned"]
