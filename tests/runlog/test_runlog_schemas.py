"""Schemas: Foxglove names exactly, and every message we write validates against its schema."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from google.protobuf.json_format import MessageToDict
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from runlog_util import write_synthetic

from weed_core.runlog import iter_events, summarize_log, topics
from weed_core.runlog.decode import decoder_for
from weed_core.runlog.mcap_records import ChannelInfo, SchemaInfo


def test_foxglove_topics_use_the_well_known_names_and_weed_topics_ours(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=5.0)
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    names = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert names["/robot/pose"] == "foxglove.PoseInFrame"
    assert names["/robot/pose_estimate"] == "foxglove.PoseInFrame"
    assert names["/gps/fix"] == "foxglove.LocationFix"
    assert names["/tf"] == "foxglove.FrameTransforms"
    assert names["/events"] == "foxglove.Log"
    assert names["/mission/geojson"] == "foxglove.GeoJSON"
    for topic, name in names.items():
        assert name.startswith(("foxglove.", "weed.")), topic
        channel = summary.channels[_cid(summary, topic)]
        schema = summary.schemas[channel.schema_id]
        assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
        assert json.loads(schema.data)["title"] == name  # foxglove-sdk takes the name from it


def _cid(summary: object, topic: str) -> int:
    return next(c.id for c in summary.channels.values() if c.topic == topic)  # type: ignore[attr-defined]


def test_every_json_message_validates_against_its_embedded_schema(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=40.0)
    seen: dict[str, int] = {}
    validators: dict[int, jsonschema.protocols.Validator] = {}
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None and channel.message_encoding == "json"
            if schema.id not in validators:
                doc = json.loads(schema.data)
                jsonschema.Draft202012Validator.check_schema(doc)
                validators[schema.id] = jsonschema.Draft202012Validator(doc)
            validators[schema.id].validate(json.loads(message.data))
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert set(seen) == set(topics.TOPICS)  # every topic was written and checked


def _sdk_protobuf_log(path: Path) -> None:
    """Write a log of the well-known types as foxglove-sdk does (protobuf), fields filled."""
    import foxglove
    from foxglove import channels as fc
    from foxglove import messages as fm

    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    stamp = fm.Timestamp(sec=12, nsec=5_000_000)
    pose = fm.Pose(position=fm.Vector3(x=1.5, y=-2.25, z=0.0), orientation=fm.Quaternion(w=1.0))
    fc.PoseInFrameChannel("/a", context=ctx).log(
        fm.PoseInFrame(timestamp=stamp, frame_id="map", pose=pose), log_time=1
    )
    frame = fm.FrameTransform(parent_frame_id="map", child_frame_id="base_link")
    fc.FrameTransformsChannel("/b", context=ctx).log(
        fm.FrameTransforms(transforms=[frame, frame]), log_time=2
    )
    fix = fm.LocationFix(
        latitude=51.18,
        longitude=6.5,
        position_covariance=[0.1] * 9,
        position_covariance_type=fm.LocationFixPositionCovarianceType.DiagonalKnown,
    )
    fc.LocationFixChannel("/c", context=ctx).log(fix, log_time=3)
    fc.LogChannel("/d", context=ctx).log(
        fm.Log(timestamp=stamp, level=fm.LogLevel.Warning, message="hot", name="n"), log_time=4
    )
    fc.GeoJsonChannel("/e", context=ctx).log(fm.GeoJson(geojson="{}"), log_time=5)
    writer.close()


def test_foreign_protobuf_messages_decode_as_the_protobuf_library_reads_them(
    tmp_path: Path,
) -> None:
    path = tmp_path / "sdk.mcap"
    _sdk_protobuf_log(path)
    seen: set[str] = set()
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema is not None and channel.message_encoding == "protobuf"
            ref = MessageToDict(
                decoded, preserving_proto_field_name=True, use_integers_for_enums=True
            )
            info = ChannelInfo(channel.id, schema.id, channel.topic, channel.message_encoding, {})
            ours = decoder_for(
                "sdk.mcap", info, SchemaInfo(schema.id, schema.name, schema.encoding, schema.data)
            )
            assert ours is not None
            got = ours(message.data)
            _assert_subset(ref, got, channel.topic)
            seen.add(channel.topic)
    assert seen == {"/a", "/b", "/c", "/d", "/e"}


def _assert_subset(ref: object, got: object, where: str) -> None:
    """Assert our decode holds what the protobuf library decoded (plus proto3 defaults)."""
    if isinstance(ref, dict):
        assert isinstance(got, dict), where
        for k, v in ref.items():
            _assert_subset(v, got[k], f"{where}.{k}")
    elif isinstance(ref, list):
        assert isinstance(got, list) and len(ref) == len(got), where
        for a, b in zip(ref, got, strict=True):
            _assert_subset(a, b, where)
    elif isinstance(ref, str) and isinstance(got, dict):
        stamp = Timestamp()  # MessageToDict writes a Timestamp as RFC 3339 text
        stamp.FromJsonString(ref)
        assert (stamp.seconds, stamp.nanos) == (got["seconds"], got["nanos"]), where
    elif isinstance(ref, str) and isinstance(got, int):
        assert int(ref) == got, where  # MessageToDict writes 64-bit ints as strings
    else:
        assert ref == got, f"{where}: {ref!r} != {got!r}"


def test_transforms_chain_body_modules_and_camera(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=3.0)
    with path.open("rb") as f:
        msgs = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/tf"])]
    # 2.5 Hz: every other state with the slow topics (5 Hz), from the first
    stamps = [m["transforms"][0]["timestamp"] for m in msgs]
    assert [s["sec"] + s["nsec"] / 1e9 for s in stamps] == pytest.approx(want.t_s[::4].tolist())
    tf = {t["child_frame_id"]: t for t in msgs[5]["transforms"]}
    assert tf["base_link"]["parent_frame_id"] == "local_enu"
    assert {tf[f"module_{i}"]["parent_frame_id"] for i in (1, 2, 3)} == {"base_link"}
    assert abs(tf["module_1"]["translation"]["x"] - 0.4 / 3**0.5) < 1e-5  # pivot radius
    assert abs(tf["module_2"]["translation"]["y"] - 0.2) < 1e-5  # +120 deg
    assert tf["camera"]["parent_frame_id"] == "base_link"
    # optical frame: its +z (forward) is the body's +x
    q = tf["camera"]["rotation"]
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    z_axis = (2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y))
    assert max(abs(a - b) for a, b in zip(z_axis, (1.0, 0.0, 0.0), strict=True)) < 1e-9


def test_mission_geojson_and_embedded_records(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=3.0)
    with path.open("rb") as f:
        reader = make_reader(f)
        geo = [m for _, _, m in reader.iter_messages(topics=["/mission/geojson"])]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a for a in reader.iter_attachments()}
    assert len(geo) == 1 and geo[0].log_time == 0
    fc = json.loads(json.loads(geo[0].data)["geojson"])
    assert fc["type"] == "FeatureCollection" and fc["features"][0]["properties"]["role"] == "route"
    assert (
        metadata["weed.run"]["seed"] == "0" and metadata["weed.run"]["source"] == "weed-simulator"
    )
    assert json.loads(metadata["weed.summary"]["json"])["status"] == "completed"
    assert json.loads(attachments["weed.mission"].data)["origin"]["lat"] == 51.18
    assert attachments["weed.robot_config"].media_type == "application/json"


def test_events_carry_kind_level_and_data(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=60.0)
    events = list(iter_events(path))
    switch = next(e for e in events if e["kind"] == "route_switch")
    assert switch["data"] == {"from": "primary", "to": "backup", "reason": "timeout"}
    assert switch["level"] == 3 and abs(switch["t_s"] - 30.0) < 1e-9
    assert [e["kind"] for e in iter_events(path, 29.0, 31.0)] == ["route_switch"]
    info = summarize_log(path)
    assert info["topics"]["/events"]["count"] == len(events)
    assert info["source"] == "weed-simulator" and info["has_mission"] and info["has_summary"]
    assert abs(info["duration_s"] - 60.0) < 1e-9 and info["compression"] == ["zstd"]
