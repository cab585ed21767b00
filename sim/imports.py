"""Objects named by an import path ``package.module:attr`` or by an entry point: the way
plug-ins come in (terrains here; learners and features in ``cotbench.plugins``)."""

from __future__ import annotations

import importlib
import importlib.metadata
from typing import Any


class ImportFailure(ValueError):
    """An import path or entry point that names nothing usable (one line, naming it)."""


def import_attr(path: str) -> Any:
    """The object at ``package.module:attr`` (``attr`` may be dotted)."""
    module_name, _, attr = path.partition(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001  a plug-in's import can fail in any way
        raise ImportFailure(f"{path!r}: cannot import {module_name}: {type(exc).__name__}: {exc}") from None
    try:
        obj = module
        for part in attr.split("."):
            obj = getattr(obj, part)
    except AttributeError:
        raise ImportFailure(f"{path!r}: module {module_name} has no attribute {attr!r}") from None
    return obj


def _entry_point(group: str, name: str) -> importlib.metadata.EntryPoint | None:
    matches = [ep for ep in importlib.metadata.entry_points(group=group) if ep.name == name]
    return matches[0] if matches else None


def entry_point_path(group: str, name: str) -> str | None:
    """The import path ``package.module:attr`` entry point ``name`` of ``group`` names; None
    where there is none."""
    found = _entry_point(group, name)
    return None if found is None else found.value


def load_entry_point(group: str, name: str) -> Any | None:
    """The object of entry point ``name`` in ``group`` of an installed distribution; None
    where there is none."""
    found = _entry_point(group, name)
    if found is None:
        return None
    try:
        return found.load()
    except Exception as exc:  # noqa: BLE001
        raise ImportFailure(f"{name!r}: entry point {found.value} of group {group} fails to load: "
                            f"{type(exc).__name__}: {exc}") from None
