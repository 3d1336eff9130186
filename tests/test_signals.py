"""SIGTERM removes partial outputs, as Ctrl-C does: generate.py and the renderer, killed mid-write."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import REPO_ROOT
from test_generate import tone_wav

from gesture_lit.infra.interrupt import TERMINATED_STATUS, Terminated, sigterm_as_interrupt
from gesture_lit.pretrained import SHIPPED_CHECKPOINT

# Run in a child process: `patch` replaces a step of the command with one that sends the process SIGTERM
# once the step has written something, then `command` runs.
CHILD = """
import os, signal, sys
{patch}
sys.exit({command})
"""

TERMINATE_AFTER_THE_FIRST_BVH = """
import gesture_lit.workflows.export as export
real = export.export_bvh
def export_then_terminated(*args, **kwargs):
    result = real(*args, **kwargs)
    os.kill(os.getpid(), signal.SIGTERM)
    return result
export.export_bvh = export_then_terminated
"""

TERMINATE_WHILE_RENDERING = """
import gesture_lit.workflows.render as render
real = render.StickFigure.draw
def draw_then_terminated(self, frame):
    if frame == 5:
        os.kill(os.getpid(), signal.SIGTERM)
    return real(self, frame)
render.StickFigure.draw = draw_then_terminated
"""


def run_child(patch: str, command: str, arguments: list[str]) -> subprocess.CompletedProcess:
    code = CHILD.format(patch=textwrap.dedent(patch), command=command)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run(
        [sys.executable, "-c", code, *map(str, arguments)],
        cwd=REPO_ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_handler_raises_a_keyboard_interrupt_and_is_restored():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt) as caught:
        with sigterm_as_interrupt():
            os.kill(os.getpid(), signal.SIGTERM)
    assert isinstance(caught.value, Terminated)
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize(
    "patch, video",
    [(TERMINATE_AFTER_THE_FIRST_BVH, "false"), (TERMINATE_WHILE_RENDERING, "true")],
    ids=["after the first bvh", "while rendering its video"],
)
def test_generate_killed_with_sigterm_leaves_no_outputs(tmp_path, patch, video):
    wav, out = tone_wav(tmp_path / "speech.wav"), tmp_path / "out"
    arguments = [f"ckpt={SHIPPED_CHECKPOINT}", f"audio={wav}", f"out={out}", "samples=2", f"video={video}"]
    result = run_child(
        patch, "__import__('gesture_lit.commands.generate').commands.generate.main(sys.argv[1:])", arguments
    )
    assert result.returncode == TERMINATED_STATUS, result.stderr[-2000:]
    assert "SIGTERM" in result.stderr and "Traceback" not in result.stderr
    assert sorted(out.iterdir()) == []  # no sample .npy / .bvh, no temporary .mp4


def test_render_killed_with_sigterm_leaves_no_video(tmp_path):
    t = np.linspace(0, 2 * np.pi, 40)[:, None]
    motion = tmp_path / "motion.npy"
    np.save(motion, (np.sin(t + np.arange(33)) * 10 + np.arange(33)).astype(np.float32))
    result = run_child(
        TERMINATE_WHILE_RENDERING,
        "__import__('gesture_lit.commands.render').commands.render.main(sys.argv[1:])",
        [motion, f"out={tmp_path / 'clip.mp4'}"],
    )
    assert result.returncode == TERMINATED_STATUS, result.stderr[-2000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["motion.npy"]
