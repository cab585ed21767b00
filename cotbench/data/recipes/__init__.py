"""The recipes and courses that ship with cotbench (package data, so an installed wheel
runs them from any directory): ``quick``, ``thesis-lab``, ``exploration``,
``reproduce-quick``; courses ``thesis-track`` and ``patches`` in ``courses/``.

:func:`resolve` turns what a user typed into a file: an existing path as it is, else a
bundled name (with or without ``.toml``), else the path unchanged (whose reader then
says it is missing).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def folder() -> Path:
    return Path(str(resources.files(__name__)))


def names(kind: str = "recipe") -> list[str]:
    """Bundled recipe (or, with ``kind="course"``, course) names."""
    where = folder() / ("courses" if kind == "course" else "")
    return sorted(p.stem for p in where.glob("*.toml"))


def resolve(text: str | Path, kind: str = "recipe") -> Path:
    path = Path(text)
    if path.exists() or path.parent != Path("."):
        return path
    bundled = folder() / ("courses" if kind == "course" else "") / f"{path.stem}.toml"
    return bundled if path.suffix in ("", ".toml") and bundled.is_file() else path
