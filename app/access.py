"""Who may use the service: tokens, roles, signed browser sessions and the accepted hosts.

Access control is on whenever a token is configured or the service binds an address other
machines can reach. Two roles: ``planner`` (``WEED_AUTH_TOKEN``: everything) and ``viewer``
(``WEED_READ_TOKEN``: reads only, for dashboards). A non-loopback bind without
``WEED_AUTH_TOKEN`` generates one at first start and keeps it in ``DATA/auth-token`` (mode
0600). Browsers exchange a token for a session cookie signed with a key derived from the
planner token, so changing the token signs every browser out. The ASGI guard that applies all
this to each request is :mod:`app.guard`.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import ipaddress
import logging
import os
import secrets
import socket
import threading
import time
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

from app.settings import Settings

log = logging.getLogger("weed.app")

PLANNER = "planner"
VIEWER = "viewer"
ROLES = (PLANNER, VIEWER)
TOKEN_FILE = "auth-token"
MIN_TOKEN_CHARS = 16
LOOPBACK_NAMES = frozenset({"localhost", "127.0.0.1", "::1"})
_SESSION_VERSION = "v1"


def is_loopback(host: str) -> bool:
    """Whether binding ``host`` keeps the service on this machine (127.0.0.0/8, ::1, localhost)."""
    name = host.strip().strip("[]").lower()
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def host_name(header: str) -> str:
    """The host name of a ``Host`` header or URL authority, lower case, without the port."""
    value = header.strip().lower()
    if value.startswith("["):  # [::1]:8000
        return value[1 : value.find("]")] if "]" in value else value
    if value.count(":") == 1:
        value = value.split(":", 1)[0]
    return value.rstrip(".")


class AccessConfigError(ValueError):
    """The access settings cannot be used (the message says which and why)."""


@dataclass
class Access:
    """The access policy of one running service."""

    enabled: bool
    planner_token: str = ""
    viewer_token: str = ""
    allowed_hosts: frozenset[str] = LOOPBACK_NAMES
    any_host: bool = False
    public_origin: str = ""  # scheme://host[:port] of WEED_PUBLIC_URL, or ""
    session_s: float = 12 * 3600.0
    secure_cookie: bool = False
    token_file: Path | None = None
    generated: bool = False  # the token was made at this start (print it once)
    _key: bytes = b""
    _planner_digest: bytes = b""
    _viewer_digest: bytes = b""
    _revoked: dict[str, float] = field(default_factory=dict)
    # Checked session values and Host headers, so a request costs a dict lookup rather than
    # an HMAC or a parse (bench/bench_guard.py); bounded, cleared when full.
    _sessions: dict[str, tuple[str, int]] = field(default_factory=dict)
    _hosts: dict[str, bool] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def __post_init__(self) -> None:
        self._planner_digest = hashlib.sha256(self.planner_token.encode()).digest()
        self._viewer_digest = hashlib.sha256(self.viewer_token.encode()).digest()
        self._key = hmac.new(
            self.planner_token.encode(), b"weed session key v1", hashlib.sha256
        ).digest()

    # --- tokens ------------------------------------------------------------------------------

    def role_for_token(self, token: str) -> str | None:
        """The role a presented token grants, or None; compared in constant time."""
        # Digests of equal length compared with compare_digest: the time tells neither how
        # much of a token matched nor how long the real one is. Both comparisons always run.
        given = hashlib.sha256(token.encode()).digest()
        planner = bool(self.planner_token) and hmac.compare_digest(given, self._planner_digest)
        viewer = bool(self.viewer_token) and hmac.compare_digest(given, self._viewer_digest)
        if planner:
            return PLANNER
        if viewer:
            return VIEWER
        return None

    # --- sessions ----------------------------------------------------------------------------

    def new_session(self, role: str, now: float | None = None) -> tuple[str, float]:
        """A signed session value for ``role`` and the time it expires (Unix seconds)."""
        expires = int((now if now is not None else time.time()) + self.session_s)
        nonce = secrets.token_urlsafe(12)
        body = f"{_SESSION_VERSION}.{role}.{expires}.{nonce}"
        return f"{body}.{self._sign(body)}", float(expires)

    def check_session(self, value: str, now: float | None = None) -> str | None:
        """The role of a valid, unexpired, not signed-out session value, else None."""
        known = self._sessions.get(value)
        if known is None:
            parts = value.split(".")
            if len(parts) != 5 or parts[0] != _SESSION_VERSION or parts[1] not in ROLES:
                return None
            body, signature = ".".join(parts[:4]), parts[4]
            if not hmac.compare_digest(signature.encode(), self._sign(body).encode()):
                return None
            try:
                expires = int(parts[2])
            except ValueError:
                return None
            if parts[3] in self._revoked:
                return None
            known = (parts[1], expires)
            with self._lock:
                if len(self._sessions) >= 4096:
                    self._sessions.clear()
                self._sessions[value] = known
        if known[1] <= (now if now is not None else time.time()):
            return None
        return known[0]

    def revoke_session(self, value: str) -> None:
        """Sign a session out: its value stops working now, not only when it expires."""
        parts = value.split(".")
        if len(parts) != 5 or self.check_session(value) is None:
            return
        now = time.time()
        with self._lock:
            # Forget revocations whose sessions have expired anyway, so the set stays small.
            for nonce, expires in list(self._revoked.items()):
                if expires <= now:
                    del self._revoked[nonce]
            self._revoked[parts[3]] = float(parts[2])
            self._sessions.pop(value, None)

    def _sign(self, body: str) -> str:
        digest = hmac.new(self._key, body.encode(), hashlib.sha256).digest()
        return base64.urlsafe_b64encode(digest).rstrip(b"=").decode()

    # --- hosts -------------------------------------------------------------------------------

    def host_allowed(self, host_header: str) -> bool:
        """Whether a request's ``Host`` names this service (DNS rebinding defence)."""
        if self.any_host:
            return True
        known = self._hosts.get(host_header)
        if known is None:
            known = host_name(host_header) in self.allowed_hosts
            if len(self._hosts) >= 1024:  # many names (an attack, a scan): keep the cap
                self._hosts.clear()
            self._hosts[host_header] = known
        return known


def _read_token_file(path: Path) -> str:
    mode = path.stat().st_mode & 0o777
    if mode & 0o077:
        # Someone widened it (a copy, a restore): narrow it again rather than refuse to start.
        log.warning("%s was readable by others (mode %o): set to 0600", path.name, mode)
        path.chmod(0o600)
    token = path.read_text(encoding="utf-8").strip()
    if not token:
        raise AccessConfigError(f"the token file {path.name} in the data folder is empty")
    return token


def _generate_token_file(path: Path) -> str:
    token = secrets.token_urlsafe(32)
    # O_EXCL with the mode at creation: the file is never readable by others, not even briefly.
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(token + "\n")
    return token


def _check_token(name: str, token: str) -> None:
    if token and len(token) < MIN_TOKEN_CHARS:
        raise AccessConfigError(
            f"{name} is too short ({len(token)} characters): use at least {MIN_TOKEN_CHARS}, "
            "e.g. python -c 'import secrets; print(secrets.token_urlsafe(32))'"
        )


def machine_names() -> set[str]:
    """This machine's names and addresses: what "the bound address" means for 0.0.0.0 / ::.

    The addresses of every interface count, not only those the host name resolves to: on a
    LAN the name often resolves to 127.0.1.1 alone, and the machine's own LAN address got 421.
    """
    names: set[str] = set()
    try:
        hostname = socket.gethostname()
        names.update({hostname.lower(), socket.getfqdn().lower()})
        for info in socket.getaddrinfo(hostname, None):
            names.add(str(info[4][0]).lower())
    except OSError:
        pass
    names |= interface_addresses()
    return names


def interface_addresses() -> set[str]:
    """The IPv4 and IPv6 addresses of this machine's interfaces (IPv6 without a zone)."""
    import psutil

    out: set[str] = set()
    for addresses in psutil.net_if_addrs().values():
        for a in addresses:
            if a.family in (socket.AF_INET, socket.AF_INET6):
                out.add(a.address.split("%", 1)[0].lower())
    return out


def public_origin(public_url: str) -> str:
    """``scheme://host[:port]`` of a public URL, or "" when none is set."""
    if not public_url:
        return ""
    parts = urllib.parse.urlsplit(public_url)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        raise AccessConfigError(
            f"WEED_PUBLIC_URL {public_url!r} is not an http:// or https:// address"
        )
    return f"{parts.scheme}://{parts.netloc}".lower()


def resolve_access(settings: Settings) -> Access:
    """Work out the access policy from the settings, making the token file when it is needed."""
    planner = settings.auth_token.get_secret_value().strip()
    viewer = settings.read_token.get_secret_value().strip()
    _check_token("WEED_AUTH_TOKEN", planner)
    _check_token("WEED_READ_TOKEN", viewer)
    if planner and viewer and planner == viewer:
        raise AccessConfigError("WEED_READ_TOKEN must differ from WEED_AUTH_TOKEN")
    origin = public_origin(settings.public_url)
    hosts = set(LOOPBACK_NAMES)
    bind = settings.host.strip().strip("[]").lower()
    if bind in ("0.0.0.0", "::", ""):
        hosts |= machine_names()
    else:
        hosts.add(bind)
    if origin:
        hosts.add(host_name(urllib.parse.urlsplit(origin).netloc))
    extra = [h.strip() for h in settings.allowed_hosts.split(",") if h.strip()]
    hosts |= {host_name(h) for h in extra if h != "*"}
    enabled = bool(planner or viewer) or not is_loopback(settings.host)
    access = Access(
        enabled=enabled,
        allowed_hosts=frozenset(hosts),
        any_host="*" in extra,
        public_origin=origin,
        session_s=settings.session_hours * 3600.0,
        secure_cookie=origin.startswith("https://"),
    )
    if not enabled:
        return access
    token_file: Path | None = None
    generated = False
    if not planner:
        token_file = settings.data_dir / TOKEN_FILE
        if token_file.is_file():
            planner = _read_token_file(token_file)
        else:
            planner, generated = _generate_token_file(token_file), True
    return Access(
        enabled=True,
        planner_token=planner,
        viewer_token=viewer,
        allowed_hosts=access.allowed_hosts,
        any_host=access.any_host,
        public_origin=origin,
        session_s=access.session_s,
        secure_cookie=access.secure_cookie,
        token_file=token_file,
        generated=generated,
    )
