"""glibc's allocator for processes that take large arrays block after block.

By default glibc serves an allocation above its mmap threshold (128 KiB at start; the dynamic
rule raises it up to 32 MiB as such chunks are freed) with a fresh ``mmap`` whose pages fault
in zeroed, and gives freed memory at the top of the heap back above its trim threshold; any
threshold set by hand (Dask's nanny sets ``MALLOC_TRIM_THRESHOLD_``) switches the dynamic rule
off (mallopt(3)). A node process receiving 0.8-8 MB stress blocks, or a fleet worker taking
2 MB batches, then faults every block's pages in again. Fixed thresholds at the values the
dynamic rule reaches (mmap 32 MiB, trim twice that) keep such buffers in the heap and reuse
them; a process keeps at most 64 MiB of freed heap.

* :func:`allocate_like_a_plain_process`: set them in this process (``mallopt``; the fleet's
  Dask workers, ``bogie_bringup.fleet.worker``);
* :data:`GLIBC_TUNABLES`: the same as glibc tunables, for the environment of a process about
  to start (the graph's node processes, ``process_graph``, and the launch files).
"""
from __future__ import annotations

import ctypes
import ctypes.util

#: glibc mallopt(3) parameters: the largest mmap threshold the dynamic rule reaches on a
#: 64-bit machine (DEFAULT_MMAP_THRESHOLD_MAX) and the trim threshold it pairs with it.
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
MMAP_THRESHOLD_BYTES = 32 << 20
TRIM_THRESHOLD_BYTES = 2 * MMAP_THRESHOLD_BYTES
#: The same thresholds as the value of the ``GLIBC_TUNABLES`` environment variable.
GLIBC_TUNABLES = (f"glibc.malloc.mmap_threshold={MMAP_THRESHOLD_BYTES}:"
                  f"glibc.malloc.trim_threshold={TRIM_THRESHOLD_BYTES}")


def allocate_like_a_plain_process() -> bool:
    """Fixed glibc thresholds in this process (see the module docstring); False where the C
    library has no ``mallopt`` (not glibc)."""
    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(M_TRIM_THRESHOLD,
                                                                                  TRIM_THRESHOLD_BYTES))
