"""Long takes cut into utterances (gesture_lit/data/segment.py, data.segment): at pauses, into fixed
lengths, by take."""

import json

import numpy as np
import pytest
from conftest import REPO_ROOT, run_train_script
from long_takes import flat_folder, with_node_names, write_long_takes
from omegaconf import OmegaConf

from gesture_lit.data.corpus import FolderCorpus
from gesture_lit.data.datamodule import GestureDataModule
from gesture_lit.data.segment import fixed_bounds, merge_short, pause_bounds

MAPS = OmegaConf.to_container(OmegaConf.load(REPO_ROOT / "conf" / "skeletons.yaml"))


def energy_of(db: np.ndarray) -> np.ndarray:
    return np.maximum(np.log(db) - 3.0, 0.0)


def test_pauses_are_cut_in_their_middle_and_short_pieces_merged():
    fps = 20
    loud, quiet = np.full(60, 70.0), np.full(20, 30.0)  # 3 s of speech, 1 s pauses
    db = np.concatenate([quiet, loud, quiet, loud, quiet[:4], loud[:10], quiet, loud, quiet])
    bounds = pause_bounds(energy_of(db), fps, min_pause_s=0.5, min_utterance_s=2.0, silence_db=25.0)
    # the leading and trailing silence stay attached; the 0.2 s gap is no pause; the 0.5 s piece after it
    # is part of the utterance before the next 1 s pause
    assert bounds[0][0] == 0 and bounds[-1][1] == len(db)
    assert [b for _, b in bounds[:-1]] == [20 + 60 + 10, 20 + 60 + 20 + 60 + 4 + 10 + 10]
    assert all(b - a >= 40 for a, b in bounds)
    assert pause_bounds(energy_of(loud), fps, 0.5, 2.0, 25.0) == [(0, 60)]  # no pause: one utterance


def test_fixed_pieces_and_merging():
    assert fixed_bounds(230, 20, length_s=5.0, min_utterance_s=2.0) == [(0, 100), (100, 230)]
    assert fixed_bounds(260, 20, length_s=5.0, min_utterance_s=2.0) == [(0, 100), (100, 200), (200, 260)]
    assert merge_short([(0, 5), (5, 10), (10, 50)], 20) == [(0, 50)]
    assert merge_short([(0, 5)], 20) == [(0, 5)]  # a short take stays whole


@pytest.fixture(scope="module")
def long_take_folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("long")
    return flat_folder(root / "corpus", write_long_takes(root / "source"))


@pytest.mark.parametrize("segment", ["pauses", "fixed"])
def test_takes_are_cut_after_the_split_so_a_takes_pieces_stay_in_one_split(
    long_take_folder, tmp_path, segment
):
    module = GestureDataModule(
        FolderCorpus(long_take_folder), tmp_path / "cache", skeleton="auto", skeleton_maps=MAPS,
        segment=segment, segment_length_s=4.0, progress=False,
    )  # fmt: skip
    module.prepare_data()
    module.setup()
    takes = {
        split: {s["take"] for s in module.segments if s["split"] == split} for split in ("train", "test")
    }
    assert len(takes["train"]) == len(takes["test"]) == 1 and not takes["train"] & takes["test"]
    # two takes: none is left for dev, which is the last piece of the training take
    (dev,) = [s for s in module.segments if s["split"] == "dev"]
    assert dev["take"] in takes["train"]
    train = sorted((s for s in module.segments if s["split"] == "train"), key=lambda s: s["start_frame"])
    assert train[-1]["end_frame"] == dev["start_frame"]
    # the pieces of a take tile it, and each is at least segment_min_utterance_s long
    for take in takes["train"] | takes["test"]:
        pieces = sorted((s for s in module.segments if s["take"] == take), key=lambda s: s["start_frame"])
        assert pieces[0]["start_frame"] == 0
        assert all(a["end_frame"] == b["start_frame"] for a, b in zip(pieces, pieces[1:]))
        assert all(p["end_s"] - p["start_s"] >= 2.0 for p in pieces)
    if segment == "pauses":  # three 2-3 s utterances with 1 s gaps per take: cut at each gap
        assert len(module.segments) == 6
    names = [u.name for u in module.splits.test]
    assert len(names) == len(module.datasets["test"]) and all("@" in n for n in names)
    lengths = [len(item["motion"]) for item in module.features["test"]]
    assert [p["end_frame"] - p["start_frame"] for p in module.segments if p["split"] == "test"] == lengths


@pytest.mark.slow
def test_train_py_trains_and_evaluates_on_two_long_takes(long_take_folder, tmp_path):
    """The issue's "done when": data=folder data.skeleton=auto data.segment=pauses on two long takes, here
    of a skeleton with Blender rigify's node names: evaluation finds the wrists, shoulders and FGD's bones by
    the paper's joint each column plays, not by the node's name."""
    folder = with_node_names(long_take_folder, tmp_path / "rigify", "rigify")
    arguments = ["data=folder", f"data.corpus.root={folder}", "data.skeleton=auto"]
    arguments += ["data.segment=pauses", "experiment=tiny", f"paths.log_dir={tmp_path / 'log'}"]
    result = run_train_script([*arguments, f"paths.cache_dir={tmp_path / 'cache'}"], timeout=600)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    (metrics_path,) = (tmp_path / "log").rglob("metrics.json")
    metrics = json.loads(metrics_path.read_text())
    assert metrics["status"] == "ok", metrics.get("problems")
    assert np.isfinite(metrics["test"]["kde_mean"]) and metrics["test"]["n_sequences"] == 3  # one take's 3
    assert metrics["test"]["motion"]["hellinger"].keys() == {"all", "shoulders", "wrists"}
    assert np.isfinite(metrics["test"]["gesture_metrics"]["fgd"])
    config = (metrics_path.parent / ".hydra" / "config.yaml").read_text()
    assert "spine.001" in config  # the rigify map was chosen, and its names are the run's data.joints
    segments = json.loads((metrics_path.parent / "segments.json").read_text())
    assert {s["split"] for s in segments} == {"train", "dev", "test"} and len(segments) == 6


def test_speech_without_pauses_is_cut_at_its_quietest_moments_below_the_longest_length():
    fps = 20
    db = np.full(60 * fps, 70.0)  # a minute of speech without a pause
    dips = [12 * fps, 26 * fps, 41 * fps]
    for frame in dips:  # softer moments, far from the 25 dB below the loud level that a pause needs
        db[frame - 3 : frame + 3] = 58.0
    energy = energy_of(db)
    assert pause_bounds(energy, fps, 0.5, 2.0, 25.0) == [(0, len(db))]  # no limit: one minute-long piece
    bounds = pause_bounds(energy, fps, 0.5, 2.0, 25.0, max_utterance_s=15.0)
    assert bounds[0][0] == 0 and bounds[-1][1] == len(db)
    assert all(a[1] == b[0] for a, b in zip(bounds, bounds[1:]))
    assert all(2 * fps <= end - start <= 15 * fps for start, end in bounds)
    cuts = [end for _, end in bounds[:-1]]
    assert all(any(abs(cut - dip) <= 2 for cut in cuts) for dip in dips)  # cut in every dip
    assert len(cuts) == 4  # and once more, mid-way in the 19 s after the last dip (not in 2 s steps)
    with pytest.raises(ValueError, match="segment_max_utterance_s"):
        GestureDataModule(
            FolderCorpus(REPO_ROOT), REPO_ROOT / "nowhere", skeleton="auto", segment="pauses",
            segment_max_utterance_s=3.0,
        )  # fmt: skip
