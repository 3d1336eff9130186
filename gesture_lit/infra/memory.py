"""Keep freed memory in the process instead of handing it back to the operating system (glibc only).

glibc's malloc serves every block above its mmap threshold (at most 32 MiB) with a fresh `mmap` and unmaps
it on free; smaller freed blocks at the top of the heap are returned with `brk` once they pass the trim
threshold. Torch on a CPU allocates through malloc without a cache of its own, so each LSTM call's
workspace, gates and gradients (tens of MiB for a bucket of 24 sequences of 600 frames) arrive as new
pages that the kernel zero-fills one 4 KiB page fault at a time. Measured on this project's 2-core machine
for one Algorithm-1 iteration at the paper's sizes (batch 32, k_unroll 10, sequences of 200-600 frames):
the batched GanModule took 2.2 million page faults and spent 16% of its CPU time in the kernel; the same
work one sequence at a time took 0.2 million (3%). With mmap off and the trim threshold high, freed blocks
are reused from the heap: the batched iteration went from 12.3-13.1 s to 10.5-11.6 s, the per-sequence
loop stayed at 24-26 s (`benchmarks/bench_train.py`). The quick preset's 60-frame chunks stay below the
mmap threshold: its fit time did not change (34 s either way for 60 iterations).

The cost is memory. The process keeps its heap (beyond `trim_threshold` of free memory at its top, which
is still returned), and the heap fragments: torch's aligned allocations need a little more than a freed
block of the same size holds, so blocks are reused for smaller requests and the heap grows until its free
blocks cover the mix. For the iteration above, resident memory rose to 4.6 GiB over 24 iterations and then
held (3.3 GiB after the first, 4.57-4.59 from the 14th on), against a 2.0 GiB peak with glibc's defaults.
Transparent huge pages (torch's THP_MEM_ALLOC_ENABLE) were slower here: the kernel compacts memory to find
them.
"""

import ctypes

# mallopt parameters, from glibc's malloc.h
_M_TRIM_THRESHOLD = -1
_M_MMAP_MAX = -4


def keep_freed_memory(trim_threshold: int = 1 << 30) -> bool:
    """Stop glibc from unmapping freed blocks and trimming the heap below `trim_threshold` bytes free.

    Applies to the whole process (and to processes it forks) from the call on. Returns True if the
    settings were applied, False where the C library has no `mallopt` (not glibc: macOS, musl, Windows).
    """
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the symbols already loaded into this process, libc's among them
    except (OSError, TypeError, AttributeError):  # no mallopt, or no way to look it up (Windows)
        return False
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    # mallopt returns 1 on success; glibc caps values it cannot take rather than failing
    return bool(mallopt(_M_MMAP_MAX, 0)) and bool(mallopt(_M_TRIM_THRESHOLD, min(trim_threshold, 2**31 - 1)))
