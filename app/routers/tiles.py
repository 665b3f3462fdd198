"""Offline imagery: list, upload and delete packs; serve their tiles and PMTiles files."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Depends, Request, Response
from fastapi.responses import FileResponse
from starlette.concurrency import run_in_threadpool
from starlette.responses import MalformedRangeHeader, RangeNotSatisfiable

from app.deps import SettingsDep
from app.errors import ApiError
from app.importpool import ImportPool
from app.tilebounds import TooLargeError
from app.tilepacks import CONTENT_TYPES, TilePack, TilePackError, check_pack
from app.tileregistry import TileRegistry
from app.uploads import multipart_openapi, receive_upload

router = APIRouter(tags=["imagery"])

# Tiles of a pack never change under the same name (an upload gets a fresh name), so the
# browser may keep them a day; revalidation is by ETag (format, name, size and mtime).
TILE_CACHE = "public, max-age=86400"


async def get_tiles(request: Request) -> TileRegistry:
    """The imagery packs."""
    registry: TileRegistry = request.app.state.tiles
    return registry


TilesDep = Annotated[TileRegistry, Depends(get_tiles)]


def _pack(tiles: TileRegistry, name: str) -> TilePack:
    pack = tiles.get(name)
    if pack is None:
        known = ", ".join(p.info.name for p in tiles.all()) or "none"
        raise ApiError(404, f"no imagery pack {name!r}; packs: {known}")
    return pack


@router.get("/api/tiles")
async def list_packs(tiles: TilesDep) -> dict[str, Any]:
    """List the imagery packs with name, format, bounds, zoom range and attribution."""
    return {"packs": [p.info.as_json() for p in tiles.all()]}


@router.post(
    "/api/tiles",
    status_code=201,
    openapi_extra=multipart_openapi("an MBTiles or PMTiles file of raster tiles"),
)
async def upload_pack(request: Request, tiles: TilesDep, settings: SettingsDep) -> dict[str, Any]:
    """Store an uploaded MBTiles or PMTiles pack in the data folder and list it."""
    upload = await receive_upload(request, settings.data_dir / "tmp")
    name, label = tiles.reserve(upload.filename)
    try:
        # Checked in an import worker, under its caps and with the deadlines of
        # app.tilebounds; no lock is held meanwhile, so other uploads and deletes go on.
        pool: ImportPool = request.app.state.import_pool
        info = await pool.run(check_pack, upload.path, name, label)
        pack = await run_in_threadpool(tiles.add_checked, upload.path, info)
    except TilePackError as exc:
        raise ApiError(
            422,
            f"{exc.file} is not a usable imagery pack: {exc.reason}",
            problems=[{"file": exc.file, "item": "pack", "field": "file", "message": exc.reason}],
        ) from None
    finally:
        tiles.release(name)
        upload.discard()
    return pack.info.as_json()


@router.delete("/api/tiles/{name}", status_code=204)
async def delete_pack(name: str, tiles: TilesDep) -> Response:
    """Delete an uploaded pack (packs given with --tiles stay)."""
    pack = _pack(tiles, name)
    if not pack.info.uploaded:
        raise ApiError(
            409, f"pack {name!r} was given at start (--tiles); it cannot be deleted here"
        )
    await run_in_threadpool(tiles.delete, name)
    return Response(status_code=204)


# GET and HEAD as two routes: one api_route with both methods gave both operations the GET's
# operation id, and FastAPI warned "Duplicate Operation ID" on every /openapi.json.
@router.get("/tiles/{name}/{z}/{x}/{y}.{ext}")
@router.head("/tiles/{name}/{z}/{x}/{y}.{ext}")
async def tile(
    name: str, z: int, x: int, y: int, ext: str, request: Request, tiles: TilesDep
) -> Response:
    """Serve one tile of a pack (XYZ scheme, rows from the north); 404 where there is none."""
    pack = _pack(tiles, name)
    if ext != pack.info.tile_type:
        raise ApiError(404, f"pack {name!r} holds .{pack.info.tile_type} tiles, not .{ext}")
    etag = f'"{name}-{z}-{x}-{y}-{pack.path.stat().st_mtime_ns:x}"'
    headers = {"Cache-Control": TILE_CACHE, "ETag": etag}
    if request.headers.get("if-none-match") == etag:
        return Response(status_code=304, headers=headers)
    try:
        data = await run_in_threadpool(pack.tile, z, x, y)
    except TooLargeError as exc:
        raise ApiError(422, f"pack {name!r}: {exc}") from None
    if data is None:
        raise ApiError(404, f"pack {name!r} has no tile {z}/{x}/{y}")
    return Response(data, media_type=CONTENT_TYPES[ext], headers=headers)


@router.get("/tiles/{name}.pmtiles")
@router.head("/tiles/{name}.pmtiles")
async def pmtiles_file(name: str, request: Request, tiles: TilesDep) -> FileResponse:
    """Serve a PMTiles pack whole, with range requests, for readers in the browser."""
    pack = _pack(tiles, name)
    if pack.info.format != "pmtiles":
        raise ApiError(404, f"pack {name!r} is {pack.info.format}, not pmtiles")
    _check_range(request.headers.get("range"), pack.path.stat().st_size, name)
    return FileResponse(
        pack.path,
        media_type="application/vnd.pmtiles",
        headers={"Cache-Control": TILE_CACHE},
        filename=None,
    )


def _check_range(header: str | None, size: int, name: str) -> None:
    """Refuse a Range the file cannot answer with the error shape (Starlette's is plain text)."""
    if header is None:
        return
    try:
        FileResponse._parse_range_header(header, size)  # the check it will make
    except MalformedRangeHeader as exc:
        problem = exc.content.rstrip(".")
        raise ApiError(400, f"the Range header {header[:80]!r} cannot be read: {problem}") from None
    except RangeNotSatisfiable:
        raise ApiError(
            416,
            f"the Range header {header[:80]!r} is outside {name}.pmtiles ({size} bytes)",
            headers={"Content-Range": f"bytes */{size}"},
        ) from None
