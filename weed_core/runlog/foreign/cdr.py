"""cdr decoders for ROS 2 MCAP channels, built once per schema; failures noted, never raised.

``mcap_ros2`` builds a decoder from a channel's ``ros2msg`` schema; a channel without one (or
with an empty one) gets the message definition of a rosbags typestore instead. A schema that
cannot be parsed, a message encoding that is not cdr, a message that does not decode: the
topic's messages are counted in :attr:`Collected.failed` (the import's notes say so) and the
import goes on with the other topics.
"""

from __future__ import annotations

from typing import Any

from weed_core.runlog.foreign.sources import Collected


class CdrDecoders:
    """cdr decoders by schema (``mcap_ros2``), built once; failures noted, never raised."""

    def __init__(self, out: Collected, typestore: str | None) -> None:
        from weed_core.runlog.foreign.cdrguard import BoundedDecoderFactory

        self.out, self.typestore = out, typestore
        # Each message's declared lengths are checked against its bytes before it is decoded.
        self.factory = BoundedDecoderFactory()
        self.by_schema: dict[tuple[str, str, bytes], Any] = {}
        self.broken: dict[str, str] = {}  # topic -> why it cannot be decoded

    def decode(self, ch: Any, s: Any, t_ns: int, data: bytes) -> Any:
        """Return the decoded message, or None (counted in ``out.failed``)."""
        if ch.topic in self.broken:
            self.out.fail(ch.topic, t_ns, self.broken[ch.topic])
            return None
        if ch.message_encoding != "cdr":
            why = f"message encoding {ch.message_encoding!r} is not cdr"
        else:
            try:
                dec = self._decoder(ch, s)
            except _NoDecoderError as exc:
                why = str(exc)
            else:
                try:
                    return dec(data)
                except Exception as exc:  # malformed cdr raises struct/index/unicode errors
                    self.out.fail(ch.topic, t_ns, f"{type(exc).__name__}: {exc}")
                    return None
        self.broken[ch.topic] = why
        self.out.fail(ch.topic, t_ns, why)
        return None

    def _decoder(self, ch: Any, s: Any) -> Any:
        from mcap.records import Schema

        typ = self.out.topics.get(ch.topic, ("?", 0))[0]
        if s is None or not s.data.strip():  # no definition stored: the typestore's
            name, encoding, text = typ, "ros2msg", self._msgdef(typ).encode()
        else:
            name, encoding, text = s.name, s.encoding, s.data
        key = (name, encoding, text)
        if key not in self.by_schema:
            try:
                # mcap_ros2 caches its decoders by schema id: one id per distinct schema
                schema = Schema(id=len(self.by_schema) + 1, name=name, encoding=encoding, data=text)
                dec = self.factory.decoder_for("cdr", schema)
            except Exception as exc:  # the schema text is the file's: any parse error
                raise _NoDecoderError(f"schema {name} cannot be parsed: {exc}") from exc
            if dec is None:
                raise _NoDecoderError(f"schema encoding {encoding!r} is not ros2msg")
            self.by_schema[key] = dec
        return self.by_schema[key]

    def _msgdef(self, typ: str) -> str:
        from rosbags.typesys import get_typestore
        from rosbags.typesys.base import TypesysError

        from weed_core.runlog.foreign.typestores import NEWEST_LTS, store

        name = self.typestore or NEWEST_LTS
        try:
            text: str = get_typestore(store(name)).generate_msgdef(typ, ros_version=2)[0]
        except (TypesysError, KeyError) as exc:
            raise _NoDecoderError(f"no message definition stored, and {name} has no {typ}") from exc
        if self.out.typestore is None:
            self.out.typestore = name
            self.out.notes.append(
                f"message definitions missing from the log were taken from the {name} typestore"
            )
        return text


class _NoDecoderError(ValueError):
    """A channel's messages cannot be decoded (why: the message)."""
