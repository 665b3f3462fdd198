"""Peers for link tests, all on loopback: MAVSDK's vehicle side, a faulty UDP proxy, a hostile peer.

MAVSDK (the ``mavsdk`` wheel's C++ library) runs its own implementation of the mission
protocol's vehicle side in ``MissionRawServer``; it stores what it is sent and serves it back.
"""

from __future__ import annotations

import math
import os
import pty
import random
import select
import socket
import threading
import time
import tty
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

LISTS = ("mission", "fence", "rally")  # MAVLink's mission_type 0, 1, 2


def rich_plan() -> Any:
    """The wire plan of ``mission_samples.rich_mission()`` on ArduPilot's convention."""
    from mission_samples import rich_mission

    from weed_core.link.items import mission_to_wire

    plan, _ = mission_to_wire(rich_mission(), "ardupilot")
    return plan


def wire_key(item: Any) -> tuple[object, ...]:
    """Return a wire item's fields as a comparable tuple (NaN params as 'nan')."""
    params = tuple("nan" if math.isnan(p) else p for p in item.params)
    return (item.seq, item.frame, item.command, params, item.x, item.y, item.z, item.mission_type)


def same_items(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """Return whether two lists of wire items are equal field by field."""
    return [wire_key(i) for i in a] == [wire_key(i) for i in b]


def connect(endpoint: str) -> tuple[Any, Any]:
    """Open our port to ``endpoint``, say hello and wait for the vehicle's heartbeat."""
    from weed_core.link import MavPort, wait_vehicle

    port = MavPort(endpoint)
    port.heartbeat()
    return port, wait_vehicle(port, timeout_s=10)


def round_trip(
    proxy: Any, timing: Any, between: Callable[[], None] | None = None
) -> tuple[Any, Any]:
    """Upload the rich mission (ArduPilot) through ``proxy``, call ``between``, download it back.

    Both the port and the proxy are closed however it ends; returns (upload, download).
    """
    from mission_samples import rich_mission

    from weed_core.link import download_from, upload_to

    port, peer = connect(proxy.endpoint)
    try:
        up = upload_to(port, peer, rich_mission(), convention="ardupilot", timing=timing)
        if between is not None:
            between()
        return up, download_from(port, peer, convention="ardupilot", timing=timing)
    finally:
        port.close()
        proxy.close()


def assert_lists_equal(down: Any, up: Any, note: Callable[[], str] = lambda: "") -> None:
    """Assert the download holds each list the upload sent, item by item (``note`` on failure)."""
    for name in LISTS:
        assert same_items(down.plan.of(name), up.plan.of(name)), f"{name}\n{note()}"


class SerialPair:
    """Two pseudo-terminals joined byte for byte: a null-modem cable on this machine.

    ``a`` and ``b`` are device paths that open as serial ports (pyserial, MAVSDK's
    ``serial://``); what one side writes, the other reads. Pseudo-terminals ignore the baud rate.
    ``unplug()`` stops carrying bytes (the cable pulled), ``plug()`` carries them again.
    """

    def __init__(self) -> None:
        self._masters: list[int] = []
        self._slaves: list[int] = []
        for _ in range(2):
            master, slave = pty.openpty()
            tty.setraw(slave)  # no echo or line editing before a program opens it
            self._masters.append(master)
            self._slaves.append(slave)  # kept open: a side closing must not end the pty
        self.a, self.b = (os.ttyname(fd) for fd in self._slaves)
        self.carried = 0
        self._connected = threading.Event()
        self._connected.set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._pump, name="serial pair", daemon=True)
        self._thread.start()

    def _pump(self) -> None:
        one, other = self._masters
        while not self._stop.is_set():
            ready, _, _ = select.select(self._masters, [], [], 0.1)
            for fd in ready:
                data = os.read(fd, 4096)
                if self._connected.is_set():
                    os.write(other if fd == one else one, data)
                    self.carried += len(data)

    def unplug(self) -> None:
        """Stop carrying bytes (both ways); what is written meanwhile is lost."""
        self._connected.clear()

    def plug(self) -> None:
        """Carry bytes again."""
        self._connected.set()

    def close(self) -> None:
        """Stop the pump and close both pseudo-terminals."""
        self._stop.set()
        self._thread.join(timeout=2)
        for fd in self._masters + self._slaves:
            os.close(fd)


def free_udp_port() -> int:
    """Return a UDP port on 127.0.0.1 nobody listens on now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class MavsdkVehicle:
    """MAVSDK as an autopilot listening on ``udpin://127.0.0.1:port``; uploads it received."""

    port: int
    incoming: list[tuple[str, list[Any]]] = field(default_factory=list)
    sdk: Any = None  # the Mavsdk instance, for a test's own server plugins

    @property
    def endpoint(self) -> str:
        """The pymavlink endpoint a ground station uses to reach it."""
        return f"udpout:127.0.0.1:{self.port}"


@contextmanager
def mavsdk_vehicle(port: int | None = None, listen: str | None = None) -> Iterator[MavsdkVehicle]:
    """Run MAVSDK's vehicle side (system 1, component 1) for the length of the block.

    It listens on UDP ``port`` (a free one by default), or on ``listen``, a MAVSDK connection
    URL (``tcpin://127.0.0.1:PORT``, ``serial:///dev/pts/N:57600``).
    """
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer

    vehicle = MavsdkVehicle(port or free_udp_port())
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    url = listen or f"udpin://127.0.0.1:{vehicle.port}"
    result = sdk.add_any_connection(url)
    assert result.name == "SUCCESS", f"MAVSDK could not open {url}: {result.name}"
    vehicle.sdk = sdk
    server = MissionRawServer(sdk.server_component())

    def on_mission(result: Any, plan: Any, _user: Any) -> None:
        vehicle.incoming.append((result.name, list(plan.mission_items)))

    server.subscribe_incoming_mission(on_mission)
    try:
        yield vehicle
    finally:
        sdk.destroy()


def describe(data: bytes) -> str:
    """Return the MAVLink messages in a datagram in short: type, seq, count, result, list."""
    from pymavlink.dialects.v20 import common

    parser = common.MAVLink(None)
    parser.robust_parsing = True
    out = []
    for msg in parser.parse_buffer(data) or []:
        text = msg.get_type()
        for name in ("seq", "count", "type", "mission_type"):
            if name in msg.get_fieldnames() and (name != "type" or text == "MISSION_ACK"):
                text += f" {name}={getattr(msg, name)}"
        out.append(text)
    return ", ".join(out) or f"{len(data)} bytes"


@dataclass
class Faults:
    """What the proxy does to each datagram, each way: probabilities, and a cut switch."""

    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0  # hold a datagram back and send it after the next one
    cut_after: int | None = None  # from the vehicle: after this many datagrams, send none
    seed: int = 7


class FaultyProxy:
    """A UDP proxy between a ground station and a vehicle that loses, repeats and reorders.

    The ground station sends to ``127.0.0.1:listen``; the proxy forwards to the vehicle's port
    and sends the vehicle's answers back to whoever last sent to it.
    """

    def __init__(self, vehicle_port: int, faults: Faults) -> None:
        self.faults = faults
        self.rng = random.Random(faults.seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.client: tuple[str, int] | None = None
        self.from_vehicle = 0
        self.stats = {"dropped": 0, "duplicated": 0, "reordered": 0}
        self.trace: list[str] = []  # what each fault did to which message, for a failure's report
        self.t0 = time.monotonic()
        self.held: dict[str, bytes | None] = {"up": None, "down": None}
        self.stop = threading.Event()
        self.threads = [
            threading.Thread(target=self._pump, args=("up",), daemon=True),
            threading.Thread(target=self._pump, args=("down",), daemon=True),
        ]
        for t in self.threads:
            t.start()

    @property
    def endpoint(self) -> str:
        """Where the ground station sends."""
        return f"udpout:127.0.0.1:{self.front.getsockname()[1]}"

    def _pump(self, way: str) -> None:
        src = self.front if way == "up" else self.back
        src.settimeout(0.1)
        while not self.stop.is_set():
            try:
                data, addr = src.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if way == "up":
                self.client = addr
            else:
                self.from_vehicle += 1
                cut = self.faults.cut_after
                if cut is not None and self.from_vehicle > cut:
                    continue
            self._forward(way, data)

    def _send(self, way: str, data: bytes) -> None:
        if way == "up":
            self.back.sendto(data, self.vehicle)
        elif self.client is not None:
            self.front.sendto(data, self.client)

    def _note(self, way: str, what: str, data: bytes) -> None:
        t = time.monotonic() - self.t0
        self.trace.append(f"{t:7.3f} {way:4} {what:9} {describe(data)}")

    def report(self) -> str:
        """Return the faults as they happened, one line each (the last 200)."""
        return "\n".join(self.trace[-200:])

    def _forward(self, way: str, data: bytes) -> None:
        f, rng = self.faults, self.rng
        if rng.random() < f.drop:
            self.stats["dropped"] += 1
            self._note(way, "dropped", data)
            return
        if rng.random() < f.reorder and self.held[way] is None:
            self.held[way] = data
            self.stats["reordered"] += 1
            self._note(way, "held", data)
            return
        copies = 2 if rng.random() < f.duplicate else 1
        self.stats["duplicated"] += copies - 1
        if copies > 1:
            self._note(way, "doubled", data)
        for _ in range(copies):
            self._send(way, data)
        held, self.held[way] = self.held[way], None
        if held is not None:
            self._note(way, "late", held)
            self._send(way, held)

    def close(self) -> None:
        """Stop the proxy and close its sockets."""
        self.stop.set()
        for t in self.threads:
            t.join(timeout=2)
        self.front.close()
        self.back.close()


Match = tuple[str, dict[str, int]]  # a message type and fields it must have


class LateCopyProxy(FaultyProxy):
    """A proxy that delivers a copy of one of our messages again right after a later one.

    That is what a reordering link does to a message we resent: the first copy went through,
    and the link held the second back behind what we sent next. ``copy``: the first message of
    ours that matches is kept; ``after``: the copy goes right after the first match of this.
    ``hold``: the vehicle's first message that matches goes after its next one.
    """

    def __init__(
        self, vehicle_port: int, copy: Match, after: Match, hold: Match | None = None
    ) -> None:
        self.copy, self.after, self.hold = copy, after, hold
        self.kept: bytes | None = None
        self.replayed = 0
        super().__init__(vehicle_port, Faults())

    def _forward(self, way: str, data: bytes) -> None:
        from pymavlink.dialects.v20 import common

        if way == "down":
            self._hold_one(data)
            return
        self._send(way, data)
        if self.replayed:
            return
        for msg in common.MAVLink(None).parse_buffer(data) or []:
            if self.kept is None and _matches(msg, self.copy):
                self.kept = data
            elif self.kept is not None and _matches(msg, self.after):
                self._note(way, "late copy", self.kept)
                self._send(way, self.kept)
                self.replayed += 1

    def _hold_one(self, data: bytes) -> None:
        from pymavlink.dialects.v20 import common

        held = self.held["down"]
        if held is not None:
            self._send("down", data)
            self._note("down", "late", held)
            self._send("down", held)
            self.held["down"], self.hold = None, None
            return
        msgs = common.MAVLink(None).parse_buffer(data) or []
        if self.hold is not None and any(_matches(m, self.hold) for m in msgs):
            self.held["down"] = data
            self._note("down", "held", data)
            return
        self._send("down", data)


class DropProxy(FaultyProxy):
    """A proxy that loses the vehicle's first ``times`` messages matching ``drop``, nothing else."""

    def __init__(self, vehicle_port: int, drop: Match, times: int = 1) -> None:
        self.drop, self.times = drop, times
        self.dropped: list[str] = []
        super().__init__(vehicle_port, Faults())

    def _forward(self, way: str, data: bytes) -> None:
        from pymavlink.dialects.v20 import common

        msgs = (common.MAVLink(None).parse_buffer(data) or []) if way == "down" else []
        if len(self.dropped) < self.times and any(_matches(m, self.drop) for m in msgs):
            self.dropped.append(describe(data))
            self._note(way, "dropped", data)
            return
        self._send(way, data)


def _matches(msg: Any, match: Match) -> bool:
    name, fields = match
    return msg.get_type() == name and all(getattr(msg, k, None) == v for k, v in fields.items())


class HostilePeer:
    """A 'vehicle' on loopback that answers a download with MISSION_COUNT 65535 amid garbage."""

    def __init__(self, count: int = 65535) -> None:
        from pymavlink.dialects.v20 import common

        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.mav = common.MAVLink(None, srcSystem=1, srcComponent=1)
        self.count = count
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    @property
    def endpoint(self) -> str:
        """Where the ground station sends."""
        return f"udpout:127.0.0.1:{self.sock.getsockname()[1]}"

    def _run(self) -> None:
        from pymavlink.dialects.v20 import common

        rng = random.Random(3)
        client = None
        parser = common.MAVLink(None)
        parser.robust_parsing = True
        beat = 0.0
        while not self.stop.is_set():
            try:
                data, client = self.sock.recvfrom(65536)
                for msg in parser.parse_buffer(data) or []:
                    if msg.get_type() == "MISSION_REQUEST_LIST":
                        out = self.mav.mission_count_encode(255, 190, self.count, msg.mission_type)
                        self.sock.sendto(out.pack(self.mav), client)
            except TimeoutError:
                pass
            if client is None:
                continue
            # garbage: random bytes and frames with a broken checksum, many a second
            self.sock.sendto(rng.randbytes(rng.randint(1, 280)), client)
            if time.monotonic() - beat > 0.5:
                hb = self.mav.heartbeat_encode(10, 3, 0, 0, 0)
                self.sock.sendto(hb.pack(self.mav), client)
                beat = time.monotonic()

    def close(self) -> None:
        """Stop the peer."""
        self.stop.set()
        self.thread.join(timeout=2)
        self.sock.close()
