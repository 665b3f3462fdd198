"""``weed replay``: serves a run on 127.0.0.1 and prints the URL; bad input is named."""

from __future__ import annotations

import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from app.cli import main


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_weed_replay_demo_prints_a_loopback_url_that_serves_the_viewer() -> None:
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "replay", "--demo", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        url = ""
        for line in proc.stdout:
            if line.startswith("http://"):
                url = line.strip()
                break
        assert url.startswith(f"http://127.0.0.1:{port}/?websocket=ws://127.0.0.1:{port}/run/")
        with urllib.request.urlopen(url.split("?")[0], timeout=10) as resp:
            assert resp.status == 200
            assert b"<html" in resp.read(4096).lower()
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_weed_replay_of_a_missing_file_names_it(tmp_path: Path) -> None:
    missing = tmp_path / "nope.mcap"
    try:
        main(["replay", str(missing)])
    except SystemExit as exc:
        assert str(missing) in str(exc) and "no such file" in str(exc)
    else:
        raise AssertionError("expected an error")


def test_weed_replay_export_writes_a_self_contained_page(tmp_path: Path) -> None:
    out = tmp_path / "demo.html"
    assert main(["replay", "--demo", "--export", str(out)]) == 0
    assert "__VISER_EMBED_DATA__" in out.read_text(encoding="utf-8")


def test_a_simulated_log_exports_to_a_replay_page(tmp_path: Path) -> None:
    import json

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))
    from api_samples import small_mission

    mission = tmp_path / "m.mission.json"
    mission.write_text(json.dumps(small_mission("cli replay")))
    log = tmp_path / "run.mcap"
    assert main(["simulate", str(mission), "--out", str(log), "--quiet"]) == 0
    out = tmp_path / "run.html"
    assert main(["replay", str(log), "--export", str(out)]) == 0
    page = out.read_text(encoding="utf-8")
    assert "__VISER_EMBED_DATA__" in page and len(page) > 100_000


def test_weed_replay_of_a_file_that_is_not_a_log_names_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bogus = tmp_path / "notes.mcap"
    bogus.write_text("shopping list")
    assert main(["replay", str(bogus), "--export", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "notes.mcap" in err and "not an MCAP file" in err
