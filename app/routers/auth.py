"""Browser sign-in: trade a token for a session cookie, sign out, and say who is signed in.

The cookie is HttpOnly (page scripts cannot read it), SameSite=Strict (other sites' requests
do not carry it), Secure when ``WEED_PUBLIC_URL`` is https, and signed and expiring (see
:class:`app.access.Access`). Failed sign-ins are counted per client address with the failed
bearer tokens (:mod:`app.throttle`): past the limit, wrong tokens answer 429; a right one is
always let in.
"""

from __future__ import annotations

import time
from typing import Any

from fastapi import APIRouter, Request, Response
from pydantic import BaseModel, Field

from app.access import PLANNER, Access
from app.errors import ApiError
from app.guard import SESSION_COOKIE, client_address, session_cookie
from app.throttle import retry_after

router = APIRouter(prefix="/api/auth", tags=["access"])


class Login(BaseModel):
    """A sign-in: the planner or the read-only token."""

    token: str = Field(
        min_length=1, max_length=512, description="WEED_AUTH_TOKEN or WEED_READ_TOKEN"
    )


def _access(request: Request) -> Access:
    access: Access = request.app.state.access
    return access


@router.post("/login")
async def login(body: Login, request: Request, response: Response) -> dict[str, Any]:
    """Check a token and, when it is valid, set the session cookie that signs the browser in."""
    access = _access(request)
    if not access.enabled:
        return {"auth_required": False, "role": PLANNER, "expires_at": None}
    failures = request.app.state.failures
    client = client_address(request.scope)
    now = time.time()
    # The token is checked first: a right one signs in even from a throttled address.
    role = access.role_for_token(body.token.strip())
    if role is None:
        wait = failures.blocked_for(client, now)
        if wait > 0:
            raise ApiError(
                429,
                f"too many failed sign-ins from this address; try again in {retry_after(wait)} s",
                headers={"Retry-After": retry_after(wait), "Connection": "close"},
            )
        failures.add(client, now)
        raise ApiError(
            401,
            "the token is not valid",
            problems=[{"file": "body", "item": "body", "field": "token", "message": "not valid"}],
            headers={"Connection": "close"},
        )
    value, expires = access.new_session(role, now)
    response.set_cookie(
        SESSION_COOKIE,
        value,
        max_age=int(access.session_s),
        path="/",
        httponly=True,
        samesite="strict",
        secure=access.secure_cookie,
    )
    return {"auth_required": True, "role": role, "expires_at": expires}


@router.post("/logout")
async def logout(request: Request, response: Response) -> dict[str, Any]:
    """Sign the browser out: the session stops working and the cookie is removed."""
    access = _access(request)
    value = session_cookie({k: v for k, v in request.scope["headers"]})
    if value is not None:
        access.revoke_session(value)
    response.delete_cookie(
        SESSION_COOKIE, path="/", httponly=True, samesite="strict", secure=access.secure_cookie
    )
    return {"signed_out": value is not None}


@router.get("/session")
async def session(request: Request) -> dict[str, Any]:
    """Whether sign-in is required and the role of this request's credential (null: none)."""
    access = _access(request)
    if not access.enabled:
        return {"auth_required": False, "role": PLANNER}
    headers = {k: v for k, v in request.scope["headers"]}
    role: str | None = None
    auth = headers.get(b"authorization", b"").decode("latin-1")
    if auth.lower().startswith("bearer "):
        role = access.role_for_token(auth[7:].strip())
    else:
        value = session_cookie(headers)
        role = access.check_session(value) if value is not None else None
    return {"auth_required": True, "role": role}
