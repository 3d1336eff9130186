"""`python -m gesture_lit.commands.render <file.npy | file.bvh> [audio=<wav>] [out=<file.mp4>] ...`: a stick-figure
video with the speech as sound track (`gesture_lit.workflows.render` says what is drawn and every setting). A
Hydra app on conf/render.yaml (`--help`, `-m`); exit status 0, 1 for bad input, 130 / 143 when interrupted.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from gesture_lit.commands.runner import command_app, in_multirun, run_app
from gesture_lit.workflows.render import load_motion, parse_size, render_video


def _number(value, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{key} takes a number, got {value!r}")
    return float(value)


def render_command(cfg: DictConfig) -> list[Path]:
    """Render the video of the settings of conf/render.yaml; returns [the .mp4 written]."""
    if OmegaConf.is_missing(cfg, "motion"):
        raise ValueError("motion=<file.npy | file.bvh> is required")
    source = Path(str(cfg.motion)).expanduser()
    fps = _number(cfg.fps, "fps")
    max_seconds = None if cfg.max_seconds is None else _number(cfg.max_seconds, "max_seconds")
    size = parse_size(cfg.size)
    positions, names, bones, fps = load_motion(source, fps, max_seconds)
    if cfg.out is not None:
        out = Path(str(cfg.out)).expanduser()
    elif in_multirun():
        out = Path(cfg.paths.output_dir) / f"{source.stem}.mp4"
    else:
        out = source.with_suffix(".mp4")
    render_video(
        positions,
        out,
        fps=fps,
        joint_names=names,
        audio=None if cfg.audio is None else Path(str(cfg.audio)).expanduser(),
        bones=bones,
        title=source.name if cfg.title is None else str(cfg.title),
        size=size,
        max_seconds=max_seconds,
    )
    return [out]


# Bad input: these errors, reported in one line, exit status 1; interrupted: the temporary video is removed.
app = command_app("render", render_command, (ValueError, OSError, RuntimeError), 1, "no video written")


def _as_override(path: str) -> str:
    """`motion=<path>`, the path quoted where Hydra's override grammar would read its characters."""
    if re.fullmatch(r"[\w./~+@%-]+", path):
        return f"motion={path}"
    return "motion='" + path.replace("\\", "\\\\").replace("'", "\\'") + "'"


def main(argv=None) -> int:
    """The command line (see the module docstring; `argv`: its arguments, default the process's). Returns
    the exit status: 0, 1 with a one-line message, 130 / 143 when interrupted."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and "=" not in argv[0] and not argv[0].startswith("-"):
        argv[0] = _as_override(argv[0])  # the motion file given first, as before the Hydra command line
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
