"""Tests for gesture_lit.data.features (Praat prosody, MFCC, loading, alignment)."""

import math
import struct
import time
import wave

import numpy as np
import pytest

from gesture_lit.data.features import (
    PROSODY_COLUMNS,
    AudioError,
    align,
    extract_mfcc,
    extract_prosody,
    frame_count,
    group_means,
    load_sound,
    mfcc_from_sound,
    prosody_from_sound,
    prosody_from_tracks,
    samples_per_frame,
    step_differences,
)

ENERGY, D_ENERGY, DD_ENERGY, F0, D_F0, DD_F0 = range(6)


# ------------------------------------------------------------------------------------------- WAV writers


def harmonic_tone(f0_hz, duration_s, sample_rate, amplitude=0.3):
    """Sine with 4 harmonics (1/k amplitudes); f0_hz may be an array per sample. Returns float64 (N,)."""
    n = int(round(duration_s * sample_rate))
    f0 = np.broadcast_to(np.asarray(f0_hz, dtype=np.float64), (n,))
    phase = 2 * np.pi * np.cumsum(f0) / sample_rate
    tone = sum(np.sin(k * phase) / k for k in range(1, 5))
    return amplitude * tone / np.max(np.abs(tone))


def write_int_wav(path, samples, sample_rate, sample_width=2):
    """samples (N,) or (N, channels) in [-1, 1] as 8/16/24/32-bit integer PCM with the `wave` module."""
    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim == 1:
        samples = samples[:, None]
    full_scale = 2 ** (8 * sample_width - 1)
    ints = np.clip(np.round(samples * full_scale), -full_scale, full_scale - 1).astype("<i8")
    if sample_width == 1:  # 8-bit WAV is unsigned
        raw = (ints + 128).astype(np.uint8).tobytes()
    else:
        raw = ints.astype("<i4").view(np.uint8).reshape(*ints.shape, 4)[..., :sample_width].tobytes()
    with wave.open(str(path), "wb") as out:
        out.setnchannels(samples.shape[1])
        out.setsampwidth(sample_width)
        out.setframerate(int(sample_rate))
        out.writeframes(raw)
    return path


def write_float_wav(path, samples, sample_rate):
    """samples (N,) or (N, channels) as 32-bit IEEE float WAV (format tag 3), written by hand."""
    samples = np.asarray(samples, dtype="<f4")
    if samples.ndim == 1:
        samples = samples[:, None]
    channels = samples.shape[1]
    raw = samples.tobytes()
    fmt = struct.pack("<HHIIHH", 3, channels, sample_rate, sample_rate * channels * 4, channels * 4, 32)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt + b"data" + struct.pack("<I", len(raw)) + raw
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)
    return path


def expected_f0_feature(f0_hz):
    return max(math.log(f0_hz + 1) - 4, 0.0)


# ----------------------------------------------------------------------------------------- pure helpers


def test_step_differences_and_grouping_by_hand():
    x = np.array([0.0, 5.0, 15.0, 30.0, 50.0])
    d = step_differences(x)
    np.testing.assert_allclose(d, [0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(step_differences(d), [0.0, 0.2, 0.2, 0.2, 0.2])
    np.testing.assert_allclose(group_means(x, 2), [2.5, 22.5])  # the incomplete last group is dropped
    assert group_means(x, 6).shape == (0,)


def test_prosody_from_tracks_columns_by_hand():
    energy = np.array([0.0, 5.0, 15.0, 30.0, 50.0])
    f0 = np.array([10.0, 10.0, 0.0, 0.0, 0.0])
    features = prosody_from_tracks(energy, f0, group=2)
    # energy: x -> [2.5, 22.5]; d = [0, 1, 2, 3] -> [0.5, 2.5]; dd = [0, .2, .2, .2] -> [0.1, 0.2]
    # f0: x -> [10, 0]; d = [0, 0, -2, 0] -> [0, -1]; dd = [0, 0, -.4, .4] -> [0, 0]
    expected = [[2.5, 0.5, 0.1, 10.0, 0.0, 0.0], [22.5, 2.5, 0.2, 0.0, -1.0, 0.0]]
    np.testing.assert_allclose(features, expected, atol=1e-12)
    assert PROSODY_COLUMNS == ("energy", "d_energy", "dd_energy", "f0", "d_f0", "dd_f0")


def test_samples_per_frame():
    assert samples_per_frame(20.0) == 10
    assert samples_per_frame(25) == 8
    assert samples_per_frame(np.int64(200)) == 1
    for bad in (30.0, 15.0, 0.0, -20.0, float("nan"), 400.0):
        with pytest.raises(ValueError, match="fps"):
            samples_per_frame(bad)


# ------------------------------------------------------------------------------------------------ prosody


def test_tone_f0_energy_and_shape(tmp_path):
    """1 s at 150 Hz then 1 s at 220 Hz, equal loudness: only the f0 column follows the pitch change."""
    rate = 16000
    f0 = np.where(np.arange(2 * rate) < rate, 150.0, 220.0)
    wav = write_int_wav(tmp_path / "tone.wav", harmonic_tone(f0, 2.0, rate), rate)
    features = extract_prosody(wav)

    expected_t = len(np.arange(0, 2.0 - 0.005, 0.005)) // 10
    assert features.shape == (expected_t, 6) and features.dtype == np.float32
    assert np.isfinite(features).all()
    first, second = features[2:18], features[22:-2]  # away from the onset, the switch (frame 20) and the end
    np.testing.assert_allclose(first[:, F0], expected_f0_feature(150.0), atol=1e-2)
    np.testing.assert_allclose(second[:, F0], expected_f0_feature(220.0), atol=1e-2)
    np.testing.assert_allclose(first[:, [D_F0, DD_F0]], 0.0, atol=1e-3)
    # energy is a loud tone's log dB level, the same for both halves
    assert (features[1:-1, ENERGY] > 1.0).all()
    assert abs(first[:, ENERGY].mean() - second[:, ENERGY].mean()) < 0.02
    # the pitch rise shows up as a positive f0 difference around the switch
    assert features[18:22, D_F0].max() > 1e-3


def test_loudness_step_moves_energy_not_f0(tmp_path):
    rate = 16000
    tone = harmonic_tone(150.0, 2.0, rate, amplitude=0.5)
    tone[:rate] *= 0.1  # 20 dB quieter first second
    features = extract_prosody(write_int_wav(tmp_path / "step.wav", tone, rate))
    quiet, loud = features[2:18], features[22:-2]
    # 20 dB more: log(L + 20) - log(L) with L the quiet level in dB
    quiet_db = np.exp(quiet[:, ENERGY].mean() + 3)
    np.testing.assert_allclose(loud[:, ENERGY].mean(), math.log(quiet_db + 20) - 3, atol=0.02)
    np.testing.assert_allclose(quiet[:, F0], expected_f0_feature(150.0), atol=1e-2)
    np.testing.assert_allclose(loud[:, F0], expected_f0_feature(150.0), atol=1e-2)
    assert features[18:22, D_ENERGY].max() > 1e-3


@pytest.mark.parametrize("duration_s", [3.0, 3.03, 0.1])
def test_frame_count_at_20_fps(tmp_path, duration_s):
    rate = 16000
    wav = write_int_wav(tmp_path / "t.wav", harmonic_tone(150.0, duration_s, rate), rate)
    expected_t = len(np.arange(0, duration_s - 0.005, 0.005)) // 10
    assert frame_count(duration_s, 20.0) == expected_t
    assert extract_prosody(wav).shape == (expected_t, 6)
    assert extract_mfcc(wav).shape == (expected_t, 26)
    if duration_s == 3.0:
        assert expected_t == 59


def test_other_fps_changes_grouping(tmp_path):
    rate = 16000
    wav = write_int_wav(tmp_path / "t.wav", harmonic_tone(150.0, 2.0, rate), rate)
    samples = len(np.arange(0, 2.0 - 0.005, 0.005))
    assert extract_prosody(wav, fps=40.0).shape == (samples // 5, 6)
    assert extract_mfcc(wav, n_mfcc=13, fps=40.0).shape == (samples // 5, 13)
    with pytest.raises(ValueError, match="fps=30"):
        extract_prosody(wav, fps=30.0)


def test_prosody_from_sound_matches_file(tmp_path):
    rate = 16000
    wav = write_int_wav(tmp_path / "t.wav", harmonic_tone(180.0, 1.0, rate), rate)
    np.testing.assert_array_equal(prosody_from_sound(load_sound(wav)), extract_prosody(wav))


# ---------------------------------------------------------------------------------------------------- MFCC


def test_mfcc_columns_and_frame_centres(tmp_path):
    """A burst in frames 10-11 shows in c0 exactly there: MFCC frame k lines up with prosody frame k."""
    rate = 16000
    audio = 0.001 * np.random.default_rng(0).standard_normal(2 * rate)
    audio[int(0.5 * rate) : int(0.6 * rate)] += harmonic_tone(200.0, 0.1, rate, amplitude=0.5)
    wav = write_int_wav(tmp_path / "burst.wav", audio, rate)
    mfcc, prosody = extract_mfcc(wav, n_mfcc=26), extract_prosody(wav)
    assert mfcc.shape == (len(prosody), 26) and mfcc.dtype == np.float32
    assert np.isfinite(mfcc).all()
    loud_frames = np.flatnonzero(mfcc[:, 0] > mfcc[:, 0].min() + 0.5 * np.ptp(mfcc[:, 0]))
    assert set(loud_frames) <= {9, 10, 11, 12} and {10, 11} <= set(loud_frames)
    assert set(np.flatnonzero(prosody[:, F0] > 0)) <= {9, 10, 11, 12}
    np.testing.assert_allclose(extract_mfcc(wav, n_mfcc=1)[:, 0], mfcc[:, 0], rtol=1e-5)
    with pytest.raises(ValueError, match="n_mfcc"):
        extract_mfcc(wav, n_mfcc=28)


def test_mfcc_frames_are_anchored_to_the_start(tmp_path):
    """50 ms more at the start moves every frame by exactly one; extra time at the end moves none."""
    rate = 16000
    rng = np.random.default_rng(1)
    audio = 0.01 * rng.standard_normal(rate)
    audio[4000:6000] += harmonic_tone(200.0, 0.125, rate, amplitude=0.5)
    longer = np.concatenate([0.01 * rng.standard_normal(800), audio, 0.01 * rng.standard_normal(480)])
    mfcc = extract_mfcc(write_int_wav(tmp_path / "a.wav", audio, rate))
    mfcc_longer = extract_mfcc(write_int_wav(tmp_path / "b.wav", longer, rate))
    assert len(mfcc) == 19 and len(mfcc_longer) == 21  # 1.0 s and 1.08 s
    burst = slice(5, 14)  # frames around the burst (0.25-0.375 s), where a misplaced window shows most
    np.testing.assert_allclose(mfcc_longer[1:][burst, 0], mfcc[burst, 0], rtol=0.02)


def test_mfcc_frames_for_sound_not_starting_at_zero(tmp_path):
    rate = 16000
    wav = write_int_wav(tmp_path / "t.wav", harmonic_tone(150.0, 1.0, rate), rate)
    sound = load_sound(wav)
    shifted = sound.copy()
    shifted.shift_times_by(2.5)
    reference = mfcc_from_sound(sound)
    # equal up to the sub-sample placement of the analysis windows
    np.testing.assert_allclose(mfcc_from_sound(shifted), reference, atol=1e-2 * np.abs(reference).max())


# ------------------------------------------------------------------------------------------ file formats


@pytest.mark.parametrize("rate", [8000, 22050, 44100, 96000])
def test_any_sample_rate(tmp_path, rate):
    wav = write_int_wav(tmp_path / f"tone_{rate}.wav", harmonic_tone(150.0, 1.0, rate), rate)
    prosody, mfcc = extract_prosody(wav), extract_mfcc(wav)
    expected_t = len(np.arange(0, 1.0 - 0.005, 0.005)) // 10
    assert prosody.shape == (expected_t, 6) and mfcc.shape == (expected_t, 26)
    assert np.isfinite(prosody).all() and np.isfinite(mfcc).all()
    np.testing.assert_allclose(prosody[2:-2, F0], expected_f0_feature(150.0), atol=1e-2)


def test_stereo_is_averaged_to_mono(tmp_path):
    rate = 16000
    left = harmonic_tone(150.0, 1.0, rate, amplitude=0.6)
    right = -0.5 * left
    wav = write_int_wav(tmp_path / "stereo.wav", np.stack([left, right], axis=1), rate)
    sound = load_sound(wav)
    assert sound.n_channels == 1
    np.testing.assert_allclose(sound.values[0], (left + right) / 2, atol=2 / 32768)
    assert np.isfinite(extract_prosody(wav)).all() and np.isfinite(extract_mfcc(wav)).all()


@pytest.mark.parametrize("kind", ["int8", "int24", "int32", "float32", "float32_stereo"])
def test_sample_formats(tmp_path, kind):
    rate = 16000
    tone = harmonic_tone(150.0, 1.0, rate)
    path = tmp_path / f"{kind}.wav"
    if kind.startswith("float32"):
        samples = np.stack([tone, 0.5 * tone], axis=1) if kind.endswith("stereo") else tone
        write_float_wav(path, samples, rate)
        expected = samples.mean(axis=1) if samples.ndim == 2 else samples
        tolerance = 1e-6
    else:
        width = {"int8": 1, "int24": 3, "int32": 4}[kind]
        write_int_wav(path, tone, rate, sample_width=width)
        expected, tolerance = tone, 1.01 / 2 ** (8 * width - 1)
    np.testing.assert_allclose(load_sound(path).values[0], expected, atol=tolerance)
    prosody = extract_prosody(path)
    assert np.isfinite(prosody).all() and np.isfinite(extract_mfcc(path)).all()
    np.testing.assert_allclose(prosody[2:-2, F0], expected_f0_feature(150.0), atol=1e-2)


# ------------------------------------------------------------------------------------------------ errors


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.wav"
    with pytest.raises(AudioError, match="not found") as error:
        load_sound(path)
    assert str(path) in str(error.value)
    with pytest.raises(AudioError, match="nowhere.wav"):
        extract_prosody(path)
    with pytest.raises(AudioError, match="nowhere.wav"):
        extract_mfcc(path)


def test_directory_is_not_audio(tmp_path):
    with pytest.raises(AudioError, match="not found") as error:
        load_sound(tmp_path)
    assert str(tmp_path) in str(error.value)


def test_text_file_renamed_wav(tmp_path):
    path = tmp_path / "notes.wav"
    path.write_text("this is not audio\n" * 100)
    with pytest.raises(AudioError, match="cannot read") as error:
        extract_prosody(path)
    assert str(path) in str(error.value)


def test_empty_wav(tmp_path):
    path = write_int_wav(tmp_path / "empty.wav", np.zeros(0), 16000)
    with pytest.raises(AudioError) as error:
        load_sound(path)
    assert str(path) in str(error.value) and "0 samples" in str(error.value)


def test_silent_wav(tmp_path):
    path = write_int_wav(tmp_path / "silent.wav", np.zeros(16000), 16000)
    with pytest.raises(AudioError, match="silent") as error:
        extract_mfcc(path)
    assert str(path) in str(error.value)
    # a stereo file whose channels cancel is silent once mixed to mono
    tone = harmonic_tone(150.0, 1.0, 16000)
    cancelling = write_float_wav(tmp_path / "cancel.wav", np.stack([tone, -tone], axis=1), 16000)
    with pytest.raises(AudioError, match="silent"):
        load_sound(cancelling)


def test_too_short_wav(tmp_path):
    path = write_int_wav(tmp_path / "short.wav", harmonic_tone(150.0, 0.05, 16000), 16000)
    with pytest.raises(AudioError, match="too short") as error:
        extract_prosody(path)
    assert str(path) in str(error.value)
    assert load_sound(path, min_duration_s=0.01).duration == pytest.approx(0.05)


def test_non_finite_samples(tmp_path):
    tone = harmonic_tone(150.0, 1.0, 16000)
    tone[1234] = np.nan
    path = write_float_wav(tmp_path / "nan.wav", tone, 16000)
    with pytest.raises(AudioError, match="non-finite") as error:
        load_sound(path)
    assert str(path) in str(error.value) and "1234" in str(error.value)


# ------------------------------------------------------------------------------------------------- align


def test_align_cuts_to_shorter():
    speech, motion = np.arange(100 * 6).reshape(100, 6), np.arange(95 * 33).reshape(95, 33)
    speech_out, motion_out = align(speech, motion, fps=20.0)
    assert speech_out.shape == (95, 6) and motion_out.shape == (95, 33)
    np.testing.assert_array_equal(speech_out, speech[:95])
    np.testing.assert_array_equal(motion_out, motion)
    speech_out, motion_out = align(speech[:80], motion, fps=20.0)  # exactly 0.75 s apart: within 1 s
    assert len(speech_out) == len(motion_out) == 80


def test_align_mismatch_names_both_files():
    speech, motion = np.zeros((100, 6)), np.zeros((79, 33))  # 5.0 s against 3.95 s
    with pytest.raises(ValueError) as error:
        align(speech, motion, fps=20.0, speech_name="a0007.wav", motion_name="take_07.bvh")
    message = str(error.value)
    assert "a0007.wav" in message and "take_07.bvh" in message
    assert "5.000 s" in message and "3.950 s" in message
    assert len(align(speech, motion, fps=20.0, tolerance_s=1.1)[0]) == 79


# ------------------------------------------------------------------------------------------ real speech


def test_real_recording(real_data_dir):
    wav = real_data_dir / "cmu_arctic" / "arctic_a0007.wav"
    prosody, mfcc = extract_prosody(wav), extract_mfcc(wav)
    sound = load_sound(wav)
    assert sound.sampling_frequency == 16000 and sound.duration == pytest.approx(4.0, abs=0.01)
    expected_t = len(np.arange(0, sound.duration - 0.005, 0.005)) // 10
    assert prosody.shape == (expected_t, 6) and mfcc.shape == (expected_t, 26)
    assert np.isfinite(prosody).all() and np.isfinite(mfcc).all()
    voiced = prosody[:, F0] > 0
    assert 0.2 < voiced.mean() < 0.95  # speech has voiced and unvoiced stretches
    # voiced frames of an adult male speaker: roughly 60-250 Hz
    f0_hz = np.exp(prosody[voiced, F0] + 4) - 1
    assert 60 < np.median(f0_hz) < 250
    assert (prosody[:, ENERGY] > 0).all()


@pytest.mark.slow
def test_ten_minute_file(tmp_path):
    rate = 16000
    duration = 600.0
    t = np.arange(int(duration * rate)) / rate
    f0 = 150 + 30 * np.sin(2 * np.pi * 0.5 * t)
    audio = harmonic_tone(f0, duration, rate) * (np.sin(2 * np.pi * 0.7 * t) > 0)
    audio += 1e-3 * np.random.default_rng(0).standard_normal(len(audio))
    wav = write_int_wav(tmp_path / "long.wav", audio, rate)
    start = time.perf_counter()
    prosody = extract_prosody(wav)
    seconds = time.perf_counter() - start
    expected_t = len(np.arange(0, duration - 0.005, 0.005)) // 10
    assert prosody.shape == (expected_t, 6) and np.isfinite(prosody).all()
    assert seconds < 60, f"extract_prosody took {seconds:.1f} s on a 10-minute file"
