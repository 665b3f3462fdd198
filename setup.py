"""Build step of the project: compile the simulator's hot path with mypyc.

Everything else about the package is in pyproject.toml. The modules named in native-modules.txt
become C extensions next to their sources (an editable install builds them in place), and
weed_core/_native_build.json records the hash of each compiled source so that weed_core can tell
when a source was edited after the build and fall back to it (weed_core/_native.py).

WEED_PURE_PYTHON=1 at install time skips the compilation. Without a working C compiler the
extensions fail to build and are skipped too (they are optional): the plain-Python sources run,
with the same results, about five times slower.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path

from setuptools import setup

HERE = Path(__file__).resolve().parent
RECORD = HERE / "weed_core" / "_native_build.json"
# Only these commands build code; the others (egg_info for metadata, sdist) need no mypy run.
BUILD_COMMANDS = {"build", "build_ext", "bdist_wheel", "editable_wheel", "develop", "install"}


def native_sources() -> list[str]:
    lines = (HERE / "native-modules.txt").read_text(encoding="utf-8").splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


def remove_previous_build() -> None:
    """Delete extensions and the record of an earlier in-place build before making new ones."""
    for path in [*HERE.glob("weed_core_native__mypyc*.so"), *HERE.glob("weed_core/**/*.so")]:
        path.unlink()
    RECORD.unlink(missing_ok=True)


def compiled_extensions() -> list[object]:
    pure = os.environ.get("WEED_PURE_PYTHON", "").strip().lower() not in ("", "0", "false", "no")
    if not BUILD_COMMANDS.intersection(sys.argv[1:]):
        return []
    remove_previous_build()
    if pure:
        return []
    sources = native_sources()
    try:
        from mypyc.build import mypycify

        extensions = mypycify(sources, group_name="weed_core_native")
    # Any failure of mypyc (it exits on a type error) leaves a working plain-Python install;
    # tests/sim/test_native_build.py fails on it, so CI does not miss it.
    except (Exception, SystemExit) as error:
        print(
            f"weed: mypyc did not compile the hot path ({error}); plain Python runs",
            file=sys.stderr,
        )
        return []
    for extension in extensions:
        extension.optional = True
    import mypy.version

    record = {
        "compiler": f"mypyc {mypy.version.__version__}",
        "sources": {
            path.removesuffix(".py").replace("/", "."): hashlib.sha256(
                (HERE / path).read_bytes()
            ).hexdigest()
            for path in sources
        },
    }
    RECORD.write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    return list(extensions)


setup(ext_modules=compiled_extensions())
