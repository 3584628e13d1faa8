"""Give the memory a phase of a run freed back to the operating system (glibc's ``malloc_trim``).

A run allocates and frees many arrays of a few MB each (the reference's samples, the engines' post-processing,
the metrics). glibc's allocator raises its mmap threshold after the first large block is freed, so later
blocks of that size come from the heap, and what is freed there stays in the process's resident set until it
is trimmed (tens of MB for a 200 s run at 2 kHz). :func:`release_freed_memory` trims
it between phases (after the setup, after each engine), so that the recordings, which import Rerun and the
Foxglove SDK and stream, start from the run's live data. It changes no number; on a C library without
``malloc_trim`` (musl, macOS, Windows) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc

__all__ = ["release_freed_memory"]

_TRIM = None  # the C library's malloc_trim once looked up, False when there is none


def _malloc_trim():
    global _TRIM
    if _TRIM is None:
        _TRIM = False
        try:
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
            trim = libc.malloc_trim
            trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
            _TRIM = trim
        except (OSError, AttributeError):
            pass
    return _TRIM


def release_freed_memory(collect: bool = False) -> bool:
    """Return the heap's free memory to the operating system; ``collect`` runs the garbage collector first.

    Returns
    -------
    bool
        Whether the C library could trim (glibc).
    """
    if collect:
        gc.collect()
    trim = _malloc_trim()
    if not trim:
        return False
    trim(0)
    return True
