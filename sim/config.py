"""Reading TOML configuration with one clear message per mistake.

Every error names the file, the key (dotted, with list indices) and what was expected;
courses, patch maps and dataset recipes all use these helpers.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any


class ConfigError(ValueError):
    """A configuration file is wrong; the message is one line: file, key, expectation."""


def key_error(cls: type[ConfigError], path: Path, key: str, expected: str, got: Any = None) -> ConfigError:
    return cls(f"{path}: key '{key}': expected {expected}" + ("" if got is None else f", got {got!r}"))


def read_toml(cls: type[ConfigError], path: Path, what: str) -> dict[str, Any]:
    path = Path(path)
    if path.is_dir():
        raise cls(f"{path}: a directory, not a {what} file")
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise cls(f"{path}: no such {what} file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise cls(f"{path}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise cls(f"{path}: cannot read the {what} file ({exc.strerror or exc})") from None


def check_keys(cls: type[ConfigError], path: Path, prefix: str, table: Any, allowed: set[str]) -> None:
    """``table`` must be a table whose keys are all in ``allowed``."""
    if not isinstance(table, dict):
        raise key_error(cls, path, prefix, "a table", table)
    for key in table:
        if key not in allowed:
            raise key_error(cls, path, f"{prefix}.{key}" if prefix else key,
                            f"one of the keys {', '.join(sorted(allowed))} (unknown key)")


def number(cls: type[ConfigError], path: Path, key: str, value: Any, kind: type = float,
           positive: bool = True, bounds: tuple[float, float] | None = None) -> Any:
    """``value`` as a ``kind`` (float, int or bool): finite, positive unless told
    otherwise, and within ``bounds`` (inclusive; ``sim.limits``) if given."""
    if kind is bool:
        if not isinstance(value, bool):
            raise key_error(cls, path, key, "true or false", value)
        return value
    if isinstance(value, bool) or not isinstance(value, int | float) or (kind is int and not isinstance(value, int)):
        raise key_error(cls, path, key, "an integer" if kind is int else "a number", value)
    if not math.isfinite(value):
        raise key_error(cls, path, key, "a finite number", value)
    if positive and not value > 0:
        raise key_error(cls, path, key, "a positive number", value)
    if bounds is not None and not bounds[0] <= value <= bounds[1]:
        raise key_error(cls, path, key, f"a number in [{bounds[0]:g}, {bounds[1]:g}]", value)
    return kind(value)
