"""Learners and features by spec: the open benchmark's way in.

A spec is one of

- a built-in name: ``igmn``, ``Lab-M``;
- an import path ``package.module:attr``: a learner class or factory (scikit-learn style:
  ``fit`` and ``predict``, optionally ``partial_fit``), a feature object or a factory of one;
- the name of an entry point in the group ``cotbench.learners`` / ``cotbench.features``
  of an installed distribution;

each optionally with keyword parameters in Python's syntax: ``pkg.knn:make(n_neighbors=7)``,
``igmn(delta=0.7)``. Objects given from Python (an estimator, a feature) take the place
of a spec in :func:`cotbench.experiments.benchmark.run`.

What the benchmark does with a learner depends on what it *can do*, never on its name:
it learns predict-then-learn if the model has ``partial_fit`` (else it fits the learning
part once); it is seeded with the scenario seed if its constructor takes ``random_state``;
and it gets the learning targets' range, ``(min, 95th percentile)`` of the learning part's
CoT, if its constructor takes ``target_bounds`` (the binned Hoeffding tree's CoT classes).

A feature declares ``name``, ``dim`` (columns), ``needs_image`` (walk scans only) and
``extract(context, centres) -> (n, dim)`` (see :class:`cotbench.perception.features.FeatureContext`).
Its output is checked: the right shape and finite values, or one error naming the spec.

Each plug-in has a *code identity*: the hash of the source of the module that defines it,
its parameters and the ``version`` it declares (if any). Cache keys hold it, so editing a
feature or learner recomputes what it made, and editing another one does not.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import re
import site
import sys
import sysconfig
from collections.abc import Callable, Iterable
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from sim.imports import ImportFailure, entry_point_path, import_attr, load_entry_point

LEARNER_GROUP = "cotbench.learners"
FEATURE_GROUP = "cotbench.features"
TARGET_BOUNDS = "target_bounds"  # the hook: a learner taking it gets the learning targets' range
TARGET_TOP_PERCENTILE = 95.0  # of the learning targets: the top of ``target_bounds`` (thesis 4.2.2)
_SPEC = re.compile(r"^\s*([^\s()]+)\s*(\((.*)\))?\s*$", re.S)


class PluginError(ValueError):
    """A spec that does not resolve to a usable learner or feature (one line, naming it)."""


SPEC_CHARS = 10_000  # a spec longer than this is refused before it is parsed (a parser's memory)


def split_params(spec: str) -> tuple[str, dict[str, Any]]:
    """``"pkg.mod:attr(k=1, name='x')"`` -> ``("pkg.mod:attr", {"k": 1, "name": "x"})``.
    Each key once, each number finite (so the canonical spec parses back to the same)."""
    if len(spec) > SPEC_CHARS:
        raise PluginError(f"{spec[:40]!r}...: a spec of {len(spec):,} characters; expected at most {SPEC_CHARS:,}")
    match = _SPEC.match(spec)
    if not match:
        raise PluginError(f"{spec!r}: not a spec (a name or package.module:attr, with optional (key=value, ...))")
    head, params = match.group(1), {}
    if match.group(2):
        try:
            call = ast.parse(f"f({match.group(3)})", mode="eval").body
            if call.args or any(kw.arg is None for kw in call.keywords):
                raise ValueError("positional")
            for kw in call.keywords:
                if kw.arg in params:
                    raise ValueError(f"{kw.arg!r} given twice")
                params[kw.arg] = ast.literal_eval(kw.value)
        except (SyntaxError, ValueError, MemoryError, RecursionError) as exc:
            raise PluginError(f"{spec!r}: parameters must be key=literal pairs, each key once ({exc})") from None
        for key, value in params.items():
            if not _finite(value):
                raise PluginError(f"{spec!r}: parameter {key!r}: expected finite numbers, got {value!r}")
    return head, params


def _finite(value: Any) -> bool:
    """No NaN or infinite number anywhere in a literal (complex parts included)."""
    if isinstance(value, float):
        return bool(np.isfinite(value))
    if isinstance(value, complex):
        return bool(np.isfinite(value.real) and np.isfinite(value.imag))
    if isinstance(value, dict):
        return all(_finite(k) and _finite(v) for k, v in value.items())
    if isinstance(value, list | tuple | set | frozenset):
        return all(_finite(v) for v in value)
    return True


def spec_text(head: str, params: dict[str, Any]) -> str:
    """The canonical spec: parameters sorted, as results and caches name it."""
    if not params:
        return head
    return f"{head}({', '.join(f'{k}={params[k]!r}' for k in sorted(params))})"


def file_name(text: str, limit: int = 80) -> str:
    """``text`` made safe for a file name (plus a short hash of it where that changed it)."""
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", text)[:limit]
    return safe if safe == text else f"{safe}-{hashlib.sha1(text.encode()).hexdigest()[:8]}"


def split_combined(name: str) -> list[str]:
    """The parts of a combined feature name, split at spaces outside parentheses and
    outside the string literals of parameters (``mode=") ("`` is one part's)."""
    parts, depth, word, quote, escaped = [], 0, "", "", False
    for ch in name:
        if quote:
            escaped, quote = (not escaped and ch == "\\"), ("" if ch == quote and not escaped else quote)
        elif depth and ch in "'\"":
            quote = ch
        else:
            depth += (ch == "(") - (ch == ")")
        if ch.isspace() and depth == 0 and not quote:
            if word:
                parts.append(word)
            word = ""
        else:
            word += ch
    return parts + ([word] if word else [])


def _entry_point(group: str, name: str) -> Any | None:
    try:
        return load_entry_point(group, name)
    except ImportFailure as exc:
        raise PluginError(str(exc)) from None


def _import(path: str) -> Any:
    try:
        return import_attr(path)
    except ImportFailure as exc:
        raise PluginError(str(exc)) from None


def locate(head: str, group: str, builtins: dict[str, Any]) -> Any:
    """The object a spec's head names: built-in, import path or entry point."""
    if head in builtins:
        return builtins[head]
    if ":" in head:
        return _import(head)
    found = _entry_point(group, head)
    if found is None:
        known = ", ".join(builtins)
        raise PluginError(f"unknown {group.split('.')[-1][:-1]} {head!r}; expected one of {known}, an import path "
                          f"package.module:attr, or an entry point of the group {group}")
    return found


def code_identity(obj: Any, params: dict[str, Any] | None = None, module_name: str | None = None) -> str:
    """Hash of the source of the code that defines ``obj`` (its class, for an instance, or
    ``module_name``): that module and every module it may import from its own package
    (:func:`_package_sources`), the version it declares, and ``params``."""
    target = obj if inspect.isclass(obj) or inspect.isfunction(obj) or inspect.ismethod(obj) else type(obj)
    module = sys.modules.get(module_name or getattr(target, "__module__", ""), None)
    digest = hashlib.sha1()
    digest.update(_module_source_hash(module).encode())
    for path in _package_sources(module):
        digest.update(_file_hash(str(path), path.stat().st_mtime_ns).encode())
    version = getattr(obj, "version", None) or getattr(module, "__version__", None)
    digest.update(json.dumps([str(version), params or {}], sort_keys=True, default=repr).encode())
    return digest.hexdigest()[:16]


def terrain_identities(refs: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Each plug-in terrain among ``refs`` (built-ins have none): its name, label id and
    code identity (its defining module's, as for a feature)."""
    from sim.terrain.catalogue import TERRAIN_GROUP, is_builtin, terrain_type

    out = {}
    for ref in sorted(r for r in set(refs) if not is_builtin(r)):
        kind = terrain_type(ref)
        path = ref if ":" in ref else entry_point_path(TERRAIN_GROUP, ref)
        out[ref] = {"name": kind.name, "label": kind.label,
                    "code": code_identity(kind, module_name=path.partition(":")[0])}
    return out


def _module_source_hash(module: Any) -> str:
    try:
        path = inspect.getsourcefile(module)
    except TypeError:  # a built-in or compiled module: its name and version stand for it
        return f"{getattr(module, '__name__', '?')}"
    return _file_hash(path, Path(path).stat().st_mtime_ns) if path else "?"


def _package_sources(module: Any) -> list[Path]:
    """The Python sources a module's code may use from its own distribution: every ``.py``
    file of its top-level package; for a top-level module outside site-packages (a folder
    on ``PYTHONPATH``), the modules beside it that it imports, and theirs. So editing a
    helper module changes its identity, and editing an unrelated plug-in does not."""
    top = sys.modules.get(getattr(module, "__name__", "").partition(".")[0])
    file = getattr(top, "__file__", None)
    if not file:
        return []
    folder = Path(file).parent
    if Path(file).name == "__init__.py":
        return sorted(folder.rglob("*.py"))
    installed = {Path(p) for p in (*site.getsitepackages(), site.getusersitepackages(), sysconfig.get_path("stdlib"))}
    if folder in installed:
        return []
    found: set[Path] = set()
    todo = [Path(file)]
    while todo:
        for name in _imported_names(todo.pop()):
            path = folder / f"{name}.py"
            if path.is_file() and path not in found and path != Path(file):
                found.add(path)
                todo.append(path)
    return sorted(found)


def _imported_names(path: Path) -> set[str]:
    """The top-level names a module's absolute imports name (its source, not run)."""
    try:
        tree = ast.parse(path.read_text())
    except (OSError, SyntaxError, UnicodeDecodeError, ValueError):
        return set()
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.partition(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition(".")[0])
    return names


@cache
def _file_hash(path: str, mtime_ns: int) -> str:
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()


def file_identity(*modules: Any) -> str:
    """Hash of the sources of ``modules`` (the built-in stack's code)."""
    return hashlib.sha1("".join(_module_source_hash(m) for m in modules).encode()).hexdigest()[:16]


def accepted_params(factory: Callable[..., Any]) -> set[str]:
    """The keyword parameters a class or factory names (an instance: its ``get_params``)."""
    if not (inspect.isclass(factory) or inspect.isfunction(factory)):
        return set(factory.get_params()) if hasattr(factory, "get_params") else set()
    try:
        return {p.name for p in inspect.signature(factory).parameters.values()
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    except (TypeError, ValueError):
        return set()


def stream(seed: int, spec: str) -> np.random.Generator:
    """A plug-in's own random stream: from the seed and its spec, whatever else runs."""
    return np.random.default_rng([seed, int(hashlib.sha1(spec.encode()).hexdigest()[:8], 16)])


def target_bounds(y_learn: np.ndarray) -> tuple[float, float]:
    """The learning targets' range as the hook gives it: (min, ``TARGET_TOP_PERCENTILE``)."""
    return float(np.min(y_learn)), float(np.percentile(y_learn, TARGET_TOP_PERCENTILE))
