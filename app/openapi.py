"""An OpenAPI document that describes what the service does, and 405s for wrong methods.

FastAPI's generated document declared only 200 and a 422 whose ``detail`` is an array,
while every error here is ``{"detail": {"message", "problems", ...}}`` (:mod:`app.errors`)
and routes also answer 400, 404, 409, 412, 413, 415, 428 and 503. :func:`openapi_document`
takes FastAPI's document and declares, per operation, the errors it can answer with the
one error shape, those the guard (:mod:`app.guard`) answers ahead of the routes included
(400/421 on Host, 401 without a credential, 403 on writes); declares the bearer token and
the session cookie as security schemes, required only while access control is on; gives the
media types of answers that are not JSON (tiles, images, PMTiles with 206 ranges, logs);
marks ``If-Match`` required where the route answers 428 without it; and removes the default
of the union tag ``mode`` of headings, which the server requires.

:data:`fallback` answers any ``/api/...`` path that no route took: 405 with the ``Allow``
the path's routes have, or 404; without it such requests fell through to the static files.
"""

from __future__ import annotations

from typing import Any, Final

from fastapi import FastAPI, Request
from fastapi.openapi.utils import get_openapi
from fastapi.responses import JSONResponse
from fastapi.routing import APIRoute, APIRouter
from pydantic import BaseModel, ConfigDict, Field

from app.guard import OPEN_PATHS, SAFE_METHODS, SESSION_COOKIE
from app.schemas import Problem
from weed_core.mission.formats import FORMATS


class ErrorDetail(BaseModel):
    """What went wrong: a one-line message, and where for input errors."""

    model_config = ConfigDict(extra="allow")

    message: str = Field(description="one line naming the input and what is wrong with it")
    problems: list[Problem] | None = Field(
        None, description="each problem located by file, item and field"
    )


class ErrorBody(BaseModel):
    """The body of every error response."""

    detail: ErrorDetail


_REASONS: Final = {
    400: "malformed request (no Host header, a body that is not JSON, an unknown format)",
    401: "sign-in required: no credential, or one that is not valid (access control on)",
    403: "refused: a read-only token writing, or a cross-site browser request",
    404: "no such mission, revision, run, campaign, image, imagery pack or link",
    409: "the request conflicts with the resource's state",
    412: "If-Match names a revision that is not the current one",
    413: "a body, upload or mission over its size or count limit",
    415: "a body of the wrong media type",
    422: "the input is invalid; problems name item and field",
    421: "the Host header names a host this service does not answer for",
    428: "If-Match is required",
    429: "too many at once (campaigns, plans, failed sign-ins); see Retry-After",
    502: "the vehicle refused, stopped answering or sent what we cannot read (vehicle links)",
    503: "busy (the run queue or the upload parsers are full) or stopping; see Retry-After",
}

# Operations whose errors go past the rules below, keyed by (method, path).
_EXTRA: Final[dict[tuple[str, str], set[int]]] = {
    ("put", "/api/missions/{mission_id}"): {412, 428},
    ("post", "/api/missions/{mission_id}/revisions/{revision}/restore"): {412, 413, 428},
    ("delete", "/api/missions/{mission_id}"): {412},
    ("post", "/api/runs/{run_id}/cancel"): {409},
    ("get", "/api/missions/{mission_id}/export"): {400},
    ("get", "/api/runs/{run_id}/replay"): {503},
    ("post", "/api/missions/{mission_id}/runs"): {503},
    ("post", "/api/missions/validate"): {503},
    ("post", "/api/runs/import"): {404},
    ("post", "/api/missions/import"): {404, 412},  # ?into=: no such mission, a stale If-Match
    ("get", "/api/runs/{run_id}/comparison"): {409},
    ("post", "/api/missions/{mission_id}/campaigns"): {429, 503},
    ("post", "/api/campaigns/{campaign_id}/cancel"): {409},
    ("delete", "/api/campaigns/{campaign_id}"): {409},
    ("post", "/api/campaigns/{campaign_id}/runs/{index}/replay"): {409, 503},
    ("delete", "/api/tiles/{name}"): {409},
    ("post", "/api/missions/{mission_id}/plans"): {429, 503},
    ("post", "/api/plans/{plan_id}/accept"): {409, 412, 428, 503},
    ("post", "/api/plans/{plan_id}/cancel"): {409},
    ("post", "/api/auth/login"): {401, 429},
    ("post", "/api/links"): {404, 409},
    ("post", "/api/links/{link_id}/upload"): {409, 502},
    ("post", "/api/links/{link_id}/download"): {409, 502},
    ("post", "/api/links/{link_id}/command"): {409, 502},
}
_BINARY: Final = {"schema": {"type": "string", "format": "binary"}}
_TILE: Final = "/tiles/{name}/{z}/{x}/{y}.{ext}"
_CONDITIONAL: Final = frozenset({"/api/missions", "/api/missions/{mission_id}"})
_TILE_TYPES: Final = {media: _BINARY for media in ("image/png", "image/jpeg", "image/webp")}
_PMTILES: Final = "/tiles/{name}.pmtiles"
_PMTILES_TYPES: Final = {"application/vnd.pmtiles": _BINARY}
# Successful answers that are not JSON, keyed by (method, path).
_CONTENT: Final[dict[tuple[str, str], dict[str, Any]]] = {
    **{(method, _TILE): _TILE_TYPES for method in ("get", "head")},
    **{(method, _PMTILES): _PMTILES_TYPES for method in ("get", "head")},
    ("get", "/api/runs/{run_id}/images/{n}"): {
        **_TILE_TYPES,
        "application/octet-stream": _BINARY,
    },
    ("get", "/api/runs/{run_id}/log.mcap"): {"application/octet-stream": _BINARY},
    ("get", "/api/runs/{run_id}/replay.viser"): {"application/octet-stream": _BINARY},
    ("get", "/api/runs/{run_id}/replay.html"): {"text/html": {"schema": {"type": "string"}}},
    ("get", "/api/runs/{run_id}/stream"): {"text/event-stream": {"schema": {"type": "string"}}},
    ("get", "/api/links/{link_id}/events"): {"text/event-stream": {"schema": {"type": "string"}}},
    ("get", "/api/missions/{mission_id}/export"): {
        fmt.media_type: {"schema": {}} if "json" in fmt.media_type else _BINARY
        for fmt in FORMATS.values()
    },
}
_IF_MATCH_REQUIRED: Final = {code for code, codes in _EXTRA.items() if 428 in codes}


def _errors_of(method: str, path: str, operation: dict[str, Any], signed_in: bool) -> set[int]:
    # The guard (app.guard) answers ahead of the routes: 400 without Host, 421 for a foreign
    # Host, 401 without a credential (access control on), 403 for a viewer's or a cross-site
    # browser's write.
    codes = {400, 421}
    if signed_in and path not in OPEN_PATHS:
        codes.add(401)
    if method.upper() not in SAFE_METHODS:
        codes.add(403)
    if operation.get("parameters") or operation.get("requestBody"):
        codes.add(422)
    if "{" in path:
        codes.add(404)
    if "requestBody" in operation:
        codes |= {400, 413, 415}
        content = operation["requestBody"].get("content", {})
        if "multipart/form-data" in content or operation.get("x-weed-mission-body"):
            codes.add(503)  # the parse pool is full
    return codes | _EXTRA.get((method, path), set())


def _security(doc: dict[str, Any], signed_in: bool) -> None:
    """Declare the bearer token and the session cookie; optional when access control is off."""
    doc["components"]["securitySchemes"] = {
        "bearerToken": {
            "type": "http",
            "scheme": "bearer",
            "description": "WEED_AUTH_TOKEN (planner) or WEED_READ_TOKEN (viewer, reads only)",
        },
        "sessionCookie": {
            "type": "apiKey",
            "in": "cookie",
            "name": SESSION_COOKIE,
            "description": "set by POST /api/auth/login",
        },
    }
    required: list[dict[str, list[str]]] = [{"bearerToken": []}, {"sessionCookie": []}]
    for path, item in doc.get("paths", {}).items():
        for operation in item.values():
            if path in OPEN_PATHS:
                operation["security"] = []
            else:
                operation["security"] = required if signed_in else [*required, {}]


def _declare_errors(doc: dict[str, Any], signed_in: bool) -> None:
    ref = {"$ref": "#/components/schemas/ErrorBody"}
    for path, item in doc.get("paths", {}).items():
        if not path.startswith(("/api/", "/tiles/")):
            continue
        for method, operation in item.items():
            responses = operation.setdefault("responses", {})
            for code in sorted(_errors_of(method, path, operation, signed_in)):
                responses[str(code)] = {
                    "description": _REASONS[code],
                    "content": {"application/json": {"schema": ref}},
                }
            content = _CONTENT.get((method, path))
            if content is not None:
                ok = next(code for code in responses if code.startswith("2"))
                responses[ok]["content"] = content
            if (method, path) in _IF_MATCH_REQUIRED:
                for param in operation.get("parameters", []):
                    if param.get("in") == "header" and param.get("name") == "if-match":
                        param["required"] = True
                        param["schema"] = {"type": "string", "minLength": 1}
            if path == _TILE:
                responses["304"] = {"description": "the tile is unchanged (If-None-Match)"}
            if method == "get" and path in _CONDITIONAL:  # app.conditional
                responses["304"] = {"description": "unchanged since the ETag in If-None-Match"}
            if path == _PMTILES:
                responses["206"] = {
                    "description": "the requested byte range (Range), or ranges as multipart",
                    "content": {**_PMTILES_TYPES, "multipart/byteranges": _BINARY},
                }
                responses["416"] = {
                    "description": "the range is outside the file",
                    "content": {"application/json": {"schema": ref}},
                }


def _require_union_tags(schemas: dict[str, Any]) -> None:
    """The discriminator ``mode`` has to be sent: no default, and required."""
    for schema in schemas.values():
        mode = schema.get("properties", {}).get("mode")
        if isinstance(mode, dict) and "const" in mode and "default" in mode:
            del mode["default"]
            required = schema.setdefault("required", [])
            if "mode" not in required:
                required.insert(0, "mode")


def openapi_document(app: FastAPI) -> dict[str, Any]:
    """The service's OpenAPI document (built once, then kept)."""
    if app.openapi_schema:
        return app.openapi_schema
    doc = get_openapi(
        title=app.title, version=app.version, description=app.description, routes=app.routes
    )
    schemas = doc.setdefault("components", {}).setdefault("schemas", {})
    schemas.pop("HTTPValidationError", None)
    schemas.pop("ValidationError", None)
    for name, schema in (("ErrorBody", ErrorBody), ("Problem", Problem)):
        body = schema.model_json_schema(ref_template="#/components/schemas/{model}")
        for sub, sub_schema in body.pop("$defs", {}).items():
            schemas.setdefault(sub, sub_schema)
        schemas[name] = body
    signed_in = bool(getattr(app.state, "access", None) and app.state.access.enabled)
    _security(doc, signed_in)
    _declare_errors(doc, signed_in)
    _require_union_tags(schemas)
    app.openapi_schema = doc
    return doc


fallback = APIRouter(include_in_schema=False)

_METHODS: Final = ["GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"]


@fallback.api_route("/api/{rest:path}", methods=_METHODS)
async def no_such_endpoint(request: Request, rest: str) -> JSONResponse:
    """405 with ``Allow`` when the path exists with other methods, else 404."""
    return _refuse(request)


async def wrong_method(request: Request) -> JSONResponse:
    """405 with ``Allow``, on a literal path a templated sibling would otherwise take."""
    return _refuse(request)


def refuse_other_methods(router: APIRouter, path: str, allowed: set[str]) -> None:
    """Answer 405 on ``path`` for every method but ``allowed``.

    Add it ahead of the sibling template: without it ``GET /api/missions/import`` is taken
    by ``GET /api/missions/{mission_id}`` and answers 404 for a mission called "import".
    """
    methods = [m for m in _METHODS if m not in allowed]
    router.add_api_route(path, wrong_method, methods=methods, include_in_schema=False)


def _refuse(request: Request) -> JSONResponse:
    allowed = _allowed_methods(request)
    if allowed:
        methods = ", ".join(allowed)
        message = f"{request.method} is not allowed on {request.url.path}; use {methods}"
        return JSONResponse(
            {"detail": {"message": message, "allowed": allowed}},
            status_code=405,
            headers={"Allow": methods},
        )
    message = f"no API endpoint at {request.url.path}"
    return JSONResponse({"detail": {"message": message}}, status_code=404)


def _api_routes(routes: list[Any]) -> list[APIRoute]:
    """The app's routes in the order they match, out of FastAPI's included-router wrappers."""
    found: list[APIRoute] = []
    for route in routes:
        inner = getattr(route, "original_router", None)
        if inner is fallback:
            continue
        if inner is not None:
            found.extend(_api_routes(inner.routes))
        elif isinstance(route, APIRoute) and route.endpoint is not wrong_method:
            found.append(route)
    return found


def _allowed_methods(request: Request) -> list[str]:
    """The methods of the most literal path template that matches the request's path.

    ``/api/runs/import`` also fits ``/api/runs/{run_id}``; the OpenAPI document lists them
    apart, and ``Allow`` names the methods of the literal one.
    """
    path = request.url.path
    routes = _api_routes(request.app.router.routes)
    templates = {r.path for r in routes if r.path_regex.match(path)}
    if not templates:
        return []
    # The most literal template is the resource (the import route, not a mission called so).
    template = min(templates, key=lambda t: (t.count("{"), t))
    methods: set[str] = set()
    for route in routes:
        if route.path == template:
            methods |= route.methods or set()
    return [m for m in _METHODS if m in methods]
