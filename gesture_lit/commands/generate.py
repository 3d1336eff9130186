"""Generate gestures for any speech file with a trained run: a Hydra app on `conf/generate.yaml`.

    python generate.py [ckpt=<run folder or .ckpt>] audio=<wav or folder of wavs> [noise=variating]
                       [noise.F=40] [seed=0] [samples=3] [out=<folder>] [which=last|best] [template=<bvh>]
                       [skeleton=<map>|auto] [video=true] [coverage_warning=0.02]
    python generate.py --help                               # every setting, with its value
    python generate.py -m audio=a.wav,b.wav seed=0,1        # a multirun: each job in its own folder

For each of `samples` noise seeds (seed, seed + 1, ...) it writes `<wav name>_sample<k>.npy` (T x 33 poses,
file units, 20 fps), `.bvh` (the full skeleton, by inverse kinematics, see `gesture_lit.workflows.export`; with
`skeleton`, another character's, `template`, its motion carried over onto its bones) and, with
video=true, `.mp4` (stick figure with the speech as sound track; the default where the optional `video`
extra, imageio-ffmpeg, is installed, and said so where it is not). Without `ckpt` it takes the most recent
finished run under outputs/ (naming it), or, where there is none, the model shipped inside the package
(`gesture_lit/pretrained/`). Nothing already there is replaced unless overwrite=true, and a killed run's
leftovers in an output folder are removed by the next run (`heal_interrupted`).
Features are extracted with the training run's settings and scaled with its scalers, both read from the
checkpoint, which is data: loading it runs no code from it (see `gesture_lit.workflows.checkpoint`). Where more than
`coverage_warning` (2 %) of a feature's frames lie outside the range of the model's training speech, one
warning line per WAV names the features and fractions (see `gesture_lit.workflows.coverage`). Exit status and error
reports: see `gesture_lit.commands.runner`.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from omegaconf import DictConfig, OmegaConf

from gesture_lit.commands.runner import command_app, in_multirun, run_app
from gesture_lit.data.bvh import load_bvh
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS, choose_skeleton, joint_roles, skeleton_from_data
from gesture_lit.infra.atomic import atomic_open, process_alive, remove_stale_temporaries, write_text_atomic
from gesture_lit.infra.checks import check_integer
from gesture_lit.workflows.checkpoint import CheckpointError, load_run
from gesture_lit.workflows.coverage import coverage_warning
from gesture_lit.workflows.export import export_bvh, retarget_positions
from gesture_lit.workflows.inference import (
    GenerateError,
    find_checkpoint,
    generate_samples,
    speech_batch,
    speech_features,
    speech_files,
)
from gesture_lit.workflows.render import render_video, video_writer_available


def template_skeleton(template: str | None, skeleton: dict | None):
    """The BVH skeleton the generated positions are exported onto: `template`, or the one stored in the
    checkpoint as data (the run's first training file's hierarchy)."""

    if template is not None:
        path = Path(template)
        if not path.is_file():
            raise GenerateError(f"template BVH not found: {path}")
        return load_bvh(path)
    if skeleton is None:
        raise GenerateError(
            "the checkpoint stores no skeleton (an older gesture-lit run): give template=<bvh>"
        )
    return skeleton_from_data(skeleton)


class ExportTarget(NamedTuple):
    """Where the samples' BVH files go: the skeleton, and how the model's joints reach it."""

    template: Any  # the Bvh the samples are exported onto
    joints: list[str]  # its nodes that play the model's joints, in the pose's order
    skeleton_map: str | None  # the map of conf/skeletons.yaml that named them; None: the model's own names
    retarget: Callable[[np.ndarray], np.ndarray] | None  # positions onto the template; None: as generated


def export_target(
    template: str | None, skeleton: str | None, skeleton_maps: Mapping, stored: dict | None, joints: list[str]
) -> ExportTarget:
    """The skeleton the samples are exported onto, from the `template` and `skeleton` settings.

    skeleton None: the template (or the checkpoint's stored skeleton) must have the model's joints, `joints`,
    and gets the positions as generated (the training character). skeleton a map name of `skeleton_maps` or
    auto (`choose_skeleton` on the template's nodes): another character; its nodes of that map play the
    paper's joints and the positions are carried over onto its bones (`retarget_positions`) from the
    checkpoint's stored training skeleton. GenerateError names the file and joints where they do not fit."""

    bvh = template_skeleton(template, stored)
    if skeleton is None:
        missing = [name for name in joints if name not in set(bvh.joint_names)]
        if missing:
            raise GenerateError(
                f"template={template} has no node {', '.join(missing)} (the model's joints): for another "
                "character give skeleton=<map>|auto (the maps of conf/skeletons.yaml)"
            )
        return ExportTarget(bvh, list(joints), None, None)
    if template is None:
        raise GenerateError(
            f"skeleton={skeleton} maps the joints of another character: give template=<bvh> too"
        )
    if stored is None:
        raise GenerateError(
            "the checkpoint stores no training skeleton (an older gesture-lit run): its motion cannot be carried "
            "onto another skeleton"
        )
    if len(joints) != len(UPPER_BODY_JOINTS):
        raise GenerateError(
            f"skeleton={skeleton} maps the paper's {len(UPPER_BODY_JOINTS)} joints; the model generates "
            f"{len(joints)} ({', '.join(joints)})"
        )
    maps = OmegaConf.to_container(skeleton_maps) if isinstance(skeleton_maps, DictConfig) else skeleton_maps
    try:
        name, names = choose_skeleton(bvh.joint_names, str(skeleton), maps or {}, str(template), "skeleton")
    except ValueError as error:
        raise GenerateError(str(error)) from None
    source = skeleton_from_data(stored)
    names = list(names)
    return ExportTarget(
        bvh, names, name, lambda motion: retarget_positions(motion, source, joints, bvh, names)
    )


def true_or_false(value: object, key: str) -> bool:
    """A yes / no setting `key`: true / false (also 1 / 0, yes / no)."""
    text = str(value).lower()
    if text not in ("1", "true", "yes", "0", "false", "no"):
        raise GenerateError(f"{key} must be true or false, got {value!r}")
    return text in ("1", "true", "yes")


def want_video(value: object) -> bool:
    """The `video` setting: true / false (also 1 / 0, yes / no), or None (not given): whether the video
    writer is installed."""

    available = video_writer_available()
    if value is None:
        if not available:
            print(
                "generate: no .mp4 videos: the video writer is not installed (pip install 'gesture-lit[video]'; "
                "video=false skips this note)",
                file=sys.stderr,
            )
        return available
    wanted = true_or_false(value, "video")
    if wanted and not available:
        raise GenerateError(
            "video=true needs the video writer: pip install 'gesture-lit[video]' (imageio-ffmpeg), or video=false"
        )
    return wanted


def output_folder(value: str | None, wav: Path, log_dir: Path) -> Path:
    """The folder the samples of `wav` go to: `value`; by default log_dir/generated/<wav name>. In a multirun
    each job has a folder of its own, the job's, or with `value` its subfolder of that name in `value`, so that
    jobs never write to the same names. GenerateError where it is a file."""
    from hydra.core.hydra_config import HydraConfig

    job = Path(HydraConfig.get().runtime.output_dir) if in_multirun() else None
    if value is not None:
        out = Path(str(value)).expanduser()
        if job is not None:
            out = out / job.name
    elif job is not None:
        out = job
    else:
        out = log_dir / "generated" / wav.stem
    if out.exists() and not out.is_dir():
        raise GenerateError(f"out={out}: is a file, not a folder")
    return out


def sample_names(wav: Path, samples: int, video: bool) -> list[str]:
    """The names of the files written for `wav`, in the order written: `<wav name>_sample<k>` (its whole name
    before .wav: take.1.wav gives take.1_sample0) with .npy, .bvh and, with `video`, .mp4, for k < `samples`."""
    extensions = (".npy", ".bvh", ".mp4") if video else (".npy", ".bvh")
    return [f"{wav.stem}_sample{k}{extension}" for k in range(samples) for extension in extensions]


def check_targets(targets: list[Path], overwrite: bool) -> None:
    """Refuse a run that would write one file twice (two speech files of one name) or, without `overwrite`,
    replace a file (or link) it did not write; with `overwrite`, say which files it replaces."""
    seen: set[Path] = set()
    for path in targets:
        if path in seen:
            raise GenerateError(
                f"{path}: two speech files of this name would write it; give them other names"
            )
        seen.add(path)
    existing = [path for path in targets if os.path.lexists(path)]
    if not existing:
        return
    more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
    if not overwrite:
        raise GenerateError(
            f"{existing[0]} exists{more}: give another out= or overwrite=true to replace what is there"
        )
    print(f"generate: overwrite=true: replacing {existing[0]}{more}", file=sys.stderr)


# Beside the samples while generate.py writes them (the process id in its name): names the files of the set, one
# a line after a first line that says what it is; removed once every file is written. One whose process is gone
# marks a set that a kill cut short (`heal_interrupted`).
INCOMPLETE_MARKER = "generate-incomplete.{pid}.txt"


def write_marker(out: Path, names: list[str]) -> Path:
    """Mark the set `names` in `out` as being written (`INCOMPLETE_MARKER`); returns the marker."""
    marker = out / INCOMPLETE_MARKER.format(pid=os.getpid())
    header = f"generate.py (process {os.getpid()}) is writing these files; while this file is here, they are"
    header += " an incomplete set"
    write_text_atomic(marker, "\n".join([header, *names]) + "\n")
    return marker


def heal_interrupted(out: Path) -> None:
    """Remove from `out` what a killed generate.py left: its temporaries (`remove_stale_temporaries`) and the
    files of each set it did not finish (named by its marker), one line on stderr for each."""
    for path in remove_stale_temporaries(out):
        print(f"generate: removed {path}, the temporary of a killed run", file=sys.stderr)
    for marker in sorted(out.glob(INCOMPLETE_MARKER.format(pid="*"))):
        pid = marker.name.split(".")[1]
        if not pid.isdigit() or process_alive(int(pid)):
            continue
        names = [name for name in marker.read_text().splitlines()[1:] if name and Path(name).name == name]
        removed = [name for name in names if os.path.lexists(out / name)]
        for name in removed:
            (out / name).unlink()
        marker.unlink()
        print(
            f"generate: {out}: removed the incomplete set of an interrupted run (process {pid}): "
            f"{', '.join(removed) or 'no file'}",
            file=sys.stderr,
        )


def make_folder(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise GenerateError(f"out={out}: cannot create the folder ({error.strerror or error})") from None


def noise_settings(cfg: DictConfig) -> tuple[str | None, int | None, float | None]:
    """(kind, F, p_repeat) given on the command line (None: the checkpoint's), checked."""
    noise = cfg.get("noise") or {}
    kind, F, p_repeat = noise.get("kind"), noise.get("F"), noise.get("p_repeat")
    if F is not None:
        F = check_integer(F, "noise.F", 1, error=GenerateError)
    if p_repeat is not None:
        if isinstance(p_repeat, bool) or not isinstance(p_repeat, (int, float)) or not 0.0 <= p_repeat <= 1.0:
            raise GenerateError(f"noise.p_repeat must be a probability from 0 to 1, got {p_repeat!r}")
        p_repeat = float(p_repeat)
    return kind, F, p_repeat


def coverage_limit(value: object) -> float | None:
    """The `coverage_warning` setting: a fraction from 0 to 1, or None (no check)."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise GenerateError(f"coverage_warning must be a fraction from 0 to 1 (or null), got {value!r}")
    return float(value)


def run(cfg: DictConfig) -> list[Path]:
    """Generate for the settings of conf/generate.yaml; returns the files written (nothing is left behind
    where it fails)."""
    if OmegaConf.is_missing(cfg, "audio"):
        raise GenerateError("audio=<wav file or folder> is required")
    wavs = speech_files(cfg.audio)
    kind, F, p_repeat = noise_settings(cfg)
    seed = check_integer(cfg.seed, "seed", 0, error=GenerateError)
    samples = check_integer(cfg.samples, "samples", 1, error=GenerateError)
    video = want_video(cfg.video)
    limit = coverage_limit(cfg.get("coverage_warning"))
    overwrite = true_or_false(cfg.get("overwrite", False), "overwrite")
    # checked before any work is done, made once there is output
    outs = [output_folder(cfg.out, wav, Path(cfg.paths.log_dir)) for wav in wavs]
    names = [sample_names(wav, samples, video) for wav in wavs]
    folder_sets: dict[Path, list[str]] = {}  # output folder -> the names of the files written there
    for out, wav_names in zip(outs, names):
        folder_sets.setdefault(out, []).extend(wav_names)
    for out in folder_sets:
        if out.is_dir():
            heal_interrupted(out)
    check_targets([out / name for out, wav_names in folder_sets.items() for name in wav_names], overwrite)
    checkpoint = find_checkpoint(cfg.ckpt, Path(str(cfg.outputs)), str(cfg.which))

    try:
        model, config, scalers, skeleton = load_run(checkpoint, eval_noise=kind, F=F, p_repeat=p_repeat)
        stored = getattr(model, "hparams", {})
        if kind == "variating" and None in (stored.get("F", 0), stored.get("p_repeat", 0)):
            # trained with one vector per sequence, it records no F or p_repeat: Algorithm 2's own settings
            F = F if F is not None else int(cfg.algorithm2.F)
            p_repeat = p_repeat if p_repeat is not None else float(cfg.algorithm2.p_repeat)
            model, config, scalers, skeleton = load_run(checkpoint, eval_noise=kind, F=F, p_repeat=p_repeat)
    except CheckpointError as error:
        raise GenerateError(str(error)) from None
    given = {"noise": kind, "noise.F": F, "noise.p_repeat": p_repeat}
    noise_options = [f"{key}={value}" for key, value in given.items() if value is not None]
    if noise_options and not model.is_generative:
        print(
            f"generate: warning: {checkpoint} holds a deterministic model ({type(model).__name__}), which takes "
            f"no noise: {' '.join(noise_options)} has no effect and every sample is the same",
            file=sys.stderr,
        )
    joints = list(config["data"]["joints"])
    target = export_target(cfg.template, cfg.get("skeleton"), cfg.get("skeleton_maps"), skeleton, joints)
    seeds = list(range(seed, seed + samples))
    key = getattr(model, "speech_feature", "speech")  # the features the model reads
    motions = []
    for wav in wavs:
        features = speech_features(wav, config)
        warning = coverage_warning(wav, features[key], scalers[key], key, limit)
        if warning is not None:
            print(warning, file=sys.stderr)
        motions.append(generate_samples(model, speech_batch(wav, config, scalers, features), seeds, scalers))

    fps = float(config["data"]["fps"])
    onto = "" if target.skeleton_map is None else f" on {cfg.template} (skeleton map {target.skeleton_map})"
    written: list[Path] = []
    markers: list[Path] = []
    reports: list[str] = []
    try:
        for out, folder_names in folder_sets.items():
            make_folder(out)
            markers.append(write_marker(out, folder_names))
        for wav, out, wav_motions in zip(wavs, outs, motions):
            for k, motion in enumerate(wav_motions):
                stem = f"{wav.stem}_sample{k}"
                written.append(out / f"{stem}.npy")
                with atomic_open(written[-1], "wb") as handle:  # replaces a link, never writes through it
                    np.save(handle, motion.astype(np.float32))
                written.append(out / f"{stem}.bvh")
                positions = motion if target.retarget is None else target.retarget(motion)
                error = export_bvh(
                    written[-1], positions, target.template, joint_names=target.joints, fps=fps
                )
                reports.append(
                    f"{out / stem}.bvh: {len(motion)} frames{onto}; IK position error max "
                    f"{error['max_error']:.3g} file units"
                )
                if video:
                    written.append(out / f"{stem}.mp4")
                    render_video(motion, written[-1], fps=fps, joint_names=joint_roles(joints), audio=wav)
    except BaseException as error:
        for path in written:  # no partial outputs
            path.unlink(missing_ok=True)
        if isinstance(error, OSError):  # full disk, read-only folder, ...
            failed = written[-1] if written else (markers[-1].parent if markers else outs[0])
            raise GenerateError(f"{failed}: cannot write it ({error.strerror or error})") from None
        if isinstance(error, RuntimeError):  # ffmpeg failed (its message names the file): on one line
            raise GenerateError(" ".join(str(error).split())[:500]) from None
        raise
    finally:
        for marker in markers:
            marker.unlink(missing_ok=True)
    for line in reports:  # only once every file is written
        print(line)
    return written


# Bad input: these errors, reported in one line, exit status 2; interrupted: the outputs so far are removed.
BAD_INPUT = (GenerateError, FileNotFoundError, ValueError)
app = command_app("generate", run, BAD_INPUT, 2, "partial outputs removed")


def main(argv: list[str] | None = None) -> int:
    """The command line (`argv`: its arguments, default the process's); returns the exit status: 0, 2 for
    bad input, 1 for Hydra's own report (an unknown key), 130 / 143 when interrupted by Ctrl-C / SIGTERM
    (either way the outputs written so far are removed)."""
    return run_app(app, argv)


if __name__ == "__main__":
    sys.exit(main())
