"""Schemas: Foxglove names exactly, and every message we write validates against its schema."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
from mcap.reader import make_reader
from runlog_util import write_synthetic

from weed_core.runlog import iter_events, summarize_log, topics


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
        schema = summary.schemas[summary.channels[_cid(summary, topic)].schema_id]
        assert schema.encoding == "jsonschema"
        assert json.loads(schema.data)["title"] == name  # foxglove-sdk takes the name from it


def _cid(summary: object, topic: str) -> int:
    return next(c.id for c in summary.channels.values() if c.topic == topic)  # type: ignore[attr-defined]


def test_every_message_validates_against_its_embedded_schema(tmp_path: Path) -> None:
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


def test_transforms_chain_body_modules_and_camera(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    want = write_synthetic(path, duration_s=3.0)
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
