"""Generate gestures for any speech file with a trained run.

    python generate.py ckpt=<run folder or .ckpt> audio=<wav> [noise=variating] [noise.F=40] [seed=0]
                       [samples=3] [out=<folder>] [which=last|best] [template=<bvh>] [video=true]

For each of `samples` noise seeds (seed, seed + 1, ...) it writes `<wav name>_sample<k>.npy` (T x 33 poses,
file units, 20 fps), `.bvh` (the full skeleton, by inverse kinematics, see `gesture_lit.export`) and, with
video=true, `.mp4` (stick figure with the speech as sound track; the default where the optional `video`
extra, imageio-ffmpeg, is installed, and said so where it is not). Without `ckpt` it takes the most recent run
under outputs/, or, where there is none, the model shipped inside the package (`gesture_lit/pretrained/`). Features are extracted with the training run's settings and scaled with its scalers, both read
from the checkpoint, which is data: loading it runs no code from it (see `gesture_lit.checkpoint`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch

from gesture_lit.data.features import load_sound, mfcc_from_sound, prosody_from_sound
from gesture_lit.interrupt import TERMINATED_STATUS, Terminated, sigterm_as_interrupt
from gesture_lit.noise import NOISE_KINDS

OPTIONS = {
    "ckpt": None,
    "audio": None,
    "noise": None,
    "noise.F": None,
    "noise.p_repeat": None,
    "seed": "0",
    "samples": "3",
    "out": None,
    "which": "last",
    "template": None,
    "video": None,  # default: true where the video writer (the `video` extra) is installed
    "outputs": "outputs",
}


class GenerateError(ValueError):
    """Bad input to the generation command; the message names the file or key."""


def parse_arguments(argv: list[str]) -> dict[str, str | None]:
    options = dict(OPTIONS)
    for argument in argv:
        key, sep, value = argument.partition("=")
        if not sep or key not in OPTIONS:
            raise GenerateError(
                f"unknown argument {argument!r}; expected key=value with key in {sorted(OPTIONS)}"
            )
        options[key] = value
    if options["audio"] is None:
        raise GenerateError("audio=<wav file> is required")
    return options


def find_checkpoint(ckpt: str | None, outputs: Path, which: str = "last") -> Path:
    """A .ckpt file, a run folder (its checkpoints/<which>.ckpt), or None: the newest run under `outputs`."""
    if which not in ("last", "best"):
        raise GenerateError(f"which must be last or best, got {which!r}")
    if ckpt is None:
        candidates = sorted(outputs.glob(f"**/checkpoints/{which}.ckpt"), key=lambda p: p.stat().st_mtime)
        if candidates:
            return candidates[-1]
        from gesture_lit.pretrained import SHIPPED_CHECKPOINT, SHIPPED_FACTS

        if not SHIPPED_CHECKPOINT.is_file():
            raise GenerateError(f"no trained run found under {outputs} (give ckpt=<run folder or .ckpt>)")
        print(
            f"generate: no run under {outputs}; using the model shipped with gesture-lit ({SHIPPED_CHECKPOINT}, "
            f"trained by the command in {SHIPPED_FACTS.name})",
            file=sys.stderr,
        )
        return SHIPPED_CHECKPOINT
    path = Path(ckpt).expanduser()
    if path.is_dir():
        run, path = path, path / "checkpoints" / f"{which}.ckpt"
        if not path.is_file():
            path = reused_model(run) or path
    if not path.is_file():
        raise GenerateError(f"checkpoint not found: {path}")
    return path


def reused_model(run: Path) -> Path | None:
    """The trained-model store's checkpoint that a run folder without checkpoints/ evaluated: a run that
    reused an earlier run's model records `"checkpoint_source": "reused <store entry>"` in its metrics.json;
    None where it records no such entry."""
    import json

    from gesture_lit.checkpoint import reused_store_checkpoint

    try:
        stored = reused_store_checkpoint(json.loads((run / "metrics.json").read_text()))
    except (OSError, ValueError):
        return None
    if stored is not None:
        print(
            f"generate: {run} reused a trained model; using its store entry {stored} (the checkpoint that run "
            "evaluated)",
            file=sys.stderr,
        )
    return stored


def load_run(checkpoint: Path, noise: str | None = None, chunk_frames: int | None = None, p_repeat=None):
    """(model in eval mode, the run's resolved config, the scalers, the stored skeleton data) from a
    gesture-lit checkpoint; see `gesture_lit.checkpoint` (loading runs no code from the file)."""
    from gesture_lit.checkpoint import CheckpointError, load_model, read_checkpoint
    from gesture_lit.data.datamodule import MinMaxScaler

    try:
        state = read_checkpoint(checkpoint)
        if not isinstance(state.get("config"), dict) or "GestureDataModule" not in state:
            raise CheckpointError(f"{checkpoint}: not a gesture-lit checkpoint (no config or scalers inside)")
        config = state["config"]
        data_state = state["GestureDataModule"]
        scalers = {k: MinMaxScaler.from_state_dict(v) for k, v in data_state["scalers"].items()}
        model = load_model(checkpoint, eval_noise=noise, chunk_frames=chunk_frames, p_repeat=p_repeat)
    except CheckpointError as error:
        raise GenerateError(str(error)) from None
    except (KeyError, TypeError, ValueError) as error:
        raise GenerateError(f"{checkpoint}: not a gesture-lit checkpoint ({error})") from None
    return model, config, scalers, data_state.get("skeleton")


def speech_batch(wav: Path, config: dict, scalers: dict) -> dict:
    """The speech of a WAV file as a one-sequence batch, with the run's features and scaling."""
    data = config["data"]
    sound = load_sound(wav)
    prosody = prosody_from_sound(sound, fps=data["fps"], name=str(wav))
    mfcc = mfcc_from_sound(sound, n_mfcc=data["n_mfcc"], fps=data["fps"], name=str(wav))
    n = min(len(prosody), len(mfcc))
    if n < 2:
        raise GenerateError(f"{wav}: too short to generate motion ({n} frames)")
    prosody = scalers["speech"].transform(prosody[:n])
    mfcc = scalers["mfcc"].transform(mfcc[:n])
    pose_dim = len(scalers["motion"].data_min)
    return {
        "speech": torch.from_numpy(np.asarray(prosody, np.float32))[None],
        "mfcc": torch.from_numpy(np.asarray(mfcc, np.float32))[None],
        "motion": torch.zeros(1, n, pose_dim),
        "lengths": torch.tensor([n]),
        "names": [wav.stem],
    }


@torch.no_grad()
def generate_samples(model, batch: dict, seeds: list[int], scalers: dict) -> list[np.ndarray]:
    """One (T, D) motion in file units per seed."""
    motions = []
    for seed in seeds:
        generator = torch.Generator().manual_seed(seed)
        noise = model.noise_for(batch, generator)
        poses = model.generate(batch, noise)[0].double()
        motions.append(np.asarray(scalers["motion"].inverse_transform(poses).numpy()))
    return motions


def template_skeleton(template: str | None, skeleton: dict | None):
    """The BVH skeleton the generated positions are exported onto: `template`, or the one stored in the
    checkpoint as data (the run's first training file's hierarchy)."""
    from gesture_lit.data.bvh import load_bvh
    from gesture_lit.skeleton import skeleton_from_data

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


def want_video(value: str | None) -> bool:
    """The `video` option: true / false, or None (not given): whether the video writer is installed."""
    from gesture_lit.render import video_writer_available

    available = video_writer_available()
    if value is None:
        if not available:
            print(
                "generate: no .mp4 videos: the video writer is not installed (pip install 'gesture-lit[video]'; "
                "video=false skips this note)",
                file=sys.stderr,
            )
        return available
    if value.lower() not in ("1", "true", "yes", "0", "false", "no"):
        raise GenerateError(f"video must be true or false, got {value!r}")
    wanted = value.lower() in ("1", "true", "yes")
    if wanted and not available:
        raise GenerateError(
            "video=true needs the video writer: pip install 'gesture-lit[video]' (imageio-ffmpeg), or video=false"
        )
    return wanted


def output_folder(value: str | None, wav: Path) -> Path:
    """The folder the samples go to (default outputs/generated/<wav name>); GenerateError where it is a file."""
    out = Path(value or Path("outputs") / "generated" / wav.stem).expanduser()
    if out.exists() and not out.is_dir():
        raise GenerateError(f"out={out}: is a file, not a folder")
    return out


def make_folder(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise GenerateError(f"out={out}: cannot create the folder ({error.strerror or error})") from None


def run(argv: list[str]) -> list[Path]:
    options = parse_arguments(argv)
    wav = Path(options["audio"]).expanduser()
    if options["noise"] is not None and options["noise"] not in NOISE_KINDS:
        raise GenerateError(f"noise must be one of {NOISE_KINDS}, got {options['noise']!r}")
    try:
        seed, samples = int(options["seed"]), int(options["samples"])
        chunk = int(options["noise.F"]) if options["noise.F"] else None
        p_repeat = float(options["noise.p_repeat"]) if options["noise.p_repeat"] else None
    except ValueError as error:
        raise GenerateError(
            f"seed, samples and noise.F take integers, noise.p_repeat a number: {error}"
        ) from error
    if samples < 1:
        raise GenerateError(f"samples must be >= 1, got {samples}")
    if chunk is not None and chunk < 1:
        raise GenerateError(f"noise.F must be >= 1 frame, got {chunk}")
    if p_repeat is not None and not 0.0 <= p_repeat <= 1.0:
        raise GenerateError(f"noise.p_repeat must be a probability from 0 to 1, got {p_repeat}")
    video = want_video(options["video"])
    out = output_folder(options["out"], wav)  # checked before any work is done, made once there is output
    checkpoint = find_checkpoint(options["ckpt"], Path(options["outputs"]), options["which"])
    model, config, scalers, skeleton = load_run(checkpoint, options["noise"], chunk, p_repeat)
    noise_options = [f"{k}={options[k]}" for k in ("noise", "noise.F", "noise.p_repeat") if options[k]]
    if noise_options and not model.is_generative:
        print(
            f"generate: warning: {checkpoint} holds a deterministic model ({type(model).__name__}), which takes "
            f"no noise: {' '.join(noise_options)} has no effect and every sample is the same",
            file=sys.stderr,
        )
    batch = speech_batch(wav, config, scalers)
    motions = generate_samples(model, batch, list(range(seed, seed + samples)), scalers)

    from gesture_lit.export import export_bvh

    template = template_skeleton(options["template"], skeleton)
    make_folder(out)
    fps = float(config["data"]["fps"])
    joints = list(config["data"]["joints"])
    written: list[Path] = []
    reports: list[str] = []
    try:
        for k, motion in enumerate(motions):
            stem = out / f"{wav.stem}_sample{k}"
            written.append(stem.with_suffix(".npy"))
            np.save(written[-1], motion.astype(np.float32))
            written.append(stem.with_suffix(".bvh"))
            error = export_bvh(written[-1], motion, template, joint_names=joints, fps=fps)
            reports.append(
                f"{stem}.bvh: {len(motion)} frames; IK position error max {error['max_error']:.3g} file units"
            )
            if video:
                from gesture_lit.render import render_video

                written.append(stem.with_suffix(".mp4"))
                render_video(motion, written[-1], fps=fps, joint_names=joints, audio=wav)
    except BaseException as error:
        for path in written:  # no partial outputs
            path.unlink(missing_ok=True)
        if isinstance(error, OSError):  # full disk, read-only folder, ...
            raise GenerateError(f"{written[-1]}: cannot write it ({error.strerror or error})") from None
        if isinstance(error, RuntimeError):  # ffmpeg failed (its message names the file): on one line
            raise GenerateError(" ".join(str(error).split())[:500]) from None
        raise
    for line in reports:  # only once every file is written
        print(line)
    return written


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status: 0, 2 for bad input, 130 / 143 when interrupted by Ctrl-C
    / SIGTERM (either way the outputs written so far are removed)."""
    try:
        with sigterm_as_interrupt():
            written = run(sys.argv[1:] if argv is None else argv)
    except (GenerateError, FileNotFoundError, ValueError) as error:
        print(f"generate: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as error:
        terminated = isinstance(error, Terminated)
        print(f"generate: {error or 'interrupted'}; partial outputs removed", file=sys.stderr)
        return TERMINATED_STATUS if terminated else 130
    for path in written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
