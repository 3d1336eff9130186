"""Atomic file writes: a temporary file in the target's folder, flushed to disk, then renamed over the target.

A reader (or a later run after a kill) sees the old file or the complete new one, never half of one. The
temporary's name holds the writer's process id, `.<name>.<pid>.<random>.tmp[.<suffix>]`, so a later run can
tell the leftover of a killed writer from a write in progress (`remove_stale_temporaries`).
`file_lock` makes processes that would build the same thing (a corpus, a trained model) take turns.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

# The temporaries of `atomic_open` and of the video writer (`gesture_lit.workflows.render`): the target's name, the
# writer's process id, a random part, then .tmp and, for a video, the target's suffix.
TEMPORARY_NAME = re.compile(r"\.(?P<name>.+)\.(?P<pid>\d+)\.\w+\.tmp(\.\w+)?")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w"):
    """Open a temporary sibling of `path` for writing ("w" or "wb"); on success it replaces `path`, on an
    exception it is removed and `path` is untouched (an OSError that names no file then names `path`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it 0600; the file gets the mode any new file would
    try:
        with os.fdopen(fd, mode) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException as error:
        Path(tmp).unlink(missing_ok=True)
        # A failed write (a full disk) names no file, and torch's zip writer hides it behind a RuntimeError
        # of its own: an OSError naming the target instead.
        failed = error.__context__ if isinstance(error, RuntimeError) else error
        if isinstance(failed, OSError) and failed.filename is None:
            raise OSError(failed.errno, failed.strerror, str(path)) from error
        raise
    _fsync_folder(path.parent)


def process_alive(pid: int) -> bool:
    """Whether a process with this id runs on this machine (possibly another user's)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporaries in `folder` (`TEMPORARY_NAME`) whose writer is no longer running: what a kill -9
    left (an orphaned ffmpeg may even have finished writing one). Returns the files removed."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    removed = []
    for path in sorted(folder.iterdir()):
        match = TEMPORARY_NAME.fullmatch(path.name)
        if match and path.is_file() and not process_alive(int(match["pid"])):
            path.unlink(missing_ok=True)
            removed.append(path)
    return removed


def _fsync_folder(folder: Path) -> None:
    """Make a rename in `folder` durable (a no-op where folders cannot be opened for it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def copy_file_atomic(source: str | os.PathLike, target: str | os.PathLike) -> None:
    """Copy `source` to `target` through a temporary sibling of `target` (same folder, hence same
    filesystem): `target` is the old file or the whole copy, never part of one."""
    with open(source, "rb") as reader, atomic_open(target, "wb") as writer:
        shutil.copyfileobj(reader, writer, 1 << 20)


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    with atomic_open(path, "w") as handle:
        handle.write(text)


def write_json_atomic(path: str | os.PathLike, data: dict) -> None:
    with atomic_open(path, "w") as handle:
        json.dump(data, handle, indent=2, sort_keys=True)
        handle.write("\n")


@contextlib.contextmanager
def file_lock(path: str | os.PathLike):
    """An exclusive lock on the file `path` (created, with its folder, where missing) held while the block
    runs; other processes wait for it. An advisory `flock`: the kernel releases it when the holder exits,
    however it ends, so a killed process never leaves a stale lock. Across machines it excludes only on a
    filesystem whose locks are coherent between them (README, "Sweeps on a cluster")."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
