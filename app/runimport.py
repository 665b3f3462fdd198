"""Turn an uploaded log into a run's MCAP: ours and Foxglove's as they are, ROS logs converted.

Runs in an import worker process (:mod:`app.importtasks`, :mod:`app.importpool`): reading a
bag is CPU work. Every refusal is an :class:`~app.errors.ApiError` 422 whose message names
the upload by its own file name and says what was wrong; the server's paths never reach it
(reader errors carry the path they opened, so only their ``problem`` is shown, and any other
text has the data folder scrubbed out).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from app import runfiles
from app.errors import ApiError, describe
from weed_core.runlog import RunData, RunLogError
from weed_core.runlog.foreign import TopicChoiceError, convert_log, detect, parse_topic_choice
from weed_core.runlog.foreign.typestores import TypestoreChoiceError, parse_choice


def bad_log(filename: str, message: str, field: str = "") -> ApiError:
    """Return the 422 for an upload that is not a readable run log."""
    return ApiError(
        422,
        f"{filename} is not a readable run log: {message}",
        problems=[{"file": filename, "item": "", "field": field, "message": message}],
    )


def public_message(exc: BaseException, *paths: Path) -> str:
    """Return an error's text for the uploader: the problem, never a server path."""
    text = exc.problem if isinstance(exc, RunLogError) else describe(exc)
    for p in sorted({str(p) for p in paths}, key=len, reverse=True):
        text = text.replace(p, "<upload>")
    return text


def _origin(mission: dict[str, Any] | None) -> tuple[float, float] | None:
    origin = (mission or {}).get("origin")
    if isinstance(origin, dict) and "lat" in origin and "lon" in origin:
        return float(origin["lat"]), float(origin["lon"])
    return None


def store_log(
    src: Path,
    dest: Path,
    filename: str,
    fields: dict[str, str],
    mission: dict[str, Any] | None,
    work_dir: Path,
) -> tuple[RunData, dict[str, Any] | None]:
    """Move or convert the upload at ``src`` to ``dest``; return its RunData and import notes.

    Form fields read: ``topics`` (``role=topic`` pairs, ROS logs), ``metadata`` (the
    ``metadata.yaml`` of an uploaded rosbag2 ``.db3``), ``typestore`` (the ROS 2 distro whose
    message definitions decode a bag that stores none, e.g. ``ros2_humble``). ``dest`` is
    removed again on failure.
    """
    scrub = (src, dest, src.parent, dest.parent, work_dir, dest.parent.parent)
    try:
        topics = parse_topic_choice(fields.get("topics"))
    except TopicChoiceError as exc:
        raise bad_log(filename, str(exc), "topics") from None
    try:
        typestore = parse_choice(fields.get("typestore"))
    except TypestoreChoiceError as exc:
        raise bad_log(filename, str(exc), "typestore") from None
    try:
        kind = detect(src)
        notes = None
        # a .mcap that is no MCAP at all: the MCAP reader's message says what it starts with
        if kind == "mcap" or (kind == "unknown" and filename.lower().endswith(".mcap")):
            if topics:
                raise bad_log(filename, "topics= applies to ROS logs only", "topics")
            if typestore:
                raise bad_log(filename, "typestore= applies to ROS 2 bags only", "typestore")
            src.replace(dest)
        else:
            conv = convert_log(
                src,
                dest,
                mission=mission,
                topics=topics,
                origin=_origin(mission),
                metadata_yaml=fields.get("metadata") or None,
                shown=filename,
                work_dir=work_dir,
                typestore=typestore,
            )
            notes = conv.as_dict()
        data = runfiles.load_run(dest)
        if len(data.t_s) == 0 and len(data.gps_t_s) == 0:
            raise bad_log(filename, "the log has no poses and no GPS fixes")
        return data, notes
    except Exception as exc:
        runfiles.forget(dest)
        dest.unlink(missing_ok=True)
        if isinstance(exc, ApiError):
            raise
        raise bad_log(filename, public_message(exc, *scrub)) from exc
