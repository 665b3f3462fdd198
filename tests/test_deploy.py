"""The deployment, checked offline: there is no Docker engine here, but there is Compose.

The compose file is validated against the Compose specification's JSON Schema
(``check-jsonschema --builtin-schema vendor.compose-spec``) and by the real Compose v2 binary
that the PyPI package ``compose-go`` ships (called directly: its Python wrapper always exits
0). The Dockerfile must install with the README's commands and run what the README runs.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from app.settings import Settings

REPO = Path(__file__).resolve().parents[1]
COMPOSE_FILE = REPO / "docker-compose.yml"
DOCKERFILE = REPO / "Dockerfile"


def _compose_binary() -> Path:
    compose = pytest.importorskip("compose")  # the compose-go package
    binary = Path(compose.__file__).parent / "docker-compose"
    assert binary.is_file(), f"compose-go ships no binary at {binary}"
    return binary


def _compose(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(_compose_binary()), *args], capture_output=True, text=True, cwd=cwd, timeout=60
    )


def _check_jsonschema(path: Path) -> subprocess.CompletedProcess[str]:
    exe = shutil.which("check-jsonschema") or str(
        Path(sys.executable).with_name("check-jsonschema")
    )
    return subprocess.run(
        [exe, "--builtin-schema", "vendor.compose-spec", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )


def _config() -> dict[str, Any]:
    r = _compose("-f", str(COMPOSE_FILE), "config", "--format", "json")
    assert r.returncode == 0, r.stderr
    config: dict[str, Any] = json.loads(r.stdout)
    return config


def test_compose_file_matches_the_compose_spec_schema() -> None:
    r = _check_jsonschema(COMPOSE_FILE)
    assert r.returncode == 0, r.stdout + r.stderr


def test_compose_v2_accepts_the_compose_file() -> None:
    r = _compose("-f", str(COMPOSE_FILE), "config", "-q")
    assert r.returncode == 0, r.stderr


def test_compose_v2_rejects_a_dependency_on_a_missing_service(tmp_path: Path) -> None:
    broken = tmp_path / "docker-compose.yml"
    text = COMPOSE_FILE.read_text().replace(
        "    restart: unless-stopped\n", "    restart: unless-stopped\n    depends_on: [database]\n"
    )
    assert "depends_on" in text
    broken.write_text(text)
    (tmp_path / "Dockerfile").write_text("FROM scratch\n")
    r = _compose("-f", str(broken), "config", "-q", cwd=tmp_path)
    assert r.returncode != 0
    assert "database" in r.stderr


def test_schema_check_rejects_a_malformed_service(tmp_path: Path) -> None:
    broken = tmp_path / "docker-compose.yml"
    broken.write_text(COMPOSE_FILE.read_text().replace("restart: unless-stopped", "restart: [1]"))
    assert _check_jsonschema(broken).returncode != 0


def test_compose_publishes_the_app_port_only_with_a_data_volume_and_health_check() -> None:
    service = _config()["services"]["weed"]
    published = {(p["target"], p["published"], p.get("host_ip")) for p in service["ports"]}
    # The replay is proxied through the app (behind its sign-in): its port is not published.
    assert published == {(8000, "8000", "127.0.0.1")}
    env = service["environment"]
    assert env["WEED_PORT"] == "8000" and env["WEED_REPLAY_PORT"] == "8080"
    (volume,) = service["volumes"]
    assert volume["type"] == "volume" and volume["target"] == "/data"
    assert volume["source"] in _config()["volumes"]
    assert env["WEED_DATA_DIR"] == "/data"
    assert "/api/health" in " ".join(service["healthcheck"]["test"])
    assert service["command"][-5:] == ["serve", "--host", "0.0.0.0", "--data", "/data"]


def test_every_environment_setting_is_a_documented_settings_field() -> None:
    env = _config()["services"]["weed"]["environment"]
    fields = {f"WEED_{name.upper()}" for name in Settings.model_fields}
    unknown = sorted(set(env) - fields)
    assert not unknown, f"docker-compose.yml sets WEED_ variables no setting reads: {unknown}"


def _readme_quick_start() -> list[str]:
    readme = (REPO / "README.md").read_text()
    section = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```sh\n(.*?)```", section, re.S)
    assert block is not None, "README quick start has no sh block"
    return [line.split("#")[0].strip() for line in block.group(1).splitlines() if line.strip()]


def _make_recipe(target: str) -> tuple[list[str], list[str]]:
    """Return (prerequisites, recipe lines) of a Makefile target."""
    text = (REPO / "Makefile").read_text()
    m = re.search(rf"^{re.escape(target)}:([^\n]*)\n((?:\t[^\n]*\n)*)", text, re.M)
    assert m is not None, f"Makefile has no target {target}"
    return m.group(1).split(), [line.strip() for line in m.group(2).splitlines()]


def _dockerfile_instructions() -> list[tuple[str, str]]:
    text = DOCKERFILE.read_text().replace("\\\n", " ")
    out = []
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            word, _, rest = line.partition(" ")
            out.append((word.upper(), rest.strip()))
    return out


def test_dockerfile_installs_with_the_readme_commands() -> None:
    quick = _readme_quick_start()
    assert "make run" in quick and any("docker compose up" in c for c in quick)
    prereqs, run_recipe = _make_recipe("run")
    assert prereqs == ["install"], "make run must install first, then serve"
    assert any("weed serve" in line for line in run_recipe)
    install_prereqs, _ = _make_recipe("install")
    recipes = [line for t in install_prereqs for line in _make_recipe(t)[1]]
    assert any("pip install -q -e ." in line for line in recipes)
    assert any("npm ci" in line for line in recipes)

    instructions = _dockerfile_instructions()
    assert instructions[0] == ("FROM", "python:3.11-slim")
    runs = [rest for word, rest in instructions if word == "RUN"]
    assert "make install" in runs, "the image must install with the README's `make run` steps"
    apt = next(r for r in runs if "apt-get install" in r)
    assert {"nodejs", "npm", "make"} <= set(shlex.split(apt))
    # The copy of the checkout comes before the install, so make sees the same Makefile.
    words = [w for w, _ in instructions]
    assert words.index("COPY") < [r for w, r in instructions].index("make install")


def test_dockerfile_serves_on_all_interfaces_with_data_in_the_volume() -> None:
    instructions = dict(_dockerfile_instructions())
    assert json.loads(instructions["CMD"])[-5:] == ["serve", "--host", "0.0.0.0", "--data", "/data"]
    assert set(instructions["EXPOSE"].split()) == {"8000"}
    assert json.loads(instructions["VOLUME"]) == ["/data"]


def test_dockerignore_keeps_local_state_out_of_the_image() -> None:
    ignored = set((REPO / ".dockerignore").read_text().split())
    assert {".venv", "node_modules", "data", ".git"} <= ignored


def test_cluster_profile_adds_a_dask_scheduler_and_scalable_workers_from_the_app_image() -> None:
    plain = _config()["services"]
    assert set(plain) == {"weed"}  # without the profile, no cluster services start
    r = _compose("-f", str(COMPOSE_FILE), "--profile", "cluster", "config", "--format", "json")
    assert r.returncode == 0, r.stderr
    services = json.loads(r.stdout)["services"]
    sched, worker = services["dask-scheduler"], services["dask-worker"]
    image = services["weed"]["image"]
    assert sched["image"] == worker["image"] == image
    assert sched["profiles"] == worker["profiles"] == ["cluster"]
    assert sched["command"][:2] == ["/app/.venv/bin/dask", "scheduler"]
    assert "8786" in sched["command"]
    assert worker["command"][:3] == ["/app/.venv/bin/dask", "worker", "tcp://dask-scheduler:8786"]
    assert "dask-scheduler" in worker["depends_on"]
    assert "container_name" not in worker and not worker.get("ports")  # --scale needs both
    # The scheduler runs pickled code from any client: never published, on any address.
    assert not sched.get("ports")
    # With the documented WEED_DASK_SCHEDULER the app is pointed at the scheduler service, and
    # WEED_PUBLISH_ADDR=0.0.0.0 (README's way to reach the app) publishes the app alone.
    env = {
        **os.environ,
        "WEED_DASK_SCHEDULER": "tcp://dask-scheduler:8786",
        "WEED_PUBLISH_ADDR": "0.0.0.0",
    }
    args = ["-f", str(COMPOSE_FILE), "--profile", "cluster", "config", "--format", "json"]
    r = subprocess.run(
        [str(_compose_binary()), *args],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=60,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    published = json.loads(r.stdout)["services"]
    app_env = published["weed"]["environment"]
    assert app_env["WEED_DASK_SCHEDULER"] == "tcp://dask-scheduler:8786"
    assert {p["host_ip"] for p in published["weed"]["ports"]} == {"0.0.0.0"}
    assert not published["dask-scheduler"].get("ports")
