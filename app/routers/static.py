"""The browser UI from ``static/`` and a whitelist of npm files under ``/vendor/``."""

from __future__ import annotations

import mimetypes
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse

from app.deps import SettingsDep
from app.errors import ApiError

# Only these folders of node_modules are served: the dist builds the UI imports.
VENDOR_DIRS: tuple[str, ...] = (
    "leaflet/dist",
    "@geoman-io/leaflet-geoman-free/dist",
    "uplot/dist",
)

# Browsers refuse ES modules served with a non-JavaScript type; do not trust the host's table.
for _ext, _type in (
    (".js", "text/javascript"),
    (".mjs", "text/javascript"),
    (".css", "text/css"),
    (".map", "application/json"),
    (".svg", "image/svg+xml"),
    (".json", "application/json"),
    (".wasm", "application/wasm"),
):
    mimetypes.add_type(_type, _ext)

router = APIRouter(tags=["ui"])


def _vendor_file(node_modules: Path, path: str) -> Path:
    """Resolve ``path`` under a whitelisted dist folder, or raise a 404."""
    if "\x00" in path:
        raise ApiError(404, "no such vendor file")
    for allowed in VENDOR_DIRS:
        if path.startswith(allowed + "/"):
            root = (node_modules / allowed).resolve()
            target = (node_modules / path).resolve()
            if target.is_relative_to(root) and target.is_file():
                return target
            break
    raise ApiError(404, f"no vendor file {path!r}; served folders: {', '.join(VENDOR_DIRS)}")


@router.api_route("/vendor/{path:path}", methods=["GET", "HEAD"], include_in_schema=False)
async def vendor(path: str, settings: SettingsDep) -> FileResponse:
    """Serve a file from a whitelisted npm dist folder."""
    target = _vendor_file(settings.node_modules_dir, path)
    return FileResponse(target, headers={"Cache-Control": "public, max-age=3600"})
