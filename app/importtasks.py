"""What an import does in its worker process (:mod:`app.importpool`): read, convert, check.

Only small plain values cross back to the server: a run's summary fields and import notes, a
pack's description; the server then stores them. Errors cross back as
:class:`~app.errors.ApiError` (it pickles whole).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from app import runimport, thumbnails

log = logging.getLogger("weed.app")


def import_log(
    src: Path,
    dest: Path,
    filename: str,
    fields: dict[str, str],
    mission: dict[str, Any] | None,
    work_dir: Path,
) -> dict[str, Any]:
    """Store the uploaded log at ``dest`` (see :func:`app.runimport.store_log`); its fields."""
    data, notes = runimport.store_log(src, dest, filename, fields, mission, work_dir)
    try:
        thumbnails.write_thumbnails(dest, data)
    except Exception:
        # The run is stored and readable; its replay decodes its pictures (bounded) instead.
        log.exception("thumbnails of %s not made", filename)
    return {
        "seed": data.info.seed,
        "source": data.info.source,
        "duration_s": data.duration_s,
        "summary": data.info.summary,
        "notes": notes,
    }
