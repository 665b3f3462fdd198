"""The data folder is the service's own: other local users read no mission, run or token, and
on a wildcard bind the machine's own interface addresses are accepted Host names."""

from __future__ import annotations

import sqlite3
import stat
from pathlib import Path

import httpx
from api_samples import small_mission
from api_server import start_server
from api_wait import start_run, wait_run

from app.access import interface_addresses


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_new_data_folder_is_owner_only_and_so_is_what_it_holds(tmp_path: Path) -> None:
    srv = start_server(tmp_path / "data", env={"WEED_LOAD_EXAMPLES": "false"})
    try:
        with srv.client() as c:
            mission_id = c.post("/api/missions", json=small_mission()).json()["id"]
            run_id = start_run(c, mission_id)
            wait_run(c, run_id)
    finally:
        srv.stop()
    data = tmp_path / "data"
    assert _mode(data) == 0o700
    assert _mode(data / "weed.sqlite3") == 0o600
    logs = list((data / "runs").glob("*.mcap"))
    assert logs, "the run wrote no log"
    assert {_mode(p) for p in logs} == {0o600}
    assert _mode(data / "runs") == 0o700


def test_a_database_an_older_version_left_readable_is_tightened(tmp_path: Path) -> None:
    data = tmp_path / "data"
    data.mkdir()
    sqlite3.connect(data / "weed.sqlite3").close()
    (data / "weed.sqlite3").chmod(0o644)
    srv = start_server(data, env={"WEED_LOAD_EXAMPLES": "false"})
    try:
        assert _mode(data / "weed.sqlite3") == 0o600
    finally:
        srv.stop()


def test_on_a_wildcard_bind_the_interfaces_addresses_are_accepted_hosts(tmp_path: Path) -> None:
    ours = sorted(a for a in interface_addresses() if ":" not in a and not a.startswith("127."))
    token = "t" * 40
    srv = start_server(
        tmp_path / "data",
        env={"WEED_LOAD_EXAMPLES": "false", "WEED_AUTH_TOKEN": token},
        args=["--host", "0.0.0.0"],
    )
    try:
        port = srv.url.rsplit(":", 1)[1]
        # Sent to loopback, named as the machine's own LAN address: only the Host header varies.
        for address in ours:
            r = httpx.get(
                f"{srv.url}/api/missions",
                headers={"Host": f"{address}:{port}", "Authorization": f"Bearer {token}"},
            )
            assert r.status_code == 200, (address, r.status_code, r.text)
        r = httpx.get(
            f"{srv.url}/api/missions",
            headers={
                "Host": f"not-this-machine.example:{port}",
                "Authorization": f"Bearer {token}",
            },
        )
        assert r.status_code == 421
        assert "answering requests for" in srv.log()
    finally:
        srv.stop()
