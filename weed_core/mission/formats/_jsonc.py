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
from typing import Any

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import Change, dropped, parse_json

# A string (kept, escapes and all) or a comment (removed); strings first, so "//" inside a
# string such as a URL is never taken for a comment. Written without nested repeats, so it
# runs in linear time on hostile input.
_STRING_OR_COMMENT = re.compile(rb'("[^"\\]*(?:\\.[^"\\]*)*")|//[^\n]*|/\*.*?\*/', re.DOTALL)


def strip_comments(data: bytes) -> tuple[bytes, int, int]:
    """Remove comments outside strings; return the text, how many, and the first one's line."""
    count = 0
    first_line = 0

    def replace(match: re.Match[bytes]) -> bytes:
        nonlocal count, first_line
        if match.group(1) is not None:
            return match.group(1)
        count += 1
        if not first_line:
            first_line = data.count(b"\n", 0, match.start()) + 1
        # A block comment's newlines are kept, so JSON errors still name the right line.
        return b"\n" * match.group(0).count(b"\n") or b" "

    return _STRING_OR_COMMENT.sub(replace, data), count, first_line


def parse_json_with_comments(data: bytes, file: str, notes: list[Change]) -> Any:
    """Parse strict JSON, else the same without comments (noted); raise the strict error."""
    try:
        return parse_json(data, file)
    except MissionError as strict:
        if b"//" not in data and b"/*" not in data:
            raise
        text, count, line = strip_comments(data)
        if not count:
            raise
        try:
            doc = parse_json(text, file)
        except MissionError:
            raise strict from None
        notes.append(
            dropped(
                f"{count} comment(s) (// or /* */), which JSON does not allow, skipped as "
                "MAVSDK's jsoncpp importer skips them (QGroundControl refuses such a file)",
                f"line {line}",
            )
        )
        return doc
