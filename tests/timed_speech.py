"""A constructed speech track timed to a real motion capture take, for testing timing measures on real motion.

No shared recording is a co-speech take (the CMU and ReActIdle BVH files are everyday and idle motion, the CMU
ARCTIC WAVs have no motion), so the pairing is built: what is real is the motion (its kinematics, its rhythm,
its density of speed minima, its capture noise); the speech is a voice synthesised here whose pitch accents
fall at the ends of the real wrists' strongest strokes (the apex a beat's accent is timed to: Leonard &
Cummins 2011), a few tens of ms off, with a quarter of those strokes left without an accent and a few accents
without a stroke. So the coupling is planted, of the kind the measure looks for: what the tests check is that
the measure recovers it from Praat's f0 of the WAV among every other speed minimum of the real take (about as
many again), and loses it when the motion is played late, buried in noise or held still.
"""

from __future__ import annotations

import wave
from pathlib import Path

import numpy as np
from scipy.signal import find_peaks

WRISTS = ("LeftHand", "RightHand")


def stroke_accents(
    positions: np.ndarray, fps: float, joint_names, rng: np.random.Generator, per_second: float = 1.0
) -> np.ndarray:
    """Accent times (s) for (T, 3 J) real positions: the ends of the wrists' strongest strokes (minima of
    their mean speed that the speed falls into by at least 30 % of its peak), at most `per_second` a second
    and 0.4 s apart, jittered by N(0, 30 ms); a quarter dropped, and 0.1 a second added at random."""
    names = list(joint_names)
    joints = positions.reshape(len(positions), -1, 3)[:, [names.index(w) for w in WRISTS]]
    speed = np.linalg.norm(np.diff(joints, axis=0), axis=-1).mean(axis=1) * fps
    ends, props = find_peaks(-speed / speed.max(), prominence=0.3, distance=int(0.4 * fps))
    duration = len(positions) / fps
    keep = np.sort(ends[np.argsort(props["prominences"])[::-1][: int(per_second * duration)]])
    times = (keep + 0.5) / fps + rng.normal(0.0, 0.03, len(keep))
    times = times[rng.random(len(times)) >= 0.25]
    extra = rng.uniform(0.0, duration, rng.poisson(0.1 * duration))
    times = np.sort(np.concatenate([times, extra]))
    return times[(times > 0.3) & (times < duration - 0.3)]


def voice(accents: np.ndarray, duration_s: float, rng: np.random.Generator, rate: int = 16000) -> np.ndarray:
    """A voice of `duration_s`: syllables (harmonic vowels under a smooth envelope) about 4 a second, an
    accented one centred on each accent (louder, f0 up 40 % peaking at its centre), on a slowly rising and falling f0 of
    about 125 Hz. int16 samples at `rate`."""
    centres = list(accents)
    t = 0.35
    while t < duration_s - 0.35:  # unaccented syllables in the gaps, at least 0.2 s from any other
        if all(abs(t - c) >= 0.2 for c in centres):
            centres.append(t)
        t += rng.uniform(0.2, 0.3)
    time = np.arange(int(duration_s * rate)) / rate
    f0 = 125.0 * (1.0 + 0.05 * np.cos(2 * np.pi * time / 3.0))  # a slow, smooth intonation
    loudness = np.zeros_like(time)
    accented = set(float(a) for a in accents)
    for centre in centres:
        near = np.abs(time - centre) < 0.09
        envelope = np.cos(np.pi * (time[near] - centre) / 0.18) ** 2
        loudness[near] = np.maximum(loudness[near], envelope * (1.0 if centre in accented else 0.5))
        if centre in accented:
            f0[near] *= 1.0 + 0.4 * np.exp(-0.5 * ((time[near] - centre) / 0.04) ** 2)
    phase = 2 * np.pi * np.cumsum(f0) / rate
    signal = sum(np.sin(k * phase) / k for k in range(1, 9)) * loudness
    signal += rng.normal(0.0, 1e-3, len(signal))
    return np.round(signal / np.abs(signal).max() * 0.6 * 32767).astype("<i2")


def write_wav(path: Path, samples: np.ndarray, rate: int = 16000) -> None:
    with wave.open(str(path), "wb") as f:
        f.setnchannels(1)
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(samples.tobytes())


def played_late(motion: np.ndarray, seconds: float, fps: float) -> np.ndarray:
    """The same motion `seconds` late: the first pose held for that long, the end cut."""
    k = int(round(seconds * fps))
    return np.concatenate([np.repeat(motion[:1], k, axis=0), motion[:-k]])
