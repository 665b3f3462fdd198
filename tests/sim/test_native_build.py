"""The mypyc-compiled hot path: it is what the install gives, it gives the same runs as the
plain-Python sources, and an edited source never runs as its old compiled self."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import weed_core
from weed_core import _native

PACKAGE = Path(weed_core.__file__).resolve().parent
REPO = PACKAGE.parent
PURE_SESSION = _native.env_wants_pure()

# One mission run in a fresh interpreter: which build ran, and a digest of every state.
RUN_CODE = """
import hashlib, json, sys
from weed_core import _native
from weed_core.mission.formats import load_mission
from weed_core.sim import run
from weed_core.sim.recorder import MemoryRecorder
rec = MemoryRecorder()
result = run(load_mission(sys.argv[1]), seed=int(sys.argv[2]), recorder=rec)
states = repr([(s.t_s, s.x_m, s.y_m, s.yaw_rad, s.wheel_speeds_mps) for s in rec.states])
print(json.dumps({
    "status": _native.status(),
    "states": len(rec.states),
    "digest": hashlib.sha256(states.encode()).hexdigest(),
    "summary": result.summary,
}, sort_keys=True, default=str))
"""


def run_in_fresh_python(
    mission: Path, seed: int, *, pure: bool, cwd: Path | None = None, pythonpath: Path | None = None
) -> dict[str, Any]:
    env = {k: v for k, v in os.environ.items() if k not in (_native.PURE_ENV, "PYTHONPATH")}
    if pure:
        env[_native.PURE_ENV] = "1"
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    done = subprocess.run(
        [sys.executable, "-c", RUN_CODE, str(mission), str(seed)],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    out: dict[str, Any] = json.loads(done.stdout)
    out["stderr"] = done.stderr
    return out


def test_the_install_runs_the_compiled_hot_path() -> None:
    status = _native.status()
    if PURE_SESSION:
        assert status["mode"] == "WEED_PURE_PYTHON=1"
        assert not any(status["modules"].values()), status
    else:
        assert status["mode"] == "compiled", (
            f"the compiled hot path does not run ({status['mode']}): `make install` rebuilds it"
        )
        assert len(status["modules"]) >= 15, status
        missing = [m for m, compiled in status["modules"].items() if not compiled]
        assert not missing, (
            f"these modules failed to compile (is a C compiler installed?): {missing}"
        )
        assert Path(sys.modules["weed_core.sim.loop"].__file__ or "").suffix == ".so"


@pytest.mark.skipif(
    PURE_SESSION, reason="WEED_PURE_PYTHON=1: there is no compiled build to compare"
)
@pytest.mark.slow
def test_compiled_and_plain_python_runs_are_bit_identical() -> None:
    mission = REPO / "missions" / "mod-qe1-road.mission.json"
    compiled = run_in_fresh_python(mission, seed=3, pure=False)
    pure = run_in_fresh_python(mission, seed=3, pure=True)
    assert compiled["status"]["compiled"] is True
    assert pure["status"]["mode"] == "WEED_PURE_PYTHON=1"
    assert not any(pure["status"]["modules"].values())
    assert compiled["states"] > 5_000
    assert compiled["digest"] == pure["digest"]
    timing = ("wall_time_s", "real_time_factor")  # the one thing the build should change
    assert compiled["summary"]["real_time_factor"] > pure["summary"]["real_time_factor"]
    for key in timing:
        del compiled["summary"][key], pure["summary"][key]
    assert compiled["summary"] == pure["summary"]


def copy_of_the_build(tmp_path: Path) -> Path:
    """Copy the built package (and mypyc's shared library) so a test can change the copy."""
    shared = sorted(REPO.glob("weed_core_native__mypyc*.so"))
    if not shared and not PURE_SESSION:
        pytest.skip("not an in-place (editable) build: the extensions live elsewhere")
    shutil.copytree(PACKAGE, tmp_path / "weed_core", ignore=shutil.ignore_patterns("__pycache__"))
    for lib in shared:
        shutil.copy2(lib, tmp_path / lib.name)
    return tmp_path


def python_in(root: Path, code: str) -> str:
    """Run ``code`` in a fresh interpreter that imports weed_core from ``root``; its stdout."""
    env = {k: v for k, v in os.environ.items() if k != _native.PURE_ENV}
    env["PYTHONPATH"] = str(root)
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=root, check=True
    )
    return done.stdout.strip()


STATUS_CODE = "from weed_core import _native; import json; print(json.dumps(_native.status()))"


@pytest.mark.slow
@pytest.mark.skipif(PURE_SESSION, reason="WEED_PURE_PYTHON=1: there is no compiled build")
def test_an_edited_source_runs_as_python_not_as_its_stale_extension(tmp_path: Path) -> None:
    root = copy_of_the_build(tmp_path)
    mission = REPO / "missions" / "mod-qe1-road.mission.json"

    untouched = run_in_fresh_python(mission, 1, pure=False, cwd=root, pythonpath=root)
    assert untouched["status"]["mode"] == "compiled"
    assert untouched["stderr"] == ""

    lspb = root / "weed_core" / "nav" / "lspb.py"
    lspb.write_text(lspb.read_text(encoding="utf-8") + "\n# edited after the build\n")
    edited = run_in_fresh_python(mission, 1, pure=False, cwd=root, pythonpath=root)
    assert edited["status"]["mode"] == "stale: weed_core/nav/lspb.py"
    assert not any(edited["status"]["modules"].values()), edited["status"]
    assert "older than their sources (weed_core/nav/lspb.py)" in edited["stderr"]
    assert edited["digest"] == untouched["digest"]


def test_a_missing_build_record_runs_the_sources(tmp_path: Path) -> None:
    root = copy_of_the_build(tmp_path)
    (root / "weed_core" / _native.BUILD_RECORD).unlink(missing_ok=True)
    status = json.loads(python_in(root, STATUS_CODE))
    assert status == {"mode": "not built", "modules": {}, "compiled": False}
    origin = python_in(root, "import weed_core.sim.loop as m; print(m.__file__)")
    assert origin == str(root / "weed_core" / "sim" / "loop.py")


@pytest.mark.skipif(PURE_SESSION, reason="WEED_PURE_PYTHON=1: there is no compiled build")
def test_an_extension_that_failed_to_build_runs_every_source(tmp_path: Path) -> None:
    # As after an install without a C compiler: the build record is there, extensions are not.
    root = copy_of_the_build(tmp_path)
    for extension in (root / "weed_core").glob("geo.*.so"):
        extension.unlink()
    status = json.loads(python_in(root, STATUS_CODE))
    assert status["mode"] == "not built: no extension for weed_core/geo.py"
    assert status["compiled"] is False and not any(status["modules"].values())
    origin = python_in(root, "import weed_core.robot.drive as m; print(m.__file__)")
    assert origin == str(root / "weed_core" / "robot" / "drive.py")
