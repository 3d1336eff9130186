"""python -m gesture_lit.commands.report: a run's self-contained HTML page, opened in a real headless browser."""

import re
import shutil
import subprocess

import pytest
from conftest import compose_config

from gesture_lit.commands import report as report_command

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "chrome")


def browser() -> str | None:
    return next((path for name in BROWSERS if (path := shutil.which(name))), None)


def headless(executable: str, page, *options: str) -> str:
    """Chromium's headless run of `page` (scripts run for up to 20 s of virtual time); its stdout."""
    command = [
        executable,
        "--headless",
        "--no-sandbox",  # tests may run as root
        "--disable-gpu",
        "--hide-scrollbars",
        "--virtual-time-budget=20000",
        *options,
        page.as_uri(),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=180)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_a_folder_that_is_no_run_is_one_line(tmp_path, capsys):
    assert report_command.main([f"run={tmp_path / 'absent'}"]) == 2
    assert report_command.main([f"run={tmp_path}"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("report:")]
    assert lines == [
        f"report: {tmp_path / 'absent'}: no such run folder",
        f"report: {tmp_path}: not a run folder (no metrics.json)",
    ]
    assert not list(tmp_path.iterdir())
    assert report_command.main(["--help"]) == 0
    assert "run: ???" in capsys.readouterr().out


@pytest.mark.slow
def test_the_report_of_a_tiny_run_opens_in_a_headless_browser(tmp_path, shared_cache):
    pytest.importorskip("imageio_ffmpeg", reason="the videos need imageio-ffmpeg (the video extra)")
    from gesture_lit.workflows.training import train

    run = tmp_path / "run"
    settings = "report={utterances:2,samples:1,seed:0,max_seconds:8,size:480x240}"  # the quick preset's
    train(compose_config(["model=unrolled_cgan", "experiment=tiny", settings], run, shared_cache))
    page = run / "report.html"  # written at the end of the run
    text = page.read_text()
    # the command writes the same page for any run folder
    assert (
        report_command.main([f"run={run}", "utterances=1", "samples=2", f"out={tmp_path / 'again.html'}"])
        == 0
    )
    again = (tmp_path / "again.html").read_text()
    assert len(re.findall(r"<video ", again)) == 3 and "generated, noise seed 1" in again
    assert "True sampler" in text and "Mismatched real motion" in text and "this run: Unrolled-CGAN*" in text
    assert len(re.findall(r"<video [^>]*src='data:video/mp4;base64,", text)) == 4  # 2 utterances x (real, 1)
    assert "id='learning-curve' src='data:image/png;base64," in text
    assert "id='frame-strip' src='data:image/png;base64," in text
    assert not re.search(r"(src|poster)='(?!data:)", text)  # nothing outside the file

    executable = browser()
    if executable is None:
        pytest.skip(f"no headless browser ({', '.join(BROWSERS)}) on PATH: apt-get install chromium")
    dom = headless(executable, page, "--dump-dom")
    durations = [float(d) for d in re.findall(r'data-duration="([^"]+)"', dom)]
    assert len(durations) == 4 and all(1.0 < d < 9.0 for d in durations), durations  # 2-3 s utterances
    assert "data-error" not in dom
    drawn = [int(w) for w in re.findall(r'data-drawn="(\d+)"', dom)]
    assert len(drawn) >= 2 and all(w > 100 for w in drawn), drawn  # the learning curve and the strip
    screenshot = tmp_path / "report.png"
    headless(executable, page, "--window-size=1400,2400", f"--screenshot={screenshot}")
    from matplotlib.image import imread

    pixels = imread(screenshot)
    assert pixels.shape[:2] == (2400, 1400) and pixels[..., :3].std() > 0.05  # a page, not a blank
