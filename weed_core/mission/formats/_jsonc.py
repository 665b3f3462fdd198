"""JSON with ``//`` and ``/* */`` comments, as MAVSDK's jsoncpp-based plan importer accepts it.

QGroundControl never writes comments, but hand-annotated plans circulate: PX4's MAVSDK test
``fw_mission.plan`` has one after an item's params, and the MAVSDK those tests use reads it
(``MissionImport::parse_json`` parses with jsoncpp, which allows comments by default).
QGroundControl (QJsonDocument) and MAVSDK 4.1 (measured: "Parse error") refuse such a file.
Only a document that fails as strict JSON is retried without its comments, so a comment-free
plan is parsed exactly as before, and the import report says comments were skipped.
"""

from __future__ import annotations

import re
from typing import Any, Final

import numpy as np

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import Change, dropped, parse_json

# A string (kept, escapes and all) or a comment (removed); strings first, so "//" inside a
# string such as a URL is never taken for a comment. An unterminated string or block comment
# runs to the end of the text (the JSON parse then fails), so no match is ever retried from a
# later start: one pass, linear in the size of the input.
_STRING_OR_COMMENT = re.compile(
    rb'("[^"\\]*(?:\\.[^"\\]*)*(?:"|\Z))|//[^\n]*|/\*.*?(?:\*/|\Z)', re.DOTALL
)


MAX_COMMENTS: Final = 1000
"""Comment markers a plan may hold; more are not retried (re's pass costs ~1 s per 2M)."""


def strip_comments(data: bytes) -> tuple[bytes, int]:
    """Remove comments outside strings; return the text and the first comment's line (0: none).

    The substitution keeps group 1 (a string) and drops a comment with no Python call per
    match, so a 20 MB file of comments is stripped at C speed; the first comment is where the
    stripped text first differs from the input (numpy finds it).
    """
    text = _STRING_OR_COMMENT.sub(rb"\1", data)
    if len(text) == len(data):
        return text, 0
    n = len(text)
    a = np.frombuffer(data, dtype=np.uint8, count=n)
    b = np.frombuffer(text, dtype=np.uint8)
    differ = np.flatnonzero(a != b)
    first = int(differ[0]) if differ.size else n
    return text, data.count(b"\n", 0, first) + 1


def parse_json_with_comments(data: bytes, file: str, notes: list[Change]) -> Any:
    """Parse strict JSON, else the same without comments (noted); raise the strict error."""
    try:
        return parse_json(data, file)
    except MissionError as strict:
        markers = data.count(b"//") + data.count(b"/*")
        if not markers or markers > MAX_COMMENTS:
            raise  # no comments, or a flood of them no annotated plan has: only the JSON error
        text, line = strip_comments(data)
        if not line:
            raise
        try:
            doc = parse_json(text, file)
        except MissionError:
            raise strict from None
        notes.append(
            dropped(
                "comments (// or /* */), which JSON does not allow, skipped as MAVSDK's "
                "jsoncpp importer skips them (QGroundControl refuses such a file); the first "
                "is here",
                f"line {line}",
            )
        )
        return doc
