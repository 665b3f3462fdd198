"""The batch decoders and row functions of the reader give what the message-wise ones give."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from weed_core.runlog import rows
from weed_core.runlog.decode import batch_decoder_for, decoder_for, num
from weed_core.runlog.errors import RunLogError
from weed_core.runlog.mcap_records import ChannelInfo

JSON_CHANNEL = ChannelInfo(1, 0, "/robot/pose", "json", {})

# (batch function, row function) per topic
PAIRS = {
    "pose": (rows.pose_rows, rows.pose_row),
    "modules": (rows.modules_rows, rows.modules_row),
    "wheels": (rows.wheels_rows, rows.wheels_row),
    "drivers": (rows.drivers_rows, rows.drivers_row),
    "compass": (rows.compass_rows, rows.compass_row),
    "sonar": (rows.sonar_rows, rows.sonar_row),
}


def _row_by_row(row: Any, ms: list[dict[str, Any]]) -> np.ndarray:
    out = [v for m in ms for v in row(m)]
    return np.asarray(out, dtype=np.float64)


def _agree(batch: Any, row: Any, ms: list[dict[str, Any]]) -> bool:
    """Tell whether a batch function returned None or exactly the row functions' floats."""
    got = batch(ms)
    if got is None:
        return False
    want = _row_by_row(row, ms)
    a = np.frombuffer(got, dtype=np.float64)
    assert a.shape == want.shape
    assert np.array_equal(a, want, equal_nan=True)
    assert np.array_equal(np.signbit(a), np.signbit(want))
    return True


# --- regular messages, as our writer writes them ---------------------------------------------


def _pose(x: float, y: float, z: float, w: float) -> dict[str, Any]:
    return {
        "timestamp": {"sec": 1, "nsec": 2},
        "frame_id": "local_enu",
        "pose": {
            "position": {"x": x, "y": y, "z": 0},
            "orientation": {"x": 0, "y": 0, "z": z, "w": w},
        },
    }


REGULAR: dict[str, list[dict[str, Any]]] = {
    "pose": [_pose(1.5, -2.25, 0.1, 0.995), _pose(-0.0, 3.0, None, 1.0)],
    "modules": [
        {"angles_rad": [0.1, -0.2, 0.3], "target_angles_rad": [0, 1, None], "speeds_mps": [1, 2, 3]}
    ],
    "wheels": [
        {
            "speeds_mps": [1.0, 2, 3, 4, 5, None],
            "vx_mps": 0.5,
            "vy_mps": 0,
            "w_radps": -1e-6,
            "slip_mps": None,
        }
    ],
    "drivers": [{"temps_c": [20.5] * 6, "derate_factor": 1, "speed_scale_k": 0.75}],
    "compass": [{"yaw_rad": 3.1, "heading_deg": 12.0, "gyro_radps": None}],
    "sonar": [
        {"index": 3, "bearing_body_rad": 1.0, "range_m": None},
        {"index": 0, "bearing_body_rad": -1.0, "range_m": 2.5},
    ],
}


@pytest.mark.parametrize("topic", sorted(PAIRS))
def test_regular_batches_take_the_fast_way_and_equal_the_row_functions(topic: str) -> None:
    batch, row = PAIRS[topic]
    assert _agree(batch, row, REGULAR[topic] * 3)


# --- anything else goes to the row functions ---------------------------------------------------

IRREGULAR: dict[str, list[Any]] = {
    "pose": [
        {"pose": None},
        {"pose": [1, 2]},
        {"pose": {"position": {"x": 1.0}, "orientation": {"z": 0.0, "w": 1.0}}},
        {"pose": {"position": {"x": "1.5", "y": 2}, "orientation": {}}},
        {"pose": {"position": [1, 2], "orientation": "north"}},
        {
            "pose": {
                "position": {"x": True, "y": 1},
                "orientation": {"x": 0, "y": 0, "z": 0, "w": 1},
            }
        },
        {},
    ],
    "modules": [
        {"angles_rad": [0.1, 0.2], "target_angles_rad": [0, 0, 0]},
        {"angles_rad": (0.1, 0.2, 0.3), "target_angles_rad": [0, 0, 0]},
        {"angles_rad": [0.1, "x", 0.3], "target_angles_rad": [0, 0, 0, 9]},
        {"angles_rad": "abc", "target_angles_rad": {"a": 1, "b": 2, "c": 3}},
        {"target_angles_rad": [0, 0, 0]},
    ],
    "wheels": [
        {"speeds_mps": [1] * 7, "vx_mps": 0, "vy_mps": 0, "w_radps": 0, "slip_mps": 0},
        {"speeds_mps": [1] * 6, "vx_mps": False, "vy_mps": 0, "w_radps": 0, "slip_mps": 0},
        {"speeds_mps": [1] * 6, "vx_mps": [0], "vy_mps": 0, "w_radps": 0, "slip_mps": 0},
        {"speeds_mps": [1] * 6},
        {"speeds_mps": [1] * 6, "vx_mps": 10**400, "vy_mps": 0, "w_radps": 0, "slip_mps": 0},
    ],
    "drivers": [{"temps_c": None, "derate_factor": 1, "speed_scale_k": 1}, {"temps_c": [1] * 6}],
    "compass": [{"yaw_rad": "0.5", "gyro_radps": 0}, {"yaw_rad": 1.0}],
    "sonar": [{"index": 1, "bearing_body_rad": 0.5, "range_m": {"m": 1}}, {"index": 2}],
}


@pytest.mark.parametrize("topic", sorted(PAIRS))
def test_an_irregular_message_sends_the_whole_batch_to_the_row_functions(topic: str) -> None:
    batch, row = PAIRS[topic]
    for odd in IRREGULAR[topic]:
        ms = [*REGULAR[topic], odd, *REGULAR[topic]]
        assert batch(ms) is None, odd
        _row_by_row(row, ms)  # and the row functions read it without raising


def test_row_functions_make_nan_of_what_is_not_a_number() -> None:
    assert rows.pose_row({"pose": {"position": [1, 2], "orientation": "x"}})[:2] == [math.nan] * 2
    assert rows.compass_row({"yaw_rad": True, "gyro_radps": "0.25"})[1] == 0.25
    assert math.isnan(rows.compass_row({"yaw_rad": True})[0])
    assert num(10**400) == math.inf and num(-(10**400)) == -math.inf


_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.none(),
)
_value = st.one_of(_number, st.booleans(), st.text(max_size=3), st.lists(_number, max_size=7))


def _maybe(d: dict[str, Any], draw: Any) -> dict[str, Any]:
    """Drop a key now and then, and now and then replace a value by something else."""
    out = {}
    for k, v in d.items():
        if draw(st.integers(0, 9)) == 0:
            continue
        out[k] = draw(_value) if draw(st.integers(0, 9)) == 0 else v
    return out


@st.composite
def _message(draw: Any, topic: str) -> dict[str, Any]:
    n = draw(_number)

    def nums(k: int) -> list[Any]:
        return draw(st.lists(_number, min_size=k, max_size=k))

    if topic == "pose":
        pos = _maybe({"x": n, "y": draw(_number), "z": 0}, draw)
        ori = _maybe(dict(zip("xyzw", nums(4), strict=True)), draw)
        return _maybe({"pose": _maybe({"position": pos, "orientation": ori}, draw)}, draw)
    if topic == "modules":
        return _maybe({"angles_rad": nums(3), "target_angles_rad": nums(3)}, draw)
    if topic in ("wheels", "drivers"):
        key, names = (
            ("speeds_mps", ("vx_mps", "vy_mps", "w_radps", "slip_mps"))
            if topic == "wheels"
            else ("temps_c", ("derate_factor", "speed_scale_k"))
        )
        return _maybe({key: nums(6), **{k: draw(_number) for k in names}}, draw)
    names = (
        ("yaw_rad", "gyro_radps")
        if topic == "compass"
        else ("index", "bearing_body_rad", "range_m")
    )
    return _maybe({k: draw(_number) for k in names}, draw)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_batch_functions_return_none_or_exactly_the_row_functions_floats(data: Any) -> None:
    topic = data.draw(st.sampled_from(sorted(PAIRS)))
    ms = data.draw(st.lists(_message(topic), min_size=1, max_size=6))
    batch, row = PAIRS[topic]
    _agree(batch, row, ms)  # asserts equality whenever the batch function answers


# --- GPS fixes ---------------------------------------------------------------------------------


def _fix(**kw: Any) -> dict[str, Any]:
    base = {
        "latitude": 51.18,
        "longitude": -2.03,
        "altitude": 0,
        "position_covariance": [4.0, 0, 0, 0, 4.0, 0, 0, 0, 16.0],
        "position_covariance_type": 2,
    }
    return {**base, **kw}


def _fix_rows_by_row(ms: list[dict[str, Any]]) -> np.ndarray:
    return np.asarray([v for m in ms for v in rows.fix_row(m) or ()], dtype=np.float64)


def test_regular_fixes_take_the_fast_way() -> None:
    ms = [
        _fix(),
        _fix(heading=1.5),
        _fix(position_covariance=[-1.0]),
        _fix(position_covariance=[None]),
        _fix(position_covariance=[0, 1], latitude=51),
        _fix(heading=None, position_covariance_type=3),
    ]
    got = rows.fix_rows(ms)
    assert got is not None
    assert np.array_equal(np.frombuffer(got), _fix_rows_by_row(ms), equal_nan=True)
    assert list(got)[2] == 2.0  # sigma = sqrt of the first variance


@pytest.mark.parametrize(
    "odd",
    [
        {"longitude": 1.0},  # no latitude: the row function leaves the message out
        _fix(position_covariance_type="DIAGONAL_KNOWN"),  # an enum name, as some writers do
        _fix(position_covariance_type=0),
        _fix(position_covariance_type=True),
        _fix(position_covariance=[]),
        _fix(position_covariance="4"),
        _fix(heading="north"),
        _fix(latitude="51.2"),
    ],
)
def test_irregular_fixes_go_to_the_row_function(odd: dict[str, Any]) -> None:
    ms = [_fix(), odd]
    assert rows.fix_rows(ms) is None
    _fix_rows_by_row(ms)


# --- JSON decoding of a batch ------------------------------------------------------------------


def _decoders() -> tuple[Any, Any]:
    one = decoder_for("x.mcap", JSON_CHANNEL, None)
    many = batch_decoder_for("x.mcap", JSON_CHANNEL, None)
    assert one is not None and many is not None
    return one, many


def test_a_json_batch_decodes_as_each_message_does() -> None:
    one, many = _decoders()
    payloads = [
        b'{"a":1,"b":[1.5,null],"c":{"d":"\\u00e9"}}',
        '{"k":"é"}'.encode(),
        b'  {"padded": true}  ',  # whitespace: message-wise, same value
        b'{"x":NaN,"y":-Infinity}',
    ]
    got = many(payloads)
    want = [one(p) for p in payloads]
    assert json.dumps(got) == json.dumps(want)


@pytest.mark.parametrize(
    "bad",
    [
        [b'{"a":1}', b"[1, 2]"],  # not an object
        [b'{"a":1}', b'{"a":'],  # not JSON
        [b'{"a":1}', b'{"a":"\xff"}'],  # not UTF-8
        [b'{"a":"', b'"}, {}'],  # only valid JSON when joined: each message on its own
        [b'{"a":1}{"b":2}', b'{"c":3}'],  # two objects in one message
    ],
)
def test_a_bad_message_in_a_json_batch_raises_what_the_message_wise_decoder_raises(
    bad: list[bytes],
) -> None:
    one, many = _decoders()
    with pytest.raises(RunLogError) as want:
        for p in bad:
            one(p)
    with pytest.raises(RunLogError) as got:
        many(bad)
    assert str(got.value) == str(want.value) and "/robot/pose" in str(got.value)
