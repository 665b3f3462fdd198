"""One error shape for every failure: ``{"detail": {"message": ..., "problems": [...]}}``.

A problem names where the input is wrong the way the mission formats do: ``file`` (the upload,
or ``"body"``), ``item`` (``routes[0].waypoints[3]``), ``field`` (``lat``) and ``message``.
"""

from __future__ import annotations

import logging
import secrets
from collections.abc import Iterable, Sequence
from typing import Any, Final

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import ValidationError
from starlette.exceptions import HTTPException as StarletteHTTPException

log = logging.getLogger("weed.app")


class ApiError(Exception):
    """An error answered with ``status`` and the common error body."""

    def __init__(
        self,
        status: int,
        message: str,
        *,
        problems: Sequence[dict[str, Any]] = (),
        headers: dict[str, str] | None = None,
        **extra: Any,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.message = message
        self.problems = list(problems)
        self.headers = headers
        self.extra = extra

    def __reduce__(self) -> tuple[Any, ...]:
        # Raised in a parse worker process (app.parsepool) and re-raised here: keep it whole.
        return (_rebuild, (self.status, self.message, self.problems, self.headers, self.extra))

    def body(self) -> dict[str, Any]:
        """The JSON body of the response."""
        detail: dict[str, Any] = {"message": self.message, **self.extra}
        if self.problems:
            detail["problems"] = self.problems
        return {"detail": detail}


def _rebuild(
    status: int,
    message: str,
    problems: list[dict[str, Any]],
    headers: dict[str, str] | None,
    extra: dict[str, Any],
) -> ApiError:
    return ApiError(status, message, problems=problems, headers=headers, **extra)


def describe(exc: BaseException) -> str:
    """Say what went wrong in words for the user: never the bare name of the exception."""
    if isinstance(exc, MemoryError):
        return "it needs more memory than the server allows"
    text = str(exc).strip()
    return text or "an internal error stopped it (the server log has the details)"


def not_found(what: str, ident: str) -> ApiError:
    """A 404 naming the kind of thing and its id."""
    return ApiError(404, f"no {what} with id {ident!r}")


def _format_loc(loc: Iterable[int | str]) -> tuple[str, str]:
    """Split a pydantic location into the item (up to the last list index) and the field."""
    parts = list(loc)
    last_index = max((i for i, p in enumerate(parts) if isinstance(p, int)), default=-1)
    item = ""
    for p in parts[: last_index + 1]:
        item += f"[{p}]" if isinstance(p, int) else (f".{p}" if item else str(p))
    rest = [str(p) for p in parts[last_index + 1 :]]
    if not item:
        # A mission-wide section such as settings.sonar: the section is the item.
        if len(rest) > 1:
            return rest[0], ".".join(rest[1:])
        return "mission", ".".join(rest)
    return item, ".".join(rest)


def problems_from_errors(errors: Iterable[Any], file: str = "body") -> list[dict[str, Any]]:
    """Turn pydantic error dicts into problems that name the item and field."""
    problems: list[dict[str, Any]] = []
    for err in errors:
        loc = [p for p in err.get("loc", ()) if p not in ("body",)]
        # Discriminated unions put the tag in the location ('heading', 'hold', 'heading_deg');
        # it is not a field the user wrote, so it goes.
        tag = err.get("ctx", {}).get("discriminator") if isinstance(err.get("ctx"), dict) else None
        loc = [p for p in loc if p != tag]
        etype = err.get("type", "")
        message = str(err.get("msg", "invalid"))
        if etype == "json_invalid":
            reason = err.get("ctx", {}).get("error", "")
            pos = loc[-1] if loc and isinstance(loc[-1], int) else None
            where = f" at character {pos}" if pos is not None else ""
            problems.append(
                {
                    "file": file,
                    "item": "body",
                    "field": "",
                    "message": f"malformed JSON{where}: {reason}".rstrip(": "),
                }
            )
            continue
        if message.startswith("Value error, "):
            message = message[len("Value error, ") :]
        item, field = _format_loc(loc)
        problems.append({"file": file, "item": item, "field": field, "message": message})
    return problems


def summarize(problems: Sequence[dict[str, Any]], what: str) -> str:
    """One line for ``detail.message``: the first problem and how many more."""
    if not problems:
        return f"{what} is invalid"
    p = problems[0]
    where = ".".join(x for x in (p.get("item", ""), p.get("field", "")) if x)
    first = f"{where}: {p['message']}" if where else p["message"]
    more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
    return f"{what} is invalid: {first}{more}"


MISSION_BODY: Final = {"x-weed-mission-body": True}
"""``openapi_extra`` of a route whose body is a mission: its errors are located the way the
mission file readers locate them (``routes[0] 'primary' waypoints[2]``), from the raw body."""


def _mission_body_problems(request: Request, exc: RequestValidationError) -> list[dict[str, Any]]:
    route = request.scope.get("route")
    extra = getattr(route, "openapi_extra", None) or {}
    errors = exc.errors()
    if not extra.get("x-weed-mission-body") or any(e.get("type") == "json_invalid" for e in errors):
        return []
    if not all(tuple(e.get("loc", ()))[:1] == ("body",) for e in errors):
        return []
    from app.missionio import validation_problems
    from weed_core.mission import Mission

    try:
        Mission.model_validate(exc.body)
    except ValidationError as again:
        return validation_problems(again, exc.body)
    return []


def install_handlers(app: FastAPI) -> None:
    """Route every exception to the common error body; nothing escapes as a bare 500."""

    @app.exception_handler(ApiError)
    async def _api_error(_: Request, exc: ApiError) -> JSONResponse:
        return JSONResponse(exc.body(), status_code=exc.status, headers=exc.headers)

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(_: Request, exc: StarletteHTTPException) -> JSONResponse:
        detail = exc.detail
        body = detail if isinstance(detail, dict) else {"message": str(detail)}
        return JSONResponse({"detail": body}, status_code=exc.status_code, headers=exc.headers)

    @app.exception_handler(RequestValidationError)
    async def _request_invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        problems = _mission_body_problems(request, exc) or problems_from_errors(exc.errors())
        status = 400 if any(p["item"] == "body" and not p["field"] for p in problems) else 422
        body = {"detail": {"message": summarize(problems, "request"), "problems": problems}}
        return JSONResponse(body, status_code=status)

    @app.exception_handler(ValidationError)
    async def _model_invalid(_: Request, exc: ValidationError) -> JSONResponse:
        problems = problems_from_errors(exc.errors())
        body = {"detail": {"message": summarize(problems, "mission"), "problems": problems}}
        return JSONResponse(body, status_code=422)

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        return unexpected_response(request.method, request.url.path, exc)


def unexpected_response(method: str, path: str, exc: BaseException) -> JSONResponse:
    """The answer to an exception no handler knew: logged in full, told to the client plainly.

    The client reads neither the exception's name nor its text (they can hold server paths);
    the incident id finds the full trace in the server log.
    """
    incident = secrets.token_hex(4)
    if isinstance(exc, MemoryError):
        log.error("out of memory on %s %s (incident %s)", method, path, incident)
        message = f"the request needs more memory than the server can give it (incident {incident})"
        body = {"detail": {"message": message, "incident": incident}}
        return JSONResponse(body, status_code=413)
    log.error("unexpected error on %s %s (incident %s)", method, path, incident, exc_info=exc)
    message = f"internal error; the server log has the details (incident {incident})"
    return JSONResponse({"detail": {"message": message, "incident": incident}}, status_code=500)
