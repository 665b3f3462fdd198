"""Load the example missions (``missions/*.mission.json``) into the store once."""

from __future__ import annotations

import logging
import re
from pathlib import Path

from app import missionio
from app.errors import ApiError
from app.store import Store

log = logging.getLogger("weed.app")


def example_id(path: Path) -> str:
    """A stable id from the file name: ``qualifying-1.mission.json`` -> ``qualifying-1``."""
    stem = path.name.removesuffix(".json").removesuffix(".mission")
    return re.sub(r"[^A-Za-z0-9_-]+", "-", stem).strip("-")[:64] or "example"


def load_examples(store: Store, folder: Path) -> list[str]:
    """Add every example not loaded before; return the ids added.

    Each file is remembered once loaded, so a restart adds nothing and an example the user
    deleted stays deleted; a new example file is picked up on the next start.
    """
    added: list[str] = []
    if not folder.is_dir():
        return added
    for path in sorted(folder.glob("*.mission.json")):
        key = f"example:{path.name}"
        if store.get_meta(key) is not None:
            continue
        try:
            mission = missionio.read_upload(path.read_bytes(), path.name).mission
        except (ApiError, OSError) as exc:
            log.warning("example %s not loaded: %s", path.name, exc)
            continue
        ident = example_id(path)
        row = store.create_mission(
            missionio.mission_json(mission), source=path.name, ident=ident, replace_id=True
        )
        store.set_meta(key, row.id)
        added.append(row.id)
    return added
