"""Receive a multipart upload straight into the data folder, never into memory or /tmp.

The body is parsed as it streams in (``python_multipart``); the file part is written to
``<data>/tmp/<random>.part``, so an upload can be as large as its limit allows while the
process holds only one chunk, and nothing is written outside the data folder. The caller
moves the file where it belongs or deletes it.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from fastapi import Request
from python_multipart.multipart import MultipartParser, parse_options_header

from app.errors import ApiError
from app.store import new_id

MAX_FIELD_BYTES = 64 * 1024  # plain form fields (mission_id and the like)
# An upload is one file and a field or two; 200,000 tiny fields took 4-15 s to parse.
MAX_PARTS = 16
MAX_PART_HEADER_BYTES = 4096  # one header line of a part
MAX_PART_HEADERS = 8  # header lines of one part


@dataclass
class Upload:
    """One received file and the form's other fields."""

    filename: str
    path: Path
    size: int
    fields: dict[str, str] = field(default_factory=dict)

    def discard(self) -> None:
        """Delete the received file."""
        self.path.unlink(missing_ok=True)


def multipart_openapi(description: str, extra_fields: dict[str, str] | None = None) -> Any:
    """The OpenAPI request body of an upload endpoint (parsed by hand, so declared by hand)."""
    props: dict[str, Any] = {"file": {"type": "string", "format": "binary"}}
    for name, text in (extra_fields or {}).items():
        props[name] = {"type": "string", "description": text}
    return {
        "requestBody": {
            "required": True,
            "description": description,
            "content": {
                "multipart/form-data": {
                    "schema": {"type": "object", "required": ["file"], "properties": props}
                }
            },
        }
    }


def _missing_file(name: str) -> ApiError:
    return ApiError(
        422,
        f"the upload has no file: send multipart/form-data with a file field {name!r}",
        problems=[{"file": "", "item": "request", "field": name, "message": "file is required"}],
    )


async def receive_upload(request: Request, tmp_dir: Path, file_field: str = "file") -> Upload:
    """Stream the request's multipart body; return the file field, written under ``tmp_dir``."""
    ctype, params = parse_options_header(request.headers.get("content-type", ""))
    boundary = params.get(b"boundary")
    if ctype != b"multipart/form-data" or not boundary:
        raise ApiError(415, f"send multipart/form-data with a file field {file_field!r}")
    tmp_dir.mkdir(parents=True, exist_ok=True)
    path = tmp_dir / f"{new_id()}.part"

    state: dict[str, Any] = {"name": None, "filename": None, "buf": bytearray()}
    header_field, header_value = bytearray(), bytearray()
    headers: dict[bytes, bytes] = {}
    fields: dict[str, str] = {}
    out: IO[bytes] | None = None
    found: dict[str, Any] = {}
    counts = {"parts": 0}
    size = 0

    def on_part_begin() -> None:
        counts["parts"] += 1
        if counts["parts"] > MAX_PARTS:
            raise ApiError(413, f"the multipart body has more than {MAX_PARTS} parts")
        headers.clear()
        state.update(name=None, filename=None, buf=bytearray())

    def on_header_field(data: bytes, start: int, end: int) -> None:
        header_field.extend(data[start:end])

    def on_header_value(data: bytes, start: int, end: int) -> None:
        header_value.extend(data[start:end])

    def on_header_end() -> None:
        headers[bytes(header_field).lower()] = bytes(header_value)
        header_field.clear()
        header_value.clear()

    def on_headers_finished() -> None:
        nonlocal out
        _, disp = parse_options_header(headers.get(b"content-disposition", b""))
        name = disp.get(b"name", b"").decode("utf-8", "replace")
        state["name"] = name
        if name == file_field and b"filename" in disp and "name" not in found:
            state["filename"] = disp[b"filename"].decode("utf-8", "replace")
            out = path.open("wb")

    def on_part_data(data: bytes, start: int, end: int) -> None:
        nonlocal size
        if out is not None and state["filename"] is not None:
            out.write(data[start:end])
            size += end - start
            return
        buf: bytearray = state["buf"]
        buf.extend(data[start:end])
        if len(buf) > MAX_FIELD_BYTES:
            raise ApiError(413, f"form field {state['name']!r} is longer than {MAX_FIELD_BYTES}")

    def on_part_end() -> None:
        nonlocal out
        if out is not None and state["filename"] is not None:
            out.close()
            out = None
            found["name"] = state["filename"] or "upload"
        elif state["name"]:
            fields[str(state["name"])] = bytes(state["buf"]).decode("utf-8", "replace")

    parser = MultipartParser(
        boundary,
        {
            "on_part_begin": on_part_begin,
            "on_part_data": on_part_data,
            "on_part_end": on_part_end,
            "on_header_field": on_header_field,
            "on_header_value": on_header_value,
            "on_header_end": on_header_end,
            "on_headers_finished": on_headers_finished,
        },
        max_header_count=MAX_PART_HEADERS,
        max_header_size=MAX_PART_HEADER_BYTES,
    )
    try:
        async for chunk in request.stream():
            parser.write(chunk)
        parser.finalize()
    except ApiError:
        _cleanup(out, path)
        raise
    except Exception as exc:
        _cleanup(out, path)
        if getattr(exc, "status_code", None) == 413:
            raise
        if "Maximum header" in str(exc):
            raise ApiError(
                413,
                f"part {counts['parts']} of the multipart body has too many or too long "
                f"headers (at most {MAX_PART_HEADERS} lines of {MAX_PART_HEADER_BYTES} bytes)",
            ) from None
        raise ApiError(400, f"the multipart body could not be parsed: {exc}") from exc
    if "name" not in found:
        _cleanup(out, path)
        raise _missing_file(file_field)
    return Upload(found["name"], path, size, fields)


def _cleanup(out: IO[bytes] | None, path: Path) -> None:
    if out is not None:
        with contextlib.suppress(OSError):
            out.close()
    path.unlink(missing_ok=True)
