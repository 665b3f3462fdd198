"""Decimal text of whole arrays of numbers at once: the log's encoder formats a batch of messages
with numpy instead of one ``%.4f`` at a time.

:func:`fixed` returns, for each value, its text with a fixed number of decimals, right-aligned
in a field as wide as the batch's longest (JSON allows the leading spaces), so that every
message of one topic in a batch has the same length and can be laid out as rows of one byte
array. The digits are those of ``round(abs(v) * 10**decimals)`` (half to even, on the
product), so a value is off by at most half a unit of its last decimal plus one rounding of the
product, as ``%.*f`` is to within that rounding. Non-finite values are ``null``; ``-0`` is
written ``0``. Values too large for exact digits in a float (10**15 units of the last decimal
and more) are formatted one by one with ``%``: they only come from a broken sample.
"""

from __future__ import annotations

import numpy as np


# 4-character codes as uint32 (ASCII, so a code's bytes are its text, in memory order): 4
# digits zero-padded ("0042") and space-padded ("  42"), negative ("  -7", " -42", "-123"; a
# group of 4 digits puts its sign in the code before), four spaces, and a point before 3 digits
def _table(fmt: bytes, values: range) -> np.ndarray:
    return np.frombuffer(b"".join(fmt % i for i in values), dtype=np.uint32)


_ZERO = _table(b"%04d", range(10_000))
_SPACED = _table(b"%4d", range(10_000))
_NEGATIVE = np.concatenate((_table(b"%4d", range(0, -1000, -1)), _SPACED[1000:]))
_NEGATIVE[0] = np.frombuffer(b"  -0", dtype=np.uint32)[0]
_DOT3 = _table(b".%03d", range(1000))
_BLANK = np.frombuffer(b"    ", dtype=np.uint32)[0]
_SIGN = np.frombuffer(b"   -", dtype=np.uint32)[0]
_EXACT = 1e15  # below this, the splits into groups of digits are exact floors
_POW10 = 10.0 ** np.arange(20)
_NULL = np.frombuffer(b"null", dtype=np.uint8)
_SLICE = 8192  # values rendered at a time: their temporaries stay in the CPU's cache


def _split(q: np.ndarray, count: int) -> list[np.ndarray]:
    """Split integer-valued floats ``0 <= q < 1e16`` into ``count`` groups of 4 digits (most
    significant first), as integer arrays.

    Each split is an exact floor: q / 1e4 is rounded once, and a true quotient just below an
    integer is at least 1e-4 below it, far more than that rounding (q < 2**53).
    """
    out: list[np.ndarray] = []
    for _ in range(count - 1):
        high = np.floor(q / 1e4)
        out.append((q - high * 1e4).astype(np.intp))
        q = high
    out.append(q.astype(np.intp))
    out.reverse()
    return out


def _render(
    codes: np.ndarray,
    whole: np.ndarray,
    frac: np.ndarray,
    neg: np.ndarray,
    has_neg: bool,
    decimals: int,
) -> None:
    """Fill ``codes`` (values, groups + decimal codes): the integer part right-aligned in its
    codes (blank before the first digit, that one spaced or with its sign, then zero-padded),
    then the point with the first three decimals and groups of four (the last padded with
    zeros on the right, which the caller cuts off)."""
    groups = codes.shape[1] - ((decimals + 4) // 4 if decimals else 0)
    leading = np.ones(len(whole), dtype=bool)
    for k, g in enumerate(_split(whole, groups)):
        top = leading & (g != 0) if k < groups - 1 else leading
        first = np.where(neg, _NEGATIVE[g], _SPACED[g]) if has_neg else _SPACED[g]
        codes[:, k] = np.where(top, first, np.where(leading, _BLANK, _ZERO[g]))
        if has_neg and k:
            four = top & neg & (g >= 1000)  # four digits: the sign goes in the code before
            if four.any():
                codes[four, k - 1] = _SIGN
        leading &= ~top
    if not decimals:
        return
    more = codes.shape[1] - groups - 1  # codes of four decimals after the first three
    if decimals >= 3:
        head = np.floor(frac / _POW10[decimals - 3])
        rest = (frac - head * _POW10[decimals - 3]) * _POW10[4 * more - decimals + 3]
    else:
        head = frac * _POW10[3 - decimals]
        rest = frac * 0.0
    codes[:, groups] = _DOT3[head.astype(np.intp)]
    for k, g in enumerate(_split(rest, more) if more else []):
        codes[:, groups + 1 + k] = _ZERO[g]


def fixed(values: np.ndarray, decimals: int) -> np.ndarray:
    """Return the text of ``values`` (any shape) with ``decimals`` decimals, right-aligned.

    The result is a ``uint8`` array of shape ``values.shape + (width,)`` (a view); with
    ``decimals`` 0 there is no decimal point (integers). The text is built as 4-character
    codes (the integer part right-aligned in whole codes, then the point and the decimals
    from a code of the point and three digits on), so no step works a byte at a time.
    """
    shape = np.shape(values)
    v = np.asarray(values, dtype=np.float64).ravel()
    if v.size == 0:
        return np.zeros((*shape, 1), dtype=np.uint8)
    finite = np.isfinite(v)
    all_finite = bool(finite.all())
    a = np.abs(v) if all_finite else np.abs(np.where(finite, v, 0.0))
    with np.errstate(over="ignore"):
        q = np.rint(a * _POW10[decimals]) if decimals else np.rint(a)
    if float(q.max()) >= _EXACT:
        return _one_by_one(v, decimals).reshape(*shape, -1)
    scale = _POW10[decimals]
    whole = np.floor(q / scale) if decimals else q  # exact, as in _split
    neg = (v < 0) & (q > 0)
    # the integer part's width: its digits (at least one) and the sign
    digits = int(np.searchsorted(_POW10, float(whole.max()), side="right")) or 1
    wide = digits
    has_neg = bool(neg.any())
    if has_neg:
        neg_whole = float(whole[neg].max())
        wide = max(wide, (int(np.searchsorted(_POW10, neg_whole, side="right")) or 1) + 1)
    point = 1 if decimals else 0
    if not all_finite:
        wide = max(wide, 4 - point - decimals)
    groups = (wide + 3) // 4
    frac_codes = (decimals + 4) // 4 if decimals else 0  # the point and the decimals
    codes = np.empty((v.size, groups + frac_codes), dtype=np.uint32)
    for lo in range(0, v.size, _SLICE):
        sl = slice(lo, lo + _SLICE)
        _render(codes[sl], whole[sl], q[sl] - whole[sl] * scale, neg[sl], has_neg, decimals)
    chars = codes.view(np.uint8)
    start = 4 * groups - wide
    out = chars[:, start : 4 * groups + point + decimals]
    if not all_finite:
        bad = ~finite
        out[bad] = ord(" ")
        out[bad, out.shape[1] - 4 :] = _NULL
    return out.reshape(*shape, out.shape[1])


def _text(x: float, decimals: int) -> bytes:
    if x != x or x in (float("inf"), float("-inf")):
        return b"null"
    t = b"%.*f" % (decimals, x)
    return t[1:] if t[:1] == b"-" and not t.strip(b"-0.") else t  # no -0


def _one_by_one(v: np.ndarray, decimals: int) -> np.ndarray:
    """Format each value with ``%`` (values beyond exact float digits): the same layout."""
    texts = [_text(x, decimals) for x in v.ravel().tolist()]
    width = max(4, *(len(t) for t in texts))
    flat = np.frombuffer(b"".join(t.rjust(width) for t in texts), dtype=np.uint8)
    return flat.reshape(*v.shape, width)
