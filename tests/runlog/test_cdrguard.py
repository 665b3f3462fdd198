"""The ROS 2 message bounds (weed_core.runlog.foreign.cdrguard) against mcap_ros2's own coder.

Legitimate messages written by ``mcap_ros2``'s serializer decode exactly as with its plain
decoder; messages and schemas that claim more than their bytes or the caps are refused before
anything is built.
"""

from __future__ import annotations

import struct

import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from tests.rosbag_util import _Serialiser
from weed_core.runlog.foreign.cdrguard import (
    MAX_MESSAGE_ITEMS,
    BoundedDecoderFactory,
    MessageBoundsError,
)

TF = "tf2_msgs/msg/TFMessage"


def _schema(name: str, text: str) -> Schema:
    return Schema(id=1, name=name, encoding="ros2msg", data=text.encode())


def _transform(i: int) -> dict[str, object]:
    return {
        "header": {"stamp": {"sec": i, "nanosec": 5}, "frame_id": "odom" * (i + 1)},
        "child_frame_id": f"base_link_{i}",
        "transform": {
            "translation": {"x": 1.0 * i, "y": -2.0, "z": 0.5},
            "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        },
    }


def test_legitimate_tf_messages_decode_as_with_the_plain_decoder() -> None:
    ser = _Serialiser()
    schema = _schema(TF, ser.msgdef(TF))
    bounded = BoundedDecoderFactory().decoder_for("cdr", schema)
    plain = DecoderFactory().decoder_for("cdr", schema)
    assert bounded is not None and plain is not None
    for n in (0, 1, 3, 17):
        data = ser.cdr(TF, {"transforms": [_transform(i) for i in range(n)]})
        got, want = bounded(data), plain(data)
        assert len(got.transforms) == n
        assert [t.child_frame_id for t in got.transforms] == [
            t.child_frame_id for t in want.transforms
        ]
        assert [t.header.frame_id for t in got.transforms] == [
            t.header.frame_id for t in want.transforms
        ]


def test_a_sequence_longer_than_the_bytes_left_is_refused() -> None:
    ser = _Serialiser()
    dec = BoundedDecoderFactory().decoder_for("cdr", _schema(TF, ser.msgdef(TF)))
    assert dec is not None
    data = bytearray(ser.cdr(TF, {"transforms": [_transform(0)]}))
    struct.pack_into("<I", data, 4, 1_000_000)  # the sequence's length
    with pytest.raises(MessageBoundsError, match="declares 1000000 items of TransformStamped"):
        dec(bytes(data))


def test_a_sequence_of_empty_structs_past_the_cap_is_refused_without_building_it() -> None:
    text = "Nothing[] items\n" + "=" * 80 + "\nMSG: weed_test/Nothing\n"
    dec = BoundedDecoderFactory().decoder_for("cdr", _schema("weed_test/msg/Many", text))
    assert dec is not None
    ok = b"\x00\x01\x00\x00" + struct.pack("<I", 1000) + bytes(1000)
    assert len(dec(ok).items) == 1000
    n = MAX_MESSAGE_ITEMS + 1
    with pytest.raises(MessageBoundsError, match=f"declares {n} items of Nothing"):
        dec(b"\x00\x01\x00\x00" + struct.pack("<I", n) + bytes(n))


def test_schemas_over_the_caps_are_refused() -> None:
    factory = BoundedDecoderFactory()
    wide = "\n".join(f"float64 f{i}" for i in range(5000))
    with pytest.raises(MessageBoundsError, match="5000 fields; the limit is 2000"):
        factory.decoder_for("cdr", _schema("weed_test/msg/Wide", wide))
    fixed = "Nothing[100000] items\n" + "=" * 80 + "\nMSG: weed_test/Nothing\n"
    with pytest.raises(MessageBoundsError, match="builds 100001 structs per message"):
        factory.decoder_for("cdr", _schema("weed_test/msg/Fixed", fixed))
    looped = "Loop inner\n" + "=" * 80 + "\nMSG: weed_test/Loop\nLoop inner\n"
    with pytest.raises(MessageBoundsError, match="contains itself"):
        factory.decoder_for("cdr", _schema("weed_test/msg/Loop", looped))
