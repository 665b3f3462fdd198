"""The struct decoding of our JSON topics gives what json and the row functions give, or declines.

``typed.rows`` (msgspec into structs) is the reader's fast way for JSON batches; the reference
is ``json`` on each message and the per-message row functions. On any text it must either
return None (the reader then takes the reference way) or exactly the reference's floats.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from weed_core.runlog import rows, typed
from weed_core.runlog import topics as tp
from weed_core.runlog.decode import decoder_for
from weed_core.runlog.errors import RunLogError
from weed_core.runlog.mcap_records import ChannelInfo

ROW = {
    tp.POSE: rows.pose_row,
    tp.POSE_ESTIMATE: rows.pose_row,
    tp.MODULES: rows.modules_row,
    tp.WHEELS: rows.wheels_row,
    tp.DRIVERS: rows.drivers_row,
    tp.COMPASS: rows.compass_row,
    tp.SONAR: rows.sonar_row,
    tp.GPS: rows.fix_row,
}


def _reference(topic: str, payloads: list[bytes]) -> np.ndarray | None:
    """The floats json and the row functions give, or None if a message is not JSON."""
    decode = decoder_for("x.mcap", ChannelInfo(1, 0, topic, "json", {}), None)
    assert decode is not None
    out: list[float] = []
    try:
        for p in payloads:
            out += ROW[topic](decode(p)) or ()
    except RunLogError:
        return None
    return np.asarray(out, dtype=np.float64)


def _check(topic: str, payloads: list[bytes]) -> bool:
    """Assert typed.rows declines or equals the reference bit for bit; tell which."""
    fast = typed.FIX if topic == tp.GPS else typed.TOPICS[topic]
    got = typed.rows(fast, payloads)
    if got is None:
        return False
    want = _reference(topic, payloads)
    assert want is not None, "the struct way read what json refuses"
    a = np.frombuffer(got, dtype=np.float64)
    assert a.tobytes() == want.tobytes() or (
        np.array_equal(a, want, equal_nan=True)
        and np.array_equal(np.signbit(a), np.signbit(want))
        and np.array_equal(np.isnan(a), np.isnan(want))
    ), (payloads, a, want)
    return True


# --- what our writer writes ------------------------------------------------------------------

WRITTEN = {
    tp.POSE: b'{"timestamp":{"sec":12,"nsec":500000000},"frame_id":"local_enu","pose":'
    b'{"position":{"x":-1.2345,"y":0.0001,"z":0},"orientation":{"x":0,"y":0,"z":-0.0000000,'
    b'"w":1.0000000}}}',
    tp.MODULES: b'{"timestamp":{"sec":0,"nsec":0},"angles_rad":[0.1,-1.570796,0.000000],'
    b'"target_angles_rad":[0.1,null,0.3],"speeds_mps":[1.0,2.0,3.0]}',
    tp.WHEELS: b'{"timestamp":{"sec":0,"nsec":0},"speeds_mps":[1.00000,2.00000,3.00000,4.00000,'
    b'5.00000,6.00000],"vx_mps":0.50000,"vy_mps":-0.00000,"w_radps":0.000001,"slip_mps":null}',
    tp.DRIVERS: b'{"timestamp":{"sec":0,"nsec":0},"temps_c":[25.000,25.001,80.5,90,100,1e2],'
    b'"derate_factor":1.00000,"speed_scale_k":0.25000}',
    tp.COMPASS: b'{"timestamp":{"sec":0,"nsec":0},"yaw_rad":3.141593,"heading_deg":270.00000,'
    b'"gyro_radps":-0.010000}',
    tp.SONAR: b'{"timestamp":{"sec":0,"nsec":0},"frame_id":"base_link","index":5,'
    b'"bearing_body_rad":-2.094395,"range_m":null}',
    tp.GPS: b'{"timestamp":{"sec":0,"nsec":0},"frame_id":"gps","latitude":51.1800000001,'
    b'"longitude":-2.0300000000,"altitude":0,"position_covariance":[4.00000,0,0,0,4.00000,0,0,0,'
    b'16.00000],"position_covariance_type":2}',
}
WRITTEN[tp.POSE_ESTIMATE] = WRITTEN[tp.POSE]


@pytest.mark.parametrize("topic", sorted(ROW))
def test_what_our_writer_writes_takes_the_struct_way_with_the_same_floats(topic: str) -> None:
    assert _check(topic, [WRITTEN[topic]] * 3)


@pytest.mark.parametrize(
    "odd",
    [
        b'{"x":NaN}',  # json's extension: json reads it, the struct way declines
        b"[1, 2]",
        b'{"pose": null}',
        b'{"latitude": true, "longitude": 1, "position_covariance": [1]}',
        b'{"index": 1e400, "bearing_body_rad": 0, "range_m": 0}',
        b'{"yaw_rad": 1, "gyro_radps": 2, "junk": "\xff"}',  # not UTF-8, in a skipped key
        b'{"yaw_rad": 1, "gyro_radps": 2, "junk": "\\ud800"}',  # a lone surrogate
        b'{"yaw_rad": 1, "gyro_radps": 2',
        b'\xef\xbb\xbf{"yaw_rad": 1, "gyro_radps": 2}',
        b'{"angles_rad": [1, 2], "target_angles_rad": [1, 2, 3]}',
        b'{"speeds_mps": [1, 2, 3, 4, 5, 6], "vx_mps": "1", "vy_mps": 0, "w_radps": 0, '
        b'"slip_mps": 0}',
        b'{"temps_c": [1, 2, 3, 4, 5, 6], "derate_factor": 1, "speed_scale_k": 10000000000000000'
        + b"0" * 400
        + b"}",
    ],
)
def test_anything_else_is_declined(odd: bytes) -> None:
    for topic in ROW:
        assert not _check(topic, [WRITTEN[topic], odd])


# --- random texts -------------------------------------------------------------------------------

_digits = st.text("0123456789", min_size=1, max_size=22)


@st.composite
def _number_text(draw: Any) -> str:
    """A JSON number, or something near one: ints, fractions, exponents, -0, huge, null."""
    kind = draw(st.integers(0, 9))
    if kind == 0:
        return "null"
    if kind == 1:
        return draw(st.sampled_from(["true", "false", '"1.5"', "NaN", "-Infinity", "[]", "{}"]))
    sign = draw(st.sampled_from(["", "-"]))
    whole = draw(_digits).lstrip("0") or "0"
    text = sign + whole
    if kind >= 5:
        text += "." + draw(_digits)
    if kind >= 7:
        text += draw(st.sampled_from(["e", "E", "e+", "e-", "E-"])) + str(draw(st.integers(0, 330)))
    return text


def _obj(draw: Any, fields: dict[str, str]) -> str:
    """A JSON object of the fields, with now and then a key dropped, doubled or an extra one."""
    items = []
    for k, v in fields.items():
        roll = draw(st.integers(0, 19))
        if roll == 0:
            continue
        if roll == 1:
            items.append(f'"{k}":{draw(_number_text())}')  # a duplicate key: the last one wins
        items.append(f'"{k}":{v}')
    if draw(st.booleans()):
        items.insert(draw(st.integers(0, len(items))), '"extra":{"a":[1,"b",null]}')
    space = draw(st.sampled_from(["", " ", "\n"]))
    return space + "{" + ("," + space).join(items) + "}" + space


def _list_text(draw: Any, n: int) -> str:
    k = n if draw(st.integers(0, 9)) else draw(st.integers(0, n + 2))
    return "[" + ",".join(draw(_number_text()) for _ in range(k)) + "]"


@st.composite
def _message(draw: Any, topic: str) -> bytes:
    def num() -> str:
        return str(draw(_number_text()))

    if topic in (tp.POSE, tp.POSE_ESTIMATE):
        position = _obj(draw, {"x": num(), "y": num(), "z": "0"})
        orientation = _obj(draw, {k: num() for k in "xyzw"})
        pose = _obj(draw, {"position": position, "orientation": orientation})
        text = _obj(draw, {"timestamp": '{"sec":1,"nsec":2}', "pose": pose})
    elif topic == tp.MODULES:
        text = _obj(
            draw, {"angles_rad": _list_text(draw, 3), "target_angles_rad": _list_text(draw, 3)}
        )
    elif topic in (tp.WHEELS, tp.DRIVERS):
        key, names = (
            ("speeds_mps", ("vx_mps", "vy_mps", "w_radps", "slip_mps"))
            if topic == tp.WHEELS
            else ("temps_c", ("derate_factor", "speed_scale_k"))
        )
        text = _obj(draw, {key: _list_text(draw, 6), **{k: num() for k in names}})
    elif topic == tp.COMPASS:
        text = _obj(draw, {"yaw_rad": num(), "gyro_radps": num(), "heading_deg": num()})
    elif topic == tp.SONAR:
        text = _obj(draw, {"index": num(), "bearing_body_rad": num(), "range_m": num()})
    else:
        kind = draw(st.sampled_from(["2", "1", "0", "3", "2.0", '"KNOWN"', "true", "-1"]))
        fields = {
            "latitude": num(),
            "longitude": num(),
            "position_covariance": _list_text(draw, 9),
            "position_covariance_type": kind,
            "heading": num(),
        }
        text = _obj(draw, fields)
    return text.encode()


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_on_random_texts_the_struct_way_declines_or_equals_json(data: Any) -> None:
    topic = data.draw(st.sampled_from(sorted(ROW)))
    payloads = data.draw(st.lists(_message(topic), min_size=1, max_size=4))
    _check(topic, payloads)


@pytest.mark.slow
def test_the_random_texts_take_both_ways() -> None:
    """The property above is only worth something if both outcomes happen often."""
    seen = {True: 0, False: 0}

    # A fixed sequence of examples (61 of 200 take the struct way): drawn afresh each run, one
    # CI run drew only 19, and the threshold of 20 failed for no reason in the code.
    @settings(max_examples=200, deadline=None, database=None, derandomize=True)
    @given(st.data())
    def count(data: Any) -> None:
        topic = data.draw(st.sampled_from(sorted(ROW)))
        seen[_check(topic, data.draw(st.lists(_message(topic), min_size=1, max_size=2)))] += 1

    count()
    assert seen[True] > 20 and seen[False] > 20, seen


def test_sigma_comes_from_the_first_variance_as_the_row_function_takes_it() -> None:
    fixes = [
        {
            "latitude": 1,
            "longitude": 2,
            "position_covariance": [4.0],
            "position_covariance_type": 2,
        },
        {"latitude": 1, "longitude": 2, "position_covariance": [-1], "position_covariance_type": 1},
        {
            "latitude": 1,
            "longitude": 2,
            "position_covariance": [None],
            "position_covariance_type": 3,
        },
    ]
    payloads = [json.dumps(f).encode() for f in fixes]
    assert _check(tp.GPS, payloads)
    got = typed.rows(typed.FIX, payloads)
    assert got is not None and got[2] == 2.0 and math.isnan(got[6]) and math.isnan(got[10])
