"""Read the messages a run needs out of a ROS log: ROS 2 MCAP (cdr), rosbag2 folders, ROS 1 bags.

ROS 2 MCAP goes through our guarded :class:`~weed_core.runlog.mcap_read.McapFile` (every length
and decompressed size checked before it is allocated) and ``mcap_ros2``'s cdr decoder; rosbag2
SQLite folders and ROS 1 bags through ``rosbags``' readers. Either way the same row functions
(:mod:`weed_core.runlog.foreign.kinds`) turn decoded messages into numbers, topics are picked by
type unless the user names them, and the counts of messages and bytes are capped.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from weed_core.runlog.errors import EmptyLogError, LogTooLargeError, RunLogError
from weed_core.runlog.foreign import defguard
from weed_core.runlog.foreign import kinds as k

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
    notes: list[str] = field(default_factory=list)  # what was skipped or assumed, and why
    typestore: str | None = None  # the rosbags typestore the messages were decoded with
    # topic -> [messages that could not be read, the first one's error]
    failed: dict[str, list[Any]] = field(default_factory=dict)

    def fail(self, topic: str, t_ns: int, why: str) -> None:
        """Count a message of ``topic`` that cannot be decoded or read (it is skipped)."""
        entry = self.failed.setdefault(topic, [0, f"at {t_ns} ns: {why}"])
        entry[0] += 1

    def finish_notes(self) -> None:
        """Add the notes on topics not read: not needed, or with messages that failed."""
        read = {t for ts in self.chosen.values() for t in ts}
        unused = sorted(t for t in self.topics if t not in read)
        if unused:
            items = ", ".join(f"{t} ({self.topics[t][0]})" for t in unused[:20])
            more = f" and {len(unused) - 20} more" if len(unused) > 20 else ""
            self.notes.append(f"not read (no role takes their type): {items}{more}")
        for topic, (n, first) in sorted(self.failed.items()):
            typ, count = self.topics.get(topic, ("?", 0))
            of = f" of {count}" if count else ""
            self.notes.append(
                f"topic {topic} ({typ}): {n}{of} messages could not be read and were "
                f"skipped (the first {first})"
            )

    def found(self) -> str:
        """Describe the topics of the log, for messages that say what was found."""
        if not self.topics:
            return "the log holds no topics"
        items = [f"{t} ({typ}, {n})" for t, (typ, n) in sorted(self.topics.items())]
        text = "found: " + ", ".join(items)
        if self.failed:  # what would have placed the robot may be among them
            bad = [f"{t}: {n} ({first})" for t, (n, first) in sorted(self.failed.items())]
            text += "; messages that could not be read: " + ", ".join(bad)
        return text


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
        if m is None:  # the container could not decode it (counted in out.failed)
            continue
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
            # a message whose fields are not the type's (a schema that lies): skipped, noted
            out.fail(topic, t_ns, f"{type(exc).__name__}: {exc}")
    out.finish_notes()
    return out


def ros2_mcap(path: str, wanted: dict[str, str], max_bytes: int) -> Collected:
    """Read a ROS 2 MCAP (cdr messages, ros2msg schemas) through the guarded reader."""
    return ros2_mcap_files([path], path, wanted, max_bytes)


def ros2_mcap_files(
    paths: list[str],
    shown: str,
    wanted: dict[str, str],
    max_bytes: int,
    typestore: str | None = None,
) -> Collected:
    """Read the files of one ROS 2 MCAP log (a split rosbag2 bag's, in order) as one log.

    Topics and counts are summed over the files; a topic whose schema cannot be parsed, or
    whose messages cannot be decoded, is skipped with a note (``Collected.notes``). A channel
    without a schema (or an empty one) is decoded with the message definition of
    ``typestore`` (a rosbags store name; default :data:`NEWEST_LTS`), and a note says so.
    """
    from weed_core.runlog.mcap_read import McapFile

    out = Collected("ros2-mcap")
    by_topic: dict[str, tuple[str, int]] = {}
    for p in paths:
        with _guarded(shown, p, len(paths)), McapFile(p, max_bytes=max_bytes) as f:
            c = f.contents
            counts = c.message_counts or {}
            for cid, ch in c.channels.items():
                s = c.schemas.get(ch.schema_id)
                typ = k.normalise_type(s.name) if s is not None else f"({ch.message_encoding})"
                _, n = by_topic.get(ch.topic, (typ, 0))
                by_topic[ch.topic] = (typ, n + counts.get(cid, 0))
    out.topics = by_topic
    out.chosen = choose_topics(shown, by_topic, wanted)
    wanted_topics = {t for ts in out.chosen.values() for t in ts}
    from weed_core.runlog.foreign.cdr import CdrDecoders

    dec = CdrDecoders(out, typestore)
    budget = _Budget(shown)

    def messages() -> Iterator[tuple[str, int, Any]]:
        for p in paths:
            with _guarded(shown, p, len(paths)), McapFile(p, max_bytes=max_bytes) as f:
                for ch, t_ns, data in f.iter_messages(wanted_topics):
                    budget.take(len(data))
                    yield (
                        ch.topic,
                        t_ns,
                        dec.decode(ch, f.contents.schemas.get(ch.schema_id), t_ns, data),
                    )

    return collect(shown, out, messages())


@contextmanager
def _guarded(shown: str, path: str, files: int) -> Iterator[None]:
    """Name a split bag's file in its reader's errors; the upload's own name for the log."""
    try:
        yield
    except RunLogError as exc:
        if files == 1 and exc.path == shown:
            raise
        where = f"{Path(path).name}: " if files > 1 else ""
        raise renamed(exc, shown, where + exc.problem) from exc


def renamed(exc: RunLogError, shown: str, problem: str) -> RunLogError:
    """Return a copy of a reader error (same class) naming the log ``shown`` with ``problem``."""
    new = copy.copy(exc)
    new.path, new.problem = shown, problem
    new.args = (f"{shown}: {problem}",)
    return new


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


def rosbags_log(
    path: Path,
    shown: str,
    wanted: dict[str, str],
    container: str,
    *,
    typestore: str | None = None,
    ros_distro: str | None = None,
) -> Collected:
    """Read a rosbag2 folder or a ROS 1 ``.bag`` with ``rosbags``; ``shown`` names it in errors.

    A bag that stores no message definitions (rosbag2 before Iron) is decoded with the
    typestore :func:`~weed_core.runlog.foreign.typestores.choose` picks from ``typestore`` (the
    user's) and ``ros_distro`` (its metadata's), and a note says which. Messages that cannot be
    decoded are skipped, counted per topic and noted.
    """
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import get_typestore

    from weed_core.runlog.foreign import typestores

    label = LABELS[container]
    if container == "ros1-bag":
        _bound_ros1_decompression()
    name, why = typestores.choose(typestore, ros_distro)
    defguard.check_bag(path, shown, container)  # before rosbags parses the definitions
    try:
        reader = AnyReader([path], default_typestore=get_typestore(typestores.store(name)))
        reader.open()
    except (AnyReaderError, OSError, ValueError, KeyError) as exc:
        raise RunLogError(shown, f"not a readable {label}: {_clean(exc, path)}") from exc
    try:
        out = Collected(container)
        if not any(c.msgdef.format != MessageDefinitionFormat.NONE for c in reader.connections):
            out.typestore = name
            out.notes.append(
                f"the bag stores no message definitions: decoded with the {name} typestore ({why})"
            )
        elif typestore:
            out.notes.append(f"typestore {name} not used: the bag stores its message definitions")
        infos = reader.topics
        out.topics = {t: (k.normalise_type(i.msgtype or "?"), i.msgcount) for t, i in infos.items()}
        out.chosen = choose_topics(shown, out.topics, wanted)
        wanted_topics = {t for ts in out.chosen.values() for t in ts}
        conns = [c for c in reader.connections if c.topic in wanted_topics]
        budget = _Budget(shown)

        def messages() -> Iterator[tuple[str, int, Any]]:
            if not conns:  # rosbags reads every topic when given none
                return
            for conn, t_ns, raw in reader.messages(connections=conns):
                budget.take(len(raw))
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as exc:  # rosbags raises its own and struct errors
                    out.fail(conn.topic, t_ns, f"{type(exc).__name__}: {_clean(exc, path)}")
                    msg = None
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
