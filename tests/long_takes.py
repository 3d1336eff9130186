"""A generated fixture: long paired takes (WAV + BVH), each the embedded corpus's utterances laid end to end
with a second of silence (and the last pose held) between them."""

import wave
from pathlib import Path

import numpy as np

from gesture_lit.data.bvh import Bvh, BvhJoint, load_bvh, save_bvh
from gesture_lit.data.synthetic import generate_corpus


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    with wave.open(str(path), "rb") as f:
        return np.frombuffer(f.readframes(f.getnframes()), dtype="<i2"), f.getframerate()


def write_wav(path: Path, samples: np.ndarray, rate: int) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with wave.open(str(path), "wb") as f:
        f.setnchannels(1)
        f.setsampwidth(2)
        f.setframerate(rate)
        f.writeframes(samples.astype("<i2").tobytes())


def write_long_takes(
    source: Path, n_takes: int = 2, per_take: int = 3, gap_s: float = 1.0, seed: int = 0, fps: float = 24
) -> list[tuple[np.ndarray, int, Bvh]]:
    """Generate `n_takes * per_take` utterances (2-3 s, BVH at `fps`) under `source` and return each take as
    (samples, sample rate, BVH): the utterances joined with `gap_s` of silence and the held last pose."""
    corpus = generate_corpus(
        source, n_train=n_takes * per_take, n_dev=0, n_test=0, seed=seed, min_duration_s=2.0,
        max_duration_s=3.0, motion_fps=(fps,), progress=False,
    )  # fmt: skip
    wavs = sorted((corpus / "speech").glob("*.wav"), key=lambda p: int(p.stem[5:]))
    takes = []
    for k in range(n_takes):
        samples, motions, rate, first = [], [], None, None
        for wav in wavs[k * per_take : (k + 1) * per_take]:
            audio, rate = read_wav(wav)
            bvh = load_bvh(corpus / "motion" / f"gesture{wav.stem[5:]}.bvh")
            first = first or bvh
            n_frames = int(round(len(audio) / rate * bvh.fps))  # motion as long as its speech
            motion = bvh.motion[:n_frames]
            samples += [audio, np.zeros(int(gap_s * rate), dtype="<i2")]
            motions += [motion, np.repeat(motion[-1:], int(round(gap_s * bvh.fps)), axis=0)]
        takes.append(
            (np.concatenate(samples), rate, Bvh(first.joints, first.frame_time, np.concatenate(motions)))
        )
    return takes


def flat_folder(root: Path, takes, names=("take_a", "take_b")) -> Path:
    """`root/<name>.wav` + `root/<name>.bvh` for each take."""
    for name, (samples, rate, bvh) in zip(names, takes):
        write_wav(root / f"{name}.wav", samples, rate)
        save_bvh(root / f"{name}.bvh", bvh)
    return root


def with_node_names(folder: Path, target: Path, map_name: str) -> Path:
    """A copy of `folder`'s WAV and BVH files under `target` whose BVH nodes carry the names that the skeleton
    map `map_name` (conf/skeletons.yaml) gives the paper's joints (End Sites keep `<parent>_End`)."""
    import re
    import shutil

    from omegaconf import OmegaConf

    maps = OmegaConf.to_container(OmegaConf.load(Path(__file__).parents[1] / "conf" / "skeletons.yaml"))
    renames = {paper: name for paper, name in maps[map_name].items() if not name.endswith("_End")}
    target.mkdir(parents=True, exist_ok=True)
    for path in sorted(folder.iterdir()):
        if path.suffix == ".bvh":
            text = re.sub(
                r"\b(ROOT|JOINT) (\w+)", lambda m: f"{m[1]} {renames.get(m[2], m[2])}", path.read_text()
            )
            (target / path.name).write_text(text)
        elif path.suffix == ".wav":
            shutil.copy(path, target / path.name)
    return target


def on_skeleton(bvh: Bvh, names: dict[str, str]) -> Bvh:
    """`bvh` with the node names that `names` gives the paper's joints (a skeleton map of conf/skeletons.yaml).
    Where the map names a joint for the head's End Site (ZEGGS's `HeadEnd`, GENEA 2022's `b_head_null`), that
    node becomes a joint with three zero rotation channels and an End Site of its own, as in those skeletons;
    the positions of every paper joint stay the same."""
    new_index: dict[int, int] = {}  # node index in bvh -> in the result
    joints, columns, start = [], [], 0
    for k, joint in enumerate(bvh.joints):
        block = bvh.motion[:, start : start + len(joint.channels)]
        start += len(joint.channels)
        parent = new_index[joint.parent] if joint.parent >= 0 else -1
        name = names.get(joint.name, joint.name)
        new_index[k] = len(joints)
        if joint.end_site and joint.name in names and not name.endswith("_End"):
            joints.append(BvhJoint(name, parent, joint.offset, ["Zrotation", "Xrotation", "Yrotation"]))
            joints.append(BvhJoint(f"{name}_End", new_index[k], np.zeros(3), [], True))
            columns.append(np.zeros((bvh.n_frames, 3)))
        else:
            joints.append(BvhJoint(name, parent, joint.offset, list(joint.channels), joint.end_site))
            columns.append(block)
    return Bvh(joints, bvh.frame_time, np.concatenate(columns, axis=1))
