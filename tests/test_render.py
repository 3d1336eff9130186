"""Tests for gesture_lit.workflows.render: stick-figure videos with sound, stills, the command line."""

import re
import subprocess
import wave

import numpy as np
import pytest
from matplotlib.image import imread

from gesture_lit.commands.render import main
from gesture_lit.data.skeleton import UPPER_BODY_JOINTS
from gesture_lit.data.synthetic import sample_motion
from gesture_lit.workflows import render
from gesture_lit.workflows.render import default_bones, render_still, render_video

SIZE = (320, 160)


@pytest.fixture
def ffmpeg() -> str:
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg", reason="rendering videos needs imageio-ffmpeg")
    return imageio_ffmpeg.get_ffmpeg_exe()


@pytest.fixture(scope="module")
def positions() -> np.ndarray:
    """Two seconds (40 frames at 20 fps) of the synthetic corpus's motion: (40, 33), centimetres."""
    plan = {
        "duration_s": 2.0,
        "bvh_fps": 20,
        "phrases": [
            {
                "start_s": 0.4,
                "end_s": 1.8,
                "syllables": [{"nucleus_s": 1.0, "accented": True, "loudness": 0.9}],
            }
        ],
    }
    bvh, _ = sample_motion(plan, seed=3)
    return bvh.positions(translation_channels=False)[:, bvh.index(UPPER_BODY_JOINTS)].reshape(40, 33)


def write_tone(path, seconds: float, rate: int = 16000):
    t = np.arange(int(seconds * rate)) / rate
    samples = np.round(8000 * np.sin(2 * np.pi * 220.0 * t)).astype("<i2")
    with wave.open(str(path), "wb") as f:
        f.setnchannels(1)
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(samples.tobytes())
    return path


def probe(ffmpeg: str, path) -> dict:
    """What `ffmpeg -i` says of a file: duration (s), video size or None, whether it has audio."""
    text = subprocess.run([ffmpeg, "-hide_banner", "-i", str(path)], capture_output=True, text=True).stderr
    hours, minutes, seconds = re.search(r"Duration: (\d+):(\d+):([\d.]+)", text).groups()
    video = re.search(r"Stream #\S+.*: Video: (\w+).*?, (\d+)x(\d+)", text)
    return {
        "duration": 3600 * int(hours) + 60 * int(minutes) + float(seconds),
        "video": None if video is None else (video.group(1), int(video.group(2)), int(video.group(3))),
        "audio": re.search(r"Stream #\S+.*: Audio: (\w+)", text) is not None,
        "audio_codec": (re.search(r"Stream #\S+.*: Audio: (\w+)", text) or [None, None])[1],
    }


def leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp" in p.name)


# ----------------------------------------------------------------------------------------------------------
# Videos


def test_video_with_sound_has_both_streams_cut_to_the_motion(ffmpeg, positions, tmp_path):
    audio = write_tone(tmp_path / "tone.wav", seconds=3.5)  # longer than the motion: cut to 2 s
    out = render_video(positions, tmp_path / "clip.mp4", audio=audio, size=SIZE, progress=False, title="a")
    assert out == tmp_path / "clip.mp4"
    info = probe(ffmpeg, out)
    assert info["video"] == ("h264", 320, 160)
    assert info["audio"] and info["audio_codec"] == "aac"
    assert info["duration"] == pytest.approx(2.0, abs=0.1)
    assert leftovers(tmp_path) == []


def test_video_without_sound_has_only_video(ffmpeg, positions, tmp_path):
    out = render_video(positions[:30], tmp_path / "silent.mp4", size=SIZE, progress=False)
    info = probe(ffmpeg, out)
    assert info["video"] is not None and not info["audio"]
    assert info["duration"] == pytest.approx(1.5, abs=0.1)


def test_real_speech_recording_as_sound_track(ffmpeg, positions, real_data_dir, tmp_path):
    audio = real_data_dir / "cmu_arctic" / "arctic_a0007.wav"  # 4.0 s
    out = render_video(positions, tmp_path / "speech.mp4", audio=audio, size=SIZE, progress=False)
    info = probe(ffmpeg, out)
    assert info["audio"] and info["duration"] == pytest.approx(2.0, abs=0.1)


def test_frames_show_the_motion(positions):
    """The drawn frames differ where the figure moves, and the left arm is drawn in the left colour."""
    joints = np.asarray(positions).reshape(40, 11, 3)
    bones = render._bone_indices(default_bones(UPPER_BODY_JOINTS), UPPER_BODY_JOINTS)
    figure = render.StickFigure(joints, bones, UPPER_BODY_JOINTS, fps=20.0, size=SIZE)
    first = figure.draw(0).copy()
    assert first.shape == (160, 320, 3) and first.dtype == np.uint8
    moving = np.abs(joints[1:] - joints[:-1]).sum(axis=(1, 2))
    later = int(np.argmax(np.abs(joints - joints[0]).sum(axis=(1, 2))))
    assert moving.max() > 0
    assert np.any(figure.draw(later) != first)
    red = np.all(first == [214, 39, 40], axis=-1)  # SIDE_COLOURS["left"]
    assert red.sum() > 20


def test_frame_strip_title_is_a_band_above_the_frames_not_over_them(positions):
    """A titled strip is the untitled strip, pixel for pixel, below a band holding the title."""
    plain = render.frame_strip(positions, n_frames=3, size=SIZE)
    titled = render.frame_strip(positions, n_frames=3, size=SIZE, title="Unrolled-CGAN, seed 0")
    assert plain.shape == (160, 3 * 320, 3)
    # the panels' titles are drawn above the panels' top edges (not pushed off the top of the image)
    dark = (plain.min(axis=-1) < 128).mean(axis=1)  # share of dark pixels per row
    top_edge = int(np.argmax(dark > 0.3))  # the first row crossed by the panels' frames
    assert top_edge > 0 and dark[:top_edge].max() > 0
    assert titled.shape == (render.TITLE_BAND_HEIGHT + 160, 3 * 320, 3)
    np.testing.assert_array_equal(titled[render.TITLE_BAND_HEIGHT :], plain)
    band = titled[: render.TITLE_BAND_HEIGHT]
    assert band.min() < 128 and band.max() == 255  # dark text on white


# ----------------------------------------------------------------------------------------------------------
# Stills


def test_still_is_a_png_of_the_requested_size(positions, tmp_path):
    out = render_still(positions, tmp_path / "pose.png", frame=20, size=SIZE, title="frame 20")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = imread(out)
    assert image.shape[:2] == (160, 320)
    assert image[..., :3].min() < 0.5 < image[..., :3].max()  # something drawn on a light background
    with pytest.raises(ValueError, match="frame 40 outside"):
        render_still(positions, tmp_path / "none.png", frame=40, size=SIZE)
    assert not (tmp_path / "none.png").exists()


def test_bones_default_from_joint_names_or_are_given():
    assert ("Spine1", "LeftArm") in default_bones(UPPER_BODY_JOINTS)
    assert len(default_bones(UPPER_BODY_JOINTS)) == 10
    assert default_bones(["LeftArm", "LeftForeArm", "Head"]) == [("LeftArm", "LeftForeArm")]
    with pytest.raises(ValueError, match="no bones"):
        default_bones(["a", "b"])
    with pytest.raises(ValueError, match="no joint named 'Tail'"):
        render._bone_indices([("Spine", "Tail")], UPPER_BODY_JOINTS)


# ----------------------------------------------------------------------------------------------------------
# Command line and failures


def test_cli_renders_a_npy_file(ffmpeg, positions, tmp_path, capsys):
    source = tmp_path / "generated.npy"
    np.save(source, positions.astype(np.float32))
    audio = write_tone(tmp_path / "speech.wav", seconds=2.0)
    assert main([str(source), f"audio={audio}", "size=320x160"]) == 0
    out = tmp_path / "generated.mp4"
    assert capsys.readouterr().out.strip() == str(out)
    info = probe(ffmpeg, out)
    assert info["audio"] and info["duration"] == pytest.approx(2.0, abs=0.1)


def test_cli_renders_an_excerpt_of_a_real_bvh_file(ffmpeg, real_data_dir, tmp_path, capsys):
    source = real_data_dir / "cmu_mocap" / "13_29.bvh"  # 38 s at 120 fps, 31 joints
    out = tmp_path / "cmu.mp4"
    assert main([str(source), f"out={out}", "max_seconds=2", "size=320x160"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    info = probe(ffmpeg, out)
    assert info["video"] == ("h264", 320, 160) and not info["audio"]
    assert info["duration"] == pytest.approx(2.0, abs=0.1)


def test_cli_bad_inputs_give_clear_errors_and_no_output(ffmpeg, positions, tmp_path, capsys):
    missing = tmp_path / "missing.npy"
    assert main([str(missing)]) == 1
    assert "missing.npy" in capsys.readouterr().err

    wrong_shape = tmp_path / "wrong.npy"
    np.save(wrong_shape, np.zeros((10, 30)))
    assert main([str(wrong_shape)]) == 1
    err = capsys.readouterr().err
    assert "wrong.npy" in err and "(10, 30)" in err

    not_audio = tmp_path / "noise.wav"
    not_audio.write_text("this is not a WAV file\n")
    good = tmp_path / "good.npy"
    np.save(good, positions)
    assert main([str(good), f"audio={not_audio}", "size=320x160"]) == 1
    assert "noise.wav" in capsys.readouterr().err

    broken_bvh = tmp_path / "broken.bvh"
    broken_bvh.write_text("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n}\nMOTION\n")
    assert main([str(broken_bvh)]) == 1
    assert "broken.bvh, line 4" in capsys.readouterr().err

    assert main([str(good), "colour=red"]) == 1  # Hydra's own report, as train.py's
    assert "Could not override 'colour'" in capsys.readouterr().err
    assert main([str(good), "size=big"]) == 1
    assert "render: size takes <width>x<height>" in capsys.readouterr().err
    assert not any(p.suffix == ".mp4" for p in tmp_path.iterdir())
    assert leftovers(tmp_path) == []


def test_failure_while_rendering_leaves_no_partial_file(ffmpeg, positions, tmp_path, monkeypatch):
    original = render.StickFigure.draw

    def draw_then_fail(self, frame):
        if frame == 10:
            raise RuntimeError("drawing failed")
        return original(self, frame)

    monkeypatch.setattr(render.StickFigure, "draw", draw_then_fail)
    with pytest.raises(RuntimeError, match="drawing failed"):
        render_video(positions, tmp_path / "partial.mp4", size=SIZE, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_bad_positions_are_rejected_before_any_file_is_made(positions, tmp_path):
    with pytest.raises(ValueError, match=r"clip.mp4: positions have shape \(40, 32\)"):
        render_video(positions[:, :32], tmp_path / "clip.mp4", size=SIZE, progress=False)
    bad = positions.copy()
    bad[5, 0] = np.inf
    with pytest.raises(ValueError, match="frame 5"):
        render_video(bad, tmp_path / "clip.mp4", size=SIZE, progress=False)
    with pytest.raises(ValueError, match="even"):
        render_video(positions, tmp_path / "clip.mp4", size=(321, 160), progress=False)
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------------------------
# The Hydra command line: --help, multirun, file names Hydra's grammar would read


def test_help_exits_0_and_lists_every_setting():
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "gesture_lit.commands.render", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    listed = {line.split(":")[0] for line in result.stdout.splitlines() if re.match(r"\w+:", line)}
    assert {"motion", "audio", "out", "fps", "max_seconds", "size", "title"} <= listed, result.stdout


def test_a_multirun_renders_each_job_into_its_own_folder(ffmpeg, positions, tmp_path, capsys):
    sources = [tmp_path / "a.npy", tmp_path / "b.npy"]
    for source in sources:
        np.save(source, positions[:20])
    arguments = [
        "-m",
        f"motion={sources[0]},{sources[1]}",
        "size=320x160",
        f"paths.log_dir={tmp_path / 'log'}",
    ]
    assert main(arguments) == 0
    videos = sorted((tmp_path / "log").glob("rendered/multiruns/*/*/*/*.mp4"))
    assert [v.name for v in videos] == ["a.mp4", "b.mp4"] and videos[0].parent != videos[1].parent
    assert capsys.readouterr().out.split() == [str(v) for v in videos]
    assert probe(ffmpeg, videos[1])["video"] == ("h264", 320, 160)


def test_the_motion_file_given_first_may_hold_commas_quotes_and_spaces(ffmpeg, positions, tmp_path, capsys):
    source = tmp_path / "take 1, it's [left].npy"
    np.save(source, positions[:20])
    assert main([str(source), "size=320x160"]) == 0
    assert capsys.readouterr().out.strip() == str(source.with_suffix(".mp4"))
