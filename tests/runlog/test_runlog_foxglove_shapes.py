"""GPS fixes in Foxglove logs recognised by message shape, whatever the schema and its encoding."""

from __future__ import annotations

import json
from pathlib import Path

import foxglove
import numpy as np
import pytest
from google.protobuf import descriptor_pb2

from weed_core.geo import LocalFrame
from weed_core.runlog import EmptyLogError, read_run

T0 = 1_765_000_000 * 10**9
LAT0, LON0 = 51.18, -2.03


def _fix(i: int) -> dict[str, float]:
    return {"latitude": LAT0 + i * 1e-5, "longitude": LON0 + i * 2e-5, "altitude": 90.0}


def _check_track(path: Path, n: int = 20) -> None:
    data = read_run(path)
    assert len(data.t_s) == n and len(data.gps_t_s) == n
    assert data.t_s[-1] == pytest.approx((n - 1) * 0.25)
    assert data.info.origin_lat == LAT0 and data.info.origin_lon == LON0
    want_x, want_y = LocalFrame(LAT0, LON0).to_local_array(
        np.array([_fix(i)["latitude"] for i in range(n)]),
        np.array([_fix(i)["longitude"] for i in range(n)]),
    )
    assert np.allclose(data.x_m, want_x, atol=1e-6) and np.allclose(data.y_m, want_y, atol=1e-6)
    # course over ground: north-east-ish, atan2(1.11, 1.39)
    assert data.yaw_rad[0] == pytest.approx(np.arctan2(want_y[1], want_x[1]), abs=1e-6)


def test_dict_logging_with_its_auto_generated_json_schema(tmp_path: Path) -> None:
    path = tmp_path / "gnss.mcap"
    writer = foxglove.open_mcap(str(path))  # foxglove.log logs to the default context
    for i in range(20):
        foxglove.log("/gnss", _fix(i), log_time=T0 + i * 250_000_000)
        # a dict on another topic that is no fix: skipped, not an error
        foxglove.log("/status", {"battery": 0.9}, log_time=T0 + i * 250_000_000)
    writer.close()
    _check_track(path)


def test_json_channel_with_a_custom_json_schema_naming_latitude_longitude(tmp_path: Path) -> None:
    path = tmp_path / "custom.mcap"
    schema = {
        "title": "acme.Gnss",
        "type": "object",
        "properties": {"latitude": {"type": "number"}, "longitude": {"type": "number"}},
    }
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    ch = foxglove.Channel("/acme/gnss", schema=schema, context=ctx)
    for i in range(20):
        ch.log(_fix(i), log_time=T0 + i * 250_000_000)
    writer.close()
    _check_track(path)


def _gnss_descriptor() -> bytes:
    """A FileDescriptorSet of ``acme.Gnss {double latitude = 1; double longitude = 2;}``."""
    fd = descriptor_pb2.FileDescriptorProto(name="acme/gnss.proto", package="acme", syntax="proto3")
    msg = fd.message_type.add(name="Gnss")
    dbl = descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE
    opt = descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL
    msg.field.add(name="latitude", number=1, type=dbl, label=opt)
    msg.field.add(name="longitude", number=2, type=dbl, label=opt)
    return descriptor_pb2.FileDescriptorSet(file=[fd]).SerializeToString()


def _double(field: int, v: float) -> bytes:
    import struct

    return bytes([field << 3 | 1]) + struct.pack("<d", v)


def test_protobuf_message_of_another_name_with_latitude_longitude(tmp_path: Path) -> None:
    from mcap.writer import Writer

    path = tmp_path / "proto.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("acme.Gnss", "protobuf", _gnss_descriptor())
        cid = w.register_channel("/acme/gnss", "protobuf", sid)
        for i in range(20):
            fix = _fix(i)
            data = _double(1, fix["latitude"]) + _double(2, fix["longitude"])
            w.add_message(cid, T0 + i * 250_000_000, data, T0 + i * 250_000_000)
        w.finish()
    _check_track(path)


def test_a_json_schema_without_latitude_is_not_taken_for_gps(tmp_path: Path) -> None:
    path = tmp_path / "pose.mcap"
    schema = {"title": "acme.Odo", "type": "object", "properties": {"x": {"type": "number"}}}
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    ch = foxglove.Channel("/odo", schema=schema, context=ctx)
    for i in range(5):
        ch.log({"x": float(i), **_fix(i)}, log_time=T0 + i)
    writer.close()
    with pytest.raises(EmptyLogError, match=r"no GPS fix|neither a pose"):
        read_run(path)
    assert json.dumps(schema)  # the schema is what decides, not the message
