"""Speech features from WAV files with Parselmouth (Praat), at the motion frame rate.

Prosody follows the paper (Wu et al. 2021, after Chiu & Marsella): Praat pitch and intensity every 5 ms,
log-compressed, with first and second differences, then averaged over groups of 5 ms samples so that one row
describes one motion frame (10 samples -> 20 fps). Columns, in order:

    0 energy, 1 d energy, 2 dd energy, 3 f0, 4 d f0, 5 dd f0

MFCCs are an alternative speech input with the same frame count and the same frame centres as the prosody.

Frame convention (both features): frame k covers [k / fps, (k + 1) / fps); its prosody is the mean of the 5 ms
samples at k / fps + j * 5 ms, j = 0 .. group - 1, so its centre is k / fps + (group - 1) * 2.5 ms (22.5 ms
for 20 fps). The number of frames is T = floor(len(arange(0, duration - 0.005, 0.005)) / group).
"""

from __future__ import annotations

import logging
import math
import numbers
import warnings
from pathlib import Path

import numpy as np
import parselmouth

PROSODY_STEP_S = 0.005  # pitch / intensity sampling step of the paper
PROSODY_COLUMNS = ("energy", "d_energy", "dd_energy", "f0", "d_f0", "dd_f0")

# MFCC filterbank: Praat's defaults for a 16 kHz recording (filters every 100 mel from 100 mel up to the
# mel value of 8 kHz). Recordings sampled faster use the same band; slower ones are resampled to 16 kHz first,
# so the filterbank, and hence the number of available coefficients, is the same for every file.
MFCC_SAMPLE_RATE = 16000.0
MFCC_MAX_FREQUENCY_MEL = 2595.0 * math.log10(1.0 + 8000.0 / 700.0)
MFCC_MAX_COEFFICIENTS = 27  # c0 + 26 cepstral coefficients from the 27 filters of that band
MFCC_WINDOW_LENGTH_S = 0.025  # Praat's Gaussian window: 50 ms physical, about 25 ms effective

SILENCE_LEVEL = 1e-6  # largest |sample| of a file still counted as digital silence

log = logging.getLogger(__name__)


class AudioError(ValueError):
    """A WAV file that cannot be used; the message always names the file."""


# --------------------------------------------------------------------------------------------------- loading


def load_sound(wav_path: str | Path, min_duration_s: float = 0.1) -> parselmouth.Sound:
    """Read a WAV file as a mono Praat Sound.

    Anything Praat reads is accepted: any sample rate, 8/16/24/32-bit integer or 32-bit float samples, any
    number of channels (averaged to mono, as Praat's "Convert to mono" does).

    Raises:
        AudioError (naming the file): missing file, not readable as audio, truncated (its header claims more
        samples than it holds), no samples, shorter than min_duration_s seconds, non-finite samples, or
        digital silence (all |sample| < 1e-6 after mixing). Praat's other warnings are logged, naming the file.
    """
    path = Path(wav_path)
    if not path.is_file():
        raise AudioError(f"{path}: audio file not found")
    try:
        with warnings.catch_warnings(record=True) as praat_warnings:
            warnings.simplefilter("always", parselmouth.PraatWarning)
            sound = parselmouth.Sound(str(path))
    except parselmouth.PraatError as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else "unknown error"
        raise AudioError(f"{path}: cannot read as audio ({reason})") from error
    for warning in praat_warnings:  # Praat's own do not name the file
        message = " ".join(str(warning.message).split())
        if message.startswith("File too small"):  # Praat would read the missing end as silence
            raise AudioError(f"{path}: truncated: its header claims more samples than it holds ({message})")
        log.warning("%s: %s", path, message)

    samples = sound.values  # (channels, n_samples)
    if samples.size == 0:
        raise AudioError(f"{path}: audio file contains no samples")
    if not np.isfinite(samples).all():
        first_bad = int(np.argwhere(~np.isfinite(samples))[0, 1])
        raise AudioError(
            f"{path}: audio contains non-finite samples (first at sample {first_bad}, "
            f"t = {first_bad / sound.sampling_frequency:.4f} s)"
        )
    if sound.duration < min_duration_s:
        raise AudioError(f"{path}: audio is too short ({sound.duration:.4f} s < {min_duration_s} s)")
    if sound.n_channels > 1:
        sound = sound.convert_to_mono()
    if np.max(np.abs(sound.values)) < SILENCE_LEVEL:
        raise AudioError(f"{path}: audio is silent (all samples below {SILENCE_LEVEL:g} in magnitude)")
    return sound


# ------------------------------------------------------------------------------------------------- framing


def samples_per_frame(fps: float) -> int:
    """Number of 5 ms prosody samples averaged into one frame at `fps` (10 for 20 fps).

    Raises ValueError when 1 / (fps * 5 ms) is not a whole number (e.g. fps = 30).
    """
    if not (isinstance(fps, numbers.Real) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    exact = 1.0 / (fps * PROSODY_STEP_S)
    group = round(exact)
    if group < 1 or abs(exact - group) > 1e-6 * exact:
        raise ValueError(
            f"fps={fps} does not divide the 5 ms prosody step evenly: 1 / (fps * 0.005) = {exact:.6g} is not "
            "a whole number; use an fps such as 10, 20, 25, 40, 50, 100 or 200"
        )
    return group


def prosody_sample_times(duration_s: float) -> np.ndarray:
    """Times (s, from the sound's start) of the 5 ms prosody samples: arange(0, duration - 5 ms, 5 ms)."""
    return np.arange(0.0, duration_s - PROSODY_STEP_S, PROSODY_STEP_S)


def frame_count(duration_s: float, fps: float) -> int:
    """Number of feature frames T for a sound of `duration_s` seconds at `fps`."""
    return len(prosody_sample_times(duration_s)) // samples_per_frame(fps)


def step_differences(x: np.ndarray) -> np.ndarray:
    """Difference per 5 ms step divided by 5, along axis 0: d[0] = 0, d[i] = (x[i] - x[i - 1]) / 5."""
    x = np.asarray(x, dtype=np.float64)
    d = np.zeros_like(x)
    d[1:] = (x[1:] - x[:-1]) / 5.0
    return d


def group_means(x: np.ndarray, group: int) -> np.ndarray:
    """Means over non-overlapping groups of `group` rows: (N, ...) -> (N // group, ...); drops the rest."""
    x = np.asarray(x, dtype=np.float64)
    n_frames = len(x) // group
    return x[: n_frames * group].reshape(n_frames, group, *x.shape[1:]).mean(axis=1)


def prosody_from_tracks(energy: np.ndarray, f0: np.ndarray, group: int = 10) -> np.ndarray:
    """Paper's 6 features from normalised 5 ms tracks.

    Args:
        energy: (N,) normalised intensity, max(log(dB) - 3, 0), one value per 5 ms.
        f0: (N,) normalised pitch, max(log(f0 + 1) - 4, 0), one value per 5 ms.
        group: 5 ms samples per output frame (10 for 20 fps).

    Returns:
        (N // group, 6) float64: energy, d energy, dd energy, f0, d f0, dd f0, each averaged per frame.
    """
    energy = np.asarray(energy, dtype=np.float64)
    f0 = np.asarray(f0, dtype=np.float64)
    if energy.shape != f0.shape or energy.ndim != 1:
        raise ValueError(f"energy and f0 must be 1-D of equal length, got {energy.shape} and {f0.shape}")
    d_energy, d_f0 = step_differences(energy), step_differences(f0)
    tracks = np.stack(
        [energy, d_energy, step_differences(d_energy), f0, d_f0, step_differences(d_f0)], axis=1
    )  # (N, 6)
    return group_means(tracks, group)


# ------------------------------------------------------------------------------------------------- prosody


def prosody_from_sound(sound: parselmouth.Sound, fps: float = 20.0, name: str | None = None) -> np.ndarray:
    """The paper's 6 prosodic features of an already loaded Sound.

    Pitch (Praat autocorrelation, 5 ms step, default 75-600 Hz range) and intensity (5 ms step, dB) are read
    with Praat's "Get value at time" (linear interpolation for pitch, cubic for intensity) at every
    prosody_sample_times() instant; undefined values (unvoiced / outside the analysis) become 0.
    f0 -> max(log(f0 + 1) - 4, 0); intensity, floored at machine epsilon, -> max(log(dB) - 3, 0).

    Args:
        sound: a Praat Sound (multi-channel sounds are mixed to mono).
        fps: output frame rate; 1 / (fps * 5 ms) must be a whole number.
        name: what error messages call the sound (e.g. its file); defaults to the Sound's name.

    Returns:
        (T, 6) float32, columns PROSODY_COLUMNS, T = frame_count(sound.duration, fps).
    """
    name = name or sound.name or "<sound>"
    group = samples_per_frame(fps)
    if sound.n_channels > 1:
        sound = sound.convert_to_mono()
    times = sound.xmin + prosody_sample_times(sound.duration)
    if len(times) // group == 0:
        raise AudioError(f"{name}: audio too short ({sound.duration:.4f} s) for one frame at {fps} fps")

    try:
        pitch = sound.to_pitch(time_step=PROSODY_STEP_S)
        intensity = sound.to_intensity(time_step=PROSODY_STEP_S)
    except parselmouth.PraatError as error:  # e.g. 100 Hz audio: "Analysis window too short"
        reason = str(error).strip().splitlines()[0] if str(error).strip() else "unknown error"
        raise AudioError(
            f"{name}: Praat cannot analyse its pitch and intensity at {sound.sampling_frequency:g} Hz ({reason})"
        ) from None
    # One Python call per 5 ms (120,000 for 10 minutes) takes well under a second, so Praat's own
    # interpolation is used rather than a re-implementation.
    f0_hz = np.nan_to_num(np.array([pitch.get_value_at_time(t) for t in times]), nan=0.0)
    if not (f0_hz > 0).any():  # e.g. a DC offset, hum or noise only: usable, but no pitch to learn from
        log.warning(
            "%s: no voiced frames (Praat finds no pitch between 75 and 600 Hz): its f0 features are all 0",
            name,
        )
    level_db = np.nan_to_num(np.array([intensity.get_value(t) for t in times]), nan=0.0)
    level_db = np.maximum(level_db, np.finfo(float).eps)

    f0 = np.maximum(np.log(f0_hz + 1.0) - 4.0, 0.0)
    energy = np.maximum(np.log(level_db) - 3.0, 0.0)
    features = prosody_from_tracks(energy, f0, group).astype(np.float32)
    _check_finite(features, name, "prosody")
    return features


def extract_prosody(wav_path: str | Path, fps: float = 20.0) -> np.ndarray:
    """The paper's 6 prosodic features of a WAV file: (T, 6) float32 (see prosody_from_sound)."""
    return prosody_from_sound(load_sound(wav_path), fps=fps, name=str(wav_path))


# ---------------------------------------------------------------------------------------------------- MFCC


def mfcc_from_sound(
    sound: parselmouth.Sound,
    n_mfcc: int = 26,
    fps: float = 20.0,
    name: str | None = None,
    window_length_s: float = MFCC_WINDOW_LENGTH_S,
) -> np.ndarray:
    """MFCCs of an already loaded Sound, frame for frame with prosody_from_sound.

    Praat's "To MFCC" with n_mfcc - 1 cepstral coefficients plus c0 (column 0), time step 1 / fps, a Gaussian
    window of `window_length_s` (Praat's window length: the physical window is twice as long) and the
    16 kHz filterbank (see MFCC_MAX_FREQUENCY_MEL). The analysed stretch is chosen (zero-padded past the ends
    where needed) so that Praat's frame k is centred exactly at the prosody frame centre
    k / fps + (group - 1) * 2.5 ms, and there are exactly T = frame_count(duration, fps) frames.

    Returns:
        (T, n_mfcc) float32: c0, c1, ..., c_{n_mfcc - 1}.
    """
    name = name or sound.name or "<sound>"
    if not (isinstance(n_mfcc, numbers.Integral) and 1 <= n_mfcc <= MFCC_MAX_COEFFICIENTS):
        raise ValueError(f"n_mfcc must be an integer from 1 to {MFCC_MAX_COEFFICIENTS}, got {n_mfcc!r}")
    group = samples_per_frame(fps)
    n_frames = frame_count(sound.duration, fps)
    if n_frames == 0:
        raise AudioError(f"{name}: audio too short ({sound.duration:.4f} s) for one frame at {fps} fps")
    if sound.n_channels > 1:
        sound = sound.convert_to_mono()
    if sound.sampling_frequency < MFCC_SAMPLE_RATE:
        sound = sound.resample(MFCC_SAMPLE_RATE)

    # Praat places floor((D - 2 w) / dt) + 1 frames symmetrically in a stretch of length D; a stretch of
    # (T - 1) dt + 2 w + dt / 4 centred on the middle frame gives T frames at the wanted centres (to within
    # a sample: the extracted stretch is a whole number of samples, and dt / 4 >> one sample at 16 kHz).
    time_step = 1.0 / fps
    first_centre = sound.xmin + (group - 1) * PROSODY_STEP_S / 2
    middle = first_centre + (n_frames - 1) * time_step / 2
    half_span = ((n_frames - 1) * time_step + 2 * window_length_s + time_step / 4) / 2
    stretch = sound.extract_part(
        middle - half_span, middle + half_span, parselmouth.WindowShape.RECTANGULAR, 1.0, True
    )
    mfcc = stretch.to_mfcc(
        number_of_coefficients=max(n_mfcc - 1, 1),
        window_length=window_length_s,
        time_step=time_step,
        maximum_frequency=MFCC_MAX_FREQUENCY_MEL,
    )
    # MFCC.to_array() mangles a single frame, so c0 and c1.. are read separately.
    c0 = np.array([mfcc.get_c0_value_in_frame(i + 1) for i in range(mfcc.n_frames)])
    values = np.concatenate([c0[:, None], mfcc.to_matrix().values.T], axis=1)[:, :n_mfcc]  # (frames, n_mfcc)
    if abs(mfcc.t1 - first_centre) > 1.5 / stretch.sampling_frequency or abs(len(values) - n_frames) > 1:
        raise AssertionError(
            f"{name}: Praat MFCC frames not where expected (first centre {mfcc.t1:.6f} s, wanted "
            f"{first_centre:.6f} s; {len(values)} frames, wanted {n_frames})"
        )
    if len(values) < n_frames:  # not expected (see above); pad by repeating the last frame
        values = np.concatenate([values, values[-1:]], axis=0)
    values = values[:n_frames].astype(np.float32)
    if values.shape[1] != n_mfcc:
        raise AssertionError(f"{name}: Praat returned {values.shape[1]} MFCC columns, wanted {n_mfcc}")
    _check_finite(values, name, "MFCC")
    return values


def extract_mfcc(wav_path: str | Path, n_mfcc: int = 26, fps: float = 20.0) -> np.ndarray:
    """MFCCs of a WAV file: (T, n_mfcc) float32, c0 first, T as extract_prosody (see mfcc_from_sound)."""
    return mfcc_from_sound(load_sound(wav_path), n_mfcc=n_mfcc, fps=fps, name=str(wav_path))


# --------------------------------------------------------------------------------------------------- align


def align(
    speech: np.ndarray,
    motion: np.ndarray,
    fps: float,
    tolerance_s: float = 1.0,
    speech_name: str = "speech",
    motion_name: str = "motion",
) -> tuple[np.ndarray, np.ndarray]:
    """Cut speech (T_s, ...) and motion (T_m, ...), both at `fps`, to the shorter length.

    Raises ValueError naming both files and durations when the lengths differ by more than tolerance_s.
    """
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    speech, motion = np.asarray(speech), np.asarray(motion)
    if speech.ndim == 0 or motion.ndim == 0:
        raise ValueError(f"{speech_name} and {motion_name} must be arrays with a time axis first")
    speech_s, motion_s = len(speech) / fps, len(motion) / fps
    if abs(speech_s - motion_s) > tolerance_s:
        raise ValueError(
            f"speech and motion lengths differ by {abs(speech_s - motion_s):.3f} s (> {tolerance_s} s): "
            f"{speech_name} is {speech_s:.3f} s ({len(speech)} frames), "
            f"{motion_name} is {motion_s:.3f} s ({len(motion)} frames) at {fps} fps"
        )
    n_frames = min(len(speech), len(motion))
    return speech[:n_frames], motion[:n_frames]


def _check_finite(values: np.ndarray, name: str, what: str) -> None:
    if not np.isfinite(values).all():
        frame = int(np.argwhere(~np.isfinite(values))[0, 0])
        raise AudioError(f"{name}: {what} features are not finite (first at frame {frame})")
