"""`python -m gesture_lit.commands.coverage audio=<wav or folder> [ckpt=<run folder or .ckpt>]`: the fraction of
each speech feature's frames outside a model's training range, per recording (`gesture_lit.workflows.coverage`).
A Hydra app on conf/coverage.yaml (`--help`; exit status as `gesture_lit.commands.runner`'s).
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import OmegaConf

from gesture_lit.commands.runner import command_app, run_app
from gesture_lit.pretrained import SHIPPED_CHECKPOINT
from gesture_lit.workflows.coverage import (
    measure,
    pooled,
)
from gesture_lit.workflows.inference import GenerateError, find_checkpoint, speech_files


def coverage_command(cfg) -> list[Path]:
    """Print the coverage of `cfg.audio`'s recordings against `cfg.ckpt`'s training range (conf/coverage.yaml);
    writes nothing."""
    if OmegaConf.is_missing(cfg, "audio"):
        raise GenerateError("audio=<wav file or folder> is required")
    wavs = speech_files(cfg.audio)
    checkpoint = (
        SHIPPED_CHECKPOINT
        if cfg.ckpt is None
        else find_checkpoint(str(cfg.ckpt), Path(str(cfg.outputs)), str(cfg.which))
    )
    rows = measure(wavs, checkpoint)
    print(
        f"% of frames outside the training range of {checkpoint} (in brackets: the farthest value past the "
        "range, in % of the range's width)"
    )
    labelled = [(str(wav), row) for wav, row in zip(wavs, rows)]
    if len(rows) > 1:
        labelled.append((f"all {len(rows)} recordings", pooled(rows)))
    for label, row in labelled:
        cells = ", ".join(
            f"{name} {100 * row.outside[name]:.1f} % ({100 * row.beyond[name]:.0f} %)" for name in row.outside
        )
        print(f"{label} ({row.frames} frames): {cells}")
    return []


def _app():
    # Bad input (a missing or unreadable WAV, a checkpoint that is not one): one line, exit status 2.
    return command_app(
        "coverage", coverage_command, (GenerateError, OSError, ValueError), 2, "nothing written"
    )


def main(argv: list[str] | None = None) -> int:
    """`python -m gesture_lit.commands.coverage audio=<wav or folder> [ckpt=<run or .ckpt>]`: a Hydra app on
    conf/coverage.yaml (`--help` lists every setting)."""
    return run_app(_app(), argv)


if __name__ == "__main__":
    sys.exit(main())
