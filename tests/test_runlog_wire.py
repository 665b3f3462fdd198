"""Properties of the hand-packed protobuf: the protobuf library and our decoder agree."""

from __future__ import annotations

import math

from google.protobuf.descriptor_pb2 import FileDescriptorSet
from google.protobuf.descriptor_pool import DescriptorPool
from google.protobuf.message_factory import GetMessageClass
from hypothesis import given, settings
from hypothesis import strategies as st

from weed_core.runlog.encode_pb import ProtoEncoder
from weed_core.runlog.proto_schemas import file_descriptor_set
from weed_core.runlog.proto_wire import ProtoDecoder, _read_varint, varint
from weed_core.sim.recorder import StateSample

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


def _library_class(schema_name: str) -> type:
    pool = DescriptorPool()
    for fd in FileDescriptorSet.FromString(file_descriptor_set(schema_name)).file:
        pool.Add(fd)
    return GetMessageClass(pool.FindMessageTypeByName(schema_name))  # type: ignore[no-any-return]


@given(st.integers(min_value=0, max_value=2**64 - 1))
def test_varint_round_trips(n: int) -> None:
    data = varint(n)
    assert _read_varint(data, 0) == (n, len(data))


@settings(max_examples=60, deadline=None)
@given(
    t_ns=st.integers(min_value=0, max_value=10**14),
    x=floats,
    y=finite,
    yaw=finite,
    angles=st.tuples(floats, finite, finite),
    temps=st.tuples(*[finite] * 6),
)
def test_state_messages_decode_the_same_with_the_library_and_ours(
    t_ns: int,
    x: float,
    y: float,
    yaw: float,
    angles: tuple[float, float, float],
    temps: tuple[float, ...],
) -> None:
    sent: dict[int, bytes] = {}
    channels = {
        t: i
        for i, t in enumerate(
            [
                "/robot/pose",
                "/robot/pose_estimate",
                "/tf",
                "/robot/modules",
                "/robot/wheels",
                "/robot/drivers",
            ]
        )
    }
    enc = ProtoEncoder(
        lambda cid, _t, data: sent.__setitem__(cid, data), channels, ((0.2, 0.0),) * 3
    )
    s = StateSample(
        t_s=t_ns / 1e9, x_m=x, y_m=y, yaw_rad=yaw, est_x_m=y, est_y_m=x, est_yaw_rad=-yaw,
        vx_mps=1.0, vy_mps=-0.5, w_radps=0.1, module_angles_rad=angles,
        module_target_angles_rad=angles, wheel_speeds_mps=(1, 2, 3, 4, 5, 6),
        driver_temps_c=temps, derate_factor=1.0, speed_scale_k=0.5, slip_mps=0.0,
        route_index=0, mode="leg",
    )  # fmt: skip
    enc.state(s, t_ns)
    pose_lib = _library_class("foxglove.PoseInFrame").FromString(sent[0])
    ours = ProtoDecoder(file_descriptor_set("foxglove.PoseInFrame"))
    pose = ours.decode(sent[0], "foxglove.PoseInFrame")
    assert pose_lib.timestamp.seconds * 10**9 + pose_lib.timestamp.nanos == t_ns
    assert _same(pose_lib.pose.position.x, x) and _same(pose["pose"]["position"]["x"], x)
    drivers = ProtoDecoder(file_descriptor_set("weed.DriverTemperatures")).decode(
        sent[5], "weed.DriverTemperatures"
    )
    assert list(_library_class("weed.DriverTemperatures").FromString(sent[5]).temps_c) == list(
        temps
    )
    assert drivers["temps_c"] == list(temps)
    tf = _library_class("foxglove.FrameTransforms").FromString(sent[2])
    assert [t.child_frame_id for t in tf.transforms] == [
        "base_link", "module_1", "module_2", "module_3", "camera",
    ]  # fmt: skip


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b
