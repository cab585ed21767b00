"""argparse types for every number, seed and output path the CLI takes: a bad value is
one line naming the argument and what was expected (argparse adds the argument's name),
before anything runs. Bounds come from ``sim.limits``."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

from sim import limits


def real(low: float, high: float, low_open: bool = False) -> Callable[[str], float]:
    """A finite number in [low, high] (or (low, high] with ``low_open``)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        inside = (low < value if low_open else low <= value) and value <= high
        if not math.isfinite(value) or not inside:
            raise argparse.ArgumentTypeError(f"expected a number in {'(' if low_open else '['}{low:g}, {high:g}], "
                                             f"got {text!r}")
        return value
    return parse


def integer(low: int, high: int) -> Callable[[str], int]:
    """A whole number in [low, high]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number in [{low}, {high}], got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected a whole number in [{low}, {high}], got {text!r}")
        return value
    return parse


def seeds(text: str) -> tuple[int, ...]:
    """``3,7``: distinct dataset seeds (replicates), each within ``sim.limits.SEED``."""
    low, high = limits.SEED
    try:
        values = tuple(int(part) for part in text.split(","))
    except ValueError:
        values = ()
    if not values or any(not low <= s <= high for s in values) or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"expected distinct comma-separated seeds in [{low}, {high}] "
                                         f"such as 3,7, got {text!r}")
    return values


def point(text: str) -> tuple[float, float]:
    """``X,Y``: two finite numbers, metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected finite X,Y in metres, got {text!r}")
    return x, y


def _writable_parent(path: Path) -> None:
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise argparse.ArgumentTypeError(f"{path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{path}: {parent} is not writable")


def out_file(*suffixes: str) -> Callable[[str], str]:
    """A file to write: one of ``suffixes``, not a folder, under a writable folder."""
    def parse(text: str) -> str:
        path = Path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(f"{text}: expected a {' or '.join(suffixes)} file name")
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: a folder, expected a {' or '.join(suffixes)} file")
        _writable_parent(path)
        return text
    return parse


def out_folder(text: str) -> str:
    """A folder to write into (made if missing): not a file, under a writable folder."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: a file, expected a folder")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise argparse.ArgumentTypeError(f"{text}: not writable")
    else:
        _writable_parent(path)
    return text


def out_prefix(text: str) -> str:
    """A file-name prefix (``PREFIX.csv``, ``PREFIX.png``) under a writable folder."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: a folder, expected a file-name prefix")
    _writable_parent(path)
    return text
