"""Schemas: Foxglove names exactly, and every message we write validates against its schema."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from google.protobuf.json_format import MessageToDict
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from runlog_util import write_synthetic

from weed_core.runlog import iter_events, summarize_log, topics
from weed_core.runlog.proto_schemas import file_descriptor_set
from weed_core.runlog.proto_wire import ProtoDecoder


@pytest.mark.parametrize("encoding", ["protobuf", "json"])
def test_foxglove_topics_use_the_well_known_names_and_weed_topics_ours(
    tmp_path: Path, encoding: str
) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=5.0, encoding=encoding)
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
        if encoding == "json":
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            assert json.loads(schema.data)["title"] == name  # foxglove-sdk takes the name from it
        else:
            assert schema.encoding == "protobuf" and channel.message_encoding == "protobuf"
            fds = FileDescriptorSet.FromString(schema.data)
            defined = {f"{fd.package}.{m.name}" for fd in fds.file for m in fd.message_type}
            assert name in defined


def _cid(summary: object, topic: str) -> int:
    return next(c.id for c in summary.channels.values() if c.topic == topic)  # type: ignore[attr-defined]


def test_every_json_message_validates_against_its_embedded_schema(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=40.0, encoding="json")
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


def test_every_protobuf_message_decodes_with_the_protobuf_library_as_our_reader_does(
    tmp_path: Path,
) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=40.0, encoding="protobuf")
    seen: dict[str, int] = {}
    ours: dict[int, ProtoDecoder] = {}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema is not None
            ref = MessageToDict(
                decoded, preserving_proto_field_name=True, use_integers_for_enums=True
            )
            if schema.id not in ours:
                ours[schema.id] = ProtoDecoder(schema.data)
            got = ours[schema.id].decode(message.data, schema.name)
            _assert_subset(ref, got, channel.topic)
            if "timestamp" in got:  # the stamp inside the message is the log time
                stamp = got["timestamp"]
                assert stamp["seconds"] * 10**9 + stamp["nanos"] == message.log_time
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
    assert set(seen) == set(topics.TOPICS)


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


def test_our_foxglove_descriptors_match_the_ones_foxglove_sdk_writes(tmp_path: Path) -> None:
    import foxglove
    from foxglove import channels as fc
    from foxglove import messages as fm

    path = tmp_path / "sdk.mcap"
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(str(path), context=ctx)
    fc.PoseInFrameChannel("/a", context=ctx).log(fm.PoseInFrame(), log_time=1)
    fc.FrameTransformsChannel("/b", context=ctx).log(fm.FrameTransforms(), log_time=1)
    fc.LocationFixChannel("/c", context=ctx).log(fm.LocationFix(), log_time=1)
    fc.LogChannel("/d", context=ctx).log(fm.Log(), log_time=1)
    fc.GeoJsonChannel("/e", context=ctx).log(fm.GeoJson(), log_time=1)
    writer.close()
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    checked = 0
    for schema in summary.schemas.values():
        theirs = _fields(schema.data)
        ours = _fields(file_descriptor_set(schema.name))
        for message, fields in ours.items():
            for name, spec in fields.items():
                assert theirs[message][name] == spec, f"{message}.{name}"
                checked += 1
    assert checked > 30


def _fields(data: bytes) -> dict[str, dict[str, tuple[int, int, int, str]]]:
    fds = FileDescriptorSet.FromString(data)
    return {
        f"{fd.package}.{m.name}": {
            fl.name: (fl.number, fl.type, fl.label, fl.type_name) for fl in m.field
        }
        for fd in fds.file
        for m in fd.message_type
    }


def test_transforms_chain_body_modules_and_camera(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=3.0, encoding="json")
    with path.open("rb") as f:
        msgs = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/tf"])]
    assert len(msgs) == len(want.t_s)
    tf = {t["child_frame_id"]: t for t in msgs[10]["transforms"]}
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
    write_synthetic(path, duration_s=3.0, encoding="json")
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


@pytest.mark.parametrize("encoding", ["protobuf", "json"])
def test_events_carry_kind_level_and_data(tmp_path: Path, encoding: str) -> None:
    path = tmp_path / "run.mcap"
    write_synthetic(path, duration_s=60.0, encoding=encoding)
    events = list(iter_events(path))
    switch = next(e for e in events if e["kind"] == "route_switch")
    assert switch["data"] == {"from": "primary", "to": "backup", "reason": "timeout"}
    assert switch["level"] == 3 and abs(switch["t_s"] - 30.0) < 1e-9
    assert [e["kind"] for e in iter_events(path, 29.0, 31.0)] == ["route_switch"]
    info = summarize_log(path)
    assert info["topics"]["/events"]["count"] == len(events)
    assert info["source"] == "weed-simulator" and info["has_mission"] and info["has_summary"]
    assert abs(info["duration_s"] - 60.0) < 1e-9 and info["compression"] == ["zstd"]
