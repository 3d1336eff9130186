"""Bad input through the data pipeline and the command line: one clear error naming the file (or key).

Each case builds a small utterance (a WAV written with `wave`, a BVH written as text) and runs it through
`load_features` with a feature cache, which calls `extract_utterance`; a failing utterance must raise one
ValueError whose one-line message names the file, with no warning on the way and nothing left in the cache.
Audio that is merely unusual (clipped, 8 or 96 kHz, 4 channels) must give finite features instead.
"""

import json
import re
import subprocess
import warnings
import wave
from pathlib import Path

import numpy as np
import pytest
from conftest import run_train_script

from gesture_lit.data.corpus import FolderCorpus, TakeuchiCorpus, Utterance
from gesture_lit.data.features import AudioError, frame_count
from gesture_lit.data.prepare import FeatureCache, FeatureSettings, extract_utterance, load_features

REPO_ROOT = Path(__file__).resolve().parents[1]
FPS = 20.0
SETTINGS = FeatureSettings(joints=("Spine", "Head", "Head_End"), fps=FPS)
F0_HZ = 150.0


def write_wav(path: Path, samples: np.ndarray, rate: int) -> Path:
    """16-bit PCM; samples (n,) or (n, channels) in [-1, 1]."""
    samples = np.asarray(samples, dtype=np.float64)
    samples = samples[:, None] if samples.ndim == 1 else samples
    with wave.open(str(path), "wb") as f:
        f.setnchannels(samples.shape[1])
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(np.round(np.clip(samples, -1, 1) * 32767).astype("<i2").tobytes())
    return path


def voice(rate: int, seconds: float = 2.0) -> np.ndarray:
    """A steady 150 Hz tone with two harmonics, its loudness swelling twice a second, over a little white
    noise (so that every MFCC band holds some energy): (n,) within [-0.7, 0.7]."""
    t = np.arange(int(rate * seconds)) / rate
    tone = sum(np.sin(2 * np.pi * F0_HZ * h * t) / h for h in (1, 2, 3)) / 1.9
    noise = np.random.default_rng(0).standard_normal(len(t)).clip(-4, 4)
    return 0.6 * tone * (0.6 + 0.4 * np.sin(2 * np.pi * 2 * t)) + 0.02 * noise


def bvh_text(seconds: float = 2.0, fps: float = FPS, spine_offset: str = "0 10 0") -> str:
    """Hips (6 channels) > Spine > Head > End Site, `seconds * fps` frames of gentle swaying."""
    n_frames = int(round(seconds * fps))
    t = np.arange(n_frames) / fps
    sway = 10 * np.sin(2 * np.pi * 0.5 * t)
    frames = "\n".join(f"0 90 0 {a:.4f} 0 0 {a:.4f} {-a:.4f} 0 {a / 2:.4f} 0 {a / 3:.4f}" for a in sway)
    return (
        "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n\tJOINT Spine\n\t{\n"
        f"\t\tOFFSET {spine_offset}\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\tJOINT Head\n\t\t{{\n"
        "\t\t\tOFFSET 0 20 0\n\t\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\t\t\tEnd Site\n\t\t\t{\n"
        "\t\t\t\tOFFSET 0 8 0\n\t\t\t}\n\t\t}\n\t}\n}\n"
        f"MOTION\nFrames: {n_frames}\nFrame Time: {1 / fps!r}\n{frames}\n"
    )


def make_utterance(folder: Path, wav: Path | None = None, bvh: str | None = None) -> Utterance:
    """An utterance in `folder`: the WAV given (default: 2 s of voice, 16 kHz) and BVH text (default: 2 s)."""
    if wav is None:
        wav = write_wav(folder / "speech.wav", voice(16000), 16000)
    bvh_path = folder / "motion.bvh"
    bvh_path.write_text(bvh_text() if bvh is None else bvh)
    return Utterance("case", wav, bvh_path)


def assert_one_error(utterance: Utterance, cache_root: Path, *fragments: str, settings=SETTINGS) -> str:
    """Extraction fails with one ValueError whose one-line message holds every fragment; no warning is
    issued and nothing is left in the feature cache. Returns the message."""
    cache = FeatureCache(cache_root)
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        with pytest.raises(ValueError) as caught:
            load_features([utterance], settings, cache, progress=False)
    message = str(caught.value)
    assert "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    assert [str(w.message) for w in issued] == []
    assert not cache_root.exists() or sorted(cache_root.iterdir()) == []
    return message


def assert_finite_features(utterance: Utterance, seconds: float = 2.0) -> dict[str, np.ndarray]:
    with warnings.catch_warnings(record=True) as issued:
        warnings.simplefilter("always")
        features = extract_utterance(utterance, SETTINGS)
    assert [str(w.message) for w in issued] == []
    n_frames = len(features["motion"])
    assert abs(n_frames - seconds * FPS) <= 2
    assert features["speech"].shape == (n_frames, 6)
    assert features["mfcc"].shape == (n_frames, SETTINGS.n_mfcc)
    assert features["motion"].shape == (n_frames, 3 * len(SETTINGS.joints))
    for name, values in features.items():
        assert np.isfinite(values).all(), name
    return features


def median_f0_hz(features: dict[str, np.ndarray]) -> float:
    """Median pitch (Hz) over the frames, from the normalised f0 column log(f0 + 1) - 4."""
    return float(np.exp(np.median(features["speech"][:, 3]) + 4.0) - 1.0)


# ----------------------------------------------------------------------------------------------------------
# Motion files


def test_the_good_utterance_used_below_extracts(tmp_path):
    features = assert_finite_features(make_utterance(tmp_path))
    assert median_f0_hz(features) == pytest.approx(F0_HZ, rel=0.03)
    np.testing.assert_allclose(features["motion"][0], [0, 10, 0, 0, 30, 0, 0, 38, 0], atol=1e-4)  # at rest


def test_malformed_bvh_names_the_file_and_line(tmp_path):
    text = bvh_text().replace("\t\t}\n\t}\n}\nMOTION", "\t\t}\n\t}\nMOTION")  # the root's '}' lost
    utterance = make_utterance(tmp_path, bvh=text)
    line = text.split("\n").index("MOTION") + 1
    assert_one_error(utterance, tmp_path / "cache", f"{utterance.bvh}, line {line}", "unbalanced braces")


def test_truncated_bvh_names_the_file_and_frame(tmp_path):
    text = bvh_text()
    text = text[: int(0.7 * len(text))]  # cut in the middle of a frame line
    frames_left = len(text.split("Frame Time: 0.05\n")[1].splitlines())
    assert 0 < frames_left < 40
    utterance = make_utterance(tmp_path, bvh=text)
    assert_one_error(
        utterance, tmp_path / "cache", f"{utterance.bvh}, frame {frames_left}: truncated motion", "says 40"
    )


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_bvh_with_non_finite_motion_names_the_file_and_frame(tmp_path, bad):
    lines = bvh_text().split("\n")
    frame_5 = lines.index("Frames: 40") + 2 + 5
    values = lines[frame_5].split()
    values[4] = bad
    lines[frame_5] = " ".join(values)
    utterance = make_utterance(tmp_path, bvh="\n".join(lines))
    assert_one_error(
        utterance, tmp_path / "cache", f"{utterance.bvh}, frame 5 (line {frame_5 + 1})", f"value 4 is '{bad}'"
    )


def test_bvh_with_non_finite_offset_names_the_file_and_line(tmp_path):
    text = bvh_text(spine_offset="0 inf 0")
    line = text.split("\n").index("\t\tOFFSET 0 inf 0") + 1
    utterance = make_utterance(tmp_path, bvh=text)
    assert_one_error(utterance, tmp_path / "cache", f"{utterance.bvh}, line {line}", "bad OFFSET")


def test_bvh_whose_frame_rate_is_infinite_names_the_file(tmp_path):
    text = bvh_text().replace("Frame Time: 0.05", "Frame Time: 5e-324")  # 1 / 5e-324 frames a second: inf
    line = text.split("\n").index("Frame Time: 5e-324") + 1
    utterance = make_utterance(tmp_path, bvh=text)
    assert_one_error(utterance, tmp_path / "cache", f"{utterance.bvh}, line {line}", "'Frame Time:' must be")


def test_bvh_whose_positions_overflow_float32_names_the_file(tmp_path):
    # Finite in the file and in float64, but past float32's 3.4e38: the features would hold inf.
    utterance = make_utterance(tmp_path, bvh=bvh_text(spine_offset="0 1e39 0"))
    assert_one_error(
        utterance, tmp_path / "cache", f"{utterance.bvh}, frame 0", "'Spine' is not a finite float32"
    )


def test_bvh_lacking_a_requested_joint_names_the_joint_and_the_file(tmp_path):
    utterance = make_utterance(tmp_path)
    settings = FeatureSettings(joints=("Spine", "LeftHand", "Head"), fps=FPS)
    message = assert_one_error(
        utterance, tmp_path / "cache", str(utterance.bvh), "'LeftHand'", settings=settings
    )
    missing_part = message.split(";")[0]  # then the message lists the nodes there are
    assert "'Spine'" not in missing_part and "'Head'" not in missing_part


def test_speech_and_motion_lengths_beyond_the_tolerance_name_both_files(tmp_path):
    utterance = make_utterance(tmp_path, bvh=bvh_text(seconds=3.5))  # 2 s of speech, 3.5 s of motion
    assert_one_error(utterance, tmp_path / "cache", str(utterance.wav), str(utterance.bvh), "differ by 1.5")
    # Within the tolerance, both are cut to the shorter: the speech's frame count.
    features = extract_utterance(make_utterance(tmp_path, bvh=bvh_text(seconds=2.8)), SETTINGS)
    assert len(features["motion"]) == frame_count(2.0, FPS)


# ----------------------------------------------------------------------------------------------------------
# Audio files


def test_empty_audio_names_the_file(tmp_path):
    wav = write_wav(tmp_path / "empty.wav", np.zeros(0), 16000)
    assert_one_error(make_utterance(tmp_path, wav=wav), tmp_path / "cache", str(wav), "0 samples")


def test_silent_audio_names_the_file(tmp_path):
    wav = write_wav(tmp_path / "silent.wav", np.zeros(32000), 16000)
    assert_one_error(make_utterance(tmp_path, wav=wav), tmp_path / "cache", str(wav), "silent")


def test_text_file_named_wav_names_the_file(tmp_path):
    wav = tmp_path / "notes.wav"
    wav.write_text("these are my notes, not a recording\n" * 50)
    message = assert_one_error(make_utterance(tmp_path, wav=wav), tmp_path / "cache", str(wav), "cannot read")
    with pytest.raises(AudioError):
        extract_utterance(make_utterance(tmp_path, wav=wav), SETTINGS)
    assert "audio" in message


def test_clipped_audio_gives_finite_features(tmp_path):
    t = np.arange(32000) / 16000
    square = np.where(np.sin(2 * np.pi * F0_HZ * t) >= 0, 1.0, -1.0)  # full scale: every sample clipped
    features = assert_finite_features(
        make_utterance(tmp_path, wav=write_wav(tmp_path / "q.wav", square, 16000))
    )
    assert median_f0_hz(features) == pytest.approx(F0_HZ, rel=0.03)


@pytest.mark.parametrize("rate", [8000, 96000])
def test_unusual_sample_rates_give_finite_features_at_the_true_pitch(tmp_path, rate):
    wav = write_wav(tmp_path / f"speech{rate}.wav", voice(rate), rate)
    features = assert_finite_features(make_utterance(tmp_path, wav=wav))
    assert median_f0_hz(features) == pytest.approx(F0_HZ, rel=0.03)  # a misread rate would shift the pitch


def test_four_channel_audio_is_mixed_to_mono(tmp_path):
    mono = voice(16000)
    four = np.stack([mono, mono, 0.5 * mono, -0.25 * mono], axis=1)  # mean of the channels: 0.5625 * mono
    features = assert_finite_features(
        make_utterance(tmp_path, wav=write_wav(tmp_path / "four.wav", four, 16000))
    )
    (tmp_path / "mono").mkdir()
    reference = extract_utterance(
        make_utterance(tmp_path / "mono", wav=write_wav(tmp_path / "mono" / "m.wav", 0.5625 * mono, 16000)),
        SETTINGS,
    )
    for key in ("speech", "mfcc"):
        np.testing.assert_allclose(features[key], reference[key], atol=0.05, err_msg=key)


# ----------------------------------------------------------------------------------------------------------
# Corpus folders


def test_folder_corpus_reports_unpaired_files_and_goes_on(tmp_path):
    for name in ("a.wav", "a.bvh", "b.wav", "b.bvh", "lonely.wav", "sub/orphan.bvh", "notes.txt"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_bytes(b"")
    splits = FolderCorpus(tmp_path, dev_ratio=0.0, test_ratio=0.0).splits()
    assert [u.name for u in splits.train] == ["a", "b"]
    assert splits.skipped == [
        f"{tmp_path / 'lonely.wav'}: no matching .bvh",
        f"{tmp_path / 'sub/orphan.bvh'}: no matching .wav",
    ]


def test_takeuchi_corpus_reports_unpaired_files_and_goes_on(tmp_path):
    (tmp_path / "speech").mkdir()
    (tmp_path / "motion").mkdir()
    for i in (20, 21, 1092, 1093, 5):
        (tmp_path / "speech" / f"audio{i}.wav").write_bytes(b"")
    for i in (20, 22, 1092, 1093, 5):
        (tmp_path / "motion" / f"gesture{i}.bvh").write_bytes(b"")
    splits = TakeuchiCorpus(tmp_path).splits()
    assert ([u.name for u in splits.train], [u.name for u in splits.dev], [u.name for u in splits.test]) == (
        ["20"],
        ["1093"],
        ["1092"],
    )
    assert splits.skipped == sorted(
        [
            f"id 21: {tmp_path / 'speech' / 'audio21.wav'} has no motion file",
            f"id 22: {tmp_path / 'motion' / 'gesture22.bvh'} has no speech file",
            "id 5: outside the train/dev/test id ranges",
        ]
    )


# ----------------------------------------------------------------------------------------------------------
# Command-line overrides


def run_train(overrides: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    arguments = [
        "experiment=tiny",
        *overrides,
        f"paths.log_dir={tmp_path / 'log'}",
        f"paths.cache_dir={tmp_path / 'cache'}",
    ]
    return run_train_script(arguments, timeout=300)


def error_report(result: subprocess.CompletedProcess) -> str:
    """What the run said about its failure: the exception line(s) of a traceback, or Hydra's own report;
    never Hydra's echo of the overrides nor traceback source lines (either would name every key)."""
    lines = (result.stdout + result.stderr).splitlines()
    exception_lines = [line for line in lines if re.match(r"[\w.]*(Error|Exception): ", line)]
    if exception_lines:
        return "\n".join(exception_lines)
    return "\n".join(line for line in lines if not line.startswith(("Error executing job", " ")))


@pytest.mark.slow
def test_unknown_key_fails_naming_the_key(tmp_path):
    result = run_train(["nosuchkey=1"], tmp_path)
    assert result.returncode != 0
    assert "Could not override 'nosuchkey'" in error_report(result)
    assert not (tmp_path / "log").exists()  # nothing ran, nothing written


@pytest.mark.slow
def test_unknown_model_fails_naming_the_option_and_listing_the_choices(tmp_path):
    result = run_train(["model=nosuchmodel"], tmp_path)
    assert result.returncode != 0
    report = error_report(result)
    assert "Could not find 'model/nosuchmodel'" in report
    assert all(name in report for name in ("baseline", "cgan", "unrolled_cgan"))
    assert not (tmp_path / "log").exists()


def assert_one_line_failure(result: subprocess.CompletedProcess, log: Path, *fragments: str) -> None:
    """train.py failed on bad input: exit status 2, no traceback, one error line holding every fragment, and
    the run folder marked failed (metrics.json with the error, the traceback in error.txt), no checkpoint."""
    output = result.stdout + result.stderr
    assert result.returncode == 2 and "Traceback" not in output, output[-3000:]
    (line,) = [line for line in output.splitlines() if line.startswith("train: ")]  # the runner's one line
    assert all(fragment in line for fragment in fragments), line
    (metrics,) = log.rglob("metrics.json")
    recorded = json.loads(metrics.read_text())
    assert recorded["status"] == "failed" and all(f in recorded["error"] for f in fragments)
    assert (metrics.parent / "error.txt").is_file()
    assert list(log.rglob("*.ckpt")) == []


@pytest.mark.slow
def test_non_integer_max_steps_fails_naming_the_key(tmp_path):
    result = run_train(["trainer.max_steps=abc"], tmp_path)
    assert_one_line_failure(result, tmp_path / "log", "trainer.max_steps", "'abc'")


@pytest.mark.slow
def test_a_missing_corpus_folder_fails_in_one_line(tmp_path):
    """Raised inside Hydra's instantiate (FolderCorpus): the cause's message, not Hydra's wrapper."""
    arguments = [
        "data=folder",
        f"data.corpus.root={tmp_path / 'nowhere'}",
        f"paths.log_dir={tmp_path / 'log'}",
    ]
    result = run_train_script([*arguments, f"paths.cache_dir={tmp_path / 'cache'}"], timeout=300)
    assert_one_line_failure(result, tmp_path / "log", "folder not found", str(tmp_path / "nowhere"))


@pytest.mark.slow
def test_resuming_from_a_truncated_checkpoint_fails_in_one_line_naming_it(tmp_path):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    last = tmp_path / "killed" / "checkpoints" / "last.ckpt"
    last.parent.mkdir(parents=True)
    last.write_bytes(SHIPPED_CHECKPOINT.read_bytes()[:49152])
    result = run_train([f"resume={tmp_path / 'killed'}", "reuse_trained=false"], tmp_path)
    assert_one_line_failure(result, tmp_path / "log", str(last), "not a checkpoint")


def test_bvh_with_no_frames_names_the_file(tmp_path):
    utterance = make_utterance(tmp_path, bvh=bvh_text(seconds=0.0))
    assert_one_error(utterance, tmp_path / "cache", str(utterance.bvh), "no motion frames")


@pytest.mark.parametrize(
    "override, key",
    [
        ("noise.F=0", "noise.F"),
        ("noise.F=-5", "noise.F"),
        ("noise.p_repeat=1.5", "noise.p_repeat"),
        ("gan.lr=nan", "gan.lr"),
        ("gan.lr=-1", "gan.lr"),
        ("gan.lr=0", "gan.lr"),
        ("gan.variety_weight=-1", "gan.variety_weight"),
        ("gan.gradient_clip=inf", "gan.gradient_clip"),
    ],
)
def test_bad_numbers_fail_before_anything_runs_naming_the_key(override, key, tmp_path):
    from conftest import compose_config

    from gesture_lit.workflows.training import check_config

    with pytest.raises(ValueError, match=rf"^{re.escape(key)} must be a finite number"):
        check_config(compose_config(["noise=variating", override], tmp_path, tmp_path / "cache"))
    check_config(compose_config(["noise=variating"], tmp_path, tmp_path / "cache"))  # the defaults pass


@pytest.mark.parametrize(
    "overrides, message",
    [
        # issue 34, 6: no LSTM layer trained a per-frame network and reported ok; 1.5 was a TypeError
        (["net.num_layers=0"], "net.num_layers must be an integer >= 1, got 0"),
        (["net.num_layers=-1"], "net.num_layers must be an integer >= 1, got -1"),
        (["net.num_layers=1.5"], "net.num_layers must be an integer >= 1, got 1.5"),
        # issue 34, 12
        (["torch_threads=0"], "torch_threads must be an integer >= 1, got 0"),
        (["torch_threads=-2"], "torch_threads must be an integer >= 1, got -2"),
        (["data.batch_size=2.5"], "data.batch_size must be an integer >= 1, got 2.5"),
        (
            ["model=baseline", "baseline.max_train_frames=0"],
            "baseline.max_train_frames must be an integer >= 1",
        ),
        # issue 34, rough edges: accepted before
        (["divergence.on_nan=bogus"], "divergence.on_nan must be one of stop, rollback, got 'bogus'"),
        (["divergence.max_rollbacks=-1"], "divergence.max_rollbacks must be an integer >= 0, got -1"),
        (["eval.collapse_fraction=-1"], "eval.collapse_fraction must be a finite number >= 0.0 and <= 1.0"),
        # issue 34, rough edges: messages that did not name their key
        (["data.align_tolerance_s=-1"], "data.align_tolerance_s must be a finite number >= 0.0"),
        (["model.lr_discriminator=-1"], "model.lr_discriminator must be a finite number > 0.0"),
        (["gan.betas=[2,3]"], "gan.betas must be two numbers >= 0 and < 1 (Adam's betas), got [2, 3]"),
        (["gan.betas=x"], "gan.betas must be two numbers >= 0 and < 1 (Adam's betas), got 'x'"),
    ],
)
def test_bad_sizes_and_choices_fail_before_anything_runs_naming_the_key(overrides, message, tmp_path):
    from conftest import compose_config

    from gesture_lit.workflows.training import check_config

    with pytest.raises(ValueError, match=f"^{re.escape(message)}"):
        check_config(compose_config(overrides, tmp_path, tmp_path / "cache"))
    for allowed in (["torch_threads=null"], ["experiment=paper", "model=baseline"]):  # null: the defaults
        check_config(compose_config(allowed, tmp_path, tmp_path / "cache"))


def test_no_lstm_layer_is_one_line_exit_2_and_marks_the_run_failed(tmp_path):
    """Issue 34, 6, through train.py: the README's promise for bad input."""
    result = run_train(["net.num_layers=0"], tmp_path)
    assert_one_line_failure(result, tmp_path / "log", "net.num_layers must be an integer >= 1, got 0")


def test_a_full_disk_is_one_line_exit_2_and_marks_the_run_failed(tmp_path):
    """Issue 34, 10: a file-size limit (ulimit -f 60, as a full disk) while writing a checkpoint was an
    OSError traceback from atomic.py with no metrics.json; so was one while writing the corpus (wave.py)."""
    import os
    import resource
    import sys

    from conftest import compose_config

    from gesture_lit.workflows.training import build_datamodule

    def limited() -> None:  # 60 KB per file: the corpus's WAVs and a checkpoint are larger
        resource.setrlimit(resource.RLIMIT_FSIZE, (60 * 1024, 60 * 1024))

    def train_limited(cache: Path, run: Path) -> subprocess.CompletedProcess:
        arguments = ["experiment=tiny", "reuse_trained=false", f"hydra.run.dir={run}"]
        arguments += [f"paths.log_dir={tmp_path / 'log'}", f"paths.cache_dir={cache}"]
        env = dict(os.environ, GESTURE_LIT_ROOT=str(REPO_ROOT), OMP_NUM_THREADS="1")
        command = [sys.executable, str(REPO_ROOT / "train.py"), *arguments]
        return subprocess.run(
            command, cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=300, preexec_fn=limited
        )

    build_datamodule(compose_config(["experiment=tiny"], tmp_path / "prepared", tmp_path / "cache"))
    for cache, run, named in (
        # the corpus is there: the FGD extractor or a checkpoint is written, through atomic_open, which names it
        (tmp_path / "cache", tmp_path / "training", f"File too large: '{tmp_path / 'cache'}"),
        (tmp_path / "fresh", tmp_path / "corpus", ""),  # the corpus is written first (wave.py: no file named)
    ):
        result = train_limited(cache, run)
        output = result.stdout + result.stderr
        assert result.returncode == 2 and "Traceback" not in output, output[-3000:]
        (line,) = [
            line for line in output.splitlines() if line.startswith("train: ")
        ]  # the runner's one line
        assert "OSError: [Errno 27] File too large" in line and named in line and str(run) in line
        recorded = json.loads((run / "metrics.json").read_text())
        assert recorded["status"] == "failed" and "File too large" in recorded["error"]


def test_audio_with_no_voiced_frames_is_reported_naming_the_file(tmp_path, caplog):
    """A DC offset only (a recording of nothing through a biased input): finite features, and one warning
    that the file holds no pitch."""
    wav = write_wav(tmp_path / "dc.wav", np.full(32000, 0.3), 16000)
    with caplog.at_level("WARNING", logger="gesture_lit.data.features"):
        features = assert_finite_features(make_utterance(tmp_path, wav=wav))
    assert (features["speech"][:, 3] == 0).all()  # f0
    (line,) = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert str(wav) in line and "no voiced frames" in line
    caplog.clear()
    with caplog.at_level("WARNING", logger="gesture_lit.data.features"):
        assert_finite_features(make_utterance(tmp_path))  # speech: no warning
    assert caplog.records == []


def test_trainer_gpu_without_a_gpu_is_one_line_before_any_data_work(tmp_path, monkeypatch):
    """Issue 34, 11."""
    from conftest import compose_config

    import gesture_lit.workflows.training as training

    def no_data_work(cfg):
        raise AssertionError("the data were prepared")

    monkeypatch.setattr(training.torch.cuda, "is_available", lambda: False)
    monkeypatch.setattr(training, "build_datamodule", no_data_work)
    cfg = compose_config(["experiment=tiny", "trainer=gpu"], tmp_path, tmp_path / "cache")
    with pytest.raises(ValueError, match=r"^trainer.accelerator=gpu \(trainer=gpu\): torch finds no GPU"):
        training.train(cfg)


def test_audio_at_100_hz_is_one_line_naming_the_file(tmp_path):
    """Issue 34, 14: a WAV at 100 Hz ended in PraatError: Analysis window too short."""
    from gesture_lit.data.features import load_sound, prosody_from_sound

    t = np.arange(300) / 100.0
    wav = write_wav(tmp_path / "low.wav", 0.3 * np.sin(2 * np.pi * 20 * t), 100)
    with pytest.raises(AudioError, match=r"low.wav: Praat cannot analyse its pitch and intensity at 100 Hz"):
        prosody_from_sound(load_sound(wav), FPS, name=str(wav))


def test_a_log_dir_that_is_a_file_is_one_line_exit_2(tmp_path):
    """Issue 34, 10: paths.log_dir=<a regular file> was Hydra's traceback of its mkdir (single run and sweep)."""
    from conftest import run_train_script

    taken = tmp_path / "taken.txt"
    taken.write_text("x")
    for flags, log_dir in (([], taken), (["-m", "seed=0,1"], taken / "below")):
        arguments = [
            *flags,
            "experiment=tiny",
            f"paths.log_dir={log_dir}",
            f"paths.cache_dir={tmp_path / 'cache'}",
        ]
        result = run_train_script(arguments)
        assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr[-3000:]
        assert result.stderr.strip().splitlines() == [
            f"train: paths.log_dir={log_dir}: {taken} is a file, not a folder"
        ]
    assert taken.read_text() == "x"


def test_a_wav_whose_header_claims_more_than_it_holds_is_one_line_naming_it(tmp_path):
    """Issue 34, rough edges: it was read zero-padded to the header's length, with a Praat warning that did
    not name the file."""
    from gesture_lit.data.features import load_sound

    whole = write_wav(tmp_path / "whole.wav", voice(16000), 16000).read_bytes()
    cut = tmp_path / "cut.wav"
    cut.write_bytes(whole[: len(whole) // 2])
    with pytest.raises(AudioError, match=r"cut.wav: truncated: its header claims more samples than it holds"):
        load_sound(cut)
    assert load_sound(tmp_path / "whole.wav").duration == pytest.approx(2.0)


@pytest.mark.parametrize(
    "overrides, message",
    [
        # issue 36: Algorithm 2's settings with one noise vector per sequence used to be silently ignored
        (["noise=repeat", "noise.F=30"], "noise.F=30 cannot act with noise=repeat"),
        (["model=unrolled_cgan", "noise.p_repeat=0.3"], "noise.p_repeat=0.3 cannot act with noise=repeat"),
        # the proposed model generates with variating noise: noise=repeat would score another row
        (["noise=repeat"], "model.eval_noise=variating contradicts noise=repeat"),
        (["eval.split=val"], "eval.split must be test or dev, got 'val'"),
    ],
)
def test_noise_settings_that_cannot_act_fail_naming_the_key(overrides, message, tmp_path):
    from conftest import compose_config

    from gesture_lit.workflows.training import check_config

    with pytest.raises(ValueError, match=f"^{re.escape(message)}"):
        check_config(compose_config(overrides, tmp_path, tmp_path / "cache"))
    for allowed in (["noise.F=30"], ["model=unrolled_cgan"], ["model=cgan", "noise=variating", "noise.F=20"]):
        check_config(compose_config(allowed, tmp_path, tmp_path / "cache"))


def test_repeat_noise_with_a_chunk_length_is_one_line_exit_2(tmp_path):
    """Issue 36: `python train.py noise=repeat noise.F=30` is rejected with one line, before any data work."""
    result = run_train(["noise=repeat", "noise.F=30"], tmp_path)
    assert_one_line_failure(result, tmp_path / "log", "noise.F=30 cannot act with noise=repeat")
    assert not (tmp_path / "cache").exists()  # nothing generated or extracted
