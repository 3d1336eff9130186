"""Property tests of the BVH reader and writer (`gesture_lit.data.bvh`).

Random skeletons (1-12 joints, any tree shape, several roots now and then, End Sites), channel layouts (0, 3
or 6 channels, any order, position channels on any joint), 1-20 frames and random frame times are written as
BVH text by this file's own writer, with varied layout (indentation, brace placement, line endings,
channel-name case). Properties:

- a valid file loads with exactly the written names, parents, channels, OFFSETs, frame time and motion values,
  gives finite positions of shape (T, J, 3), and re-saves and re-loads to the same skeleton and motion (to the
  writer's 6 decimals);
- a corrupted file (lines deleted or duplicated, truncated, numbers replaced with nan / inf / words, braces
  dropped, the Frames count or Frame Time changed, garbage text or bytes inserted) or random bytes either
  loads, or raises ValueError naming the file, without a warning; never any other exception.

The slow versions run the same properties with many more examples.
"""

import random
import re
import string
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gesture_lit.data.bvh import POSITION_CHANNELS, ROTATION_CHANNELS, Bvh, load_bvh, save_bvh

ALL_CHANNELS = POSITION_CHANNELS + ROTATION_CHANNELS
NAME_CHARACTERS = string.ascii_letters + string.digits + "_:-."

FAST = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@dataclass
class Case:
    """A BVH file's text and what load_bvh must read from it."""

    text: str
    names: list[str]
    parents: list[int]
    offsets: np.ndarray  # (J, 3)
    channels: list[list[str]]  # canonical names
    end_sites: list[bool]
    frame_time: float
    motion: np.ndarray  # (T, C), the values as written (float() of each written token)


@st.composite
def bvh_cases(draw) -> Case:
    n_joints = draw(st.integers(1, 12))
    # Joint i hangs under any earlier joint, or starts another root (probability 1 / (i + 1)).
    parents = [-1] + [draw(st.sampled_from([-1, *range(i)])) for i in range(1, n_joints)]
    children = [[] for _ in range(n_joints)]
    for i, parent in enumerate(parents):
        if parent >= 0:
            children[parent].append(i)
    names = [draw(st.text(NAME_CHARACTERS, min_size=1, max_size=6)) + f"_{i}" for i in range(n_joints)]
    layouts = [draw(st.permutations(ALL_CHANNELS))[: draw(st.sampled_from([0, 3, 6]))] for _ in names]
    # None: no End Site; otherwise whether it is written before or after the joint's child joints.
    end_site = [
        draw(st.sampled_from([None, "first", "last"] if children[i] else [None, "last"]))
        for i in range(n_joints)
    ]
    offset_values = st.floats(-100, 100, allow_nan=False, allow_infinity=False)

    indent = draw(st.sampled_from(["\t", "  ", " "]))
    brace_on_same_line = draw(st.booleans())
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    spell_channel = draw(st.sampled_from([str, str.lower, str.upper]))

    lines = ["HIERARCHY"]
    expected = dict(names=[], parents=[], offsets=[], channels=[], end_sites=[])

    def add_node(name: str, parent: int, channels: list[str], is_end: bool, depth: int) -> int:
        offset = [draw(offset_values) for _ in range(3)]
        tab = indent * depth
        header = "End Site" if is_end else f"{'ROOT' if parent < 0 else 'JOINT'} {name}"
        lines.extend([f"{tab}{header} {{"] if brace_on_same_line else [f"{tab}{header}", f"{tab}{{"])
        lines.append(f"{tab}{indent}OFFSET " + " ".join(repr(v) for v in offset))
        if not is_end:
            lines.append(f"{tab}{indent}CHANNELS {len(channels)} " + " ".join(map(spell_channel, channels)))
        for key, value in zip(expected, (name, parent, offset, list(channels), is_end)):
            expected[key].append(value)
        return len(expected["names"]) - 1

    def write_joint(i: int, parent: int, depth: int) -> None:
        node = add_node(names[i], parent, layouts[i], False, depth)
        if end_site[i] == "first":
            add_node(f"{names[i]}_End", node, [], True, depth + 1)
            lines.append(f"{indent * (depth + 1)}}}")
        for child in children[i]:
            write_joint(child, node, depth + 1)
        if end_site[i] == "last":
            add_node(f"{names[i]}_End", node, [], True, depth + 1)
            lines.append(f"{indent * (depth + 1)}}}")
        lines.append(f"{indent * depth}}}")

    for i in range(n_joints):
        if parents[i] < 0:
            write_joint(i, -1, 0)

    n_frames = draw(st.integers(1, 20))
    frame_time = draw(st.floats(1e-3, 1.0))
    n_channels = sum(len(c) for c in expected["channels"])
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    values = rng.uniform(-360, 360, size=(n_frames, n_channels))
    style = draw(st.sampled_from(["fixed", "repr", "exponent"]))
    decimals = draw(st.integers(0, 6))
    if style == "fixed":
        tokens = [[f"{v:.{decimals}f}" for v in row] for row in values]
    elif style == "repr":
        tokens = [[repr(float(v)) for v in row] for row in values]
    else:
        tokens = [[f"{v:.{decimals}e}" for v in row] for row in values]
    lines += ["MOTION", f"Frames: {n_frames}", f"Frame Time: {frame_time!r}"]
    lines += [" ".join(row) for row in tokens]
    return Case(
        text=newline.join(lines) + newline,
        names=expected["names"],
        parents=expected["parents"],
        offsets=np.array(expected["offsets"], dtype=np.float64).reshape(-1, 3),
        channels=expected["channels"],
        end_sites=expected["end_sites"],
        frame_time=frame_time,
        motion=np.array([[float(t) for t in row] for row in tokens], dtype=np.float64).reshape(
            n_frames, n_channels
        ),
    )


def assert_skeleton(bvh: Bvh, case: Case) -> None:
    assert bvh.joint_names == case.names
    assert [j.parent for j in bvh.joints] == case.parents
    assert [j.channels for j in bvh.joints] == case.channels
    assert [j.end_site for j in bvh.joints] == case.end_sites
    np.testing.assert_array_equal(np.array([j.offset for j in bvh.joints]), case.offsets)
    assert bvh.frame_time == case.frame_time


def check_round_trip(case: Case) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "case.bvh"
        path.write_bytes(case.text.encode())
        bvh = load_bvh(path)
        assert_skeleton(bvh, case)
        assert bvh.n_frames == len(case.motion)
        np.testing.assert_array_equal(bvh.motion, case.motion)  # float() of the written text, exactly

        for translation_channels in (True, False):
            positions = bvh.positions(translation_channels=translation_channels)
            assert positions.shape == (len(case.motion), len(case.names), 3)
            assert np.isfinite(positions).all()

        resaved = Path(folder) / "resaved.bvh"
        save_bvh(resaved, bvh)
        again = load_bvh(resaved)
        assert_skeleton(again, case)
        assert again.n_frames == bvh.n_frames
        # save_bvh writes 6 decimals: half a unit of the last one, plus the slack of a decimal tie in binary
        np.testing.assert_allclose(again.motion, bvh.motion, rtol=0, atol=5e-7 * (1 + 1e-6))
        assert sorted(p.name for p in Path(folder).iterdir()) == ["case.bvh", "resaved.bvh"]  # no temp files


@FAST
@given(bvh_cases())
def test_valid_files_load_and_round_trip(case):
    check_round_trip(case)


@pytest.mark.slow
@SLOW
@given(bvh_cases())
def test_valid_files_load_and_round_trip_many(case):
    check_round_trip(case)


# ----------------------------------------------------------------------------------------------------------
# Corrupted files: load, or ValueError naming the file

NUMBER = re.compile(r"-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
BAD_NUMBERS = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "abc",
    "1e999",
    "-1e999",
    "5e-324",
    "",
    "--1",
    "1.2.3",
]
MUTATIONS = [
    "delete line",
    "duplicate line",
    "truncate",
    "replace number",
    "drop brace",
    "change Frames",
    "change Frame Time",
    "insert text",
    "insert bytes",
]


def mutate(text: bytes, mutation: str, place, draw) -> bytes:
    """`text` with one corruption of the kind `mutation`.

    place: a random.Random choosing where; draw: hypothesis's draw, choosing what. Places come from a Random
    seeded by hypothesis because hypothesis's own integers favour the ends of their range, which would mostly
    break the HIERARCHY line.
    """
    if mutation in ("delete line", "duplicate line"):
        lines = text.split(b"\n")
        k = place.randrange(len(lines))
        kept = lines[:k] + lines[k + 1 :] if mutation == "delete line" else lines[: k + 1] + lines[k:]
        return b"\n".join(kept)
    if mutation == "truncate":
        return text[: place.randrange(max(len(text), 1))]
    if mutation == "replace number":
        decoded = text.decode("utf-8", "replace")
        spans = [m.span() for m in NUMBER.finditer(decoded)]
        if not spans:
            return text
        start, end = place.choice(spans)
        return (decoded[:start] + draw(st.sampled_from(BAD_NUMBERS)) + decoded[end:]).encode()
    if mutation == "drop brace":
        braces = [k for k, byte in enumerate(text) if byte in b"{}"]
        if not braces:
            return text
        k = place.choice(braces)
        return text[:k] + text[k + 1 :]
    if mutation == "change Frames":
        count = draw(st.sampled_from(["0", "1", "2", "19", "21", "40", "-1", "1.5", "", "x"]))
        return re.sub(rb"Frames:[ \t]*\d+", b"Frames: " + count.encode(), text, count=1)
    if mutation == "change Frame Time":
        seconds = draw(st.sampled_from(["0", "-0.05", "5e-324", "1e-310", "1e300", "nan", "inf", "", "x"]))
        return re.sub(rb"Frame Time:[ \t]*\S+", b"Frame Time: " + seconds.encode(), text, count=1)
    k = place.randrange(len(text) + 1)
    if mutation == "insert text":
        garbage = draw(st.text(max_size=12)).encode("utf-8", "surrogatepass")
    else:
        garbage = draw(st.binary(min_size=1, max_size=12))
    return text[:k] + garbage + text[k:]


def check_loads_or_names_the_file(content: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "corrupt.bvh"
        path.write_bytes(content)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # one clear error, no warnings on the way
                bvh = load_bvh(path)
        except ValueError as error:
            assert str(path) in str(error), f"error does not name the file: {error}"
            return
        # It loaded: then it is a consistent, finite BVH whose forward kinematics runs.
        assert np.isfinite(bvh.motion).all()
        assert np.isfinite(bvh.frame_time) and bvh.frame_time > 0 and np.isfinite(bvh.fps)
        with np.errstate(over="ignore", invalid="ignore"):  # a valid file may hold absurd (finite) values
            positions = bvh.positions()
        assert positions.shape == (bvh.n_frames, len(bvh.joints), 3)


def check_corrupted(data: st.DataObject) -> None:
    case = data.draw(bvh_cases())
    content = case.text.encode()
    place = random.Random(data.draw(st.integers(0, 2**32 - 1)))
    for mutation in data.draw(st.lists(st.sampled_from(MUTATIONS), min_size=1, max_size=3)):
        content = mutate(content, mutation, place, data.draw)
    check_loads_or_names_the_file(content)


@FAST
@given(st.data())
def test_corrupted_files_load_or_raise_value_error_naming_the_file(data):
    check_corrupted(data)


@pytest.mark.slow
@SLOW
@given(st.data())
def test_corrupted_files_load_or_raise_value_error_naming_the_file_many(data):
    check_corrupted(data)


RANDOM_BYTES = st.one_of(
    st.binary(max_size=300),
    st.binary(max_size=300).map(lambda b: b"HIERARCHY\n" + b),
    st.binary(max_size=300).map(lambda b: b"\xef\xbb\xbfHIERARCHY\r\nROOT A\r\n{\r\n" + b),
)


@FAST
@given(RANDOM_BYTES)
def test_random_bytes_raise_value_error_naming_the_file(content):
    check_loads_or_names_the_file(content)


@pytest.mark.slow
@SLOW
@given(RANDOM_BYTES)
def test_random_bytes_raise_value_error_naming_the_file_many(content):
    check_loads_or_names_the_file(content)


def test_the_mutations_do_corrupt():
    """Guards the corruption tests against mutations that never break anything: each kind, applied to a
    fixed valid file at a fixed place, makes load_bvh raise."""
    text = (
        b"HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Zrotation Xrotation Yrotation\n"
        b"\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: 2\nFrame Time: 0.05\n1 2 3\n4 5 6\n"
    )

    class Fixed:  # stands in for the Random and for hypothesis's draw: hands out the given choices
        def __init__(self, *choices):
            self.choices = list(choices)

        def randrange(self, stop):
            return self.choices.pop(0)

        choice = draw = randrange

    def corrupt(mutation, *choices):
        fixed = Fixed(*choices)
        return mutate(text, mutation, fixed, fixed.draw)

    frame_1 = text.index(b"4 5")
    corrupted = {
        "delete line": corrupt("delete line", 3),  # the root's OFFSET
        "duplicate line": corrupt("duplicate line", 14),  # a frame line
        "truncate": corrupt("truncate", len(text) - 4),
        "replace number": corrupt("replace number", (frame_1, frame_1 + 1), "nan"),
        "drop brace": corrupt("drop brace", text.index(b"{")),
        "change Frames": corrupt("change Frames", "21"),
        "change Frame Time": corrupt("change Frame Time", "5e-324"),  # 1 / 5e-324 frames a second is inf
        "insert text": corrupt("insert text", 0, "abc "),
        "insert bytes": corrupt("insert bytes", text.index(b"1 2"), b"\xff\x00"),
    }
    assert sorted(corrupted) == sorted(MUTATIONS)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "good.bvh"
        path.write_bytes(text)
        assert load_bvh(path).motion.tolist() == [[1, 2, 3], [4, 5, 6]]
        for mutation, content in corrupted.items():
            path.write_bytes(content)
            with pytest.raises(ValueError, match=re.escape(str(path))):
                load_bvh(path)
            assert content != text, mutation
