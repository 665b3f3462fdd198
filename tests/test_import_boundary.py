"""weed_core must import without the web stack (DESIGN: rule of direction)."""

import subprocess
import sys

FORBIDDEN = ("fastapi", "viser", "app", "starlette", "uvicorn")


def test_import_weed_core_pulls_in_no_web_stack() -> None:
    code = (
        "import sys, pkgutil, importlib, weed_core\n"
        "for m in pkgutil.walk_packages(weed_core.__path__, 'weed_core.'):\n"
        "    importlib.import_module(m.name)\n"
        f"bad = [n for n in {FORBIDDEN!r} if n in sys.modules]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == "", f"weed_core imported {out}"
