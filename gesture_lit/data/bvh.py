"""BVH motion-capture files: reader, writer, vectorized forward kinematics and frame-rate conversion.

Conventions (they match the reference positions in ``../shared/data/real``):

- a node's local transform is translate(t) then its rotation channels composed in the order they are
  listed: ``Zrotation Xrotation Yrotation`` means R = Rz @ Rx @ Ry (column vectors, degrees);
- t is the node's OFFSET, except that position channels replace the matching OFFSET components, as
  Blender does (a joint with only ``Yposition`` keeps its OFFSET x and z);
- world position = parent_world_rotation @ t + parent_world_position;
- End Sites are nodes too, named ``<parent name>_End``, with no channels.

Positions are in file units (centimetres, inches, metres: whatever the file uses).
"""

import logging
import os
import re
import uuid
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

log = logging.getLogger(__name__)

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
_CANONICAL_CHANNEL = {name.lower(): name for name in POSITION_CHANNELS + ROTATION_CHANNELS}
_AXIS = {"X": 0, "Y": 1, "Z": 2}


@dataclass
class BvhJoint:
    """One node of a BVH hierarchy (a joint or an End Site)."""

    name: str  # End Sites are named f"{parent_name}_End"
    parent: int  # index into Bvh.joints; -1 for a root
    offset: np.ndarray  # (3,) float64, file units
    channels: list[str]  # e.g. ["Xposition", ..., "Zrotation", "Xrotation", "Yrotation"]; [] for End Sites
    end_site: bool = False


class Bvh:
    """A parsed BVH file.

    joints: nodes in file order (End Sites included), parents before children.
    frame_time: seconds per frame.
    motion: (T, total number of channels) float64, columns in file order (joint by joint, each joint's
        channels in the order listed).
    path: the file it came from, used in error messages; None for one built in memory.
    """

    def __init__(
        self, joints: list[BvhJoint], frame_time: float, motion: np.ndarray, path: str | None = None
    ):
        source = path if path is not None else "<in-memory BVH>"
        for i, joint in enumerate(joints):
            if not (joint.parent == -1 or 0 <= joint.parent < i):
                raise ValueError(
                    f"{source}: node {i} ({joint.name!r}) has parent {joint.parent}; "
                    "parents must come before their children"
                )
            if joint.parent >= 0 and joints[joint.parent].end_site:
                raise ValueError(f"{source}: node {joint.name!r} has an End Site as its parent")
            if joint.end_site and joint.channels:
                raise ValueError(f"{source}: End Site {joint.name!r} has channels {joint.channels}")
            unknown = [c for c in joint.channels if c not in _CANONICAL_CHANNEL.values()]
            if unknown:
                raise ValueError(f"{source}: node {joint.name!r} has unknown channels {unknown}")
            joint.offset = np.asarray(joint.offset, dtype=np.float64).reshape(3)
        motion = np.asarray(motion, dtype=np.float64)
        n_channels = sum(len(j.channels) for j in joints)
        if motion.ndim != 2 or motion.shape[1] != n_channels:
            raise ValueError(f"{source}: motion has shape {motion.shape}, expected (T, {n_channels})")
        if not _valid_frame_time(frame_time):
            raise ValueError(f"{source}: frame_time must be a positive number of seconds, got {frame_time}")
        self.joints = joints
        self.frame_time = float(frame_time)
        self.motion = motion
        self.path = path

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def n_frames(self) -> int:
        return self.motion.shape[0]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def positions(self, translation_channels: bool = True) -> np.ndarray:
        """World positions of every node, (T, J, 3) in file units (see ``forward_kinematics``)."""
        return forward_kinematics(self.joints, self.motion, translation_channels)

    def index(self, names: Sequence[str]) -> np.ndarray:
        """Indices (int64, in the order given) of the named nodes; ValueError names any missing ones.

        Where two nodes share a name the first one in file order is returned.
        """
        if isinstance(names, str):
            names = [names]
        first_index = {}
        for i, name in enumerate(self.joint_names):
            first_index.setdefault(name, i)
        missing = [name for name in names if name not in first_index]
        if missing:
            source = self.path if self.path is not None else "<in-memory BVH>"
            raise ValueError(
                f"{source}: no node named {', '.join(map(repr, missing))}; "
                f"nodes are {', '.join(self.joint_names)}"
            )
        return np.array([first_index[name] for name in names], dtype=np.int64)

    def __repr__(self) -> str:
        return (
            f"Bvh(path={self.path!r}, nodes={len(self.joints)}, frames={self.n_frames}, fps={self.fps:.3f})"
        )


def _valid_frame_time(seconds: float) -> bool:
    """Positive and finite, with a finite frame rate (1 / 5e-324 overflows to inf)."""
    return bool(np.isfinite(seconds) and seconds > 0 and np.isfinite(1.0 / seconds))


def _frame_seconds(value: str) -> float | None:
    """The seconds a 'Frame Time:' value gives, or None where it is not a valid one (`_valid_frame_time`)."""
    try:
        seconds = float(value)
    except ValueError:
        return None
    return seconds if _valid_frame_time(seconds) else None


# ----------------------------------------------------------------------------------------------------------
# Reading


def read_frame_rate(path) -> float:
    """A BVH file's frame rate (1 / its 'Frame Time:'), read from the header alone (the frames are not
    parsed). ValueError names the file where the line is missing or not a positive number."""
    with open(path, encoding="utf-8-sig", errors="replace") as f:
        for line in f:
            match = _FRAME_TIME_RE.match(line)
            if match:
                seconds = _frame_seconds(match.group(1))
                if seconds is None:
                    raise ValueError(
                        f"{path}: 'Frame Time:' must be a positive number, found {match.group(1)!r}"
                    )
                return 1.0 / seconds
    raise ValueError(f"{path}: no 'Frame Time:' line (not a BVH file?)")


def load_bvh(path) -> Bvh:
    """Read a BVH file. Malformed input raises ValueError naming the file and the line or frame; node names
    that appear more than once are logged as a warning naming them (the first of each is the one `Bvh.index`
    finds)."""
    path = str(path)
    with open(path, encoding="utf-8-sig", errors="replace") as f:
        text = f.read()
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    joints, motion_line = _parse_hierarchy(lines, path)
    repeated = sorted(name for name, count in Counter(joint.name for joint in joints).items() if count > 1)
    if repeated:
        log.warning(
            "%s: node names used more than once: %s (the first of each is used)", path, ", ".join(repeated)
        )
    n_channels = sum(len(j.channels) for j in joints)
    frame_time, motion = _parse_motion(lines, motion_line, n_channels, path)
    return Bvh(joints, frame_time, motion, path=path)


def _parse_hierarchy(lines: list[str], path: str) -> tuple[list[BvhJoint], int]:
    """Parse from HIERARCHY up to MOTION. Returns the nodes and the 0-based index of the MOTION line."""
    joints: list[BvhJoint] = []
    open_nodes: list[int] = []  # nodes whose '{' is open, innermost last
    awaiting_brace: int | None = None  # node declared but its '{' not yet seen
    has_offset: set[int] = set()
    has_channels: set[int] = set()
    seen_hierarchy = False

    def error(line_no: int, message: str) -> ValueError:
        return ValueError(f"{path}, line {line_no + 1}: {message}")

    for line_no, line in enumerate(lines):
        # Braces may touch words ("JOINT Neck{"), so split them off before tokenizing.
        tokens = line.replace("{", " { ").replace("}", " } ").split()
        if not tokens:
            continue
        keyword = tokens[0].upper()
        if not seen_hierarchy:
            if keyword != "HIERARCHY" or len(tokens) != 1:
                raise error(line_no, f"expected HIERARCHY, found {line.strip()!r}")
            seen_hierarchy = True
            continue
        if awaiting_brace is not None and keyword != "{":
            raise error(line_no, f"expected '{{' after the declaration of {joints[awaiting_brace].name!r}")

        if keyword == "MOTION":
            if len(tokens) != 1:
                raise error(line_no, f"unexpected text after MOTION: {line.strip()!r}")
            if open_nodes:
                raise error(
                    line_no,
                    f"unbalanced braces: {len(open_nodes)} '{{' not closed before MOTION "
                    f"(innermost open: {joints[open_nodes[-1]].name!r})",
                )
            if not joints:
                raise error(line_no, "no ROOT before MOTION")
            return joints, line_no

        if keyword in ("ROOT", "JOINT"):
            if keyword == "ROOT" and open_nodes:
                raise error(line_no, "ROOT inside another node (missing '}'?)")
            if keyword == "JOINT" and not open_nodes:
                raise error(line_no, "JOINT outside any ROOT (unbalanced braces?)")
            if open_nodes and joints[open_nodes[-1]].end_site:
                raise error(line_no, "an End Site cannot have child joints")
            rest = tokens[1:]
            opens = bool(rest) and rest[-1] == "{"
            name_tokens = rest[:-1] if opens else rest
            if not name_tokens or "{" in name_tokens or "}" in name_tokens:
                raise error(line_no, f"{keyword} without a name")
            parent = open_nodes[-1] if open_nodes else -1
            joints.append(BvhJoint(" ".join(name_tokens), parent, np.zeros(3), []))
            awaiting_brace = None
            if opens:
                open_nodes.append(len(joints) - 1)
            else:
                awaiting_brace = len(joints) - 1
        elif keyword == "END":
            if len(tokens) < 2 or tokens[1].upper() != "SITE" or tokens[2:] not in ([], ["{"]):
                raise error(line_no, f"expected 'End Site', found {line.strip()!r}")
            if not open_nodes:
                raise error(line_no, "End Site outside any joint (unbalanced braces?)")
            parent = open_nodes[-1]
            if joints[parent].end_site:
                raise error(line_no, "an End Site cannot contain another End Site")
            joints.append(BvhJoint(f"{joints[parent].name}_End", parent, np.zeros(3), [], end_site=True))
            if tokens[2:] == ["{"]:
                open_nodes.append(len(joints) - 1)
            else:
                awaiting_brace = len(joints) - 1
        elif keyword == "{":
            if awaiting_brace is None or len(tokens) != 1:
                raise error(
                    line_no, f"unexpected {line.strip()!r} (a '{{' must follow ROOT, JOINT or End Site)"
                )
            open_nodes.append(awaiting_brace)
            awaiting_brace = None
        elif keyword == "}":
            if tokens.count("}") != len(tokens):
                raise error(line_no, f"unexpected text after '}}': {line.strip()!r}")
            for _ in tokens:
                if not open_nodes:
                    raise error(line_no, "unbalanced braces: '}' without a matching '{'")
                node = open_nodes.pop()
                if node not in has_offset:
                    raise error(line_no, f"bad OFFSET: node {joints[node].name!r} has no OFFSET")
        elif keyword == "OFFSET":
            if not open_nodes:
                raise error(line_no, "OFFSET outside any node")
            node = open_nodes[-1]
            if node in has_offset:
                raise error(line_no, f"bad OFFSET: second OFFSET for {joints[node].name!r}")
            values = _parse_floats(tokens[1:])
            if values is None or len(values) != 3 or not np.all(np.isfinite(values)):
                raise error(line_no, f"bad OFFSET: expected 3 finite numbers, found {' '.join(tokens[1:])!r}")
            joints[node].offset = values
            has_offset.add(node)
        elif keyword == "CHANNELS":
            if not open_nodes:
                raise error(line_no, "CHANNELS outside any node")
            node = open_nodes[-1]
            if joints[node].end_site:
                raise error(line_no, "an End Site cannot have CHANNELS")
            if node in has_channels:
                raise error(line_no, f"second CHANNELS line for {joints[node].name!r}")
            if len(tokens) < 2 or not tokens[1].isdecimal():
                raise error(line_no, f"CHANNELS must be followed by a count, found {line.strip()!r}")
            names = tokens[2:]
            if len(names) != int(tokens[1]):
                raise error(line_no, f"CHANNELS says {int(tokens[1])} channels but lists {len(names)}")
            unknown = [n for n in names if n.lower() not in _CANONICAL_CHANNEL]
            if unknown:
                raise error(
                    line_no,
                    f"unknown channel name(s) {', '.join(unknown)} (known: "
                    f"{', '.join(_CANONICAL_CHANNEL.values())})",
                )
            channels = [_CANONICAL_CHANNEL[n.lower()] for n in names]
            if len(set(channels)) != len(channels):
                raise error(line_no, f"repeated channel in {' '.join(names)}")
            joints[node].channels = channels
            has_channels.add(node)
        else:
            raise error(line_no, f"unexpected {tokens[0]!r} in HIERARCHY")

    last = max((k for k, line in enumerate(lines) if line.strip()), default=0)  # last non-blank line
    if not seen_hierarchy:
        raise error(0, "empty file (expected HIERARCHY)")
    if open_nodes or awaiting_brace is not None:
        raise error(last, "unbalanced braces: file ends inside the hierarchy")
    raise error(last, "missing MOTION section")


def _parse_floats(tokens: list[str]) -> np.ndarray | None:
    try:
        return np.array([float(t) for t in tokens], dtype=np.float64)
    except ValueError:
        return None


_FRAMES_RE = re.compile(r"^\s*frames\s*:\s*(\S*)\s*$", re.IGNORECASE)
_FRAME_TIME_RE = re.compile(r"^\s*frame\s+time\s*:\s*(\S*)\s*$", re.IGNORECASE)


def _parse_motion(lines: list[str], motion_line: int, n_channels: int, path: str) -> tuple[float, np.ndarray]:
    """Parse the MOTION section (Frames:, Frame Time:, frame lines). Returns (frame_time, motion)."""

    def next_nonblank(start: int) -> int:
        while start < len(lines) and not lines[start].strip():
            start += 1
        return start

    i = next_nonblank(motion_line + 1)
    match = _FRAMES_RE.match(lines[i]) if i < len(lines) else None
    if match is None:
        where = i + 1 if i < len(lines) else motion_line + 1
        raise ValueError(f"{path}, line {where}: missing 'Frames:' after MOTION")
    if not match.group(1).isdecimal():
        raise ValueError(
            f"{path}, line {i + 1}: 'Frames:' must be a non-negative integer, found {match.group(1)!r}"
        )
    n_frames = int(match.group(1))
    frames_line = i

    i = next_nonblank(i + 1)
    match = _FRAME_TIME_RE.match(lines[i]) if i < len(lines) else None
    if match is None:
        where = i + 1 if i < len(lines) else frames_line + 1
        raise ValueError(f"{path}, line {where}: missing 'Frame Time:' after 'Frames:'")
    frame_time = _frame_seconds(match.group(1))
    if frame_time is None:
        raise ValueError(
            f"{path}, line {i + 1}: 'Frame Time:' must be a positive number of seconds, "
            f"found {match.group(1)!r}"
        )

    first_frame_line = i + 1
    frame_lines = lines[first_frame_line:]
    # With no frame line at all, loadtxt would warn ("input contained no data") before the error below.
    if n_frames > 0 and n_channels > 0 and any(line.strip() for line in frame_lines):
        # Fast path: numpy's C parser. Anything unexpected falls through to the line-by-line diagnosis.
        try:
            motion = np.loadtxt(frame_lines, dtype=np.float64, comments=None, ndmin=2)
        except ValueError:
            motion = None
        if motion is not None and motion.shape == (n_frames, n_channels) and np.isfinite(motion).all():
            return frame_time, motion
    _raise_frame_error(frame_lines, first_frame_line, n_frames, n_channels, path)
    return frame_time, np.zeros((n_frames, n_channels))  # only reached for empty motion


def _raise_frame_error(
    frame_lines: list[str], first_line: int, n_frames: int, n_channels: int, path: str
) -> None:
    """Raise a ValueError naming the first bad frame line; returns only for an empty, valid block."""
    rows = [line.split() for line in frame_lines]
    line_numbers = [first_line + k + 1 for k, row in enumerate(rows) if row]  # 1-based, nonblank lines
    rows = [row for row in rows if row]
    if len(rows) < n_frames and not (n_channels == 0 and not rows):
        last_line = line_numbers[-1] if rows else first_line
        raise ValueError(
            f"{path}, frame {len(rows)}: truncated motion: 'Frames:' says {n_frames} but the file "
            f"ends after {len(rows)} frame lines (line {last_line})"
        )
    if len(rows) > n_frames:
        raise ValueError(
            f"{path}, frame {n_frames} (line {line_numbers[n_frames]}): more frame lines "
            f"({len(rows)}) than 'Frames:' says ({n_frames})"
        )
    for frame, row in enumerate(rows):
        if len(row) != n_channels:
            raise ValueError(
                f"{path}, frame {frame} (line {line_numbers[frame]}): {len(row)} values, "
                f"the hierarchy has {n_channels} channels"
            )
        for column, token in enumerate(row):
            try:
                value = float(token)
            except ValueError:
                value = float("nan")
            if not np.isfinite(value):
                raise ValueError(
                    f"{path}, frame {frame} (line {line_numbers[frame]}): value {column} is {token!r}, "
                    "expected a finite number"
                )
    if rows:
        raise ValueError(f"{path}: could not parse the motion block (line {first_line + 1} on)")


# ----------------------------------------------------------------------------------------------------------
# Writing


def save_bvh(path, bvh: Bvh, precision: int = 6) -> None:
    """Write ``bvh`` to ``path`` atomically (a temporary file in the same folder, then os.replace).

    OFFSETs and the frame time are written exactly (shortest round-trip repr); motion values with
    ``precision`` decimals. Nodes are written depth-first, so a joint list already in file order (as
    ``load_bvh`` returns it) re-reads in the same order.
    """
    if not (isinstance(precision, int) and precision >= 0):
        raise ValueError(f"{path}: precision must be a non-negative integer, got {precision!r}")
    path = Path(path)
    children: list[list[int]] = [[] for _ in bvh.joints]
    roots = []
    for i, joint in enumerate(bvh.joints):
        (children[joint.parent] if joint.parent >= 0 else roots).append(i)
    channel_start = np.cumsum([0] + [len(j.channels) for j in bvh.joints])

    out = ["HIERARCHY"]
    written_order: list[int] = []

    def write_node(i: int, depth: int) -> None:
        joint = bvh.joints[i]
        tab = "\t" * depth
        written_order.append(i)
        if joint.end_site:
            out.append(f"{tab}End Site")
        else:
            out.append(f"{tab}{'ROOT' if joint.parent < 0 else 'JOINT'} {joint.name}")
        out.append(f"{tab}{{")
        out.append(f"{tab}\tOFFSET " + " ".join(repr(float(v)) for v in joint.offset))
        if not joint.end_site:
            out.append(f"{tab}\tCHANNELS {len(joint.channels)} " + " ".join(joint.channels))
        for child in children[i]:
            write_node(child, depth + 1)
        out.append(f"{tab}}}")

    for root in roots:
        write_node(root, 0)
    columns = [np.arange(channel_start[i], channel_start[i + 1]) for i in written_order]
    motion = bvh.motion[:, np.concatenate([np.zeros(0, np.int64)] + columns)]
    out += ["MOTION", f"Frames: {motion.shape[0]}", f"Frame Time: {bvh.frame_time!r}"]

    # A fresh name opened with "x" (rather than tempfile.mkstemp) so the file gets the usual umask mode.
    tmp_name = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:12]}.tmp")
    try:
        with open(tmp_name, "x", encoding="utf-8", newline="\n") as f:
            f.write("\n".join(out) + "\n")
            if motion.shape[1] > 0:
                np.savetxt(f, motion, fmt=f"%.{precision}f", delimiter=" ")
            else:
                f.write("\n" * motion.shape[0])
        os.replace(tmp_name, path)
    except BaseException:
        if os.path.exists(tmp_name):
            os.remove(tmp_name)
        raise


# ----------------------------------------------------------------------------------------------------------
# Forward kinematics


# Rotating about an axis mixes the other two coordinates: (i, j) in right-handed order.
_ROTATION_PLANE = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}


def _rotate_in_place(
    rotations: np.ndarray, axis: str, cos: np.ndarray, sin: np.ndarray, scratch: np.ndarray
) -> None:
    """rotations <- rotations @ R_axis(angle), for rotations (3, 3, T) (frames last), cos/sin (T,) of the
    angle and scratch (2, 3, T) working memory; column vectors.

    Right-multiplying by a rotation about one coordinate axis only mixes two columns:
    col_i <- cos * col_i + sin * col_j and col_j <- cos * col_j - sin * col_i.
    """
    i, j = _ROTATION_PLANE[axis]
    column_i, column_j = rotations[:, i], rotations[:, j]  # views (3, T)
    sin_i, sin_j = scratch[0], scratch[1]
    np.multiply(column_i, sin, out=sin_i)
    np.multiply(column_j, sin, out=sin_j)
    column_i *= cos
    column_i += sin_j
    column_j *= cos
    column_j -= sin_i


def forward_kinematics(
    joints: Sequence[BvhJoint], motion: np.ndarray, translation_channels: bool = True
) -> np.ndarray:
    """World positions of every node, (T, J, 3) in file units, for motion (T, channels) in file order.

    translation_channels=False ignores all position channels, so every node (root included) sits at its
    OFFSET from its parent: only rotations move the skeleton (the paper's protocol).

    Vectorized over frames; the only Python loop is over nodes. A node's world rotation is its parent's,
    right-multiplied by the node's rotation channels in the listed order. Internally frames go last
    ((3, 3, T) rotations, (3, T) positions) so every matrix entry is a contiguous run of frames, and the
    arithmetic writes into reused arrays: on a long clip, fresh memory costs more than the arithmetic.
    """
    motion = np.asarray(motion, dtype=np.float64)
    n_channels = sum(len(j.channels) for j in joints)
    if motion.ndim != 2 or motion.shape[1] != n_channels:
        raise ValueError(f"motion has shape {motion.shape}, expected (T, {n_channels}) for this hierarchy")
    n_frames = motion.shape[0]
    first_column = np.cumsum([0] + [len(j.channels) for j in joints])
    children_left = [0] * len(joints)  # a node's world rotation is kept until its last child is done
    for joint in joints:
        if joint.parent >= 0:
            children_left[joint.parent] += 1

    identity = np.broadcast_to(np.eye(3)[:, :, None], (3, 3, n_frames))
    world_positions = np.empty((len(joints), 3, n_frames))
    world_rotations: list[np.ndarray | None] = [None] * len(joints)
    free_rotations: list[np.ndarray] = []  # (3, 3, T) buffers of nodes whose children are all done
    scratch = np.empty((2, 3, n_frames))
    cos, sin = np.empty(n_frames), np.empty(n_frames)
    for i, joint in enumerate(joints):
        parent_rotation = world_rotations[joint.parent] if joint.parent >= 0 else identity
        columns = range(first_column[i], first_column[i + 1])

        # position = parent_rotation @ translation + parent_position; each translation component is the
        # OFFSET's (a number) or, for a position channel, that channel's values (T,).
        translation: list = list(joint.offset)
        if translation_channels:
            for column, name in zip(columns, joint.channels, strict=True):
                if name in POSITION_CHANNELS:
                    translation[_AXIS[name[0]]] = motion[:, column]
        position = world_positions[i]
        np.multiply(parent_rotation[:, 0], translation[0], out=position)
        for axis in (1, 2):
            np.multiply(parent_rotation[:, axis], translation[axis], out=scratch[0])
            position += scratch[0]
        if joint.parent >= 0:
            position += world_positions[joint.parent]

        if children_left[i] > 0:  # only a node with children needs its world rotation
            rotation = free_rotations.pop() if free_rotations else np.empty((3, 3, n_frames))
            np.copyto(rotation, parent_rotation)
            for column, name in zip(columns, joint.channels, strict=True):
                if name in ROTATION_CHANNELS:
                    np.deg2rad(motion[:, column], out=cos)
                    np.sin(cos, out=sin)
                    np.cos(cos, out=cos)
                    _rotate_in_place(rotation, name[0], cos, sin, scratch)
            world_rotations[i] = rotation
        if joint.parent >= 0:
            children_left[joint.parent] -= 1
            if children_left[joint.parent] == 0:
                free_rotations.append(world_rotations[joint.parent])
                world_rotations[joint.parent] = None
    return np.ascontiguousarray(world_positions.transpose(2, 0, 1))


# ----------------------------------------------------------------------------------------------------------
# Frame-rate conversion


def _near_integer(x: float, tolerance: float = 1e-3) -> int | None:
    """round(x) where x is within a relative ``tolerance`` of it (frame times are written rounded)."""
    nearest = round(x)
    return int(nearest) if nearest >= 1 and abs(x - nearest) <= tolerance * nearest else None


def resample(
    frames: np.ndarray, source_fps: float, target_fps: float = 20.0, method: str = "interpolate"
) -> np.ndarray:
    """Change the frame rate of ``frames`` (T, ...) (any trailing shape) from source_fps to target_fps.

    method="interpolate": linear interpolation in time at t = k / target_fps for every k with
        t <= (T - 1) / source_fps; output length floor((T - 1) * target_fps / source_fps) + 1.
    method="paper": the original protocol, frame dropping only. A rate ratio of 6/5 (24 -> 20 fps)
        drops every 6th frame (keeps indices with index % 6 != 5); an integer ratio k (100 -> 20,
        120 -> 20, 60 -> 20 ...) keeps every k-th frame from frame 0; any other ratio raises ValueError.
        Ratios are matched within 0.1%, since BVH frame times are rounded (1 / 0.041667 = 23.9998).
    Equal rates return the input unchanged.
    """
    if method not in ("interpolate", "paper"):
        raise ValueError(f"unknown resample method {method!r} (use 'interpolate' or 'paper')")
    frames = np.asarray(frames)
    if not (np.isfinite(source_fps) and source_fps > 0 and np.isfinite(target_fps) and target_fps > 0):
        raise ValueError(
            f"frame rates must be positive, got source_fps={source_fps}, target_fps={target_fps}"
        )
    if frames.ndim == 0:
        raise ValueError("frames must have a leading time axis, got a scalar")
    if source_fps == target_fps:
        return frames
    ratio = source_fps / target_fps
    n_frames = frames.shape[0]

    if method == "paper":
        step = _near_integer(ratio)
        if step is not None:
            return frames if step == 1 else frames[::step]
        if abs(ratio - 1.2) <= 1.2e-3:
            return frames[np.arange(n_frames) % 6 != 5]
        raise ValueError(
            f"method='paper' supports 24 -> 20 fps (ratio 6/5) and integer rate ratios; "
            f"{source_fps:g} -> {target_fps:g} fps (ratio {ratio:.4f}) is neither"
        )

    if n_frames == 0:
        return frames.astype(np.result_type(frames.dtype, np.float32))
    # The small slack keeps the last frame when (T - 1) / source_fps is an exact multiple of 1 / target_fps.
    n_out = int(np.floor((n_frames - 1) / ratio + 1e-9)) + 1
    source_index = np.minimum(np.arange(n_out) * ratio, n_frames - 1)
    lower = np.floor(source_index).astype(np.int64)
    upper = np.minimum(lower + 1, n_frames - 1)
    weight = (source_index - lower).reshape((n_out,) + (1,) * (frames.ndim - 1))
    dtype = np.result_type(frames.dtype, np.float32)
    return (frames[lower] * (1.0 - weight) + frames[upper] * weight).astype(dtype, copy=False)
