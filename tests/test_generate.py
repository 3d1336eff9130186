"""generate.py on a speech file that is not in the corpus: outputs, BVH round trip, video streams, errors;
its Hydra command line (--help, multirun, a folder of WAVs)."""

import json
import os
import re
import subprocess
import sys
import wave

import numpy as np
import pytest
from conftest import compose_config

from gesture_lit.commands.generate import main
from gesture_lit.data.bvh import load_bvh
from gesture_lit.workflows.training import train

JOINTS = [
    "Spine",
    "Spine1",
    "Neck",
    "Head",
    "Head_End",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "RightArm",
    "RightForeArm",
    "RightHand",
]


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory, shared_cache):
    folder = tmp_path_factory.mktemp("run")
    train(compose_config(["model=unrolled_cgan", "experiment=tiny"], folder, shared_cache))
    return folder


def tone_wav(path, seconds=2.0, rate=16000):
    t = np.arange(int(seconds * rate)) / rate
    f0 = 140 + 40 * np.sin(2 * np.pi * 0.7 * t)
    signal = 0.3 * np.sin(2 * np.pi * np.cumsum(f0) / rate) * (0.6 + 0.4 * np.sin(2 * np.pi * 3 * t) ** 2)
    # faded in and out over 0.2 s, as speech starts: a tone that starts at full level makes the first frame's
    # energy rise steeper than any of the embedded corpus's, and generate would warn about it
    signal *= np.clip(np.minimum(t, t[-1] - t) / 0.2, 0.0, 1.0)
    return write_wav(path, signal, rate)


def write_wav(path, signal, rate=16000):
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes((signal * 32767).astype("<i2").tobytes())
    return path


@pytest.fixture
def speech_file(tmp_path, request):
    from conftest import REAL_DATA

    real = REAL_DATA / "cmu_arctic" / "arctic_a0007.wav"
    return real if real.is_file() else tone_wav(tmp_path / "tone.wav")


def media_streams(path):
    from gesture_lit.workflows.render import ffmpeg_executable

    info = subprocess.run(
        [ffmpeg_executable(), "-hide_banner", "-i", str(path)], capture_output=True, text=True
    )
    h, m, s = re.search(r"Duration: (\d+):(\d+):([\d.]+)", info.stderr).groups()
    return "Video:" in info.stderr, "Audio:" in info.stderr, int(h) * 3600 + int(m) * 60 + float(s)


@pytest.mark.slow
def test_generate_writes_npy_bvh_and_video_for_unseen_speech(trained_run, speech_file, tmp_path):
    out = tmp_path / "out"
    assert (
        main([f"ckpt={trained_run}", f"audio={speech_file}", "samples=2", f"out={out}", "noise=variating"])
        == 0
    )
    names = sorted(p.name for p in out.iterdir())
    stem = speech_file.stem
    assert names == sorted(f"{stem}_sample{k}{ext}" for k in (0, 1) for ext in (".npy", ".bvh", ".mp4"))
    first, second = (np.load(out / f"{stem}_sample{k}.npy") for k in (0, 1))
    assert first.shape[1] == 33 and np.isfinite(first).all()
    assert not np.allclose(first, second)  # different seeds, different motions
    bvh = load_bvh(out / f"{stem}_sample0.bvh")
    assert bvh.n_frames == len(first) and bvh.frame_time == pytest.approx(0.05)
    positions = bvh.positions(translation_channels=False)[:, bvh.index(JOINTS)].reshape(len(first), -1)
    # bone lengths of generated poses are not constrained, so IK cannot hit them exactly; the docs state the
    # tolerance: the re-read positions stay within a few file units of the generated ones on average
    assert np.abs(positions - first).mean() < 5.0
    has_video, has_audio, duration = media_streams(out / f"{stem}_sample0.mp4")
    assert has_video and has_audio
    assert duration == pytest.approx(len(first) / 20.0, abs=0.25)


def test_generate_bad_inputs_give_clear_errors(trained_run, speech_file, tmp_path, capsys):
    assert main([f"ckpt={trained_run}", f"audio={tmp_path / 'missing.wav'}", f"out={tmp_path / 'o'}"]) == 2
    assert "missing.wav" in capsys.readouterr().err
    assert main([f"ckpt={tmp_path / 'nowhere'}", f"audio={speech_file}"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err
    assert main([f"audio={speech_file}", "bogus=1"]) == 1  # Hydra's own report, as train.py's
    assert "Could not override 'bogus'" in capsys.readouterr().err
    not_a_checkpoint = tmp_path / "x.ckpt"
    not_a_checkpoint.write_text("hello")
    assert main([f"ckpt={not_a_checkpoint}", f"audio={speech_file}"]) == 2
    assert "x.ckpt" in capsys.readouterr().err
    text = tmp_path / "notes.wav"
    text.write_text("not audio")
    assert main([f"ckpt={trained_run}", f"audio={text}", f"out={tmp_path / 'o2'}"]) == 2
    assert "notes.wav" in capsys.readouterr().err
    assert not (tmp_path / "o2").exists() or not any((tmp_path / "o2").iterdir())


# ----------------------------------------------------------------------------------------------------------
# Output problems: one line each, nothing left behind (the shipped model, so no training is needed)


def shipped(tmp_path, *arguments):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    wav = tone_wav(tmp_path / "speech.wav")
    return main([f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", "samples=2", *arguments])


def one_line_error(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("generate: "), captured.err
    assert captured.out == ""  # no path printed for a file that is then removed
    return lines[0]


def test_without_the_video_writer_video_defaults_to_off_and_says_so(tmp_path, capsys, monkeypatch):
    import gesture_lit.commands.generate

    monkeypatch.setattr(gesture_lit.commands.generate, "video_writer_available", lambda: False)
    out = tmp_path / "out"
    assert shipped(tmp_path, f"out={out}") == 0
    captured = capsys.readouterr()
    assert sorted(p.suffix for p in out.iterdir()) == [".bvh", ".bvh", ".npy", ".npy"]
    (note,) = captured.err.strip().splitlines()
    assert "no .mp4" in note and "video" in note
    assert shipped(tmp_path, f"out={tmp_path / 'o2'}", "video=true") == 2
    assert "video=true needs the video writer" in one_line_error(capsys)
    assert not (tmp_path / "o2").exists()


def test_out_that_is_a_file_is_one_line(tmp_path, capsys):
    existing = tmp_path / "taken.txt"
    existing.write_text("x")
    assert shipped(tmp_path, f"out={existing}", "video=false") == 2
    assert f"out={existing}: is a file" in one_line_error(capsys)
    assert shipped(tmp_path, f"out={existing / 'below'}", "video=false") == 2
    assert str(existing) in one_line_error(capsys)
    assert existing.read_text() == "x"


@pytest.mark.parametrize(
    "code, reason", [("EROFS", "Read-only file system"), ("ENOSPC", "No space left on device")]
)
def test_a_folder_that_cannot_be_written_is_one_line_and_leaves_nothing(
    tmp_path, capsys, monkeypatch, code, reason
):
    """A read-only folder (simulated: the tests may run as root, whom permissions do not stop) and a full
    disk: the write fails on the second sample, after the first sample's files were written."""
    import errno

    real_save, saved = np.save, []

    def save_once(path, array, *args, **kwargs):
        if saved:
            raise OSError(getattr(errno, code), reason)
        saved.append(path)
        return real_save(path, array, *args, **kwargs)

    monkeypatch.setattr(np, "save", save_once)
    out = tmp_path / "out"
    assert shipped(tmp_path, f"out={out}", "video=false") == 2
    line = one_line_error(capsys)
    assert "speech_sample1.npy: cannot write it" in line and reason in line
    assert sorted(out.iterdir()) == []


def deterministic_checkpoint(tmp_path):
    """A small baseline (deterministic) model in the shipped checkpoint's place: its data settings, scalers
    and skeleton, an untrained BaselineModule's hyper-parameters and weights."""
    import torch

    from gesture_lit.models.baseline import BaselineModule
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    state = torch.load(SHIPPED_CHECKPOINT, map_location="cpu", weights_only=True)
    n_mfcc = state["config"]["data"]["n_mfcc"]
    model = BaselineModule(speech_dim=n_mfcc, ae_hidden=8, repr_dim=4, speech_hidden=8, context=5)
    state["config"]["model"] = {"_target_": "gesture_lit.models.baseline.BaselineModule"}
    state["hyper_parameters"] = dict(model.hparams)
    state["state_dict"] = model.state_dict()
    state.pop("gesture_lit_generation_only", None)
    path = tmp_path / "baseline.ckpt"
    torch.save(state, path)
    return path


def test_noise_settings_for_a_deterministic_model_are_warned_about(tmp_path, capsys):
    checkpoint, wav = deterministic_checkpoint(tmp_path), tone_wav(tmp_path / "speech.wav")
    # the baseline reads MFCCs, and the tone's lie outside the corpus's: that warning is not this test's
    common = [f"ckpt={checkpoint}", f"audio={wav}", "samples=1", "video=false", "coverage_warning=null"]
    assert main([*common, f"out={tmp_path / 'a'}"]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main([*common, f"out={tmp_path / 'b'}", "noise=variating", "noise.F=40"]) == 0
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "deterministic model (BaselineModule)" in line and "noise=variating noise.F=40" in line


def test_noise_lengths_out_of_range_are_one_line(tmp_path, capsys):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    for bad, key in (
        ("seed=-1", "seed"),  # issue 34, rough edges: a numpy error that named no key
        ("noise.F=0", "noise.F"),
        ("noise.F=-5", "noise.F"),
        ("noise.p_repeat=2", "noise.p_repeat"),
    ):
        wav = tone_wav(tmp_path / "speech.wav")
        out = tmp_path / "out"
        assert main([f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", f"out={out}", "noise=variating", bad]) == 2
        assert one_line_error(capsys).startswith(f"generate: {key} must be")
        assert not out.exists()


def test_a_run_that_reused_a_trained_model_generates_from_the_store(tmp_path, capsys):
    """Such a run has no checkpoints/; its metrics.json names the store entry it evaluated."""
    import json
    import shutil

    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    store = tmp_path / "log" / "trained" / "0123456789abcdef"
    store.mkdir(parents=True)
    shutil.copyfile(SHIPPED_CHECKPOINT, store / "model.ckpt")
    run_folder = tmp_path / "log" / "runs" / "reusing"
    run_folder.mkdir(parents=True)
    finished = {"status": "ok", "test": {}}  # a run's metrics.json once it has finished
    (run_folder / "metrics.json").write_text(json.dumps({**finished, "checkpoint_source": f"reused {store}"}))
    wav = tone_wav(tmp_path / "speech.wav")
    out = tmp_path / "out"
    arguments = [f"ckpt={run_folder}", f"audio={wav}", f"out={out}", "samples=1", "video=false"]
    assert main(arguments) == 0
    assert str(store / "model.ckpt") in capsys.readouterr().err
    assert (out / "speech_sample0.bvh").is_file()
    (run_folder / "metrics.json").write_text(json.dumps({**finished, "checkpoint_source": "trained"}))
    assert main([*arguments, f"out={tmp_path / 'again'}"]) == 2
    assert "checkpoint not found" in capsys.readouterr().err


# ----------------------------------------------------------------------------------------------------------
# The Hydra command line: --help, multirun, a folder of WAVs


def paths_printed(capsys) -> list[str]:
    """The paths generate printed on stdout (after its one report line per BVH file)."""
    return [line for line in capsys.readouterr().out.splitlines() if "IK position error" not in line]


def test_help_exits_0_and_lists_every_setting():
    import sys

    from conftest import REPO_ROOT

    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / "generate.py"), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    listed = {line.split(":")[0] for line in result.stdout.splitlines() if re.match(r"\w+:", line)}
    settings = {"ckpt", "which", "outputs", "audio", "noise", "seed", "samples", "out", "template", "video"}
    settings |= {"coverage_warning", "skeleton", "skeleton_maps"}
    assert settings <= listed, result.stdout
    assert "noise=repeat | variating" in result.stdout


def test_a_multirun_over_two_wavs_and_two_seeds_writes_four_samples(tmp_path, capsys):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    wavs = [tone_wav(tmp_path / "a.wav"), tone_wav(tmp_path / "b.wav", seconds=1.5)]
    log = tmp_path / "log"
    arguments = ["-m", f"audio={wavs[0]},{wavs[1]}", "seed=0,1", "samples=1", "video=false"]
    assert main([*arguments, f"ckpt={SHIPPED_CHECKPOINT}", f"paths.log_dir={log}"]) == 0
    samples = sorted(log.glob("generated/multiruns/*/*/*/*_sample0.npy"))
    assert [p.name for p in samples] == ["a_sample0.npy"] * 2 + ["b_sample0.npy"] * 2
    assert len({p.parent for p in samples}) == 4  # one folder per job
    assert all(p.with_suffix(".bvh").is_file() for p in samples)
    assert not np.allclose(np.load(samples[0]), np.load(samples[1]))  # seed 0 and seed 1
    written = [*samples, *(p.with_suffix(".bvh") for p in samples)]
    assert sorted(paths_printed(capsys)) == sorted(map(str, written))


def test_a_failing_multirun_job_is_one_line_and_the_others_run(tmp_path, capsys):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    good, missing = tone_wav(tmp_path / "a.wav"), tmp_path / "missing.wav"
    arguments = ["-m", f"audio={missing},{good}", "samples=1", "video=false", f"ckpt={SHIPPED_CHECKPOINT}"]
    assert main([*arguments, f"paths.log_dir={tmp_path / 'log'}"]) == 2
    (line,) = [line for line in capsys.readouterr().err.splitlines() if line.startswith("generate:")]
    assert "missing.wav: no such file or folder" in line
    assert len(list((tmp_path / "log").glob("generated/multiruns/*/*/*/a_sample0.npy"))) == 1


def test_a_failing_job_gives_the_status_when_the_jobs_run_in_other_processes(tmp_path):
    """hydra/launcher=joblib runs each job in a worker process: its status still reaches the exit status."""
    pytest.importorskip("hydra_plugins.hydra_joblib_launcher")
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    good, missing = tone_wav(tmp_path / "a.wav"), tmp_path / "missing.wav"
    common = ["-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "samples=1", "video=false"]
    common += [f"ckpt={SHIPPED_CHECKPOINT}"]
    assert main([*common, f"audio={missing},{good}", f"paths.log_dir={tmp_path / 'bad'}"]) == 2
    assert len(list((tmp_path / "bad").glob("generated/multiruns/*/*/*/a_sample0.npy"))) == 1
    assert main([*common, f"audio={good}", "seed=0,1", f"paths.log_dir={tmp_path / 'good'}"]) == 0


def test_audio_may_be_a_folder_of_wavs(tmp_path, capsys):
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    folder = tmp_path / "speech"
    folder.mkdir()
    tone_wav(folder / "b.wav", seconds=1.5)
    tone_wav(folder / "a.wav")
    (folder / "notes.txt").write_text("not speech")
    common = [f"ckpt={SHIPPED_CHECKPOINT}", "samples=1", "video=false", f"paths.log_dir={tmp_path / 'log'}"]
    assert main([*common, f"audio={folder}"]) == 0
    printed = paths_printed(capsys)
    generated = tmp_path / "log" / "generated"  # by default each WAV's samples in a folder of its name
    assert printed == [str(generated / s / f"{s}_sample0{e}") for s in ("a", "b") for e in (".npy", ".bvh")]
    empty = tmp_path / "empty"
    empty.mkdir()
    for audio, message in ((empty, "the folder holds no .wav file"), (tmp_path / "nowhere", "no such file")):
        assert main([*common, f"audio={audio}"]) == 2
        assert f"audio={audio}: {message}" in one_line_error(capsys)


def test_each_speech_file_gets_a_noise_draw_of_its_own(tmp_path, capsys):
    """Sample k of two files with the same speech differs (a folder's samples are not correlated), and the
    same file and seed give the same sample again."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    folder = tmp_path / "speech"
    folder.mkdir()
    tone_wav(folder / "a.wav")
    tone_wav(folder / "b.wav")  # the same speech under another name
    common = [f"ckpt={SHIPPED_CHECKPOINT}", "samples=1", "video=false", f"paths.log_dir={tmp_path / 'log'}"]
    assert main([*common, f"audio={folder}"]) == 0
    generated = tmp_path / "log" / "generated"
    a, b = (np.load(generated / s / f"{s}_sample0.npy") for s in ("a", "b"))
    assert a.shape == b.shape and np.abs(a - b).max() > 1.0  # cm
    assert main([*common, f"audio={folder / 'a.wav'}", f"out={tmp_path / 'again'}"]) == 0
    np.testing.assert_array_equal(np.load(tmp_path / "again" / "a_sample0.npy"), a)
    capsys.readouterr()


# ----------------------------------------------------------------------------------------------------------
# Speech outside the model's training range (issue 16, item 6)


def test_outside_range_fractions_counts_the_frames_beyond_either_bound_per_column():
    from gesture_lit.workflows.coverage import outside_range_fractions

    frames = np.array([[0.0, 5.0], [1.0, 5.0], [2.0, 5.0], [3.0, 9.0]])
    fractions = outside_range_fractions(frames, low=[0.0, 6.0], high=[2.0, 6.0])
    np.testing.assert_allclose(fractions, [0.25, 1.0])  # a bound itself is inside; 3 > 2 is out
    np.testing.assert_array_equal(outside_range_fractions(np.zeros((0, 2)), [0, 0], [1, 1]), [0.0, 0.0])
    with pytest.raises(ValueError, match="do not fit"):
        outside_range_fractions(frames, low=[0.0], high=[1.0])


def test_coverage_warning_names_each_feature_over_the_limit():
    from gesture_lit.data.datamodule import MinMaxScaler
    from gesture_lit.workflows.coverage import coverage_warning

    scaler = MinMaxScaler(np.zeros(6), np.ones(6))
    frames = np.full((50, 6), 0.5)
    frames[:14, 3] = 1.5  # f0: 28 % of the frames
    frames[:1, 4] = -1.0  # d_f0: 2 %, not more than the limit
    line = coverage_warning("a.wav", frames, scaler, "speech", 0.02)
    assert line == (
        "generate: warning: a.wav: speech outside the model's training range (more than 2 % of a feature's "
        "frames, coverage_warning=0.02): f0 28.0 % of frames; the motion may be still or odd"
    )
    assert coverage_warning("a.wav", frames, scaler, "speech", 0.5) is None
    assert coverage_warning("a.wav", frames, scaler, "speech", None) is None


def test_a_pure_high_tone_is_warned_about_naming_f0(tmp_path, capsys):
    """A 500 Hz tone: f0 log(501) - 4 = 2.2 against the embedded corpus's highest 1.88 (about 420 Hz)."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    t = np.arange(32000) / 16000
    wav = write_wav(tmp_path / "whistle.wav", 0.3 * np.sin(2 * np.pi * 500 * t) * np.clip(t / 0.2, 0, 1))
    common = [f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", "samples=1", "video=false"]
    assert main([*common, f"out={tmp_path / 'out'}"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if "training range" in line]
    assert len(warnings) == 1, warnings
    assert warnings[0].startswith(f"generate: warning: {wav}: speech outside the model's training range")
    assert re.search(r"\bf0 (\d+\.\d) % of frames", warnings[0])
    assert float(re.search(r"\bf0 (\d+\.\d) %", warnings[0]).group(1)) > 50
    assert main([*common, f"out={tmp_path / 'quiet'}", "coverage_warning=null"]) == 0
    assert "training range" not in capsys.readouterr().err
    assert main([*common, f"out={tmp_path / 'bad'}", "coverage_warning=2"]) == 2
    assert "coverage_warning must be a fraction from 0 to 1" in capsys.readouterr().err


def test_speech_inside_the_training_range_gives_no_warning(tmp_path, capsys):
    """The test tone lies inside the shipped model's range; and any WAV is inside the range of its own
    features (the check against a scaler fitted on them)."""
    from gesture_lit.data.datamodule import MinMaxScaler
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows.coverage import coverage_warning
    from gesture_lit.workflows.inference import speech_features

    wav = tone_wav(tmp_path / "speech.wav")
    assert (
        main([f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", "samples=1", "video=false", f"out={tmp_path}"])
        == 0
    )
    assert "warning" not in capsys.readouterr().err
    frames = speech_features(wav, {"data": {"fps": 20.0, "n_mfcc": 26}})["speech"]
    assert coverage_warning(wav, frames, MinMaxScaler().fit(frames), "speech", 0.0) is None


# The figures docs/corpus.md gives for the shipped model on the CMU ARCTIC recordings (% of frames outside).
ARCTIC_OUTSIDE = {
    "arctic_a0007": {"energy": 0.0, "d_energy": 0.0, "dd_energy": 0.0, "f0": 0.0, "d_f0": 2.5, "dd_f0": 0.0},
    "arctic_a0009": {"energy": 0.0, "d_energy": 0.0, "dd_energy": 0.0, "f0": 0.0, "d_f0": 0.0, "dd_f0": 0.0},
}


def test_the_coverage_command_gives_the_shipped_models_figures_on_the_cmu_arctic_recordings(capsys):
    from conftest import REAL_DATA

    from gesture_lit.commands.coverage import main as coverage_main
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows.coverage import measure, pooled

    folder = REAL_DATA / "cmu_arctic"
    if not folder.is_dir():
        pytest.skip(f"the real recordings are not here ({folder})")
    wavs = sorted(folder.glob("*.wav"))
    rows = measure(wavs, SHIPPED_CHECKPOINT)
    measured = {
        wav.stem: {k: round(100 * v, 1) for k, v in row.outside.items()} for wav, row in zip(wavs, rows)
    }
    assert measured == ARCTIC_OUTSIDE
    assert coverage_main([f"audio={folder}"]) == 0
    out = capsys.readouterr().out
    assert "all 2 recordings (140 frames): energy 0.0 % (0 %)" in out and "d_f0 1.4 % (6 %)" in out
    # issue 16: at most 2 % of the real speech's frames outside the training range, for every feature
    assert max(pooled(rows).outside.values()) <= 0.02
    assert coverage_main([f"audio={folder / 'missing.wav'}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("coverage: ") and "missing.wav" in err[0]


def test_the_coverage_command_is_a_hydra_app_with_help():
    result = subprocess.run(
        [sys.executable, "-m", "gesture_lit.commands.coverage", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "audio: ???" in result.stdout and "ckpt: null" in result.stdout


# ----------------------------------------------------------------------------------------------------------
# Onto another character's skeleton (template=<bvh> skeleton=<map>|auto; issue 16, item 5)


def elbow_angles(positions, arm, forearm, hand):
    """(T,) degrees between the upper arm and the forearm; positions (T, J, 3)."""
    upper, lower = positions[:, forearm] - positions[:, arm], positions[:, hand] - positions[:, forearm]
    cos = (upper * lower).sum(-1) / (np.linalg.norm(upper, axis=-1) * np.linalg.norm(lower, axis=-1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.mark.parametrize(
    "bvh, expected_map", [("cmu_mocap/13_29.bvh", "paper"), ("reactidle/002_genuine.bvh", "reactidle")]
)
def test_generate_onto_the_shipped_bvh_characters(tmp_path, capsys, bvh, expected_map):
    """The shipped model's motion on the CMU mocap skeleton (its own units, Hips-LowerBack-Spine) and on
    ReActIdle's (metres, Blender names, hands at the forearms' End Sites): the file keeps the template's
    hierarchy, its mapped joints reach the carried-over positions within the IK error printed, the elbows
    bend as generated (every skeleton here has straight arms at rest, so the arms' turns carry over as they
    are), and the joints with nothing generated below them stay at rest."""
    import yaml
    from conftest import REAL_DATA, REPO_ROOT
    from test_export import nodes_at_rest, rotation_columns

    from gesture_lit.data.skeleton import map_joints, skeleton_from_data
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT
    from gesture_lit.workflows.checkpoint import load_run
    from gesture_lit.workflows.export import retarget_positions

    path = REAL_DATA / bvh
    if not path.is_file():
        pytest.skip(f"the real BVH files are not here ({path})")
    wav, out = tone_wav(tmp_path / "speech.wav"), tmp_path / "out"
    common = [f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", "samples=1", "video=false", f"template={path}"]
    assert main([*common, f"out={out}", "skeleton=auto"]) == 0
    (report,) = [line for line in capsys.readouterr().out.splitlines() if "IK position error" in line]
    assert f"on {path} (skeleton map {expected_map}); IK position error max" in report
    ik_error = float(re.search(r"error max ([\d.e+-]+) file units", report).group(1))

    generated = np.load(out / "speech_sample0.npy").astype(np.float64)
    template = load_bvh(path)
    reread = load_bvh(out / "speech_sample0.bvh")
    assert reread.joint_names == template.joint_names and reread.n_frames == len(generated)
    maps = yaml.safe_load((REPO_ROOT / "conf" / "skeletons.yaml").read_text())
    names = list(map_joints(maps[expected_map]))
    _, config, _, stored = load_run(SHIPPED_CHECKPOINT)
    wanted = retarget_positions(
        generated, skeleton_from_data(stored), config["data"]["joints"], template, names
    )
    reached = reread.positions(translation_channels=False)[:, reread.index(names)]
    error = np.linalg.norm(reached - wanted.reshape(reached.shape), axis=-1)
    assert error.max() <= ik_error * 1.01 + 1e-6
    arm_length = np.linalg.norm(np.diff(reached[0, 5:8], axis=0), axis=-1).sum()
    assert ik_error < 0.05 * arm_length  # the bones the model generates are near the training skeleton's

    generated = generated.reshape(len(generated), 11, 3)
    for arm in (5, 8):  # LeftArm, RightArm, each then ForeArm and Hand
        difference = np.abs(
            elbow_angles(reached, arm, arm + 1, arm + 2) - elbow_angles(generated, arm, arm + 1, arm + 2)
        )
        assert difference.mean() < 3.0, difference.mean()
    at_rest = nodes_at_rest(reread, names)
    assert len(at_rest) >= 4  # legs (and fingers)
    assert np.all(reread.motion[:, rotation_columns(reread, at_rest)] == 0.0)


def test_skeleton_without_a_template_or_a_template_without_the_joints_is_one_line(tmp_path, capsys):
    from conftest import REAL_DATA

    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    wav = tone_wav(tmp_path / "speech.wav")
    common = [
        f"ckpt={SHIPPED_CHECKPOINT}",
        f"audio={wav}",
        "samples=1",
        "video=false",
        f"out={tmp_path / 'o'}",
    ]
    assert main([*common, "skeleton=auto"]) == 2
    assert "skeleton=auto maps the joints of another character: give template=<bvh> too" in one_line_error(
        capsys
    )
    other = REAL_DATA / "reactidle" / "002_genuine.bvh"
    if not other.is_file():
        pytest.skip(f"the real BVH files are not here ({other})")
    assert main([*common, f"template={other}"]) == 2
    line = one_line_error(capsys)
    assert f"template={other} has no node Spine, " in line and "give skeleton=<map>|auto" in line
    assert main([*common, f"template={other}", "skeleton=zeggs_beat"]) == 2
    line = one_line_error(capsys)
    assert f"{other}: skeleton map 'zeggs_beat', lacks Spine -> Spine (closest: spine" in line
    assert "data.joints" not in line
    assert main([*common, f"template={other}", "skeleton=mine"]) == 2
    assert "skeleton='mine' is not a skeleton map; known: auto, paper" in one_line_error(capsys)
    assert not (tmp_path / "o").exists()


# ----------------------------------------------------------------------------------------------------------
# Nothing overwritten, nothing left half-written (issue 34, defects 1-4 and 7)


def dead_process_id() -> int:
    """The id of a process that has exited (a leftover's writer, killed)."""
    process = subprocess.Popen([sys.executable, "-c", ""])
    process.wait()
    return process.pid


def test_a_multirun_with_out_writes_each_job_into_a_folder_of_its_own(tmp_path, capsys):
    """Issue 34, 1: with out=, seed 1's samples replaced seed 0's (2 files of 4, exit 0)."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    wavs = [tone_wav(tmp_path / "a.wav"), tone_wav(tmp_path / "b.wav", seconds=1.5)]
    out = tmp_path / "mr"
    arguments = ["-m", f"audio={wavs[0]},{wavs[1]}", "seed=0,1", "samples=1", "video=false", f"out={out}"]
    assert main([*arguments, f"ckpt={SHIPPED_CHECKPOINT}", f"paths.log_dir={tmp_path / 'log'}"]) == 0
    samples = sorted(out.glob("*/*.npy"))
    assert [p.name for p in samples] == ["a_sample0.npy"] * 2 + ["b_sample0.npy"] * 2
    assert len({p.parent for p in samples}) == 4
    assert not np.allclose(np.load(samples[0]), np.load(samples[1]))  # seed 0 and seed 1, both kept
    assert sorted(paths_printed(capsys)) == sorted(
        map(str, [*samples, *(p.with_suffix(".bvh") for p in samples)])
    )


def test_a_run_that_would_replace_files_is_refused_unless_overwrite(tmp_path, capsys):
    """Issue 34, 1: no run replaces a file it did not write without saying so."""
    out = tmp_path / "out"
    assert shipped(tmp_path, f"out={out}", "video=false") == 0
    first = np.load(out / "speech_sample0.npy")
    capsys.readouterr()
    assert shipped(tmp_path, f"out={out}", "video=false", "seed=5") == 2
    line = one_line_error(capsys)
    assert f"{out / 'speech_sample0.npy'} exists (and 3 more)" in line and "overwrite=true" in line
    np.testing.assert_array_equal(np.load(out / "speech_sample0.npy"), first)
    assert shipped(tmp_path, f"out={out}", "video=false", "seed=5", "overwrite=true") == 0
    assert "overwrite=true: replacing" in capsys.readouterr().err
    assert not np.allclose(np.load(out / "speech_sample0.npy"), first)


def test_wav_names_with_dots_or_interpolations_keep_their_whole_name(tmp_path, capsys):
    """Issue 34, 2: take.1.wav and take.2.wav both wrote take.npy (names built with with_suffix), and
    ${oc.env:HOME}.wav wrote ${oc.npy."""
    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    folder = tmp_path / "speech"
    folder.mkdir()
    stems = ["take.1", "take.2", "${oc.env:HOME}"]
    for stem in stems:
        tone_wav(folder / f"{stem}.wav", seconds=1.0)
    out = tmp_path / "out"
    common = [f"ckpt={SHIPPED_CHECKPOINT}", "samples=2", "video=false", f"out={out}"]
    assert main([*common, f"audio={folder}"]) == 0
    expected = sorted(f"{s}_sample{k}{e}" for s in stems for k in (0, 1) for e in (".npy", ".bvh"))
    assert sorted(p.name for p in out.iterdir()) == expected
    assert sorted(paths_printed(capsys)) == sorted(str(out / name) for name in expected)
    same = tmp_path / "same"  # two files of one name in a folder: refused before any work
    same.mkdir()
    tone_wav(same / "a.wav", seconds=1.0)
    tone_wav(same / "a.WAV", seconds=1.0)
    assert main([*common, f"audio={same}", f"out={tmp_path / 'o2'}"]) == 2
    assert "a_sample0.npy: two speech files of this name would write it" in one_line_error(capsys)
    assert not (tmp_path / "o2").exists()


def test_a_link_in_the_output_folder_is_replaced_never_written_through(tmp_path, capsys):
    """Issue 34, 3: np.save wrote through an existing link (out/x.npy -> victim.txt overwrote victim.txt)."""
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (out / "speech_sample0.npy").symlink_to(victim)
    assert shipped(tmp_path, f"out={out}", "video=false") == 2
    assert f"{out / 'speech_sample0.npy'} exists" in one_line_error(capsys)
    assert shipped(tmp_path, f"out={out}", "video=false", "overwrite=true") == 0
    assert victim.read_text() == "precious"
    assert not (out / "speech_sample0.npy").is_symlink()
    assert np.load(out / "speech_sample0.npy").shape[1] == 33
    capsys.readouterr()


def test_a_killed_runs_temporaries_and_incomplete_set_are_cleaned_up_by_the_next_run(tmp_path, capsys):
    """Issue 34, 4: kill -9 left hidden temporaries (an orphaned ffmpeg finishes its mp4) and a complete
    sample0 that looked like a finished set. The next run removes them, saying so."""
    out = tmp_path / "out"
    out.mkdir()
    pid = dead_process_id()
    leftovers = [
        out / f".speech_sample1.{pid}.0123456789ab.tmp.mp4",
        out / f".speech_sample1.bvh.{pid}.x1y2.tmp",
    ]
    for path in leftovers:
        path.write_bytes(b"half")
    for name in ("speech_sample0.npy", "speech_sample0.bvh"):
        (out / name).write_bytes(b"the killed run's")
    marker = out / f"generate-incomplete.{pid}.txt"
    marker.write_text("generate.py was writing\nspeech_sample0.npy\nspeech_sample0.bvh\nspeech_sample1.npy\n")
    running = out / f".speech_sample1.npy.{os.getpid()}.abcd.tmp"  # a live writer's: kept
    running.write_bytes(b"in progress")
    assert shipped(tmp_path, f"out={out}", "video=false") == 0
    err = capsys.readouterr().err
    assert f"{out}: removed the incomplete set of an interrupted run (process {pid})" in err
    assert all(str(path) in err for path in leftovers)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [running.name] + [f"speech_sample{k}{e}" for k in (0, 1) for e in (".npy", ".bvh")]
    )
    assert np.load(out / "speech_sample0.npy").shape[1] == 33


def test_a_set_being_written_is_marked_incomplete_until_every_file_is_written(tmp_path, capsys, monkeypatch):
    """Issue 34, 4: while generate.py writes (and where a kill stops it), a marker names the set."""
    import gesture_lit.commands.generate

    real_export, seen = gesture_lit.commands.generate.export_bvh, []

    def export_and_look(path, *args, **kwargs):
        seen.append(sorted(p.name for p in path.parent.glob("generate-incomplete.*.txt")))
        (marker,) = path.parent.glob("generate-incomplete.*.txt")
        seen.append(marker.read_text().splitlines()[1:])
        return real_export(path, *args, **kwargs)

    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    monkeypatch.setattr(gesture_lit.commands.generate, "export_bvh", export_and_look)
    folder, out = tmp_path / "speech", tmp_path / "out"
    folder.mkdir()
    for stem in ("a", "b"):  # two speech files, one output folder: one marker names both sets
        tone_wav(folder / f"{stem}.wav", seconds=1.0)
    arguments = [f"ckpt={SHIPPED_CHECKPOINT}", f"audio={folder}", "samples=2", "video=false", f"out={out}"]
    assert main(arguments) == 0
    assert seen[0] == [f"generate-incomplete.{os.getpid()}.txt"]
    assert seen[1] == [f"{s}_sample{k}{e}" for s in ("a", "b") for k in (0, 1) for e in (".npy", ".bvh")]
    assert not list(out.glob("generate-incomplete.*"))  # finished: no marker
    capsys.readouterr()


def finished_metrics(run, **metrics):
    (run / "metrics.json").write_text(json.dumps(metrics))


def test_without_ckpt_generate_takes_the_newest_finished_run_and_names_it(tmp_path, capsys):
    """Issue 34, 7: the newest last.ckpt was taken, also of a run still training, killed or failed, unnamed;
    and ckpt=<run folder> of a run in progress was accepted."""
    import shutil
    import time

    from gesture_lit.pretrained import SHIPPED_CHECKPOINT

    log = tmp_path / "log"
    runs = {name: log / "runs" / name for name in ("finished", "failed", "training")}
    for run in runs.values():  # the finished run is the oldest
        (run / "checkpoints").mkdir(parents=True)
        shutil.copyfile(SHIPPED_CHECKPOINT, run / "checkpoints" / "last.ckpt")
        time.sleep(0.01)
    finished_metrics(runs["finished"], status="ok", test={"kde_mean": -1.0})
    finished_metrics(runs["failed"], status="failed", error="ValueError: bad")
    wav = tone_wav(tmp_path / "speech.wav")
    common = [f"audio={wav}", "samples=1", "video=false", f"paths.log_dir={log}"]
    assert main([*common, f"out={tmp_path / 'o'}"]) == 0
    err = capsys.readouterr().err
    assert (
        f"generate: using {runs['finished'] / 'checkpoints' / 'last.ckpt'}, the newest finished run's" in err
    )
    for name, reason in (
        ("training", "the run has not finished (no metrics.json"),
        ("failed", "ValueError: bad"),
    ):
        assert main([*common, f"ckpt={runs[name]}", f"out={tmp_path / name}"]) == 2
        line = one_line_error(capsys)
        assert f"ckpt={runs[name]}: " in line and reason in line
    assert (
        main([*common, f"ckpt={runs['training'] / 'checkpoints' / 'last.ckpt'}", f"out={tmp_path / 'f'}"])
        == 0
    )
    capsys.readouterr()
