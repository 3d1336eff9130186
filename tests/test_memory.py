"""Tests for gesture_lit.infra.memory: freed blocks stay in the process, so a reallocation faults no pages in."""

import json
import platform
import subprocess
import sys

import pytest

# Allocates and fills a 64 MiB tensor, frees it, then allocates and fills a 32 MiB one; prints the minor page
# faults of the second. With glibc's defaults both are mmapped and the second faults all its pages in; with
# freed memory kept it is carved out of the first block's pages. (A second block of the same size need not
# fit: torch's aligned allocation asks for a little more than the freed block holds.)
ROUND_TRIP = """
import json, resource, sys
import torch
from gesture_lit.infra.memory import keep_freed_memory

applied = keep_freed_memory() if sys.argv[1] == "keep" else None
torch.empty(16 * 2**20).fill_(1.0)  # 64 MiB, freed at once
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
torch.empty(8 * 2**20).fill_(1.0)  # 32 MiB
print(json.dumps({"applied": applied, "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before}))
"""


def second_round_faults(mode: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", ROUND_TRIP, mode], capture_output=True, text=True, timeout=120, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the mallopt settings are glibc's")
def test_keep_freed_memory_reuses_a_freed_block_without_page_faults():
    pages = 32 * 2**20 // 4096  # of the second block
    default = second_round_faults("default")
    kept = second_round_faults("keep")
    assert default["faults"] > pages // 2, default  # glibc unmapped the block: its pages came back as faults
    assert kept["applied"] is True
    assert kept["faults"] < pages // 20, kept
