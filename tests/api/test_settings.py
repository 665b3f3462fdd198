"""Settings: loopback by default, every field from a WEED_ variable, the CLI overrides."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from app.commands import serve
from app.settings import Settings


def test_defaults_bind_loopback_on_8000() -> None:
    s = Settings()
    assert s.host == "127.0.0.1"
    assert s.port == 8000
    assert s.data_dir == Path("data")
    assert s.db_path == Path("data") / "weed.sqlite3"


def test_environment_variables_set_fields(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("WEED_PORT", "9123")
    monkeypatch.setenv("WEED_DATA_DIR", str(tmp_path))
    monkeypatch.setenv("WEED_QUEUE_SIZE", "3")
    monkeypatch.setenv("WEED_TILE_URL", "https://tiles.example/{z}/{x}/{y}.png")
    s = Settings()
    assert (s.port, s.data_dir, s.queue_size) == (9123, tmp_path, 3)
    assert s.tile_url.endswith("{y}.png")


def test_bad_environment_values_are_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WEED_PORT", "99999")
    with pytest.raises(ValueError, match="port"):
        Settings()


def test_replay_url_follows_the_host_unless_set() -> None:
    assert Settings(replay_port=8090).resolved_replay_url() == "http://127.0.0.1:8090"
    assert Settings(host="0.0.0.0").resolved_replay_url() == "http://127.0.0.1:8080"
    assert Settings(replay_url="http://robot:1").resolved_replay_url() == "http://robot:1"


def test_serve_parses_host_port_and_data() -> None:
    parser = argparse.ArgumentParser()
    serve.register(parser.add_subparsers())
    args = parser.parse_args(["serve", "--host", "0.0.0.0", "--port", "1234", "--data", "d"])
    assert (args.host, args.port, args.data) == ("0.0.0.0", 1234, Path("d"))
    defaults = parser.parse_args(["serve"])
    assert defaults.host is None and defaults.port is None and defaults.data is None


def test_a_long_dropped_list_is_shortened_to_fit_a_header() -> None:
    import json

    from app.routers.missions import MAX_DROPPED_HEADER, dropped_header

    short = ["scan at routes[0] waypoints[1]"]
    assert json.loads(dropped_header(short)) == short
    many = [f"obstacle {i}: not representable in GPX" for i in range(2000)]
    text = dropped_header(many)
    assert len(text) <= MAX_DROPPED_HEADER
    parsed = json.loads(text)
    assert parsed[0] == many[0]
    assert parsed[-1] == f"... and {2000 - (len(parsed) - 1)} more"
