"""The batch formatter of the log's numbers: the text ``%.*f`` gives, right-aligned, as JSON."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from weed_core.runlog.numfmt import fixed

SPECIAL = [0.0, -0.0, 1e-20, -1e-20, 0.5, -0.5, 1.5, -2.5, 9.99999, -9.99999, 99999.99999]
SPECIAL += [123.456, -0.00004, 0.00005, -1234.5678, 9999.0, -9999.0, 10000.0, -10000.0]
SPECIAL += [1e9, -987654321.0, 4e14, 1e16, -1e300, math.nan, math.inf, -math.inf]


def _texts(values: np.ndarray, decimals: int) -> list[bytes]:
    out = fixed(values, decimals)
    assert out.dtype == np.uint8 and out.shape[:-1] == values.shape
    return [bytes(row) for row in out.reshape(-1, out.shape[-1])]


def _check(values: np.ndarray, decimals: int) -> int:
    """Check every text; return how many differ from ``%.*f`` (only at a tie of the product)."""
    texts = _texts(values, decimals)
    widths = {len(t) for t in texts}
    assert len(widths) == 1  # one width for the whole batch
    differ = 0
    for x, text in zip(values.ravel().tolist(), texts, strict=True):
        value = text.lstrip(b" ")
        assert text == value.rjust(len(text)) and b" " not in value
        if not math.isfinite(x):
            assert value == b"null"
            continue
        assert (b"." in value) == (decimals > 0)
        assert json.loads(text) == float(value)  # JSON, leading spaces and all
        digits = value.lstrip(b"-")
        assert not (len(digits) > 1 and digits[:1] == b"0" and digits[1:2] != b".")
        want = b"%.*f" % (decimals, x)
        if want.startswith(b"-") and not want.strip(b"-0."):
            want = want[1:]  # -0 is written 0
        if value != want:
            # %.*f rounds the exact binary value; the batch rounds it times 10**decimals
            scaled = abs(x) * 10.0**decimals
            assert abs(scaled - math.floor(scaled) - 0.5) < 1e-6, (x, value, want)
            differ += 1
        assert abs(float(value) - x) <= 0.5 * 10.0**-decimals * (1 + 1e-9) + abs(x) * 1e-15
    return differ


@pytest.mark.parametrize("decimals", [0, 1, 3, 4, 5, 6, 7, 10])
def test_the_text_is_that_of_percent_f_right_aligned(decimals: int) -> None:
    rng = np.random.default_rng(decimals)
    differ = 0
    for scale in (1e-8, 1e-3, 0.5, 3.0, 100.0, 1e5, 1e9):
        differ += _check(rng.normal(0.0, scale, (40, 7)), decimals)
    assert differ <= 2  # ties are rare in random doubles
    _check(np.array(SPECIAL), decimals)


def test_a_batch_larger_than_one_slice_is_formatted_whole() -> None:
    rng = np.random.default_rng(7)
    values = rng.normal(0.0, 50.0, 20_000)
    values[::97] *= -1000.0
    values[5] = math.nan
    _check(values, 6)


def test_width_follows_the_batch_and_null_fits() -> None:
    assert _texts(np.array([1.0, -12.25]), 2) == [b"  1.00", b"-12.25"]
    assert _texts(np.array([3.0, math.nan]), 0) == [b"   3", b"null"]
    assert _texts(np.array([-5.0]), 0) == [b"-5"]
    assert fixed(np.zeros((0, 3)), 4).shape == (0, 3, 1)
