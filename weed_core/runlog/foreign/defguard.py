"""Bound the message definitions of a ROS bag before ``rosbags`` parses them.

``rosbags``' readers parse every connection's message definition when a bag is opened and
generate a Python class per type (a PEG parser, then ``exec``), in the calling thread: a
1.8 MB ROS 1 bag whose one definition has 60,000 fields held the GIL for minutes, and
300,000 fields took 3 GB. So the definitions are read first, here, with every length checked
before it is read: ROS 1 connection records (the bag's index, which is what ``rosbags``
reads) and the ``message_definitions`` table of a rosbag2 SQLite file. A definition's size,
its field count, the count of connections and the fields of all of them together are capped.

Measured (rosbags 0.11, this VM): parsing and registering 2,000 fields takes 0.15 s, 5,000
fields 0.5 s; the caps keep a whole bag's definitions under about a second.
"""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Iterable
from pathlib import Path
from typing import BinaryIO

from weed_core.runlog.errors import LogTooLargeError, RunLogError

MAX_CONNECTIONS = 1000  # connections (topic, type pairs) of one bag
MAX_DEFINITION_BYTES = 256 * 1024  # one connection's message definition, with its dependencies
MAX_DEFINITION_FIELDS = 2000  # field and constant lines of one definition
MAX_TOTAL_FIELDS = 10_000  # of all the bag's definitions together (each is parsed)
_MAX_HEADER_BYTES = 64 * 1024  # a ROS 1 record header other than a connection's data
_ROS1_MAGIC = b"#ROSBAG V2.0\n"


def count_fields(text: str) -> int:
    """Return the field and constant lines of a ``.msg`` or ``.idl`` definition text.

    Every line that is not blank, a comment, a ``===`` separator or a ``MSG:``/``IDL:`` header
    declares something the parser turns into a field (or a constant), so this is an upper
    bound of what the parser will build.
    """
    n = 0
    for line in text.splitlines():
        s = line.split("#", 1)[0].strip()
        if not s or s.startswith(("===", "MSG:", "IDL:", "//")):
            continue
        n += 1
    return n


def check_definitions(shown: str, definitions: Iterable[tuple[str, str, int, str]]) -> None:
    """Refuse a bag whose definitions pass a cap; items are (topic, type, bytes, text)."""
    total = 0
    for count, (topic, typ, size, text) in enumerate(definitions, start=1):
        if count > MAX_CONNECTIONS:
            raise LogTooLargeError(
                shown, "the bag's connection count", count, MAX_CONNECTIONS, "connections"
            )
        where = f"the message definition of topic {topic} ({typ})"
        if size > MAX_DEFINITION_BYTES:
            raise LogTooLargeError(shown, where, size, MAX_DEFINITION_BYTES)
        fields = count_fields(text)
        if fields > MAX_DEFINITION_FIELDS:
            raise LogTooLargeError(shown, where, fields, MAX_DEFINITION_FIELDS, "fields")
        total += fields
        if total > MAX_TOTAL_FIELDS:
            raise LogTooLargeError(
                shown, "the bag's message definitions", total, MAX_TOTAL_FIELDS, "fields"
            )


def check_bag(path: Path, shown: str, container: str) -> None:
    """Check the definitions of a ROS 1 ``.bag`` or a rosbag2 SQLite folder (or ``.db3``)."""
    if container == "ros1-bag":
        check_definitions(shown, ros1_definitions(path, shown))
        return
    dbs = sorted(path.glob("*.db3")) if path.is_dir() else [path]
    check_definitions(shown, (d for db in dbs for d in rosbag2_definitions(db, shown)))


def _u32(f: BinaryIO, shown: str, what: str) -> int:
    raw = f.read(4)
    if len(raw) < 4:
        raise RunLogError(shown, f"the ROS 1 bag ends inside {what}")
    value: int = struct.unpack("<I", raw)[0]
    return value


def _fields(blob: bytes, shown: str) -> dict[str, bytes]:
    """Split a ROS 1 record header (``len name=value`` fields) into a dict."""
    out: dict[str, bytes] = {}
    pos = 0
    while pos + 4 <= len(blob):
        (n,) = struct.unpack_from("<I", blob, pos)
        pos += 4
        if n > len(blob) - pos:
            raise RunLogError(shown, "a ROS 1 record header field runs past its header")
        name, sep, value = blob[pos : pos + n].partition(b"=")
        if sep:
            out[name.decode("latin-1")] = value
        pos += n
    return out


def _record(f: BinaryIO, shown: str, max_data: int) -> tuple[dict[str, bytes], bytes]:
    """Read one record (header, data), refusing lengths over the caps before reading them."""
    n = _u32(f, shown, "a record header length")
    if n > _MAX_HEADER_BYTES:
        raise LogTooLargeError(shown, "a ROS 1 record header", n, _MAX_HEADER_BYTES)
    header = _fields(f.read(n), shown)
    size = _u32(f, shown, "a record data length")
    if size > max_data:
        topic = header.get("topic", b"").decode("utf-8", "replace")
        what = f"the connection record of topic {topic} (its message definition)"
        raise LogTooLargeError(shown, what if topic else "a ROS 1 record", size, max_data)
    return header, f.read(size)


def ros1_definitions(path: Path, shown: str) -> Iterable[tuple[str, str, int, str]]:
    """Yield (topic, type, bytes, text) of the connection records in a ROS 1 bag's index."""
    with path.open("rb") as f:
        if f.read(len(_ROS1_MAGIC)) != _ROS1_MAGIC:
            return  # not ours to judge: rosbags says what is wrong with the file
        head, _ = _record(f, shown, _MAX_HEADER_BYTES)
        try:
            index_pos = struct.unpack("<Q", head["index_pos"])[0]
            conn_count = struct.unpack("<I", head["conn_count"])[0]
        except (KeyError, struct.error):
            return  # a damaged bag header: rosbags refuses it with its own message
        if conn_count > MAX_CONNECTIONS:
            raise LogTooLargeError(
                shown, "the bag's connection count", conn_count, MAX_CONNECTIONS, "connections"
            )
        if index_pos <= 0 or index_pos >= path.stat().st_size:
            return
        f.seek(index_pos)
        for _ in range(conn_count):
            head, data = _record(f, shown, MAX_DEFINITION_BYTES + 4096)
            if head.get("op") != b"\x07":
                return  # not a connection record: rosbags reports the damaged index
            inner = _fields(data, shown)
            text = inner.get("message_definition", b"")
            topic = head.get("topic", b"?").decode("utf-8", "replace")
            typ = inner.get("type", b"?").decode("utf-8", "replace")
            yield topic, typ, len(text), text.decode("utf-8", "replace")


def rosbag2_definitions(db: Path, shown: str) -> Iterable[tuple[str, str, int, str]]:
    """Yield (topic type, type, bytes, text) of a rosbag2 SQLite file's stored definitions."""
    try:
        con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    except sqlite3.Error:
        return
    try:
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "message_definitions" not in tables:
            return  # older bags: rosbags uses its own typestore
        rows = con.execute(
            "SELECT topic_type, length(encoded_message_definition),"
            " substr(encoded_message_definition, 1, ?) FROM message_definitions LIMIT ?",
            (MAX_DEFINITION_BYTES + 1, MAX_CONNECTIONS + 1),
        )
        for typ, size, text in rows:
            yield str(typ), str(typ), int(size or 0), str(text or "")
    except sqlite3.Error:
        return  # rosbags says what is wrong with the database
    finally:
        con.close()
