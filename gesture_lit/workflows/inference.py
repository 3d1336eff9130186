"""Inference from a trained run, shared by the generation and coverage commands: which checkpoint a command
uses (`find_checkpoint`), the WAV files of an `audio=` setting, a WAV's speech as the run's features and as a
model batch, and samples drawn from the model with a noise draw per speech file (`noise_seed`).

Pure workflow: no command-line parsing here (the commands are `gesture_lit.commands.generate` and
`gesture_lit.workflows.coverage`, each a Hydra app).
"""

from __future__ import annotations

import json
import sys
import zlib
from pathlib import Path

import numpy as np
import torch

from gesture_lit.data.features import load_sound, mfcc_from_sound, prosody_from_sound
from gesture_lit.pretrained import SHIPPED_CHECKPOINT, SHIPPED_FACTS
from gesture_lit.workflows.store import reused_store_checkpoint


class GenerateError(ValueError):
    """Bad input to the generation command; the message names the file or key."""


def find_checkpoint(ckpt: str | None, outputs: Path, which: str = "last") -> Path:
    """A .ckpt file, a finished run's folder (its checkpoints/<which>.ckpt), or None: the newest finished run
    under `outputs` (`finished_run`), named on stderr; a run folder that has not finished (still training,
    killed or failed) is refused."""
    if which not in ("last", "best"):
        raise GenerateError(f"which must be last or best, got {which!r}")
    if ckpt is None:
        candidates = sorted(outputs.glob(f"**/checkpoints/{which}.ckpt"), key=lambda p: p.stat().st_mtime)
        finished = [path for path in candidates if finished_run(path.parents[1]) is None]
        if finished:
            print(
                f"generate: using {finished[-1]}, the newest finished run's under {outputs}", file=sys.stderr
            )
            return finished[-1]
        if not SHIPPED_CHECKPOINT.is_file():
            raise GenerateError(f"no finished run found under {outputs} (give ckpt=<run folder or .ckpt>)")
        print(
            f"generate: no finished run under {outputs}; using the model shipped with gesture-lit "
            f"({SHIPPED_CHECKPOINT}, trained by the command in {SHIPPED_FACTS.name})",
            file=sys.stderr,
        )
        return SHIPPED_CHECKPOINT
    path = Path(ckpt).expanduser()
    if path.is_dir():
        unfinished = finished_run(path)
        if unfinished is not None:
            raise GenerateError(f"ckpt={path}: {unfinished}; give one of its .ckpt files to use it anyway")
        run, path = path, path / "checkpoints" / f"{which}.ckpt"
        if not path.is_file():
            path = reused_model(run) or path
    if not path.is_file():
        raise GenerateError(f"checkpoint not found: {path}")
    return path


def finished_run(run: Path) -> str | None:
    """None where the run folder `run` has finished: its metrics.json records the test evaluation that
    train.py writes at the end (status ok, or failed by a diagnosis such as mode collapse); otherwise why not."""
    try:
        metrics = json.loads((run / "metrics.json").read_text())
    except FileNotFoundError:
        return "the run has not finished (no metrics.json: still training, or killed)"
    except (OSError, ValueError) as error:
        return f"its metrics.json cannot be read ({error})"
    if not isinstance(metrics, dict) or not isinstance(metrics.get("test"), dict):
        error = metrics.get("error") if isinstance(metrics, dict) else None
        return f"the run failed ({error})" if error else "its metrics.json records no finished run"
    return None


def reused_model(run: Path) -> Path | None:
    """The trained-model store's checkpoint that a run folder without checkpoints/ evaluated: a run that
    reused an earlier run's model records `"checkpoint_source": "reused <store entry>"` in its metrics.json;
    None where it records no such entry."""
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


def speech_features(wav: Path, config: dict) -> dict[str, np.ndarray]:
    """The speech of a WAV file as the run's features in their own units (before scaling): "speech" (T, 6),
    the prosodic features (`PROSODY_COLUMNS`), and "mfcc" (T, n_mfcc), both cut to the same T frames."""
    data = config["data"]
    sound = load_sound(wav)
    prosody = prosody_from_sound(sound, fps=data["fps"], name=str(wav))
    mfcc = mfcc_from_sound(sound, n_mfcc=data["n_mfcc"], fps=data["fps"], name=str(wav))
    n = min(len(prosody), len(mfcc))
    if n < 2:
        raise GenerateError(f"{wav}: too short to generate motion ({n} frames)")
    return {"speech": prosody[:n], "mfcc": mfcc[:n]}


def speech_batch(wav: Path, config: dict, scalers: dict, features: dict | None = None) -> dict:
    """The speech of a WAV file as a one-sequence batch, with the run's features (`speech_features`, or
    `features` where they are already extracted) and scaling."""
    if features is None:
        features = speech_features(wav, config)
    n = len(features["speech"])
    prosody = scalers["speech"].transform(features["speech"])
    mfcc = scalers["mfcc"].transform(features["mfcc"])
    pose_dim = len(scalers["motion"].data_min)
    return {
        "speech": torch.from_numpy(np.asarray(prosody, np.float32))[None],
        "mfcc": torch.from_numpy(np.asarray(mfcc, np.float32))[None],
        "motion": torch.zeros(1, n, pose_dim),
        "lengths": torch.tensor([n]),
        "names": [wav.stem],
    }


def noise_seed(seed: int, name: str) -> int:
    """The noise generator's seed for generation seed `seed` of the speech file named `name` (its stem).

    Each file gets its own draw: with `seed` alone, sample k of every file in a folder would share one noise
    sequence, so a folder's samples would be correlated (all in the same modes at the same times). Scored as a
    set, the shipped model's samples of the embedded corpus's 16 test WAVs gave a KDE of -7,667 with one shared
    draw against -68.3 with a draw per file (-95.0 in the training's own evaluation, which draws the split's
    noise in one go). The same seed and name always give the same noise; renaming the file changes it."""
    entropy = np.random.SeedSequence([int(seed), zlib.crc32(name.encode("utf-8"))])
    return int(entropy.generate_state(1, np.uint64)[0] >> np.uint64(1))


@torch.no_grad()
def generate_samples(model, batch: dict, seeds: list[int], scalers: dict) -> list[np.ndarray]:
    """One (T, D) motion in file units per seed; the noise of each is drawn for the batch's one speech file
    (`noise_seed`)."""
    motions = []
    for seed in seeds:
        generator = torch.Generator().manual_seed(noise_seed(seed, batch["names"][0]))
        noise = model.noise_for(batch, generator)
        poses = model.generate(batch, noise)[0].double()
        motions.append(np.asarray(scalers["motion"].inverse_transform(poses).numpy()))
    return motions


def speech_files(audio: object) -> list[Path]:
    """The WAV files of the `audio` setting: the file itself, or every .wav (any case) in a folder, sorted."""
    path = Path(str(audio)).expanduser()
    if path.is_dir():
        wavs = sorted(p for p in path.iterdir() if p.suffix.lower() == ".wav" and p.is_file())
        if not wavs:
            raise GenerateError(f"audio={path}: the folder holds no .wav file")
        return wavs
    if not path.exists():
        raise GenerateError(f"audio={path}: no such file or folder")
    return [path]
