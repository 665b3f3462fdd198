"""The access policy on its own: when sign-in is on, sessions that expire, hosts that match."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest
from pydantic import SecretStr

from app.access import (
    PLANNER,
    VIEWER,
    AccessConfigError,
    host_name,
    is_loopback,
    resolve_access,
)
from app.settings import Settings

TOKEN = "unit-test-token-" + "t" * 20


def settings(tmp_path: Path, **kw: object) -> Settings:
    """Settings on a temporary data folder."""
    return Settings(data_dir=tmp_path, **kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("host", "loopback"),
    [
        ("127.0.0.1", True),
        ("127.1.2.3", True),
        ("::1", True),
        ("[::1]", True),
        ("localhost", True),
        ("0.0.0.0", False),
        ("::", False),
        ("192.168.1.20", False),
        ("weed.lan", False),
    ],
)
def test_loopback_binds_are_recognised(host: str, loopback: bool) -> None:
    assert is_loopback(host) is loopback


@pytest.mark.parametrize(
    ("header", "name"),
    [
        ("127.0.0.1:8000", "127.0.0.1"),
        ("LocalHost", "localhost"),
        ("[::1]:8000", "::1"),
        ("weed.example.org.", "weed.example.org"),
        ("weed.example.org:443", "weed.example.org"),
    ],
)
def test_host_headers_are_reduced_to_the_name(header: str, name: str) -> None:
    assert host_name(header) == name


def test_loopback_without_a_token_has_no_sign_in_and_writes_no_file(tmp_path: Path) -> None:
    access = resolve_access(settings(tmp_path))
    assert not access.enabled
    assert not (tmp_path / "auth-token").exists()
    assert access.host_allowed("127.0.0.1:8000") and access.host_allowed("localhost")
    assert not access.host_allowed("rebound.example")


def test_a_wildcard_bind_generates_an_owner_only_token_once(tmp_path: Path) -> None:
    first = resolve_access(settings(tmp_path, host="0.0.0.0"))
    assert first.enabled and first.generated
    path = tmp_path / "auth-token"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    again = resolve_access(settings(tmp_path, host="0.0.0.0"))
    assert not again.generated and again.planner_token == first.planner_token


def test_a_widened_token_file_is_narrowed_again(tmp_path: Path) -> None:
    resolve_access(settings(tmp_path, host="0.0.0.0"))
    path = tmp_path / "auth-token"
    path.chmod(0o644)
    resolve_access(settings(tmp_path, host="0.0.0.0"))
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_bad_token_settings_are_refused_with_the_setting_named(tmp_path: Path) -> None:
    with pytest.raises(AccessConfigError, match="WEED_AUTH_TOKEN is too short"):
        resolve_access(settings(tmp_path, auth_token=SecretStr("abc")))
    with pytest.raises(AccessConfigError, match="must differ"):
        resolve_access(settings(tmp_path, auth_token=SecretStr(TOKEN), read_token=SecretStr(TOKEN)))
    with pytest.raises(AccessConfigError, match="WEED_PUBLIC_URL"):
        resolve_access(settings(tmp_path, public_url="weed.example.org"))


def test_tokens_grant_their_roles_and_nothing_else(tmp_path: Path) -> None:
    viewer = "read-only-token-" + "r" * 20
    access = resolve_access(
        settings(tmp_path, auth_token=SecretStr(TOKEN), read_token=SecretStr(viewer))
    )
    assert access.role_for_token(TOKEN) == PLANNER
    assert access.role_for_token(viewer) == VIEWER
    for wrong in ("", TOKEN[:-1], TOKEN + "x", TOKEN.upper(), viewer + " "):
        assert access.role_for_token(wrong) is None


def test_a_session_expires_and_a_signed_out_one_stops_at_once(tmp_path: Path) -> None:
    access = resolve_access(settings(tmp_path, auth_token=SecretStr(TOKEN), session_hours=1.0))
    value, expires = access.new_session(VIEWER, now=1_000_000.0)
    assert expires == 1_000_000.0 + 3600
    assert access.check_session(value, now=1_000_000.0 + 3599) == VIEWER
    assert access.check_session(value, now=1_000_000.0 + 3600) is None
    live, _ = access.new_session(PLANNER)
    assert access.check_session(live) == PLANNER
    access.revoke_session(live)
    assert access.check_session(live) is None


def test_a_session_of_another_token_is_not_accepted(tmp_path: Path) -> None:
    one = resolve_access(settings(tmp_path, auth_token=SecretStr(TOKEN)))
    other = resolve_access(settings(tmp_path, auth_token=SecretStr(TOKEN + "2")))
    value, _ = one.new_session(PLANNER)
    assert other.check_session(value) is None  # changing the token signs everyone out


def test_public_url_and_extra_hosts_are_accepted(tmp_path: Path) -> None:
    access = resolve_access(
        settings(
            tmp_path,
            auth_token=SecretStr(TOKEN),
            public_url="https://Weed.Example.org/",
            allowed_hosts="weed.lan, 192.168.1.20",
        )
    )
    assert access.public_origin == "https://weed.example.org"
    assert access.secure_cookie
    for host in ("weed.example.org", "weed.lan:8000", "192.168.1.20:8000", "[::1]:8000"):
        assert access.host_allowed(host), host
    assert not access.host_allowed("weed.example.org.evil.example")
