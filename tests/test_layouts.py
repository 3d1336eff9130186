"""The public corpora's layouts as data= options over FolderCorpus (conf/data/genea2020.yaml, genea2022.yaml,
beat.yaml, zeggs.yaml): tiny generated folders in each layout, each file's frame rate checked, and long takes
in each layout, frame rate and skeleton read end to end."""

from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT, compose_config
from hydra.utils import instantiate
from long_takes import on_skeleton, write_long_takes, write_wav
from omegaconf import OmegaConf

from gesture_lit.data.bvh import Bvh, BvhJoint, read_frame_rate, save_bvh

LAYOUTS = {  # option: (speech path, motion path, frame rate) of a take named <name>
    "genea2020": ("Audio/{name}.wav", "Motion/{name}.bvh", 60),
    "genea2022": ("wav/{name}.wav", "bvh/{name}.bvh", 30),
    "beat": ("{speaker}/{name}.wav", "{speaker}/{name}.bvh", 120),
    "zeggs": ("{name}.wav", "{name}.bvh", 60),
}


def write_bvh(path: Path, fps: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    joints = [BvhJoint("Hips", -1, np.zeros(3), ["Zrotation", "Xrotation", "Yrotation"])]
    save_bvh(path, Bvh(joints, 1.0 / fps, np.zeros((3, 3))))


def layout_folder(root: Path, option: str, n_takes: int = 5, fps: float | None = None) -> Path:
    speech, motion, rate = LAYOUTS[option]
    for k in range(n_takes):
        fields = {"name": f"{k + 1}_speaker{k % 2}_take{k}", "speaker": str(k % 2 + 1)}
        (root / speech.format(**fields)).parent.mkdir(parents=True, exist_ok=True)
        (root / speech.format(**fields)).write_bytes(b"")  # listing reads no audio
        write_bvh(root / motion.format(**fields), fps or rate)
    return root


def corpus_of(option: str, root: Path, tmp_path: Path):
    cfg = compose_config([f"data={option}", f"data.corpus.root={root}"], tmp_path, tmp_path / "cache")
    return cfg, instantiate(cfg.data.corpus)


@pytest.mark.parametrize("option", list(LAYOUTS))
def test_each_layout_pairs_its_files_and_splits_by_take(option, tmp_path):
    root = layout_folder(tmp_path / option, option)
    cfg, corpus = corpus_of(option, root, tmp_path)
    splits = corpus.splits()
    assert (len(splits.train), len(splits.dev), len(splits.test)) == (3, 1, 1) and not splits.skipped
    for utterance in splits.train + splits.dev + splits.test:
        assert utterance.wav.stem == utterance.bvh.stem and utterance.wav.suffix == ".wav"
        assert read_frame_rate(utterance.bvh) == pytest.approx(LAYOUTS[option][2])
    assert cfg.data.segment == "pauses" and cfg.data.skeleton in cfg.data.skeleton_maps
    assert cfg.data.fps == 20.0  # every corpus is resampled to the model's rate


@pytest.mark.parametrize("option", list(LAYOUTS))
def test_a_file_at_another_frame_rate_is_an_error_naming_it(option, tmp_path):
    root = layout_folder(tmp_path / option, option)
    wrong = root / LAYOUTS[option][1].format(name="extra", speaker="1")
    write_bvh(wrong, 25.0)
    (root / LAYOUTS[option][0].format(name="extra", speaker="1")).write_bytes(b"")
    _, corpus = corpus_of(option, root, tmp_path)
    with pytest.raises(ValueError, match=rf"{wrong}: 25 fps, but this corpus's motion is"):
        corpus.splits()


def test_a_missing_layout_folder_is_named(tmp_path):
    (tmp_path / "Audio").mkdir()
    _, corpus = corpus_of("genea2020", tmp_path, tmp_path)
    with pytest.raises(FileNotFoundError, match=f"motion folder not found: {tmp_path / 'Motion'}"):
        corpus.splits()


def prepared(overrides: list[str], tmp_path: Path):
    """The data module `python train.py <overrides>` would build, prepared and set up."""
    from gesture_lit.workflows.training import build_datamodule

    return build_datamodule(compose_config(["data.progress=false", *overrides], tmp_path, tmp_path / "cache"))


def features_by_name(module) -> dict[str, dict]:
    return {
        utterance.name: item
        for split in ("train", "dev", "test")
        for utterance, item in zip(getattr(module.splits, split), module.features[split], strict=True)
    }


@pytest.mark.parametrize("option", list(LAYOUTS))
def test_long_takes_in_each_layout_on_its_skeleton_read_as_the_same_takes_with_the_papers_names(
    option, tmp_path
):
    """End to end through each layout's config: three long takes written in its folders, at its frame rate, on
    its skeleton's node names (the head's end a joint where that skeleton has one), cut at pauses, give the
    same utterances, paper-joint positions and speech features as the same takes with the paper's names in
    a flat folder (data=folder)."""
    speech, motion, rate = LAYOUTS[option]
    skeleton = OmegaConf.load(REPO_ROOT / "conf" / "data" / f"{option}.yaml").skeleton
    names = OmegaConf.to_container(OmegaConf.load(REPO_ROOT / "conf" / "skeletons.yaml"))[skeleton]
    takes = write_long_takes(tmp_path / "source", n_takes=3, per_take=2, fps=rate)
    root, flat = tmp_path / option, tmp_path / "flat"
    for k, (samples, sample_rate, bvh) in enumerate(takes):
        fields = {"name": f"{k + 1}_speaker{k % 2}_take{k}", "speaker": str(k % 2 + 1)}
        write_wav(root / speech.format(**fields), samples, sample_rate)
        write_wav(flat / f"{fields['name']}.wav", samples, sample_rate)
        (root / motion.format(**fields)).parent.mkdir(parents=True, exist_ok=True)
        save_bvh(root / motion.format(**fields), on_skeleton(bvh, names))
        save_bvh(flat / f"{fields['name']}.bvh", bvh)
    if option in ("zeggs", "genea2022"):  # the head's end is a joint there
        assert (
            f"JOINT {names['Head_End']}"
            in (root / motion.format(name="1_speaker0_take0", speaker="1")).read_text()
        )

    layout = prepared([f"data={option}", f"data.corpus.root={root}"], tmp_path / "a")
    paper = prepared(
        ["data=folder", f"data.corpus.root={flat}", f"data.corpus.motion_fps={rate}", "data.segment=pauses"],
        tmp_path / "b",
    )
    assert list(layout.settings.joints) == [names[j] for j in paper.settings.joints]
    ours, theirs = features_by_name(layout), features_by_name(paper)
    assert len(ours) >= 6 and ours.keys() == theirs.keys()  # two utterances a take, cut at the pauses
    for name, item in ours.items():
        np.testing.assert_allclose(item["motion"], theirs[name]["motion"], atol=1e-3)
        np.testing.assert_array_equal(item["speech"], theirs[name]["speech"])
