"""Safe XML parsing for GPX and KML: defusedxml with DTDs, entities and external refs refused.

A mission file has no reason to carry a DTD, so refusing any DTD stops billion-laughs and
external-entity attacks before an entity is ever expanded.
"""

from __future__ import annotations

import re
from xml.etree.ElementTree import Element, ParseError

import defusedxml
import defusedxml.ElementTree as SafeET

from weed_core.mission.errors import MissionError
from weed_core.mission.formats._common import check_size


def parse_xml(data: bytes, file: str) -> Element:
    """Parse XML safely; raise MissionError naming why it was refused."""
    check_size(data, file)
    try:
        root: Element = SafeET.fromstring(
            data, forbid_dtd=True, forbid_entities=True, forbid_external=True
        )
    except defusedxml.DTDForbidden as exc:
        raise MissionError.single(
            file, "document", "", "XML with a DTD is refused (entities could expand without bound)"
        ) from exc
    except defusedxml.EntitiesForbidden as exc:
        raise MissionError.single(
            file, "document", "", "XML entity declarations are refused"
        ) from exc
    except defusedxml.ExternalReferenceForbidden as exc:
        raise MissionError.single(
            file, "document", "", "XML external references are refused"
        ) from exc
    except defusedxml.DefusedXmlException as exc:
        raise MissionError.single(file, "document", "", f"unsafe XML refused: {exc}") from exc
    except (LookupError, ValueError) as exc:  # e.g. an encoding="..." Python does not know
        raise MissionError.single(file, "document", "", f"XML cannot be decoded: {exc}") from exc
    except ParseError as exc:
        line, col = exc.position
        raise MissionError.single(
            file, "document", "", f"not well-formed XML at line {line} col {col}"
        ) from exc
    return root


# Characters XML 1.0 cannot hold at all (C0 controls other than tab, newline, return).
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def xml_safe(text: str) -> str:
    """Replace the characters XML 1.0 cannot hold with U+FFFD, so the writer's output parses."""
    return _NOT_XML.sub("\ufffd", text)


def local(tag: str) -> str:
    """Return an element tag without its namespace."""
    return tag.rsplit("}", 1)[-1]
