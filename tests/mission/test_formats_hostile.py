"""Hostile input: every case is refused with a located reason, quickly (no timing asserts here;
pytest-timeout guards against a hang)."""

from __future__ import annotations

import io
import json
import zipfile

import pytest
from mission_samples import rich_mission

from weed_core.mission.errors import MissionError
from weed_core.mission.formats import load_mission, read_mission, write_mission
from weed_core.mission.formats._common import MAX_FILE_BYTES

pytestmark = pytest.mark.timeout(10)


def _refused(data: bytes, name: str) -> str:
    with pytest.raises(MissionError) as info:
        read_mission(data, name)
    return str(info.value)


def _native() -> dict[str, object]:
    return json.loads(write_mission(rich_mission(), "json").data)  # type: ignore[no-any-return]


def test_oversized_file_is_refused_before_parsing() -> None:
    text = _refused(b" " * (MAX_FILE_BYTES + 1), "big.mission.json")
    assert "big.mission.json: file: -:" in text and "20 MB" in text


def test_oversized_file_on_disk_is_refused_without_reading(tmp_path: object) -> None:
    path = tmp_path / "big.geojson"  # type: ignore[operator]
    with open(path, "wb") as f:
        f.truncate(MAX_FILE_BYTES + 10)  # sparse: costs no disk
    with pytest.raises(MissionError, match="limit"):
        load_mission(path)


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_nan_and_infinity_in_json_text_are_refused(token: str) -> None:
    text = json.dumps(_native()).replace('"time_budget_s": 1800.0', f'"time_budget_s": {token}')
    assert token in text
    message = _refused(text.encode(), "x.mission.json")
    assert "x.mission.json: document:" in message and "not valid JSON" in message


def test_number_overflowing_to_infinity_is_refused_where_it_is() -> None:
    text = json.dumps(_native()).replace('"time_budget_s": 1800.0', '"time_budget_s": 1e400')
    message = _refused(text.encode(), "x.mission.json")
    assert message.startswith("x.mission.json: settings: time_budget_s: Input should be a finite")


def test_nan_in_geojson_coordinates_is_refused() -> None:
    doc = json.loads(write_mission(rich_mission(), "geojson").data)
    text = json.dumps(doc).replace("-2.03,", "NaN,", 1)
    assert "not valid JSON" in _refused(text.encode(), "x.geojson")


def test_nan_in_wpl_is_refused() -> None:
    text = write_mission(rich_mission(), "waypoints").data.decode()
    rows = text.splitlines()
    fields = rows[3].split("\t")
    fields[8] = "nan"
    rows[3] = "\t".join(fields)
    message = _refused("\n".join(rows).encode(), "x.waypoints")
    assert message == "x.waypoints: line 4: latitude: 'nan' is not a finite number"


def test_latitude_out_of_range_is_located() -> None:
    doc = _native()
    doc["routes"][1]["waypoints"][1]["lat"] = 91.0  # type: ignore[index]
    message = _refused(json.dumps(doc).encode(), "x.mission.json")
    assert message.startswith("x.mission.json: routes[1] 'backup-a' waypoints[1]: lat: ")


def test_too_many_waypoints_is_refused_by_the_model_limit() -> None:
    doc = _native()
    doc["routes"][0]["waypoints"] = [{"lat": 51.18, "lon": -2.03}] * 10_001  # type: ignore[index]
    message = _refused(json.dumps(doc).encode(), "x.mission.json")
    assert "routes[0] 'primary': waypoints:" in message and "10000" in message


def test_self_intersecting_polygon_is_refused_with_the_reason() -> None:
    doc = _native()
    pts = doc["nogo"][0]["points"]  # type: ignore[index]
    pts[1], pts[2] = pts[2], pts[1]  # a bow tie
    message = _refused(json.dumps(doc).encode(), "x.mission.json")
    assert (
        "nogo[0] 'pond': points: polygon is not a simple area (self-intersection at lat" in message
    )


def test_deep_nesting_is_refused() -> None:
    for name in ("deep.mission.json", "deep.geojson", "deep.plan"):
        message = _refused(b"[" * 100_000 + b"]" * 100_000, name)
        assert f"{name}: document: -: nested too deeply" in message
    message = _refused(b'{"a":' * 50_000 + b"1" + b"}" * 50_000, "deep.mission.json")
    assert "nested too deeply" in message


def test_billion_laughs_is_refused() -> None:
    entities = "".join(f'<!ENTITY l{i} "{("&l" + str(i - 1) + ";") * 10}">' for i in range(1, 10))
    body = f'<?xml version="1.0"?><!DOCTYPE kml [<!ENTITY l0 "ha">{entities}]><kml>&l9;</kml>'
    for name in ("laughs.kml", "laughs.gpx"):
        assert "DTD is refused" in _refused(body.encode(), name)


def test_external_entity_is_refused() -> None:
    body = (
        '<?xml version="1.0"?><!DOCTYPE gpx [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
        '<gpx version="1.1"><wpt lat="1" lon="1"><name>&x;</name></wpt></gpx>'
    )
    message = _refused(body.encode(), "xxe.gpx")
    assert "refused" in message and "root:" not in message


def test_kmz_zip_bomb_is_refused() -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", b"<kml>" + b" " * (60 * 1024 * 1024) + b"</kml>")
    data = buffer.getvalue()
    assert len(data) < 200_000
    message = _refused(data, "bomb.kmz")
    assert "bomb.kmz: archive:" in message and "limit" in message


def test_kmz_high_ratio_member_is_refused() -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", b"<kml>" + b"\0" * (20 * 1024 * 1024) + b"</kml>")
    assert "zip bomb" in _refused(buffer.getvalue(), "ratio.kmz")


def test_kmz_with_lying_size_headers_stops_at_the_declared_size() -> None:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("doc.kml", b"<kml>" + b" " * (8 * 1024 * 1024) + b"</kml>")
    data = bytearray(buffer.getvalue())
    # claim 100 bytes uncompressed in both headers: a reader trusting the stream would inflate 8 MB
    small = (100).to_bytes(4, "little")
    data[22:26] = small
    central = data.rfind(b"PK\x01\x02")
    data[central + 24 : central + 28] = small
    message = _refused(bytes(data), "liar.kmz")
    assert "liar.kmz: archive member 'doc.kml': -: cannot be read" in message


def test_not_a_zip_is_refused() -> None:
    assert "not a zip archive" in _refused(b"PK\x03\x04garbage", "x.kmz")


def test_unknown_format_is_refused_with_the_known_extensions() -> None:
    message = _refused(b"hello", "notes.docx")
    assert "unknown format" in message and ".plan" in message


def test_malformed_xml_is_located() -> None:
    assert "not well-formed XML at line 1" in _refused(b"<kml><Document></kml>", "x.kml")
