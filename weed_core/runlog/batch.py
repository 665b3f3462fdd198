"""The JSON messages of one batch of samples, laid out with numpy.

:class:`~weed_core.runlog.encode_json.JsonEncoder` packs the numbers of a batch of samples
(``BATCH_STATES`` states and the sensor readings between them) into rows of bytes, and hands
them here at once. Each topic's messages of the batch are then rows of one byte array: the MCAP
message record's header, the JSON's fixed text, and its numbers as fixed-width fields formatted
by :func:`weed_core.runlog.numfmt.fixed` (right-aligned, so one topic's messages of a batch
have one length). :func:`windows` and :func:`chunks` then cut the batch into chunks by time: a
chunk holds each topic's messages of its time window, topic after topic, so its bytes are
slices of those arrays and its message index is computed, not collected a message at a time.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from weed_core.runlog.mcap_write import MESSAGE_HEADER
from weed_core.runlog.numfmt import fixed

_NS = 1_000_000_000


@dataclass(frozen=True, slots=True)
class Rows:
    """Message records of one topic: ``rows`` (n, ``size``) bytes, and their log times (n,)."""

    rows: np.ndarray
    times: np.ndarray
    size: int


EMPTY = Rows(np.empty((0, 0), dtype=np.uint8), np.empty(0, dtype=np.int64), 0)


Handle = tuple[tuple[int, str], int]
Stamp = tuple[Handle, Handle]  # seconds, nanoseconds


class Numbers:
    """The numbers of one batch, formatted together: one :func:`fixed` call per group (a call
    costs tens of microseconds whatever its size). A group is a number of decimals and a name
    for numbers of another magnitude (seconds and nanoseconds, degrees): the fields of one
    group share a width."""

    def __init__(self) -> None:
        self._arrays: dict[tuple[int, str], list[np.ndarray]] = {}
        self._chars: dict[Handle, np.ndarray] = {}

    def add(self, values: np.ndarray, decimals: int, kind: str = "") -> Handle:
        """Queue ``values`` (shape (n,) or (n, k)); return the handle of their text."""
        arrays = self._arrays.setdefault((decimals, kind), [])
        arrays.append(values)
        return (decimals, kind), len(arrays) - 1

    def run(self) -> None:
        """Format everything queued."""
        for group, arrays in self._arrays.items():
            flat = np.concatenate([a.ravel() for a in arrays])
            chars = fixed(flat, group[0])
            start = 0
            for i, a in enumerate(arrays):
                self._chars[group, i] = chars[start : start + a.size].reshape(*a.shape, -1)
                start += a.size

    def text(self, handle: Handle, column: int | None) -> np.ndarray:
        """The text (n, width) of a queued array, or of one of its columns."""
        chars = self._chars[handle]
        return chars if column is None else chars[:, column]


_Field = tuple[Handle, int | None]


class Layout:
    """The records of one message shape: fixed text and fixed-width fields, in order."""

    def __init__(self, n: int, numbers: Numbers) -> None:
        self.n = n
        self.numbers = numbers
        self._parts: list[bytes | _Field] = []

    def text(self, literal: bytes) -> None:
        """Append fixed text (the same in every message)."""
        self._parts.append(literal)

    def field(self, handle: Handle, column: int | None = None) -> None:
        """Append a field: the text of a queued array (or one of its columns)."""
        self._parts.append((handle, column))

    def fields(self, handle: Handle, seps: Sequence[bytes], first: int = 0) -> None:
        """Append columns ``first``, ``first + 1``... of a queued array, ``seps[j]`` before
        each."""
        for j, sep in enumerate(seps):
            self.text(sep)
            self.field(handle, first + j)

    def stamp(self, stamp: Stamp) -> None:
        """Append a foxglove time ``{"sec":S,"nsec":N}`` (handles of :func:`stamps`)."""
        sec, nsec = stamp
        self.text(b'{"sec":')
        self.field(sec)
        self.text(b',"nsec":')
        self.field(nsec)
        self.text(b"}")

    def records(self, channel: int, t_ns: np.ndarray) -> Rows:
        """Return the message records (log time = publish time = ``t_ns``), once the numbers
        have run."""
        n = self.n
        if n == 0:
            return EMPTY
        parts = [p if isinstance(p, bytes) else self.numbers.text(p[0], p[1]) for p in self._parts]
        sizes = [len(p) if isinstance(p, bytes) else p.shape[1] for p in parts]
        data_len = sum(sizes)
        size = MESSAGE_HEADER.size + data_len
        template = bytearray(size)
        MESSAGE_HEADER.pack_into(template, 0, 5, 22 + data_len, channel, 0, 0, 0)
        pos = MESSAGE_HEADER.size
        for part, width in zip(parts, sizes, strict=True):
            if isinstance(part, bytes):
                template[pos : pos + width] = part
            pos += width
        rows = np.empty((n, size), dtype=np.uint8)
        rows.view(np.dtype((np.void, size)))[:, 0] = np.frombuffer(
            bytes(template), dtype=np.dtype((np.void, size))
        )[0]
        pos = MESSAGE_HEADER.size
        for part, width in zip(parts, sizes, strict=True):
            if not isinstance(part, bytes):
                _column(rows, pos, part)
            pos += width
        times = np.ascontiguousarray(t_ns, dtype="<u8").view(np.uint8).reshape(n, 8)
        _column(rows, 15, times)
        _column(rows, 23, times)
        return Rows(rows, np.asarray(t_ns, dtype=np.int64), size)


def _column(rows: np.ndarray, pos: int, part: np.ndarray) -> None:
    """Copy ``part`` (n, width) into columns ``pos``... of ``rows`` (n, size), a row's field as
    one item of ``width`` bytes (a void dtype): a third faster than numpy copying the field
    byte by byte."""
    n, width = part.shape
    item = np.dtype((np.void, width))
    if part.strides[1] != 1:
        part = np.ascontiguousarray(part)
    dest = np.ndarray((n,), dtype=item, buffer=rows, offset=pos, strides=(rows.shape[1],))
    dest[:] = part.view(item)[:, 0]


def stamps(numbers: Numbers, t_ns: np.ndarray) -> Stamp:
    """Queue each time's seconds and nanoseconds; return their handles."""
    sec, nsec = np.divmod(t_ns, _NS)
    return numbers.add(sec.astype(np.float64), 0, "s"), numbers.add(
        nsec.astype(np.float64), 0, "ns"
    )


def _message(numbers: Numbers, n: int, stamp: Stamp) -> Layout:
    """Start n messages of one topic with their foxglove ``timestamp``."""
    out = Layout(n, numbers)
    out.text(b'{"timestamp":')
    out.stamp(stamp)
    return out


def _half(yaw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """z and w of the quaternion of a rotation by ``yaw`` about +z (NaN for non-finite)."""
    with np.errstate(invalid="ignore"):
        h = 0.5 * yaw
        return np.sin(h), np.cos(h)


def pose(numbers: Numbers, n: int, stamp: Stamp, xy_yaw: np.ndarray) -> Layout:
    """foxglove.PoseInFrame in ``local_enu`` from columns x, y, yaw."""
    qz, qw = _half(xy_yaw[:, 2])
    xy = numbers.add(xy_yaw[:, :2], 4)
    q = numbers.add(np.stack((qz, qw), axis=1), 7)
    out = _message(numbers, n, stamp)
    out.text(b',"frame_id":"local_enu","pose":{"position":{"x":')
    out.fields(xy, (b"", b',"y":'))
    out.text(b',"z":0},"orientation":{"x":0,"y":0,"z":')
    out.fields(q, (b"", b',"w":'))
    out.text(b"}}}")
    return out


def modules(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """weed.ModuleStates from columns a1..a3, t1..t3 (rad) and m1..m3 (m/s)."""
    angles = numbers.add(cols[:, :6], 6)
    speeds = numbers.add(cols[:, 6:9], 5)
    out = _message(numbers, n, stamp)
    out.fields(angles, (b',"angles_rad":[', b",", b","))
    out.fields(angles, (b'],"target_angles_rad":[', b",", b","), 3)
    out.fields(speeds, (b'],"speeds_mps":[', b",", b","))
    out.text(b"]}")
    return out


def transforms(
    numbers: Numbers,
    n: int,
    stamp: Stamp,
    xy_yaw: np.ndarray,
    angles: np.ndarray,
    pivots_m: Sequence[tuple[float, float]],
) -> Layout:
    """foxglove.FrameTransforms: body in ``local_enu``, the modules and the camera in the body.

    The modules' transforms are left out when a module angle of the batch is not known (an
    imported log has none): a FrameTransform's rotation must be numbers, never null.
    """
    if not bool(np.isfinite(angles).all()):
        pivots_m = ()
    qz, qw = _half(xy_yaw[:, 2])
    xy = numbers.add(xy_yaw[:, :2], 4)
    halves = [c for i in range(len(pivots_m)) for c in _half(angles[:, i])]
    q = numbers.add(np.stack([qz, qw, *halves], axis=1), 7)
    out = Layout(n, numbers)
    out.text(b'{"transforms":[{"timestamp":')
    out.stamp(stamp)
    out.text(b',"parent_frame_id":"local_enu","child_frame_id":"base_link","translation":{"x":')
    out.fields(xy, (b"", b',"y":'))
    out.text(b',"z":0},"rotation":{"x":0,"y":0,"z":')
    out.fields(q, (b"", b',"w":'))
    out.text(b"}}")
    for i, (px, py) in enumerate(pivots_m):
        out.text(b',{"timestamp":')
        out.stamp(stamp)
        out.text(
            b',"parent_frame_id":"base_link","child_frame_id":"module_%d",'
            b'"translation":{"x":%.5f,"y":%.5f,"z":0},"rotation":{"x":0,"y":0,"z":'
            % (i + 1, px, py)
        )
        out.fields(q, (b"", b',"w":'), 2 + 2 * i)
        out.text(b"}}")
    # body (x forward, y left, z up) -> optical (x right, y down, z forward)
    out.text(b',{"timestamp":')
    out.stamp(stamp)
    out.text(
        b',"parent_frame_id":"base_link","child_frame_id":"camera",'
        b'"translation":{"x":0,"y":0,"z":0},"rotation":{"x":-0.5,"y":0.5,"z":-0.5,"w":0.5}}]}'
    )
    return out


def wheels(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """weed.WheelSpeeds from columns v1..v6, vx, vy, w, slip."""
    speeds = numbers.add(cols[:, [0, 1, 2, 3, 4, 5, 6, 7, 9]], 5)
    w = numbers.add(cols[:, 8], 6)
    out = _message(numbers, n, stamp)
    out.fields(speeds, (b',"speeds_mps":[', b",", b",", b",", b",", b","))
    out.fields(speeds, (b'],"vx_mps":', b',"vy_mps":'), 6)
    out.text(b',"w_radps":')
    out.field(w)
    out.fields(speeds, (b',"slip_mps":',), 8)
    out.text(b"}")
    return out


def drivers(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """weed.DriverTemperatures from columns c1..c6, derate factor, k."""
    temps = numbers.add(cols[:, :6], 3)
    rest = numbers.add(cols[:, 6:8], 5)
    out = _message(numbers, n, stamp)
    out.fields(temps, (b',"temps_c":[', b",", b",", b",", b",", b","))
    out.fields(rest, (b'],"derate_factor":', b',"speed_scale_k":'))
    out.text(b"}")
    return out


def gps(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """foxglove.LocationFix from columns lat, lon, sigma (m): diagonal covariance.

    A fix whose sigma is not known (a receiver that reports no covariance) is written with
    covariance type 0 (UNKNOWN) and zeros, as Foxglove's schema wants numbers there.
    """
    latlon = numbers.add(cols[:, :2], 10)
    var = cols[:, 2] * cols[:, 2]
    known = np.isfinite(var)
    var = np.where(known, var, 0.0)
    cov = numbers.add(np.stack((var, 4.0 * var), axis=1), 5, "m2")
    kind = numbers.add(np.where(known, 2.0, 0.0), 0)  # DIAGONAL_KNOWN, else UNKNOWN
    out = _message(numbers, n, stamp)
    out.fields(latlon, (b',"frame_id":"gps","latitude":', b',"longitude":'))
    out.fields(cov, (b',"altitude":0,"position_covariance":[',))
    out.fields(cov, (b",0,0,0,",))
    out.fields(cov, (b",0,0,0,",), 1)
    out.text(b'],"position_covariance_type":')
    out.field(kind)
    out.text(b"}")
    return out


def compass(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """weed.Compass from columns yaw (ENU), gyro: also the compass heading in degrees."""
    with np.errstate(invalid="ignore"):
        heading = np.mod(np.degrees(np.pi / 2 - cols[:, 0]), 360.0)
    rad = numbers.add(cols[:, :2], 6)
    deg = numbers.add(heading, 5, "deg")
    out = _message(numbers, n, stamp)
    out.fields(rad, (b',"yaw_rad":',))
    out.text(b',"heading_deg":')
    out.field(deg)
    out.fields(rad, (b',"gyro_radps":',), 1)
    out.text(b"}")
    return out


def sonar(numbers: Numbers, n: int, stamp: Stamp, cols: np.ndarray) -> Layout:
    """weed.SonarRange from columns index, bearing, range (NaN: no echo, written null)."""
    index = numbers.add(cols[:, 0], 0)
    bearing = numbers.add(cols[:, 1], 6)
    rng = numbers.add(cols[:, 2], 4)
    out = _message(numbers, n, stamp)
    out.text(b',"frame_id":"base_link","index":')
    out.field(index)
    out.text(b',"bearing_body_rad":')
    out.field(bearing)
    out.text(b',"range_m":')
    out.field(rng)
    out.text(b"}")
    return out


_SENSORS: tuple[Callable[[Numbers, int, Stamp, np.ndarray], Layout], ...] = (gps, compass, sonar)


def _rows(packed: bytes, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows packed as an int64 time and ``width`` float64 numbers: (times, numbers)."""
    flat = np.frombuffer(packed, dtype=np.float64).reshape(-1, width + 1)
    return flat[:, 0].view(np.int64), flat[:, 1:]


def batch_rows(
    state_rows: bytes,
    slow_rows: bytes,
    sensors: Sequence[bytes],
    slow_flags: Sequence[int],
    channels: tuple[int, ...],
    pivots_m: Sequence[tuple[float, float]],
) -> tuple[Rows, ...]:
    """The records of a batch, by topic: pose, modules, estimate, transforms, wheels, drivers
    (the last four of the slow states only), then GPS, compass and sonar.

    The samples come packed (little-endian): ``state_rows`` time (int64 ns), x, y, yaw,
    a1..a3, t1..t3, m1..m3; ``slow_rows``, one per slow state (``slow_flags`` 1, or 2 for one
    with /tf too), estimate x y yaw, v1..v6, vx, vy, w, slip, c1..c6, derate, k; ``sensors``
    GPS (time, lat, lon, sigma),
    compass (time, yaw, gyro) and sonar (time, index, bearing, range). ``channels``: the nine
    topics' channel ids in that order.
    """
    numbers = Numbers()
    layouts: list[tuple[Layout, int, np.ndarray] | None] = []  # None: no messages
    if state_rows:
        t, cols = _rows(state_rows, 12)
        n = len(t)
        stamp = stamps(numbers, t)
        xy_yaw, mods = cols[:, :3], cols[:, 3:]
        layouts.append((pose(numbers, n, stamp, xy_yaw), channels[0], t))
        layouts.append((modules(numbers, n, stamp, mods), channels[1], t))
        flags = np.array(slow_flags, dtype=np.int8)
        rows = np.flatnonzero(flags)
        m = len(rows)
        if m:
            t_slow = t[rows]
            stamp_slow = stamps(numbers, t_slow)
            slow = np.frombuffer(slow_rows, dtype=np.float64).reshape(m, 21)
            tf_rows = np.flatnonzero(flags == 2)
            t_tf = t[tf_rows]
            tf = transforms(
                numbers,
                len(tf_rows),
                stamps(numbers, t_tf),
                xy_yaw[tf_rows],
                mods[tf_rows, :3],
                pivots_m,
            )
            # an estimate that is not known (an imported log has only its track) is not
            # written: foxglove.PoseInFrame has numbers, never null
            known = np.isfinite(slow[:, :3]).all(axis=1)
            if known.all():
                estimate = pose(numbers, m, stamp_slow, slow[:, :3])
                layouts.append((estimate, channels[2], t_slow))
            elif not known.any():  # (no empty arrays: the number formatter wants rows)
                layouts.append(None)
            else:
                t_est = t_slow[known]
                estimate = pose(numbers, len(t_est), stamps(numbers, t_est), slow[known, :3])
                layouts.append((estimate, channels[2], t_est))
            layouts.append((tf, channels[3], t_tf))
            layouts.append((wheels(numbers, m, stamp_slow, slow[:, 3:13]), channels[4], t_slow))
            layouts.append((drivers(numbers, m, stamp_slow, slow[:, 13:]), channels[5], t_slow))
        else:
            layouts += [None] * 4
    else:
        layouts += [None] * 6
    for k, packed in enumerate(sensors):
        if not packed:
            layouts.append(None)
            continue
        layout = _SENSORS[k]
        t, cols = _rows(packed, 2 if layout is compass else 3)
        layouts.append((layout(numbers, len(t), stamps(numbers, t), cols), channels[6 + k], t))
    numbers.run()
    return tuple(EMPTY if x is None else x[0].records(x[1], x[2]) for x in layouts)


# --- chunks --------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Chunk:
    """One chunk's message records (to join in order), its message index by channel (packed
    little-endian (log time, offset) pairs) and its first and last log time."""

    parts: list[bytes | np.ndarray]
    index: list[tuple[int, bytes]]
    start_ns: int
    end_ns: int


@dataclass(frozen=True, slots=True)
class Windows:
    """A batch's chunks by time: chunk ``w`` holds the log times in ``[edges[w - 1],
    edges[w])``; ``first`` and ``last`` are its first and last log time (of the messages the
    cut was made from)."""

    edges: np.ndarray
    first: list[int]
    last: list[int]


def windows(times: Sequence[np.ndarray], sizes: Sequence[np.ndarray], chunk_size: int) -> Windows:
    """Cut a batch's messages (their log times and record sizes, by topic) into chunks by time:
    the message whose bytes (taken in time order) reach a multiple of ``chunk_size`` ends a
    chunk, and the next instant starts the next one (a chunk is at least ``chunk_size`` bytes,
    like one closed when a message takes it there, less the messages that share the next
    chunk's first instant)."""
    t = np.concatenate(times)
    if len(t) == 0:
        return Windows(np.empty(0, dtype=np.int64), [], [])
    order = np.argsort(t, kind="stable")
    t_sorted = t[order]
    cum = np.cumsum(np.concatenate(sizes)[order])
    ends = np.searchsorted(cum, np.arange(chunk_size, int(cum[-1]), chunk_size), side="left")
    ends = ends[ends + 1 < len(t_sorted)]
    edges = np.unique(t_sorted[ends + 1])
    bounds = np.searchsorted(t_sorted, edges, side="left")
    first = np.concatenate(([0], bounds))
    last = np.concatenate((bounds, [len(t_sorted)])) - 1
    return Windows(edges, t_sorted[first].tolist(), t_sorted[last].tolist())


def chunks(
    blocks: Sequence[tuple[int, Rows]],
    extras: Sequence[tuple[int, int, bytes]],
    cut: Windows,
) -> Iterator[Chunk]:
    """Yield the chunks of a batch, in time order: first each block's messages of the chunk's
    time window (topic by topic, in the blocks' order), then the ``extras`` (channel, time,
    record) in the order given. Each channel's messages keep their order; a block whose times
    go backwards is ordered by chunk first (stable). The extras' times lie within the span of
    the messages ``cut`` was made from."""
    edges = cut.edges
    n_chunks = len(edges) + 1
    laid: list[tuple[int, np.ndarray, list[int], np.ndarray]] = []
    base = np.zeros(n_chunks, dtype=np.int64)  # bytes before the next block, by chunk
    for channel, block in blocks:
        n = len(block.times)
        if n == 0:
            continue
        rows = block.rows
        win = np.searchsorted(edges, block.times, side="right")
        times = block.times
        if n > 1 and bool(np.any(win[1:] < win[:-1])):
            perm = np.argsort(win, kind="stable")
            rows, times, win = rows[perm], times[perm], win[perm]
        counts = np.bincount(win, minlength=n_chunks)
        starts = np.zeros(n_chunks + 1, dtype=np.int64)
        np.cumsum(counts, out=starts[1:])
        pairs = np.empty((n, 2), dtype="<u8")
        pairs[:, 0] = times
        pairs[:, 1] = base[win] + block.size * (np.arange(n) - starts[win])
        laid.append((channel, rows, starts.tolist(), pairs))
        base += counts * block.size
    extra_win = np.searchsorted(edges, np.array([e[1] for e in extras], dtype=np.int64), "right")
    by_chunk: list[list[tuple[int, int, bytes]]] = [[] for _ in range(n_chunks)]
    for w, extra in zip(extra_win.tolist(), extras, strict=True):
        by_chunk[w].append(extra)
    bases = base.tolist()
    for w in range(n_chunks):
        parts: list[bytes | np.ndarray] = []
        index: list[tuple[int, bytes]] = []
        for channel, rows, at, pairs in laid:
            a, b = at[w], at[w + 1]
            if a < b:
                parts.append(rows[a:b])
                index.append((channel, pairs[a:b].tobytes()))
        pos = bases[w]
        loose: dict[int, list[int]] = {}
        for channel, t_ns, record in by_chunk[w]:
            loose.setdefault(channel, []).extend((t_ns, pos))
            parts.append(record)
            pos += len(record)
        index += [(c, np.array(p, dtype="<u8").tobytes()) for c, p in loose.items()]
        if parts:  # only the first window can be empty: a cut on the batch's first instant
            yield Chunk(parts, index, cut.first[w], cut.last[w])
