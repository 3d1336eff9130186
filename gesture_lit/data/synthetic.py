"""A synthetic co-speech gesture corpus whose p(gesture | speech) is known and multimodal.

No real corpus can be downloaded, so the default one is generated on first use: seeded, deterministic, real
WAV and BVH files in the paper's (Takeuchi) layout, so that the whole real pipeline (Parselmouth features,
BVH reader, forward kinematics, resampling) runs on it::

    root/speech/audio{id}.wav     22050 Hz, 16-bit mono speech-like signal
    root/motion/gesture{id}.bvh   upper-body motion, 24 or 100 fps (alternating between files)
    root/motion/gesture{id}.json  the plan: phrases, syllables, accents, loudness, drawn modes, fps, seed
    root/corpus.json              parameters and ids per split, written last (its presence = complete)

Ids follow the paper's split rule: train 20, 21, ...; test even ids 1092, 1094, ...; dev odd ids 1093, ...

Speech. The utterance is a sequence of phrases separated by pauses (0.3 to 0.8 s of near silence). A phrase
is a run of syllables at 3 to 6 per second; a syllable is a harmonic vowel (12 harmonics with a random
spectral tilt) under a smooth loudness envelope, sometimes preceded by a fricative-like noise burst. f0
declines over each phrase from a speaker's base of 85 to 230 Hz (low male to high female voices); about one
syllable in four is *accented*: louder and with an f0 rise of 30 to 50 % peaking at the centre of its vowel
(the syllable's ``nucleus_s``). Each file is recorded at its own level (a gain of -6 to +3 dB), as real
recordings are. The voice range and the level spread are wide enough that the prosody of the shipped real
speech (CMU ARCTIC) lies inside the training split's range (docs/corpus.md, "Speech the model has not seen").

Motion. For each phrase a gesture *mode* is drawn (`MODES`, probabilities `mode_probs`): which hand(s) gesture
and at which height. The active hand(s) rise from rest (arms hanging) into gesture space during the pause
before the phrase, hold there for the whole phrase with a beat stroke (a Gaussian pulse of the elbow and
shoulder flexion, sd 0.07 s, peak at the accent's ``nucleus_s``, size proportional to its loudness) on every
accented syllable, and are back at rest by the middle of the next pause. Spine, neck, head, hips and hands
sway a little everywhere (smooth random sinusoids); the head also nods on accents. The same speech is thus
answered by clearly different gestures, with beat timing tied to the speech.

Each file's plan (gesture{id}.json: phrases, syllables, accents, drawn modes) and the rule that reads a
phrase's mode back from motion are the corpus's truth, in `gesture_lit.data.corpus_truth`.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import wave
from pathlib import Path

import numpy as np
from scipy.signal.windows import tukey
from tqdm.auto import tqdm

from gesture_lit.data.bvh import Bvh, save_bvh
from gesture_lit.data.corpus_truth import MODES, hands_of, true_mode_distribution
from gesture_lit.data.synthetic_skeleton import HIPS_HEIGHT, SKELETON, skeleton_joints
from gesture_lit.data.synthetic_v3 import sample_motion_v3

# The generator's versions: a corpus made by another version (or with other parameters) is regenerated.
# 2: voices 85-230 Hz (was 110-140), f0 limits 75-500 Hz (was 90-250), a recording gain per file.
# 3: the motion of `gesture_lit.data.synthetic_v3` (a moving torso, gestures loosely tied to speech, jitter);
#    version 2's speech plan for the same seed and id, with a voiced murmur through each phrase
#    (`CONNECTED_SPEECH_LEVEL`). Version 2 stays available (`version=2`).
GENERATOR_VERSION = 3
VERSIONS = (2, 3)

# Utterance durations: "uniform" in [min_duration_s, max_duration_s]; "paper": a gamma distribution with the
# paper corpus's mean (298 min over 1,049 sentences: 17 s) and a spread of 8 s, redrawn until it falls in
# [min_duration_s, max_duration_s] (use it with a wider range, e.g. 4 to 45 s). Version 3 only.
DURATION_DISTRIBUTIONS = ("uniform", "paper")
PAPER_DURATION_MEAN_S = 17.0
PAPER_DURATION_SD_S = 8.0

# The paper's id ranges (train 20..1091, test even 1092..1182, dev odd 1093..1181).
FIRST_ID = {"train": 20, "test": 1092, "dev": 1093}
ID_STEP = {"train": 1, "test": 2, "dev": 2}
MAX_COUNT = {"train": 1072, "test": 46, "dev": 45}

# Speech.
PAUSE_RANGE_S = (0.3, 0.8)
EDGE_PAUSE_RANGE_S = (0.2, 0.4)  # silence at the start and at the end of the file
PHRASE_RANGE_S = (1.2, 3.0)
MIN_PHRASE_S = 0.8
F0_LIMITS_HZ = (75.0, 500.0)  # inside Praat's default pitch range (75 to 600 Hz), which the features use
MAX_GAIN_DB = 3.0  # a louder recording level could clip (the loudest vowel peaks at 0.6 of full scale)
SYLLABLE_RATE_RANGE = (3.0, 6.0)  # syllables per second
N_HARMONICS = 12
BACKGROUND_NOISE = 2e-4  # sd of the noise floor, full scale = 1
# Version 3: amplitude of the voiced murmur through each phrase (an unaccented vowel peaks at 0.2-0.3).
CONNECTED_SPEECH_LEVEL = 0.06

# Motion: arm poses as (abduction, shoulder flexion, elbow flexion, clavicle raise), degrees.
REST_POSE = np.array([6.0, 0.0, 8.0, 0.0])
GESTURE_POSES = {"low": np.array([10.0, 22.0, 68.0, 1.0]), "high": np.array([12.0, 62.0, 68.0, 4.0])}
POSE_JITTER = np.array([3.0, 5.0, 7.0, 1.0])  # per-phrase uniform jitter (+-) of a gesture pose
BEAT_SD_S = 0.07
BEAT_ELBOW_DEG = 20.0  # elbow flexion added by a beat of loudness 1
BEAT_SHOULDER_DEG = 6.0
HEAD_NOD_DEG = 3.0

# Idle sway amplitudes (degrees, or cm for positions) per (joint, channel).
IDLE_SWAY = {
    ("Hips", "Xposition"): 1.0, ("Hips", "Yposition"): 0.3, ("Hips", "Zposition"): 1.0,
    ("Hips", "Xrotation"): 0.5, ("Hips", "Yrotation"): 2.0, ("Hips", "Zrotation"): 0.5,
    ("Spine", "Xrotation"): 1.5, ("Spine", "Yrotation"): 1.5, ("Spine", "Zrotation"): 1.0,
    ("Spine1", "Xrotation"): 1.0, ("Spine1", "Yrotation"): 1.0, ("Spine1", "Zrotation"): 1.0,
    ("Neck", "Xrotation"): 1.5, ("Neck", "Yrotation"): 2.0, ("Neck", "Zrotation"): 1.0,
    ("Head", "Xrotation"): 3.0, ("Head", "Yrotation"): 3.0, ("Head", "Zrotation"): 2.0,
    ("LeftArm", "Xrotation"): 3.0, ("RightArm", "Xrotation"): 3.0,
    ("LeftHand", "Xrotation"): 3.0, ("LeftHand", "Yrotation"): 3.0, ("LeftHand", "Zrotation"): 3.0,
    ("RightHand", "Xrotation"): 3.0, ("RightHand", "Yrotation"): 3.0, ("RightHand", "Zrotation"): 3.0,
}  # fmt: skip
POSE_SWAY_DEG = np.array([1.0, 1.5, 1.5, 0.5])  # idle sway added to each arm's pose parameters


# ----------------------------------------------------------------------------------------------------------
# Speech


def _plan_speech(
    rng: np.random.Generator, duration_s: float, f0_base_range_hz: list[float], gain_range_db: list[float]
) -> dict:
    """Phrases, syllables, accents, the f0 base (uniform in `f0_base_range_hz`, Hz) and the recording level
    (uniform in `gain_range_db`, dB) of one utterance of `duration_s` seconds."""
    end_limit = duration_s - rng.uniform(*EDGE_PAUSE_RANGE_S)
    spans = []
    t = rng.uniform(*EDGE_PAUSE_RANGE_S)
    while True:
        length, pause = rng.uniform(*PHRASE_RANGE_S), rng.uniform(*PAUSE_RANGE_S)
        if t + length + pause + MIN_PHRASE_S > end_limit:  # no room for another phrase: this one fills
            spans.append((t, end_limit))
            break
        spans.append((t, t + length))
        t += length + pause

    phrases = []
    for start, end in spans:
        n_syllables = max(2, int(round((end - start) * rng.uniform(*SYLLABLE_RATE_RANGE))))
        period = (end - start) / n_syllables
        accented = _draw_accents(rng, n_syllables)
        syllables = []
        for k in range(n_syllables):
            onset = start + k * period
            offset = onset + period * rng.uniform(0.72, 0.88)
            unvoiced_s = min(0.3 * (offset - onset), rng.uniform(0.04, 0.07)) if rng.random() < 0.35 else 0.0
            voiced_start = onset + 0.8 * unvoiced_s
            is_accent = bool(k in accented)
            syllables.append(
                dict(
                    onset_s=onset,
                    end_s=offset,
                    nucleus_s=0.5 * (voiced_start + offset),
                    accented=is_accent,
                    loudness=rng.uniform(0.75, 1.0) if is_accent else rng.uniform(0.35, 0.55),
                    f0_rise=rng.uniform(1.3, 1.5) if is_accent else 1.0,
                    unvoiced_s=unvoiced_s,
                )
            )
        phrases.append(
            dict(
                start_s=start,
                end_s=syllables[-1]["end_s"],
                f0_start_hz=None,  # filled below, once the speaker's base is known
                f0_end_hz=None,
                mode=None,
                syllables=syllables,
            )
        )
    f0_base = rng.uniform(*f0_base_range_hz)
    for phrase in phrases:
        phrase["f0_start_hz"] = f0_base * rng.uniform(1.05, 1.15)
        phrase["f0_end_hz"] = f0_base * rng.uniform(0.82, 0.9)
    gain_db = rng.uniform(*gain_range_db)  # drawn last: the timings and accents above do not depend on it
    return dict(duration_s=duration_s, f0_base_hz=f0_base, gain_db=gain_db, phrases=phrases)


def _draw_accents(rng: np.random.Generator, n_syllables: int) -> set[int]:
    """About one syllable in four, never two neighbours (so beat strokes stay apart)."""
    wanted = max(1, int(round(n_syllables / 4)))
    accents: set[int] = set()
    for k in rng.permutation(n_syllables):
        if len(accents) == wanted:
            break
        if k - 1 not in accents and k + 1 not in accents:
            accents.add(int(k))
    return accents


def _f0_contour(plan: dict, t: np.ndarray) -> np.ndarray:
    """f0 (Hz) at times t: declining within each phrase, with a Gaussian rise at each accent."""
    f0 = np.full_like(t, plan["f0_base_hz"])
    for phrase in plan["phrases"]:
        start, end = phrase["start_s"], phrase["end_s"]
        inside = (t >= start - 0.05) & (t <= end + 0.05)
        u = np.clip((t[inside] - start) / (end - start), 0.0, 1.0)
        line = phrase["f0_start_hz"] + u * (phrase["f0_end_hz"] - phrase["f0_start_hz"])
        gain = np.ones_like(line)
        for s in phrase["syllables"]:
            if s["accented"]:
                sd = 0.4 * (s["end_s"] - s["onset_s"] - 0.8 * s["unvoiced_s"])
                gain += (s["f0_rise"] - 1.0) * np.exp(-0.5 * ((t[inside] - s["nucleus_s"]) / sd) ** 2)
        f0[inside] = line * gain
    return np.clip(f0, *F0_LIMITS_HZ)


def _synthesize_speech(
    plan: dict, sample_rate: int, rng: np.random.Generator, connected_level: float = 0.0
) -> np.ndarray:
    """The waveform of a plan: (n_samples,) int16. connected_level > 0 (version 3: `CONNECTED_SPEECH_LEVEL`)
    adds a quiet voiced murmur of that amplitude (full scale = 1) through each phrase, so that, as in connected
    speech, the level between syllables stays well above the pauses; it draws no random numbers."""
    n_samples = int(round(plan["duration_s"] * sample_rate))
    t = np.arange(n_samples) / sample_rate
    phase = 2.0 * np.pi * np.cumsum(_f0_contour(plan, t)) / sample_rate
    signal = rng.normal(0.0, BACKGROUND_NOISE, n_samples)
    harmonics = np.arange(1, N_HARMONICS + 1)[:, None]
    if connected_level > 0:
        amplitudes = harmonics[:, 0] ** -1.3
        for phrase in plan["phrases"]:
            i0, i1 = int(phrase["start_s"] * sample_rate), int(phrase["end_s"] * sample_rate)
            murmur = (amplitudes / amplitudes.sum()) @ np.sin(harmonics * phase[i0:i1])
            signal[i0:i1] += connected_level * tukey(i1 - i0, 0.1) * murmur
    for phrase in plan["phrases"]:
        for s in phrase["syllables"]:
            i0, i1 = int(s["onset_s"] * sample_rate), int(s["end_s"] * sample_rate)
            n_unvoiced = int(s["unvoiced_s"] * sample_rate)
            if n_unvoiced > 0:  # fricative: high-passed white noise
                noise = np.diff(rng.normal(0.0, 1.0, n_unvoiced + 1))
                signal[i0 : i0 + n_unvoiced] += 0.06 * s["loudness"] * tukey(n_unvoiced, 0.5) * noise
            v0 = i0 + int(0.8 * n_unvoiced)
            tilt = rng.uniform(1.0, 1.6)
            amplitudes = harmonics[:, 0] ** -tilt
            vowel = (amplitudes / amplitudes.sum()) @ np.sin(harmonics * phase[v0:i1])
            signal[v0:i1] += 0.6 * s["loudness"] * tukey(i1 - v0, 0.6) * vowel
    signal *= 10.0 ** (plan["gain_db"] / 20.0)
    return np.round(np.clip(signal, -1.0, 1.0) * 32767).astype("<i2")


def _write_wav(path: Path, samples: np.ndarray, sample_rate: int) -> None:
    with wave.open(str(path), "wb") as f:
        f.setnchannels(1)
        f.setsampwidth(2)
        f.setframerate(sample_rate)
        f.writeframes(samples.astype("<i2").tobytes())


# ----------------------------------------------------------------------------------------------------------
# Motion


def _smooth_noise(rng: np.random.Generator, t: np.ndarray, amplitude: float) -> np.ndarray:
    """Sum of three slow sinusoids (0.1 to 0.7 Hz) with random phases; |value| <= amplitude."""
    weights = rng.uniform(0.5, 1.0, 3)
    weights *= amplitude / weights.sum()
    freqs = rng.uniform(0.1, 0.7, 3)
    phases = rng.uniform(0.0, 2.0 * np.pi, 3)
    return (weights[:, None] * np.sin(2.0 * np.pi * freqs[:, None] * t + phases[:, None])).sum(axis=0)


def _ease_keyframes(t: np.ndarray, key_times: np.ndarray, key_values: np.ndarray) -> np.ndarray:
    """Raised-cosine interpolation between keyframes: t (T,), key_times (K,), key_values (K, P) -> (T, P)."""
    k = np.clip(np.searchsorted(key_times, t, side="right") - 1, 0, len(key_times) - 2)
    u = np.clip((t - key_times[k]) / (key_times[k + 1] - key_times[k]), 0.0, 1.0)
    w = (0.5 - 0.5 * np.cos(np.pi * u))[:, None]
    return key_values[k] + w * (key_values[k + 1] - key_values[k])


def sample_motion(plan: dict, seed: int, fps: float | None = None) -> tuple[Bvh, list[str]]:
    """Draw a motion for the speech of `plan`: fresh modes per phrase and fresh idle sway.

    plan: an utterance plan (the gesture{id}.json dict): needs duration_s, phrases (start_s, end_s,
        syllables with nucleus_s, accented, loudness), and optionally bvh_fps and mode_probs.
    seed: any int; sample_motion(plan, plan["seed"]) reproduces the corpus file's motion exactly.
    fps: frame rate of the returned motion; default plan["bvh_fps"].
    The plan's ``generator_version`` (absent: 2) chooses the motion model: version 3's is
    `gesture_lit.data.synthetic_v3.sample_motion_v3`, version 2's is below.
    Returns the Bvh (in memory, path None; round(duration_s * fps) frames) and the mode of each phrase.
    """
    return _sample_motion(plan, seed, fps)[:2]


def _sample_motion(plan: dict, seed: int, fps: float | None = None) -> tuple[Bvh, list[str], dict | None]:
    """`sample_motion`, with the draws of a version-3 motion (None for version 2)."""
    try:
        duration = float(plan["duration_s"])
        phrases = plan["phrases"]
        fps = float(plan["bvh_fps"] if fps is None else fps)
        beats = [[(s["nucleus_s"], s["loudness"]) for s in p["syllables"] if s["accented"]] for p in phrases]
        spans = [(float(p["start_s"]), float(p["end_s"])) for p in phrases]
    except (KeyError, TypeError) as error:
        raise ValueError(f"plan of utterance {plan.get('id', '?')}: missing or bad entry {error}") from None
    if not spans:
        raise ValueError(f"plan of utterance {plan.get('id', '?')}: no phrases")
    version = plan.get("generator_version", 2)
    if version not in VERSIONS:
        raise ValueError(f"plan of utterance {plan.get('id', '?')}: unknown generator_version {version!r}")
    if version == 3:
        return sample_motion_v3(plan, seed, fps)
    probs = np.array(list(true_mode_distribution(plan.get("mode_probs")).values()))
    rng = np.random.default_rng([seed, 2])
    modes = [MODES[i] for i in rng.choice(len(MODES), size=len(spans), p=probs)]

    n_frames = int(round(duration * fps))
    t = np.arange(n_frames) / fps
    # Keyframes: rest at both ends of the file and mid-pause; each phrase's pose from its start to its end.
    key_times = [0.0]
    for i, (start, end) in enumerate(spans):
        if i > 0:
            key_times.append(0.5 * (spans[i - 1][1] + start))
        key_times += [start, end]
    key_times.append(max(duration, spans[-1][1] + 1e-3))
    key_times = np.array(key_times)

    pose = {}  # side -> (T, 4): abduction, shoulder flexion, elbow flexion, clavicle raise
    for side_index, side in enumerate(("Left", "Right")):
        keys = [REST_POSE]
        for i, mode in enumerate(modes):
            target = REST_POSE
            if hands_of(mode)[side_index]:
                height = mode.split("_")[1]
                target = GESTURE_POSES[height] + rng.uniform(-1.0, 1.0, 4) * POSE_JITTER
            keys += ([REST_POSE] if i > 0 else []) + [target, target]
        keys.append(REST_POSE)
        pose[side] = _ease_keyframes(t, key_times, np.array(keys))
        for i, mode in enumerate(modes):
            if hands_of(mode)[side_index]:
                for time, loudness in beats[i]:
                    pulse = loudness * np.exp(-0.5 * ((t - time) / BEAT_SD_S) ** 2)
                    pose[side][:, 1] += BEAT_SHOULDER_DEG * pulse
                    pose[side][:, 2] += BEAT_ELBOW_DEG * pulse
        for p in range(4):
            pose[side][:, p] += _smooth_noise(rng, t, POSE_SWAY_DEG[p])

    # Channel values (joint, channel) -> (T,); channels not set stay 0.
    values = {key: _smooth_noise(rng, t, amplitude) for key, amplitude in IDLE_SWAY.items()}
    values[("Hips", "Yposition")] += HIPS_HEIGHT
    nod = sum(loud * np.exp(-0.5 * ((t - time) / BEAT_SD_S) ** 2) for b in beats for time, loud in b)
    values[("Head", "Xrotation")] += HEAD_NOD_DEG * nod
    for side, sign in (("Left", -1.0), ("Right", 1.0)):
        # Left arm: Z lowers the T-pose arm (-90 hangs it), negative Y flexes it forward; the right mirrors.
        abduction, flexion, elbow, clavicle = pose[side].T
        values[(f"{side}Shoulder", "Zrotation")] = -sign * clavicle
        values[(f"{side}Arm", "Zrotation")] = sign * (90.0 - abduction)
        values[(f"{side}Arm", "Yrotation")] = sign * flexion
        values[(f"{side}ForeArm", "Yrotation")] = sign * elbow

    joints = skeleton_joints(SKELETON)
    columns = [values.get((j.name, c), np.zeros(n_frames)) for j in joints for c in j.channels]
    motion = np.stack(columns, axis=1) if columns else np.zeros((n_frames, 0))
    return Bvh(joints, 1.0 / fps, motion), modes, None


# ----------------------------------------------------------------------------------------------------------
# Corpus


def _split_ids(n_train: int, n_dev: int, n_test: int) -> dict[str, list[int]]:
    counts = {"train": n_train, "dev": n_dev, "test": n_test}
    for split, count in counts.items():
        if not (isinstance(count, (int, np.integer)) and 0 <= count <= MAX_COUNT[split]):
            raise ValueError(
                f"n_{split} must be an integer in [0, {MAX_COUNT[split]}] (the paper's id range), got {count}"
            )
    return {s: [FIRST_ID[s] + ID_STEP[s] * i for i in range(int(c))] for s, c in counts.items()}


def _file_seed(seed: int, file_id: int) -> int:
    return int(np.random.SeedSequence([seed, file_id]).generate_state(1)[0])


def _write_utterance(folder: Path, split: str, file_id: int, position: int, params: dict) -> None:
    """Generate and write one utterance's WAV, BVH and plan."""
    file_seed = _file_seed(params["seed"], file_id)
    rng = np.random.default_rng([file_seed, 1])
    duration = _draw_duration(rng, params)
    version = params["generator_version"]
    plan = dict(
        id=file_id,
        split=split,
        seed=file_seed,
        sample_rate=params["sample_rate"],
        bvh_fps=params["motion_fps"][position % len(params["motion_fps"])],
        mode_probs=params["mode_probs"],
        **_plan_speech(rng, duration, params["f0_base_range_hz"], params["gain_range_db"]),
    )
    _write_wav(
        folder / "speech" / f"audio{file_id}.wav",
        _synthesize_speech(plan, plan["sample_rate"], rng, CONNECTED_SPEECH_LEVEL if version >= 3 else 0.0),
        plan["sample_rate"],
    )
    if version >= 3:
        plan["generator_version"] = version
    bvh, modes, draws = _sample_motion(plan, file_seed)
    for phrase, mode in zip(plan["phrases"], modes, strict=True):
        phrase["mode"] = mode
    if draws is not None:
        plan["motion_draws"] = draws
    save_bvh(folder / "motion" / f"gesture{file_id}.bvh", bvh)
    (folder / "motion" / f"gesture{file_id}.json").write_text(json.dumps(plan, indent=1) + "\n")


def _draw_duration(rng: np.random.Generator, params: dict) -> float:
    """One utterance's duration (s) by params' duration_distribution (`DURATION_DISTRIBUTIONS`)."""
    low, high = params["min_duration_s"], params["max_duration_s"]
    if params.get("duration_distribution", "uniform") == "uniform":
        return float(rng.uniform(low, high))
    shape = (PAPER_DURATION_MEAN_S / PAPER_DURATION_SD_S) ** 2
    for _ in range(1000):
        duration = rng.gamma(shape, PAPER_DURATION_MEAN_S / shape)
        if low <= duration <= high:
            return float(duration)
    return float(rng.uniform(low, high))  # a range the gamma hardly reaches: uniform within it


def _complete_corpus_parameters(root: Path) -> dict | None:
    try:
        return json.loads((root / "corpus.json").read_text())["parameters"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def generate_corpus(
    root,
    n_train: int = 128,
    n_dev: int = 45,
    n_test: int = 46,
    seed: int = 0,
    min_duration_s: float = 4.0,
    max_duration_s: float = 12.0,
    sample_rate: int = 22050,
    motion_fps=(24, 100),
    mode_probs: dict[str, float] | None = None,
    f0_base_range_hz=(85.0, 230.0),
    gain_range_db=(-6.0, 3.0),
    version: int = GENERATOR_VERSION,
    duration_distribution: str = "uniform",
    progress: bool = True,
) -> Path:
    """Write the synthetic corpus to `root` (layout in the module docstring) and return root as a Path.

    Durations are uniform in [min_duration_s, max_duration_s] seconds; each file's speaker has an f0 base
    uniform in f0_base_range_hz (Hz) and its recording a level uniform in gain_range_db (dB). The k-th file
    of each split has BVH rate motion_fps[k % len(motion_fps)]. Each file depends only on (seed, id) and the
    parameters. version: the generator's version (`VERSIONS`; 2 reproduces the corpus of that version
    exactly); duration_distribution: `DURATION_DISTRIBUTIONS` (version 3 only).
    Atomic: built in a temporary sibling folder, then renamed to root. If root already holds a complete
    corpus with the same parameters, nothing is done. A root holding an older or different synthetic corpus
    (or an empty folder) is replaced; any other existing root raises FileExistsError.
    """
    root = Path(root).expanduser()
    ids = _split_ids(n_train, n_dev, n_test)
    if not (2.0 <= min_duration_s <= max_duration_s):
        raise ValueError(
            "durations must satisfy 2 <= min_duration_s <= max_duration_s, "
            f"got {min_duration_s} and {max_duration_s}"
        )
    motion_fps = [int(f) if float(f).is_integer() else float(f) for f in np.atleast_1d(motion_fps)]
    if not motion_fps or min(motion_fps) <= 0:
        raise ValueError(f"motion_fps must be one or more positive frame rates, got {motion_fps}")
    f0_base_range_hz = _range(f0_base_range_hz, "f0_base_range_hz", F0_LIMITS_HZ[0], F0_LIMITS_HZ[1] / 2.0)
    gain_range_db = _range(gain_range_db, "gain_range_db", -40.0, MAX_GAIN_DB)
    if version not in VERSIONS:
        raise ValueError(f"version must be one of {list(VERSIONS)}, got {version!r}")
    if duration_distribution not in DURATION_DISTRIBUTIONS or (
        version < 3 and duration_distribution != "uniform"
    ):
        raise ValueError(
            f"duration_distribution must be one of {list(DURATION_DISTRIBUTIONS)} (version 3; version 2 has only "
            f"uniform), got {duration_distribution!r}"
        )
    if int(sample_rate) != sample_rate or sample_rate < 8000:
        raise ValueError(f"sample_rate must be an integer of at least 8000 Hz, got {sample_rate}")
    params = dict(
        generator_version=int(version),
        n_train=int(n_train),
        n_dev=int(n_dev),
        n_test=int(n_test),
        seed=int(seed),
        min_duration_s=float(min_duration_s),
        max_duration_s=float(max_duration_s),
        sample_rate=int(sample_rate),
        motion_fps=motion_fps,
        mode_probs=true_mode_distribution(mode_probs),
        f0_base_range_hz=f0_base_range_hz,
        gain_range_db=gain_range_db,
    )
    if version >= 3:  # version 2's parameters stay as they were, so its corpora are found again
        params["duration_distribution"] = duration_distribution
    params = json.loads(json.dumps(params))  # the form it takes in corpus.json, for comparison
    if _complete_corpus_parameters(root) == params:
        return root
    if root.exists() and not _replaceable(root):
        raise FileExistsError(
            f"{root} exists and is not a synthetic corpus made by this generator; choose another folder"
        )

    root.parent.mkdir(parents=True, exist_ok=True)
    build = Path(tempfile.mkdtemp(prefix=f".{root.name}.building-", dir=root.parent))
    try:
        (build / "speech").mkdir()
        (build / "motion").mkdir()
        jobs = [
            (split, file_id, k) for split in ("train", "dev", "test") for k, file_id in enumerate(ids[split])
        ]
        for split, file_id, k in tqdm(jobs, desc=f"synthetic corpus {root.name}", disable=not progress):
            _write_utterance(build, split, file_id, k, params)
        corpus = dict(parameters=params, splits=ids, true_mode_distribution=params["mode_probs"])
        (build / "corpus.json").write_text(json.dumps(corpus, indent=1) + "\n")
        _move_into_place(build, root, params)
    finally:
        if build.exists():
            shutil.rmtree(build)
    return root


def _range(value, name: str, low: float, high: float) -> list[float]:
    """[a, b] with low <= a <= b <= high, or one ValueError naming `name`."""
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be two numbers [min, max], got {value!r}") from None
    if not (low <= a <= b <= high):
        raise ValueError(f"{name} must satisfy {low:g} <= min <= max <= {high:g}, got [{a:g}, {b:g}]")
    return [a, b]


def _replaceable(root: Path) -> bool:
    """An empty folder or one holding only a synthetic corpus's entries."""
    if not root.is_dir():
        return False
    entries = {p.name for p in root.iterdir()}
    return entries <= {"speech", "motion", "corpus.json"} and (not entries or "corpus.json" in entries)


def _move_into_place(build: Path, root: Path, params: dict) -> None:
    old = None
    if root.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{root.name}.old-", dir=root.parent))
        try:
            os.replace(root, old / "corpus")
        except FileNotFoundError:  # another process moved it away first
            pass
    try:
        os.rename(build, root)
    except OSError:
        # Another process finished first: fine if it wrote the same corpus.
        if _complete_corpus_parameters(root) != params:
            raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
