"""Our guarded MCAP reader against the MCAP format's own conformance suite: all 416 inputs.

The suite (``foxglove/mcap`` ``tests/conformance``, kept in ``../shared/mcap-conformance``
beside the repository, see its ``SOURCES.md``) gives, for every combination of the format's
optional features (chunks, indexes, statistics, summary offsets, repeated records, padding), a
file and the records a conforming reader finds in it.
:class:`~weed_core.runlog.mcap_read.McapFile` keeps what a run needs of those records:
schemas, channels, the messages (channel, log time, data, in file order), attachments (name,
media type, data) and metadata; each is compared with the expectation. Sequence numbers,
publish and create times are not kept, so not compared.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from weed_core.runlog.mcap_read import McapFile

REPO = Path(__file__).resolve().parents[2]
SUITE = Path(os.environ.get("WEED_MCAP_CONFORMANCE", REPO.parent / "shared" / "mcap-conformance"))
SUITE = SUITE / "data"
INPUTS = sorted(SUITE.glob("*/*.mcap")) if SUITE.is_dir() else []


def _expected(path: Path) -> dict[str, Any]:
    """The records of the kinds we keep, from the suite's JSON, in our reader's shapes."""
    want: dict[str, Any] = {"schemas": {}, "channels": {}, "messages": [], "attachments": {}}
    want["metadata"] = {}
    for r in json.loads(path.with_suffix(".json").read_text())["records"]:
        f = dict(r["fields"])
        kind = r["type"]
        if kind == "Schema":
            data = bytes(int(b) for b in f["data"])
            want["schemas"][int(f["id"])] = (f["name"], f["encoding"], data)
        elif kind == "Channel":
            want["channels"][int(f["id"])] = (
                int(f["schema_id"]),
                f["topic"],
                f["message_encoding"],
                f["metadata"],
            )
        elif kind == "Message":
            data = bytes(int(b) for b in f["data"])
            want["messages"].append((int(f["channel_id"]), int(f["log_time"]), data))
        elif kind == "Attachment":
            data = bytes(int(b) for b in f["data"])
            want["attachments"][f["name"]] = (f["media_type"], data)
        elif kind == "Metadata":
            want["metadata"][f["name"]] = f["metadata"]
    return want


def _ours(path: Path) -> dict[str, Any]:
    with McapFile(path) as f:
        # first the messages: schemas and channels met only inside chunks are learnt there
        messages = [(ch.id, t, data) for ch, t, data in f.iter_messages()]
        c = f.contents
        return {
            "schemas": {i: (s.name, s.encoding, s.data) for i, s in c.schemas.items()},
            "channels": {
                i: (ch.schema_id, ch.topic, ch.message_encoding, ch.metadata)
                for i, ch in c.channels.items()
            },
            "messages": messages,
            "attachments": dict(c.attachments),
            "metadata": dict(c.metadata),
        }


def test_the_suite_is_all_there() -> None:
    if not INPUTS:
        pytest.skip(f"the MCAP conformance suite is not at {SUITE}")
    assert len(INPUTS) == 416
    assert {p.parent.name for p in INPUTS} == {
        "NoData",
        "OneAttachment",
        "OneMessage",
        "OneMetadata",
        "OneSchemalessMessage",
        "TenMessages",
    }


@pytest.mark.parametrize("path", INPUTS, ids=[p.stem for p in INPUTS])
def test_our_reader_finds_the_records_the_suite_expects(path: Path) -> None:
    want, got = _expected(path), _ours(path)
    # a schemaless channel (schema id 0) has no schema record to find
    assert got["schemas"] == want["schemas"]
    assert got["channels"] == want["channels"]
    assert got["messages"] == want["messages"]
    assert got["attachments"] == want["attachments"]
    assert got["metadata"] == want["metadata"]
