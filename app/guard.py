"""The ASGI guard in front of everything the service answers: Host, sign-in, role and CSRF.

It wraps the whole application (see ``app.main.WeedApp``), ahead of :mod:`app.hotreads`, so
the cached fast answers, the event streams, log downloads, static files and the replay's
websocket are all behind the same checks. In order:

1. the ``Host`` must be one of the accepted names (421 otherwise), loopback included: a page
   on a rebound DNS name cannot reach the API from a browser;
2. with access control on, a credential: ``Authorization: Bearer TOKEN`` or the session
   cookie (401; a browser asking for a page is sent to ``/login.html`` instead);
3. a viewer may only read (403 for anything but GET, HEAD and OPTIONS);
4. a state-changing request (and every websocket) that a browser sends must be same-origin:
   a cross-site form post carries a foreign ``Origin`` or ``Sec-Fetch-Site: cross-site``
   and is refused (403). A request with a cookie and neither header is refused too; one
   with neither and no cookie comes from a program (curl, a script) and passes.

The role granted is left in ``scope["weed.role"]`` for the routes. Wrong bearer tokens are
counted per client address with failed sign-ins (:mod:`app.throttle`): past the limit they
answer 429. Every refusal closes the connection, so a client refused at its headers cannot
hold one of its address's connections by trickling the body it announced.
"""

from __future__ import annotations

import json
import time
import urllib.parse

from starlette.types import ASGIApp, Receive, Scope, Send

from app.access import PLANNER, VIEWER, Access, host_name
from app.throttle import Failures, retry_after

SESSION_COOKIE = "weed_session"
_COOKIE_NAME = SESSION_COOKIE.encode()
_COOKIE_PREFIX = _COOKIE_NAME + b"="
LOGIN_PAGE = "/login.html"
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
# Reachable without signing in: the sign-in page and what it loads, the health check the
# container's probe calls, and sign-in/out themselves.
OPEN_PATHS = frozenset(
    {
        "/api/health",
        LOGIN_PAGE,
        "/js/login.js",
        "/css/app.css",
        "/favicon.ico",
        "/api/auth/login",
        "/api/auth/logout",
        "/api/auth/session",
    }
)


def _headers(scope: Scope) -> dict[bytes, bytes]:
    return {name: value for name, value in scope["headers"]}


def session_cookie(headers: dict[bytes, bytes]) -> str | None:
    """The value of the session cookie a request carries, if any."""
    raw = headers.get(b"cookie")
    if not raw or _COOKIE_PREFIX not in raw:
        return None
    # A plain split, not http.cookies: SimpleCookie took ~100 us a request, and the value
    # (letters, digits, '-', '_', '.') needs no unquoting.
    for part in raw.split(b";"):
        name, sep, value = part.strip().partition(b"=")
        if sep and name == _COOKIE_NAME:
            return value.decode("latin-1").strip('"')
    return None


def client_address(scope: Scope) -> str:
    """The client's address as the throttle keys it (the proxy's client when it is trusted)."""
    client = scope.get("client")
    return str(client[0]) if client else "?"


def _error_body(message: str) -> bytes:
    return json.dumps({"detail": {"message": message}}, separators=(",", ":")).encode()


class Guard:
    """Check every HTTP request and websocket before it reaches the app."""

    def __init__(self, app: ASGIApp, access: Access, failures: Failures | None = None) -> None:
        self.app = app
        self.access = access
        self.failures = failures if failures is not None else Failures()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        refusal = self._refusal(scope)
        if refusal is None:
            await self.app(scope, receive, send)
            return
        status, message, extra = refusal
        if kind == "websocket":
            # Closing before accepting makes the server answer the handshake with 403.
            await send({"type": "websocket.close", "code": 1008, "reason": message[:120]})
            return
        body = _error_body(message)
        headers = [
            (b"content-type", b"application/json"),
            (b"content-length", str(len(body)).encode()),
            (b"cache-control", b"no-store"),
            # The body a refused client announced is never read: close rather than wait.
            (b"connection", b"close"),
            *extra,
        ]
        await send({"type": "http.response.start", "status": status, "headers": headers})
        head = scope["method"] == "HEAD"
        await send({"type": "http.response.body", "body": b"" if head else body})

    def _refusal(self, scope: Scope) -> tuple[int, str, list[tuple[bytes, bytes]]] | None:
        """Why a request is refused (status, message, extra headers), or None to let it in."""
        access = self.access
        headers = _headers(scope)
        host = headers.get(b"host", b"").decode("latin-1")
        if not host:
            return 400, "the request has no Host header", []
        if not access.host_allowed(host):
            return (
                421,
                f"this service does not answer for host {host_name(host)!r}; "
                "add it to WEED_ALLOWED_HOSTS if it is meant to",
                [],
            )
        method = scope.get("method", "GET")
        path: str = scope["path"]
        cookie = session_cookie(headers)
        role: str | None = PLANNER  # access off: everyone may do everything
        via_cookie = False
        if access.enabled:
            if path in OPEN_PATHS:
                role = None  # answered to anyone; the routes check what they need themselves
            else:
                role, via_cookie, problem = self._credential(headers, cookie)
                if role is None:
                    if b"authorization" in headers:
                        wait = self._count_failure(scope)
                        if wait > 0:
                            return (
                                429,
                                "too many failed credentials from this address; try again "
                                f"in {retry_after(wait)} s",
                                [(b"retry-after", retry_after(wait).encode())],
                            )
                    return self._unauthorized(scope, headers, problem)
        scope["weed.role"] = role
        if role == VIEWER and method not in SAFE_METHODS:
            return 403, f"a read-only token cannot {method} {path}", []
        if scope["type"] == "websocket" or method not in SAFE_METHODS:
            problem = self._cross_site(headers, host, via_cookie or cookie is not None)
            if problem:
                return 403, problem, []
        return None

    def _credential(
        self, headers: dict[bytes, bytes], cookie: str | None
    ) -> tuple[str | None, bool, str]:
        """(role, whether it came from the cookie, why there is none) for a request."""
        auth = headers.get(b"authorization", b"").decode("latin-1").strip()
        if auth:
            scheme, _, token = auth.partition(" ")
            if scheme.lower() != "bearer" or not token.strip():
                return None, False, "the Authorization header must be 'Bearer TOKEN'"
            role = self.access.role_for_token(token.strip())
            return role, False, "the bearer token is not valid"
        if cookie is not None:
            role = self.access.check_session(cookie)
            return role, True, "the sign-in has expired or was signed out: sign in again"
        return (
            None,
            False,
            (f"sign in required: send Authorization: Bearer TOKEN, or sign in at {LOGIN_PAGE}"),
        )

    def _count_failure(self, scope: Scope) -> float:
        """Count a wrong bearer token; the seconds its address is throttled for (0: not)."""
        client, now = client_address(scope), time.time()
        wait = self.failures.blocked_for(client, now)
        if wait <= 0:
            self.failures.add(client, now)
        return wait

    def _unauthorized(
        self, scope: Scope, headers: dict[bytes, bytes], problem: str
    ) -> tuple[int, str, list[tuple[bytes, bytes]]]:
        accept = headers.get(b"accept", b"").decode("latin-1")
        page = scope["type"] == "http" and scope["method"] == "GET"
        if page and "text/html" in accept and not scope["path"].startswith("/api/"):
            # A browser opening a page: to the sign-in page, then back here. The Location is
            # a path, never built from the request's Host.
            target = scope["path"] + (
                "?" + scope["query_string"].decode("latin-1") if scope["query_string"] else ""
            )
            location = f"{LOGIN_PAGE}?next={urllib.parse.quote(target, safe='')}"
            return 303, problem, [(b"location", location.encode())]
        return 401, problem, [(b"www-authenticate", b'Bearer realm="weed"')]

    def _cross_site(self, headers: dict[bytes, bytes], host: str, has_cookie: bool) -> str:
        """Why a browser request is cross-site (CSRF, websocket hijacking), or ""."""
        origin = headers.get(b"origin")
        if origin is not None:
            value = origin.decode("latin-1").strip().lower()
            if value == "null":
                return "cross-origin request refused: Origin is 'null'"
            if self.access.public_origin and value == self.access.public_origin:
                return ""
            netloc = urllib.parse.urlsplit(value).netloc
            if netloc and netloc == host.strip().lower():
                return ""
            return f"cross-origin request refused: Origin {value!r} is not this site"
        site = headers.get(b"sec-fetch-site")
        if site is not None and site.decode("latin-1").lower() not in ("same-origin", "none"):
            return "cross-site request refused (Sec-Fetch-Site)"
        if has_cookie:
            return "a signed-in browser request must carry an Origin header"
        return ""
