"""One run at a time per output folder: an exclusive lock that names its holder.

``with output_lock(folder, "cotbench generate"):`` takes ``<folder>/.cotbench.lock`` with
``fcntl.flock``; a second run into the same folder is refused at once, in one line
naming the holder's command and pid. The kernel releases the lock when its holder exits,
however it exits, so a lock left by a killed run is never in force: the next run takes
it (and overwrites the holder it names).
"""

from __future__ import annotations

import fcntl
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

LOCK_FILE = ".cotbench.lock"


class FolderBusy(RuntimeError):
    """Another run holds the output folder."""


@contextmanager
def output_lock(folder: str | Path, command: str) -> Iterator[None]:
    """Hold ``folder`` (created if missing) for this process while the block runs."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderBusy(f"{folder}: in use by another run ({_holder(fd)}); wait for it to end, "
                             "or give another output folder") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps({"pid": os.getpid(), "command": command}).encode(), 0)
        try:
            yield
        finally:
            os.ftruncate(fd, 0)
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _holder(fd: int) -> str:
    try:
        held = json.loads(os.pread(fd, 4096, 0) or b"{}")
        return f"{held['command']}, pid {held['pid']}"
    except (ValueError, KeyError, TypeError):
        return "a run that has not said who it is yet"
