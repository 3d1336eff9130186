"""Corpus listing and splits (no feature extraction)."""

from pathlib import Path

import pytest

from gesture_lit.data.corpus import FolderCorpus, TakeuchiCorpus


def touch(path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"")


def takeuchi_folder(root: Path, ids, motion_only=(), speech_only=()) -> Path:
    for i in ids:
        touch(root / "speech" / f"audio{i}.wav")
        touch(root / "motion" / f"gesture{i}.bvh")
    for i in motion_only:
        touch(root / "motion" / f"gesture{i}.bvh")
    for i in speech_only:
        touch(root / "speech" / f"audio{i}.wav")
    return root


def test_takeuchi_split_follows_the_paper_ids(tmp_path):
    ids = [19, 20, 21, 500, 1091, 1092, 1093, 1094, 1181, 1182, 1183]
    splits = TakeuchiCorpus(takeuchi_folder(tmp_path, ids)).splits()
    assert [u.name for u in splits.train] == ["20", "21", "500", "1091"]
    assert [u.name for u in splits.test] == ["1092", "1094", "1182"]
    assert [u.name for u in splits.dev] == ["1093", "1181"]
    assert splits.test[0].wav == tmp_path / "speech" / "audio1092.wav"
    assert splits.test[0].bvh == tmp_path / "motion" / "gesture1092.bvh"
    # 19 and 1183 are outside every range: reported, not used
    assert any("id 19" in line for line in splits.skipped)
    assert any("id 1183" in line for line in splits.skipped)


def test_takeuchi_full_ranges():
    from gesture_lit.data.corpus import DEV_IDS, TEST_IDS, TRAIN_IDS

    assert (TRAIN_IDS[0], TRAIN_IDS[-1], len(TRAIN_IDS)) == (20, 1091, 1072)
    assert (TEST_IDS[0], TEST_IDS[-1], len(TEST_IDS)) == (1092, 1182, 46)
    assert (DEV_IDS[0], DEV_IDS[-1], len(DEV_IDS)) == (1093, 1181, 45)


def test_takeuchi_missing_partners_are_skipped_and_reported(tmp_path):
    root = takeuchi_folder(tmp_path, [20, 1092, 1093], motion_only=[21], speech_only=[22])
    splits = TakeuchiCorpus(root).splits()
    assert [u.name for u in splits.train] == ["20"]
    assert any("gesture21.bvh has no speech file" in line for line in splits.skipped)
    assert any("audio22.wav has no motion file" in line for line in splits.skipped)


def test_takeuchi_errors_name_the_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        TakeuchiCorpus(tmp_path / "nowhere").splits()
    takeuchi_folder(tmp_path, [20, 21])
    with pytest.raises(ValueError, match="empty split"):
        TakeuchiCorpus(tmp_path).splits()


def test_folder_corpus_seeded_ratio_split_and_unpaired_files(tmp_path):
    for i in range(20):
        touch(tmp_path / f"s{i // 10}" / f"take{i:02d}.wav")
        touch(tmp_path / f"s{i // 10}" / f"take{i:02d}.bvh")
    touch(tmp_path / "lonely.wav")
    touch(tmp_path / "orphan.bvh")
    a = FolderCorpus(tmp_path, dev_ratio=0.1, test_ratio=0.2, seed=3).splits()
    b = FolderCorpus(tmp_path, dev_ratio=0.1, test_ratio=0.2, seed=3).splits()
    c = FolderCorpus(tmp_path, dev_ratio=0.1, test_ratio=0.2, seed=4).splits()
    assert (len(a.train), len(a.dev), len(a.test)) == (14, 2, 4)
    assert a.test == b.test and a.test != c.test
    names = {u.name for split in (a.train, a.dev, a.test) for u in split}
    assert len(names) == 20
    assert any("lonely.wav" in line for line in a.skipped) and any("orphan.bvh" in line for line in a.skipped)


def test_folder_corpus_list_files(tmp_path):
    for name in ["a", "b", "c", "d"]:
        touch(tmp_path / f"{name}.wav")
        touch(tmp_path / f"{name}.bvh")
    test_list = tmp_path / "test.txt"
    test_list.write_text("# held out\nc\n")
    splits = FolderCorpus(tmp_path, test_list=test_list, dev_ratio=0.0).splits()
    assert [u.name for u in splits.test] == ["c"]
    assert [u.name for u in splits.train] == ["a", "b", "d"]
    test_list.write_text("zzz\n")
    with pytest.raises(ValueError, match="test.txt"):
        FolderCorpus(tmp_path, test_list=test_list).splits()


def test_folder_corpus_ratios_give_a_small_folder_a_test_split(tmp_path):
    """round(0.1 * 2) is 0: two takes still give one to train and one to test (none is left for dev)."""
    for name in ["take1", "take2"]:
        touch(tmp_path / f"{name}.wav")
        touch(tmp_path / f"{name}.bvh")
    splits = FolderCorpus(tmp_path).splits()
    assert (len(splits.train), len(splits.dev), len(splits.test)) == (1, 0, 1)
    for name in ["take3", "take4", "take5"]:
        touch(tmp_path / f"{name}.wav")
        touch(tmp_path / f"{name}.bvh")
    splits = FolderCorpus(tmp_path).splits()
    assert (len(splits.train), len(splits.dev), len(splits.test)) == (3, 1, 1)
    assert len(FolderCorpus(tmp_path, dev_ratio=0.0, test_ratio=0.0).splits().train) == 5


def test_the_embedded_corpus_is_generated_under_a_lock(tmp_path, monkeypatch):
    """Parallel sweep jobs on a fresh cache take turns: the corpus is built while its lock is held, so a second
    job waits and then finds it complete instead of moving its own copy over the one the first job reads."""
    import fcntl

    from gesture_lit.data.corpus import SyntheticCorpus

    corpus = SyntheticCorpus(tmp_path / "synthetic", n_train=1, n_dev=1, n_test=1)
    lock = corpus.root.parent / f"{corpus.root.name}.lock"
    held = []

    def generate(root, **options):
        with open(lock, "a") as other:  # another open file: flock conflicts with the holder's
            try:
                fcntl.flock(other, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                held.append(True)
            else:
                held.append(False)
                fcntl.flock(other, fcntl.LOCK_UN)
        takeuchi_folder(Path(root), [20, 1092, 1093])
        return Path(root)

    import gesture_lit.data.corpus as corpus_module

    monkeypatch.setattr(corpus_module, "generate_corpus", generate)  # where SyntheticCorpus looks it up
    splits = corpus.splits()
    assert held == [True]
    assert [len(splits.train), len(splits.dev), len(splits.test)] == [1, 1, 1]
    with open(lock, "a") as after:  # released once the corpus is there
        fcntl.flock(after, fcntl.LOCK_EX | fcntl.LOCK_NB)
