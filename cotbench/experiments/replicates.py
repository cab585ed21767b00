"""Replicates: a recipe run again under other dataset seeds, each in a folder of its own.

Replicate ``s`` of a recipe is the recipe with ``[dataset] seed = s``; every seed stream
follows from it (the terrain draws, the walks, the sensor noise, and the benchmark's
sampling and learners' seeds), so replicate 0 of a bundled recipe is that recipe as
written. A replicated run keeps replicate ``s`` in ``<root>/seed-<s>/``, laid out as a
run of one seed; the statistics over them are :mod:`cotbench.experiments.verdicts`.
"""

from __future__ import annotations

import re
from pathlib import Path

_FOLDER = re.compile(r"seed-(\d+)")
REPLICATES = (1, 1000)  # replicate datasets of one run (a full thesis replicate is ~25 min on 2 cores)


def folder(root: str | Path, seed: int) -> Path:
    """Where replicate ``seed`` of a replicated run at ``root`` lives."""
    return Path(root) / f"seed-{seed}"


def seeds_in(root: str | Path) -> tuple[int, ...]:
    """The replicates held under ``root`` (its ``seed-<s>`` folders), in seed order."""
    root = Path(root)
    found = (_FOLDER.fullmatch(p.name) for p in root.iterdir()) if root.is_dir() else ()
    return tuple(sorted(int(m.group(1)) for m in found if m and folder(root, int(m.group(1))).is_dir()))


def chosen(replicates: int | None, seeds: tuple[int, ...] | None) -> tuple[int, ...] | None:
    """The seeds a command runs: ``seeds`` as given, else ``0 .. replicates - 1``, else
    None (one run of the recipe's own seed, in the folder itself)."""
    if seeds is not None:
        return tuple(sorted(set(seeds)))
    return tuple(range(replicates)) if replicates is not None else None
