"""Atomic writes: the file appears whole or not at all, with the mode any new file gets (the umask's)."""

import os
import stat

import pytest

from gesture_lit.infra.atomic import atomic_open, write_json_atomic


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_written_files_get_the_umask_mode(tmp_path, mask):
    old = os.umask(mask)
    try:
        path = tmp_path / "metrics.json"
        write_json_atomic(path, {"status": "ok"})
        plain = tmp_path / "plain.txt"
        plain.write_text("x")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode) == 0o666 & ~mask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_open(path) as handle:
            handle.write("new, half")
            raise RuntimeError("killed")
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]


def disk_full_after(nbytes: int):
    """A torch.save that writes `nbytes` of the file, then fails as a full disk does."""
    import errno

    def save(obj, f, *args, **kwargs):
        f.write(b"\0" * nbytes)
        raise OSError(errno.ENOSPC, "No space left on device")

    return save


def trainer_checkpoint_io(tmp_path):
    """The checkpoint writer of the Trainer that train.py builds."""
    from conftest import compose_config
    from hydra.utils import instantiate

    cfg = compose_config(["experiment=tiny"], tmp_path, tmp_path / "cache")
    trainer = instantiate(cfg.trainer, logger=False, default_root_dir=str(tmp_path))
    return trainer.strategy.checkpoint_io


def test_trainer_checkpoints_are_renamed_from_a_temporary_in_their_own_folder(tmp_path, monkeypatch):
    """A temporary elsewhere (Lightning's own save: the system temp folder, then shutil.move) is a copy
    across filesystems, and a copy can stop halfway under the final name."""
    renames = []
    real_replace, real_rename = os.replace, os.rename
    monkeypatch.setattr(os, "replace", lambda a, b: (renames.append((a, b)), real_replace(a, b))[1])
    monkeypatch.setattr(os, "rename", lambda a, b: (renames.append((a, b)), real_rename(a, b))[1])
    target = tmp_path / "checkpoints" / "best.ckpt"
    trainer_checkpoint_io(tmp_path).save_checkpoint({"state_dict": {}, "global_step": 3}, target)
    assert [os.path.dirname(source) for source, _ in renames] == [str(target.parent)]
    assert sorted(p.name for p in target.parent.iterdir()) == ["best.ckpt"]
    import torch

    assert torch.load(target, weights_only=True)["global_step"] == 3


def test_a_checkpoint_write_that_fails_midway_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    import torch

    io = trainer_checkpoint_io(tmp_path)
    folder = tmp_path / "checkpoints"
    io.save_checkpoint({"state_dict": {}, "global_step": 1}, folder / "last.ckpt")
    monkeypatch.setattr(torch, "save", disk_full_after(49152))
    with pytest.raises(OSError, match="No space left"):
        io.save_checkpoint({"state_dict": {}, "global_step": 2}, folder / "last.ckpt")
    with pytest.raises(OSError, match="No space left"):
        io.save_checkpoint({"state_dict": {}, "global_step": 2}, folder / "best.ckpt")
    monkeypatch.undo()
    assert sorted(p.name for p in folder.iterdir()) == ["last.ckpt"]  # no best.ckpt, no temporary
    assert torch.load(folder / "last.ckpt", weights_only=True)["global_step"] == 1


def test_a_copy_that_fails_midway_leaves_no_file(tmp_path, monkeypatch):
    import errno
    import shutil

    from gesture_lit.infra.atomic import copy_file_atomic

    source = tmp_path / "last.ckpt"
    source.write_bytes(b"x" * 100_000)
    store = tmp_path / "store"

    def copy_half(reader, writer, length=0):
        writer.write(reader.read(50_000))
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(shutil, "copyfileobj", copy_half)
    with pytest.raises(OSError):
        copy_file_atomic(source, store / "model.ckpt")
    monkeypatch.undo()
    assert list(store.iterdir()) == []
    copy_file_atomic(source, store / "model.ckpt")
    assert (store / "model.ckpt").read_bytes() == source.read_bytes()
