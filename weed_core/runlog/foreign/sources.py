"""Read the messages a run needs out of a ROS log: ROS 2 MCAP (cdr), rosbag2 folders, ROS 1 bags.

ROS 2 MCAP goes through our guarded :class:`~weed_core.runlog.mcap_read.McapFile` (every length
and decompressed size checked before it is allocated) and ``mcap_ros2``'s cdr decoder; rosbag2
SQLite folders and ROS 1 bags through ``rosbags``' readers. Either way the same row functions
(:mod:`weed_core.runlog.foreign.kinds`) turn decoded messages into numbers, topics are picked by
type unless the user names them, and the counts of messages and bytes are capped.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from weed_core.runlog.errors import EmptyLogError, LogTooLargeError, RunLogError
from weed_core.runlog.foreign import defguard
from weed_core.runlog.foreign import kinds as k
from weed_core.runlog.foreign.cdrguard import BoundedDecoderFactory

MAX_MESSAGES = 2_000_000  # decoded messages of the chosen topics per log
MAX_CPU_S = 120  # CPU seconds (of the decoding thread) one log may take
MAX_MESSAGE_BYTES = 1024**3  # total payload bytes decoded per log
# camera images kept in an imported run (the rest keep their pose, not their picture)
MAX_IMAGES = 500
MAX_IMAGE_BYTES = 4 * 1024**2
MAX_IMAGES_BYTES = 128 * 1024**2


@dataclass
class Collected:
    """The numbers a run is built from, with what the log held; times are log times in ns."""

    container: str  # "ros2-mcap", "rosbag2-sqlite", "ros1-bag"
    topics: dict[str, tuple[str, int]] = field(default_factory=dict)  # topic -> (type, count)
    chosen: dict[str, list[str]] = field(default_factory=dict)  # role -> topics read
    gps: list[tuple[int, float, float, float]] = field(default_factory=list)  # t, lat, lon, sigma
    pose: list[tuple[int, float, float, float]] = field(default_factory=list)  # t, x, y, yaw
    pose_frame: str = ""
    imu: list[tuple[int, float, float]] = field(default_factory=list)  # t, yaw, gyro z
    ranges: list[tuple[int, int, float]] = field(default_factory=list)  # t, sensor index, m
    images: list[tuple[int, str, bytes | None]] = field(default_factory=list)  # t, format, data
    image_bytes: int = 0  # of the images whose data is kept
    tf: list[tuple[int, str, str, float, float, float]] = field(default_factory=list)

    def found(self) -> str:
        """Describe the topics of the log, for messages that say what was found."""
        if not self.topics:
            return "the log holds no topics"
        items = [f"{t} ({typ}, {n})" for t, (typ, n) in sorted(self.topics.items())]
        return "found: " + ", ".join(items)


def choose_topics(
    path: str, topics: dict[str, tuple[str, int]], wanted: dict[str, str]
) -> dict[str, list[str]]:
    """Pick the topics of each role by type (or as the user named them), best first."""
    chosen: dict[str, list[str]] = {}
    for role, topic in wanted.items():
        if topic not in topics:
            known = ", ".join(sorted(topics)) or "none"
            raise RunLogError(path, f"no topic {topic!r} for {role} (topics: {known})")
        typ = topics[topic][0]
        if typ not in k.ROLE_TYPES[role]:
            allowed = " or ".join(k.ROLE_TYPES[role])
            raise RunLogError(path, f"topic {topic!r} for {role} is {typ}, not {allowed}")
        chosen[role] = [topic]
    for role, types in k.ROLE_TYPES.items():
        if role in chosen:
            continue
        found = [t for t, (typ, _n) in topics.items() if typ in types]
        # the preferred type first, then the busiest topic
        found.sort(key=lambda t: (types.index(topics[t][0]), -topics[t][1], t))
        if role in ("gps", "pose", "imu"):
            found = found[:1]
        elif role == "tf":
            found = [t for t in found if t != "/tf_static"] or found
        if found:
            chosen[role] = found
    return chosen


class _Budget:
    """Count decoded messages, bytes and CPU seconds against the caps."""

    def __init__(self, path: str) -> None:
        self.path, self.messages, self.bytes = path, 0, 0
        self.cpu0 = time.thread_time()

    def take(self, n: int) -> None:
        self.messages += 1
        self.bytes += n
        if not self.messages & 0xFFF:  # every 4096 messages: the clock costs a system call
            used = time.thread_time() - self.cpu0
            if used > MAX_CPU_S:
                raise LogTooLargeError(self.path, "decoding", round(used), MAX_CPU_S, "CPU seconds")
        if self.messages > MAX_MESSAGES:
            raise LogTooLargeError(
                self.path, "the number of messages", self.messages, MAX_MESSAGES, "messages"
            )
        if self.bytes > MAX_MESSAGE_BYTES:
            raise LogTooLargeError(self.path, "the messages read", self.bytes, MAX_MESSAGE_BYTES)


def collect(path: str, out: Collected, messages: Iterator[tuple[str, int, Any]]) -> Collected:
    """Add decoded ``(topic, log time ns, message)`` of the chosen topics to ``out``."""
    role_of = {t: role for role, ts in out.chosen.items() for t in ts}
    range_index = {t: i for i, t in enumerate(out.chosen.get("range", []))}
    for topic, t_ns, m in messages:
        role = role_of.get(topic)
        typ = out.topics[topic][0]
        try:
            if role == "gps":
                fix = k.fix_row(m)
                if fix is not None:
                    out.gps.append((t_ns, *fix))
            elif role == "pose":
                out.pose.append((t_ns, *k.pose_row(typ, m)))
                out.pose_frame = out.pose_frame or str(m.header.frame_id)
            elif role == "imu":
                out.imu.append((t_ns, *k.imu_row(m)))
            elif role == "range":
                out.ranges.append((t_ns, range_index[topic], k.range_row(m)))
            elif role == "image":
                fmt, data = k.image_row(m)
                keep = (
                    len(out.images) < MAX_IMAGES
                    and len(data) <= MAX_IMAGE_BYTES
                    and out.image_bytes + len(data) <= MAX_IMAGES_BYTES
                )
                out.image_bytes += len(data) if keep else 0
                out.images.append((t_ns, fmt, data if keep else None))
            elif role == "tf":
                out.tf.extend((t_ns, *row) for row in k.tf_rows(m))
        except (AttributeError, TypeError, ValueError, IndexError) as exc:
            raise RunLogError(
                path, f"topic {topic} ({typ}): a message cannot be read: {exc}"
            ) from exc
    return out


def ros2_mcap(path: str, wanted: dict[str, str], max_bytes: int) -> Collected:
    """Read a ROS 2 MCAP (cdr messages, ros2msg schemas) through the guarded reader."""
    from mcap.records import Schema

    from weed_core.runlog.mcap_read import McapFile

    with McapFile(path, max_bytes=max_bytes) as f:
        c = f.contents
        counts = c.message_counts or {}
        out = Collected("ros2-mcap")
        by_topic: dict[str, tuple[str, int]] = {}
        for cid, ch in c.channels.items():
            s = c.schemas.get(ch.schema_id)
            typ = k.normalise_type(s.name) if s is not None else f"({ch.message_encoding})"
            _, n = by_topic.get(ch.topic, (typ, 0))
            by_topic[ch.topic] = (typ, n + counts.get(cid, 0))
        out.topics = by_topic
        out.chosen = choose_topics(f.path, by_topic, wanted)
        wanted_topics = {t for ts in out.chosen.values() for t in ts}
        factory = BoundedDecoderFactory()  # lengths checked before each decode
        decoders: dict[int, Any] = {}
        budget = _Budget(f.path)

        def messages() -> Iterator[tuple[str, int, Any]]:
            for ch, t_ns, data in f.iter_messages(wanted_topics):
                budget.take(len(data))
                dec = decoders.get(ch.id)
                if dec is None:
                    s = c.schemas.get(ch.schema_id)
                    if s is None or ch.message_encoding != "cdr":
                        raise RunLogError(f.path, f"topic {ch.topic} is not cdr with a schema")
                    try:
                        dec = factory.decoder_for(
                            "cdr", Schema(id=s.id, name=s.name, encoding=s.encoding, data=s.data)
                        )
                    except Exception as exc:  # the schema text is the file's: any parse error
                        raise RunLogError(
                            f.path, f"topic {ch.topic}: schema {s.name} cannot be parsed: {exc}"
                        ) from exc
                    if dec is None:
                        raise RunLogError(
                            f.path,
                            f"topic {ch.topic}: schema encoding {s.encoding!r} is not ros2msg",
                        )
                    decoders[ch.id] = dec
                try:
                    msg = dec(data)
                except Exception as exc:  # malformed cdr raises struct/index/unicode errors
                    raise RunLogError(
                        f.path, f"topic {ch.topic}: a message at {t_ns} ns cannot be decoded: {exc}"
                    ) from exc
                yield ch.topic, t_ns, msg

        return collect(f.path, out, messages())


MAX_ROS1_CHUNK_BYTES = 64 * 1024**2  # a ROS 1 chunk's decompressed size, as for MCAP chunks


class _ChunkTooLargeError(ValueError):
    """A ROS 1 bag chunk inflates past MAX_ROS1_CHUNK_BYTES."""


def _bounded_bz2(data: bytes) -> bytes:
    import bz2

    d = bz2.BZ2Decompressor()
    out = d.decompress(data, max_length=MAX_ROS1_CHUNK_BYTES + 1)
    if len(out) > MAX_ROS1_CHUNK_BYTES or not d.eof:
        raise _ChunkTooLargeError(_too_large())
    return out


def _bounded_lz4(data: bytes) -> bytes:
    import lz4.frame

    d = lz4.frame.LZ4FrameDecompressor()
    out: bytes = d.decompress(data, max_length=MAX_ROS1_CHUNK_BYTES + 1)
    if len(out) > MAX_ROS1_CHUNK_BYTES or not d.eof:
        raise _ChunkTooLargeError(_too_large())
    return out


def _too_large() -> str:
    return f"a chunk inflates to more than {MAX_ROS1_CHUNK_BYTES} bytes, over the limit"


def _bound_ros1_decompression() -> None:
    """Make rosbags' ROS 1 reader stop inflating a chunk at the cap (it trusts the data).

    rosbags picks a chunk's decompressor from its module-level table when it reads the chunk
    index; replacing the bz2 and lz4 entries bounds every chunk it will decompress, however
    small the chunk claims to be. (Checked in tests/runlog/test_runlog_ros.py with a lz4 bomb.)
    """
    from rosbags.rosbag1 import reader as r1

    r1.decompressors["bz2"] = _bounded_bz2
    r1.decompressors["lz4"] = _bounded_lz4


LABELS = {"rosbag2-sqlite": "rosbag2 bag", "ros1-bag": "ROS 1 bag", "ros2-mcap": "ROS 2 MCAP"}


def rosbags_log(path: Path, shown: str, wanted: dict[str, str], container: str) -> Collected:
    """Read a rosbag2 folder or a ROS 1 ``.bag`` with ``rosbags``; ``shown`` names it in errors."""
    from rosbags.highlevel import AnyReader, AnyReaderError

    label = LABELS[container]
    if container == "ros1-bag":
        _bound_ros1_decompression()
    defguard.check_bag(path, shown, container)  # before rosbags parses the definitions
    try:
        reader = AnyReader([path])
        reader.open()
    except (AnyReaderError, OSError, ValueError, KeyError) as exc:
        raise RunLogError(shown, f"not a readable {label}: {_clean(exc, path)}") from exc
    try:
        out = Collected(container)
        infos = reader.topics
        out.topics = {t: (k.normalise_type(i.msgtype or "?"), i.msgcount) for t, i in infos.items()}
        out.chosen = choose_topics(shown, out.topics, wanted)
        wanted_topics = {t for ts in out.chosen.values() for t in ts}
        conns = [c for c in reader.connections if c.topic in wanted_topics]
        budget = _Budget(shown)

        def messages() -> Iterator[tuple[str, int, Any]]:
            for conn, t_ns, raw in reader.messages(connections=conns):
                budget.take(len(raw))
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as exc:  # rosbags raises its own and struct errors
                    raise RunLogError(
                        shown, f"topic {conn.topic}: a message at {t_ns} ns cannot be decoded"
                    ) from exc
                yield conn.topic, t_ns, msg

        return collect(shown, out, messages())
    except RunLogError:
        raise
    except Exception as exc:  # a damaged database or bag raises from deep inside rosbags
        raise RunLogError(shown, f"the {label} cannot be read: {_clean(exc, path)}") from exc
    finally:
        reader.close()


def _clean(exc: BaseException, path: Path) -> str:
    """Return an exception's text without the server's paths in it."""
    text = str(exc) or type(exc).__name__
    for p in (str(path), str(path.parent)):
        text = text.replace(p, "<log>")
    return text


def require_track(path: str, got: Collected) -> None:
    """Raise a clear error when the log holds nothing that places the robot."""
    if got.gps or got.pose or got.tf:
        return
    need = ", ".join(k.ROLE_TYPES["gps"] + k.ROLE_TYPES["pose"] + k.ROLE_TYPES["tf"])
    raise EmptyLogError(path, f"no positions ({need} with messages); {got.found()}")
