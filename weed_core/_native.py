"""Which build of the simulator's hot path runs: compiled by mypyc, or the plain-Python sources.

``setup.py`` compiles the modules listed in ``native-modules.txt`` to C extensions with mypyc
and writes ``_native_build.json`` beside this file: the hash of each compiled source. The
extensions sit next to their ``.py`` files and Python prefers them, so a compiled module whose
source was edited afterwards would silently run the old code. :func:`choose` (called by
``weed_core/__init__.py`` before any other ``weed_core`` module loads) prevents that: when the
sources no longer match the build, or ``WEED_PURE_PYTHON=1`` is set, or the build record is
missing, it installs an import hook that loads every ``weed_core`` module from its source.
Compiled and plain-Python runs are bit-identical (tests/sim/test_native_build.py), so the choice
changes speed, never results.

This module is never compiled itself and imports nothing from ``weed_core``.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

BUILD_RECORD = "_native_build.json"
PURE_ENV = "WEED_PURE_PYTHON"

_PACKAGE_DIR = Path(__file__).resolve().parent

# Filled by choose(): "compiled", or why the sources run ("WEED_PURE_PYTHON=1", "not built",
# "not built: no extension for weed_core/geo.py, ...", "stale: weed_core/robot/drive.py").
_mode: str = "undecided"
_modules: list[str] = []


def env_wants_pure(environ: dict[str, str] | None = None) -> bool:
    value = (os.environ if environ is None else environ).get(PURE_ENV, "").strip().lower()
    return value not in ("", "0", "false", "no")


def source_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _read_record() -> dict[str, Any] | None:
    try:
        record = json.loads((_PACKAGE_DIR / BUILD_RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def _source_path(module: str) -> Path:
    return _PACKAGE_DIR.parent.joinpath(*module.split(".")).with_suffix(".py")


def _name(path: Path) -> str:
    return str(path.relative_to(_PACKAGE_DIR.parent))


def _stale_sources(record: dict[str, Any]) -> list[str]:
    """Compiled modules whose source differs from the one that was compiled."""
    stale = []
    for module, digest in record.get("sources", {}).items():
        path = _source_path(module)
        try:
            if source_hash(path) != digest:
                stale.append(_name(path))
        except OSError:
            stale.append(_name(path))
    return stale


def _missing_extensions(modules: list[str]) -> list[str]:
    """Modules of the build with no extension file beside their source (it failed to build)."""
    missing = []
    for module in modules:
        path = _source_path(module)
        suffixes = importlib.machinery.EXTENSION_SUFFIXES
        if not any(path.with_suffix(suffix).exists() for suffix in suffixes):
            missing.append(_name(path))
    return missing


_SOURCE_LOADER = (importlib.machinery.SourceFileLoader, importlib.machinery.SOURCE_SUFFIXES)


class _SourceOnlyFinder:
    """Meta-path finder that resolves ``weed_core.*`` to ``.py`` files, ignoring extensions."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if not fullname.startswith("weed_core.") or not path:
            return None
        for entry in path:
            spec = importlib.machinery.FileFinder(entry, _SOURCE_LOADER).find_spec(fullname)
            if spec is not None and spec.origin is not None:
                return spec
        return None


def choose() -> str:
    """Decide once per process which build runs; returns the mode (see :func:`mode`)."""
    global _mode, _modules
    if _mode != "undecided":
        return _mode
    record = _read_record()
    _modules = sorted(record.get("sources", {})) if record else []
    if env_wants_pure():
        _mode = f"{PURE_ENV}=1"
    elif record is None or not _modules:
        _mode = "not built"
    elif missing := _missing_extensions(_modules):
        some = ", ".join(missing) if len(missing) < len(_modules) else "any module (no C compiler?)"
        _mode = f"not built: no extension for {some}"
    else:
        stale = _stale_sources(record)
        _mode = "stale: " + ", ".join(stale) if stale else "compiled"
        if stale:
            print(
                f"weed_core: compiled modules are older than their sources ({', '.join(stale)});"
                " running the plain-Python sources. `make install` (or `pip install -e .`)"
                " rebuilds them.",
                file=sys.stderr,
            )
    if _mode != "compiled" and not any(isinstance(f, _SourceOnlyFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _SourceOnlyFinder())  # type: ignore[arg-type]
    return _mode


def mode() -> str:
    """``"compiled"`` or the reason the plain-Python sources run."""
    return choose()


def status() -> dict[str, Any]:
    """The mode and, for each module of the build, whether its loaded file is an extension.

    Imports those modules. Without a C compiler the extensions fail to build (each is optional,
    so the app still installs); the mode then says which are missing and the sources run.
    """
    current = choose()
    loaded: dict[str, bool] = {}
    for module in _modules:
        __import__(module)
        origin = getattr(sys.modules[module], "__file__", "") or ""
        loaded[module] = not origin.endswith(".py")
    return {"mode": current, "modules": loaded, "compiled": bool(loaded) and all(loaded.values())}
