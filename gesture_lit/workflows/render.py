"""Stick-figure videos (with the speech as sound track) and stills of generated or recorded motion.

Two panels: a front view (x right, y up, seen from in front of a character facing +z) and a side view
(z right, y up, seen from the character's right). The left side of the body is drawn in one colour, the
right in another, the spine and head in a third. Frames are drawn with matplotlib's Agg canvas (one figure,
only the lines redrawn each frame) and piped as raw RGB to the ffmpeg binary shipped by the PyPI package
imageio-ffmpeg (``pip install imageio-ffmpeg``, the project's ``video`` extra); nothing is kept in memory
but the positions, so a long motion renders in bounded memory. H.264 video, AAC audio.

Command line (a Hydra app on ``conf/render.yaml``: ``--help`` lists the settings, ``-m`` sweeps)::

    python -m gesture_lit.commands.render <file.npy | file.bvh> [audio=<wav>] [out=<file.mp4>] [fps=20]
                                 [max_seconds=<s>] [size=<W>x<H>] [title=<text>]

The first argument, a file, is short for ``motion=<file>``. A .npy holds (T, 33) positions (the 11
``UPPER_BODY_JOINTS``, joint-major x, y, z) at ``fps``; a .bvh is read, its FK positions (translation
channels applied) of every node drawn with the bones of its hierarchy, resampled to 20 fps. The output
defaults to the input's path with the suffix .mp4; the path is printed. Exit status: 0, 1 for bad input (one
line), 130 / 143 when interrupted (no video written; see ``gesture_lit.commands.runner``).
"""

from __future__ import annotations

import os
import re
import subprocess
import tempfile
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from tqdm.auto import tqdm

from gesture_lit.data.bvh import Bvh, forward_kinematics, load_bvh, resample
from gesture_lit.data.skeleton import UPPER_BODY_CHAINS, UPPER_BODY_JOINTS
from gesture_lit.infra.checks import load_numbers
from gesture_lit.workflows.export import as_joint_frames

SIDE_COLOURS = {"left": "#d62728", "right": "#1f77b4", "centre": "#444444"}
DEFAULT_SIZE = (960, 480)  # pixels, width x height; both even (the H.264 encoder needs even sizes)
PANEL_TITLE_ROOM = 24  # pixels above the panels for their 9-point titles ("front (x-y)", "side (z-y)")
TITLE_BAND_HEIGHT = 28  # pixels for an 11-point title line: above a figure's panels or a frame strip


# ----------------------------------------------------------------------------------------------------------
# Skeleton


def default_bones(joint_names: Sequence[str]) -> list[tuple[str, str]]:
    """(parent, child) name pairs of the upper-body chains whose two ends are both in ``joint_names``."""
    present = set(joint_names)
    bones = [
        (a, b)
        for chain in UPPER_BODY_CHAINS
        for a, b in zip(chain[:-1], chain[1:])
        if a in present and b in present
    ]
    if not bones:
        raise ValueError(
            f"no bones between the joints {list(joint_names)}; pass bones= as (parent, child) pairs"
        )
    return bones


def bvh_bones(bvh: Bvh) -> list[tuple[int, int]]:
    """(parent, child) node-index pairs of every bone of a BVH hierarchy (End Sites included)."""
    return [(joint.parent, i) for i, joint in enumerate(bvh.joints) if joint.parent >= 0]


def _bone_indices(bones, joint_names: list[str]) -> list[tuple[int, int]]:
    """Bones given by names or by indices -> index pairs, checked."""
    where = {}
    for i, name in enumerate(joint_names):
        where.setdefault(name, i)
    pairs = []
    for bone in bones:
        if len(bone) != 2:
            raise ValueError(f"a bone must be a (parent, child) pair, got {bone!r}")
        pair = []
        for end in bone:
            if isinstance(end, (int, np.integer)):
                if not 0 <= end < len(joint_names):
                    raise ValueError(f"bone {bone!r}: index {end} outside the {len(joint_names)} joints")
                pair.append(int(end))
            elif end in where:
                pair.append(where[end])
            else:
                raise ValueError(
                    f"bone {bone!r}: no joint named {end!r}; joints are {', '.join(joint_names)}"
                )
        pairs.append((pair[0], pair[1]))
    if not pairs:
        raise ValueError("no bones to draw")
    return pairs


def _side(name: str) -> str:
    """'left', 'right' or 'centre' from a joint name: LeftArm, upper_arm.L, LThumb, ..."""
    lower = name.lower()
    if "left" in lower or lower.endswith((".l", "_l")) or re.match(r"L[A-Z]", name):
        return "left"
    if "right" in lower or lower.endswith((".r", "_r")) or re.match(r"R[A-Z]", name):
        return "right"
    return "centre"


# ----------------------------------------------------------------------------------------------------------
# Drawing


class StickFigure:
    """One reusable figure: two panels, the bones as a line artist per side (left, right, centre) and panel.

    positions: (T, J, 3); bones: (parent, child) index pairs; names: the J joint names (for colours).
    The view limits are fixed from the whole motion, so the figure does not jump between frames.
    """

    def __init__(self, positions, bones, names, fps, size=DEFAULT_SIZE, title=None):
        width, height = size
        if not (int(width) == width and int(height) == height and width >= 64 and height >= 64):
            raise ValueError(f"size must be two integers of at least 64 pixels, got {size}")
        self.positions, self.fps = positions, fps
        self.figure = Figure(figsize=(width / 100.0, height / 100.0), dpi=100)
        self.canvas = FigureCanvasAgg(self.figure)
        low, high = positions.min(axis=(0, 1)), positions.max(axis=(0, 1))
        centre = (low + high) / 2.0
        half = 0.55 * max(float(np.max(high - low)), 1e-9)
        # room above the panels, in pixels: their own titles, and the figure's title when there is one
        top = 1.0 - (PANEL_TITLE_ROOM + (TITLE_BAND_HEIGHT if title else 0)) / height
        self.figure.subplots_adjust(left=0.02, right=0.98, bottom=0.08, top=top, wspace=0.05)
        panels = [("front (x-y)", 0), ("side (z-y)", 2)]
        self.lines = []  # (artist, horizontal axis, parent indices, child indices)
        for k, (label, horizontal) in enumerate(panels):
            axes = self.figure.add_subplot(1, 2, k + 1)
            axes.set_xlim(centre[horizontal] - half, centre[horizontal] + half)
            axes.set_ylim(centre[1] - half, centre[1] + half)
            axes.set_aspect("equal", adjustable="box")
            axes.set_xticks([])
            axes.set_yticks([])
            axes.set_title(label, fontsize=9)
            for side, colour in SIDE_COLOURS.items():
                group = [(a, b) for a, b in bones if _side(names[b]) == side]
                if group:
                    (artist,) = axes.plot([], [], "-o", color=colour, lw=2.5, ms=3.5, animated=True)
                    parents, children = (np.array(ends) for ends in zip(*group))
                    self.lines.append((artist, horizontal, parents, children))
        if title:
            self.figure.suptitle(title, fontsize=11)
        self.clock = self.figure.text(0.5, 0.02, "", ha="center", fontsize=9, animated=True)
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.figure.bbox)
        self.shape = tuple(np.asarray(self.canvas.buffer_rgba()).shape[:2])  # (height, width)

    def draw(self, frame: int) -> np.ndarray:
        """The image (height, width, 3) uint8 of one frame (a view of the canvas: copy to keep it)."""
        pose = self.positions[frame]
        self.canvas.restore_region(self.background)
        for artist, horizontal, parents, children in self.lines:
            # Segments separated by NaN so that one artist draws every bone of the group.
            x = np.stack(
                [pose[parents, horizontal], pose[children, horizontal], np.full(len(parents), np.nan)], 1
            )
            y = np.stack([pose[parents, 1], pose[children, 1], np.full(len(parents), np.nan)], 1)
            artist.set_data(x.ravel(), y.ravel())
            artist.axes.draw_artist(artist)
        self.clock.set_text(f"t = {frame / self.fps:6.2f} s")
        self.figure.draw_artist(self.clock)
        return np.asarray(self.canvas.buffer_rgba())[..., :3]


def _prepare(positions, fps, joint_names, bones, max_seconds, source):
    joint_names = list(joint_names)
    positions = as_joint_frames(positions, len(joint_names), source)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"{source}: fps must be a positive number, got {fps}")
    if max_seconds is not None:
        if not max_seconds > 0:
            raise ValueError(f"{source}: max_seconds must be positive, got {max_seconds}")
        positions = positions[: max(1, int(round(max_seconds * fps)))]
    pairs = _bone_indices(default_bones(joint_names) if bones is None else bones, joint_names)
    return positions, pairs, joint_names


def _temporary_sibling(path: Path) -> Path:
    return path.with_name(f".{path.stem}.{os.getpid()}.{uuid.uuid4().hex[:12]}.tmp{path.suffix}")


def title_band(title: str, width: int) -> np.ndarray:
    """A white (TITLE_BAND_HEIGHT, width, 3) uint8 band with `title` at its left."""
    band = Figure(figsize=(width / 100.0, TITLE_BAND_HEIGHT / 100.0), dpi=100)
    canvas = FigureCanvasAgg(band)
    band.text(0.005, 0.5, title, ha="left", va="center", fontsize=11)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def frame_strip(
    positions: np.ndarray,
    n_frames: int = 6,
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    size: tuple[int, int] = (480, 240),
    title: str | None = None,
    bones=None,
) -> np.ndarray:
    """`n_frames` evenly spaced frames of a motion side by side: an (H, n_frames * W, 3) uint8 image
    (for TensorBoard, where a strip of frames stands in for a video). `bones`: (parent, child) pairs of
    names or indices; default the upper-body chains. A `title` is drawn once, in a band of
    `TITLE_BAND_HEIGHT` pixels above the frames (H = size[1] + the band), not over each frame's panel titles."""
    positions, pairs, joint_names = _prepare(positions, fps, joint_names, bones, None, "frame strip")
    figure = StickFigure(positions, pairs, joint_names, fps, size)
    frames = np.linspace(0, len(positions) - 1, n_frames).round().astype(int)
    strip = np.concatenate([figure.draw(int(f)).copy() for f in frames], axis=1)
    if not title:
        return strip
    return np.concatenate([title_band(title, strip.shape[1]), strip], axis=0)


def render_still(
    positions: np.ndarray,
    path_png,
    frame: int = 0,
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    bones=None,
    title: str | None = None,
    size: tuple[int, int] = DEFAULT_SIZE,
) -> Path:
    """Draw frame ``frame`` of ``positions`` ((T, 3 J) or (T, J, 3)) as a PNG at ``path_png``; returns it."""
    path = Path(path_png)
    positions, pairs, joint_names = _prepare(positions, fps, joint_names, bones, None, str(path))
    if not -len(positions) <= frame < len(positions):
        raise ValueError(f"{path}: frame {frame} outside the motion's {len(positions)} frames")
    image = StickFigure(positions, pairs, joint_names, fps, size, title).draw(frame % len(positions))
    from matplotlib.image import imsave

    tmp = _temporary_sibling(path.with_suffix(".png"))
    try:
        imsave(tmp, np.ascontiguousarray(image), format="png")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


# ----------------------------------------------------------------------------------------------------------
# Video


def video_writer_available() -> bool:
    """Whether videos can be written: the optional imageio-ffmpeg package (the `video` extra) is installed."""
    import importlib.util

    return importlib.util.find_spec("imageio_ffmpeg") is not None


def ffmpeg_executable() -> str:
    """The ffmpeg binary of the imageio-ffmpeg package; a clear error where it is not installed."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise RuntimeError(
            "rendering videos needs the imageio-ffmpeg package: pip install imageio-ffmpeg "
            "(or the project's extra: pip install -e '.[video]')"
        ) from None
    return imageio_ffmpeg.get_ffmpeg_exe()


def _check_audio(ffmpeg: str, audio: Path) -> None:
    if not audio.is_file():
        raise FileNotFoundError(f"{audio}: audio file not found")
    result = subprocess.run([ffmpeg, "-hide_banner", "-i", str(audio)], capture_output=True, text=True)
    if not re.search(r"Stream #\d+:\d+.*: Audio:", result.stderr):
        detail = result.stderr.strip().splitlines()[-1:] or ["no output"]
        raise ValueError(f"{audio}: cannot read an audio stream from it (ffmpeg: {detail[0]})")


def render_video(
    positions: np.ndarray,
    path,
    fps: float = 20.0,
    joint_names: Sequence[str] = UPPER_BODY_JOINTS,
    audio=None,
    bones=None,
    title: str | None = None,
    progress: bool = True,
    size: tuple[int, int] = DEFAULT_SIZE,
    max_seconds: float | None = None,
) -> Path:
    """Render ``positions`` as a stick-figure .mp4 at ``path`` and return the path.

    positions: (T, 3 J) joint-major or (T, J, 3) world positions (any units, y up) at ``fps``.
    joint_names: the J joint names. bones: (parent, child) pairs of names or of joint indices; default
        the upper-body chains between the given names (``default_bones``; see ``bvh_bones`` for a BVH).
    audio: a sound file (WAV) muxed in as AAC, cut to the motion's duration; None: video only.
    size: (width, height) in pixels, even. max_seconds: render only the first max_seconds.
    The file appears only when complete (written to a temporary sibling, then renamed).
    """
    path = Path(path)
    positions, pairs, joint_names = _prepare(positions, fps, joint_names, bones, max_seconds, str(path))
    if any(int(s) % 2 for s in size):
        raise ValueError(f"{path}: video width and height must be even, got size {size}")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: the output folder {path.parent} does not exist")
    ffmpeg = ffmpeg_executable()
    if audio is not None:
        audio = Path(audio)
        _check_audio(ffmpeg, audio)
    figure = StickFigure(positions, pairs, joint_names, fps, size, title)
    height, width = figure.shape

    tmp = _temporary_sibling(path)
    command = [ffmpeg, "-hide_banner", "-loglevel", "error", "-y"]
    command += ["-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-framerate", f"{fps}"]
    command += ["-i", "-"]
    if audio is not None:
        command += ["-i", str(audio), "-map", "0:v:0", "-map", "1:a:0", "-c:a", "aac", "-b:a", "128k"]
    command += ["-c:v", "libx264", "-preset", "veryfast", "-crf", "23", "-pix_fmt", "yuv420p"]
    command += ["-t", f"{len(positions) / fps:.6f}", "-movflags", "+faststart", "-f", "mp4", str(tmp)]
    with tempfile.TemporaryFile() as log:  # a file, not a pipe: a chatty ffmpeg cannot block on it
        process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=log)
        try:
            try:
                for frame in tqdm(range(len(positions)), desc=f"render {path.name}", disable=not progress):
                    process.stdin.write(figure.draw(frame).tobytes())
                process.stdin.close()
            except BrokenPipeError:
                pass  # ffmpeg stopped early: its exit status and log say why
            status = process.wait()
            if status != 0:
                log.seek(0)
                message = log.read().decode(errors="replace").strip()[-2000:]
                raise RuntimeError(f"{path}: ffmpeg failed (exit status {status}): {message}")
            os.replace(tmp, path)
        finally:
            if process.poll() is None:
                process.kill()
                process.wait()
            tmp.unlink(missing_ok=True)
    return path


# ----------------------------------------------------------------------------------------------------------
# Command line


def load_motion(path, fps: float = 20.0, max_seconds: float | None = None):
    """Positions, joint names, bones and frame rate from a .npy ((T, 33) at ``fps``) or a .bvh file (FK
    with translation channels, every node, resampled to 20 fps)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: motion file not found")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        positions = load_numbers(path)
        if positions.ndim == 3 and positions.shape[1:] == (len(UPPER_BODY_JOINTS), 3):
            positions = positions.reshape(len(positions), -1)
        if positions.ndim != 2 or positions.shape[1] != 3 * len(UPPER_BODY_JOINTS) or len(positions) == 0:
            raise ValueError(
                f"{path}: array of shape {positions.shape}, expected (T, {3 * len(UPPER_BODY_JOINTS)}): "
                f"the {len(UPPER_BODY_JOINTS)} joints {', '.join(UPPER_BODY_JOINTS)}"
            )
        return positions, list(UPPER_BODY_JOINTS), default_bones(UPPER_BODY_JOINTS), fps
    if suffix == ".bvh":
        bvh = load_bvh(path)  # ValueErrors name the file and line
        if bvh.n_frames == 0:
            raise ValueError(f"{path}: the BVH file has no frames")
        motion = bvh.motion
        if max_seconds is not None:  # FK only on what will be drawn
            motion = motion[: int(np.ceil(max_seconds * bvh.fps)) + 1]
        positions = resample(forward_kinematics(bvh.joints, motion), bvh.fps, 20.0)
        return positions, bvh.joint_names, bvh_bones(bvh), 20.0
    raise ValueError(f"{path}: unknown motion file type {path.suffix!r} (expected .npy or .bvh)")


def parse_size(value) -> tuple[int, int]:
    """The `size` setting, `<W>x<H>` (or a [W, H] list) -> (width, height)."""
    parts = str(value).lower().split("x") if isinstance(value, str) else list(value)
    try:
        size = tuple(int(v) for v in parts)
    except (TypeError, ValueError):
        size = ()
    if len(size) != 2:
        raise ValueError(f"size takes <width>x<height> in pixels, e.g. 960x480, got {value!r}")
    return size
