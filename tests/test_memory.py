"""Tests for gesture_lit.memory: freed blocks stay in the process, so a reallocation faults no pages in."""

import json
import platform
import subprocess
import sys

import pytest

# Allocates a 64 MiB tensor and fills it, frees it, then does the same again; prints the minor page faults
# of the second round. With glibc's defaults the block is unmapped on free and every page faults again.
ROUND_TRIP = """
import json, resource, sys
import torch
from gesture_lit.memory import keep_freed_memory

applied = keep_freed_memory() if sys.argv[1] == "keep" else None
torch.empty(16 * 2**20).fill_(1.0)  # 64 MiB, freed at once
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
torch.empty(16 * 2**20).fill_(1.0)
print(json.dumps({"applied": applied, "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before}))
"""


def second_round_faults(mode: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", ROUND_TRIP, mode], capture_output=True, text=True, timeout=120, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the mallopt settings are glibc's")
def test_keep_freed_memory_reuses_a_freed_block_without_page_faults():
    pages = 64 * 2**20 // 4096
    default = second_round_faults("default")
    kept = second_round_faults("keep")
    assert default["faults"] > pages // 2, default  # glibc unmapped the block: its pages came back as faults
    assert kept["applied"] is True
    assert kept["faults"] < pages // 20, kept
