"""Read a place typed as coordinates, with no internet: decimal degrees, DMS, UTM and MGRS.

Accepted (case and spacing are free, a comma may separate latitude and longitude):

- decimal degrees: ``51.18, -2.03``, ``51.18N 2.03W``, ``N51.18 W2.03``, ``51.18° N 2.03° W``;
- degrees, minutes (and seconds): ``51°10'48"N 2°01'48"W``, ``51 10 48 N 2 1 48 W``,
  ``51d10m48s N, 2d1m48s W``, ``51°10.8'N 2°1.8'W``, ``51:10:48N 2:01:48W``;
- UTM zone and latitude band: ``30U 585000 5670000`` (``mE``/``mN`` suffixes allowed; a
  hemisphere letter ``N``/``S`` is understood where it cannot be the band);
- MGRS: ``30UWB8500070000``, ``30U WB 85000 70000``.

UTM goes through pyproj (EPSG:326zz / 327zz); MGRS grid letters are turned into a UTM
easting and northing by the ``mgrs`` package, then through pyproj like UTM.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pyproj import Transformer

_BANDS = "CDEFGHJKLMNPQRSTUVWX"  # 8 degrees each from 80 S; X spans 72-84 N
_HEMI = "NSEW"
_MGRS = re.compile(r"^(\d{1,2})([C-HJ-NP-X])\s*([A-HJ-NP-Z]{2})\s*(\d*)\s*(\d*)$")
_UTM = re.compile(
    r"^(\d{1,2})\s*([C-HJ-NP-X])\s+(\d+(?:\.\d+)?)\s*(?:M?E)?\s*[,\s]\s*(\d+(?:\.\d+)?)\s*(?:M?N)?$"
)
_NUMBER = re.compile(r"\d+(?:\.\d+)?")
# Everything that may stand between the numbers of one angle.
_ANGLE_MARKS = re.compile(r"[°'\":\s]")
# Marks typed or pasted for degrees, minutes and seconds, and what they stand for.
_SYMBOLS = str.maketrans(
    {"º": "°", "˚": "°", "′": "'", "’": "'", "‘": "'", "″": '"', "”": '"', "“": '"'}
)
_LETTER_MARKS = (
    (r"(\d)\s*(?:DEG|D)", "\\1°"),
    (r"(\d)\s*(?:MIN|M)", "\\1'"),
    (r"(\d)\s*(?:SEC|S)", '\\1"'),
)


class PlaceError(ValueError):
    """Text that is not a place this parser reads; the message says what is wrong."""


@dataclass(frozen=True)
class Place:
    """A parsed place: WGS84 latitude and longitude in degrees (+ north, + east)."""

    lat: float
    lon: float
    kind: str  # "decimal", "dms", "utm" or "mgrs"


def parse_place(text: str) -> Place:
    """Parse coordinates in decimal degrees, DMS, UTM or MGRS; raise :class:`PlaceError`."""
    raw = " ".join(text.split())
    if not raw:
        raise PlaceError(
            "type coordinates: 51.18, -2.03 or 51°10'48\"N 2°01'48\"W or 30U 585000 5670000"
        )
    if len(raw) > 100:
        raise PlaceError("that is longer than any coordinates (100 characters at most)")
    if not re.search(r"\d", raw):
        raise PlaceError(
            f"{raw!r} holds no coordinates (searching place names needs the internet): type "
            "decimal degrees, DMS, UTM or MGRS"
        )
    norm = raw.upper()
    compact = norm.replace(" ", "")
    if _MGRS.match(compact) and not _UTM.match(norm):
        return _from_mgrs(compact)
    m = _UTM.match(norm)
    if m:
        return _from_utm(int(m[1]), m[2], float(m[3]), float(m[4]))
    norm = norm.translate(_SYMBOLS).replace("''", '"')
    if re.search(r"\d\s*D", norm):
        # 51d10m48s: letters as marks. Only with a "d" is a digit's S its seconds, not south.
        for pattern, mark in _LETTER_MARKS:
            norm = re.sub(pattern, mark, norm)
    return _from_latlon(norm)


def utm_to_latlon(zone: int, north: bool, easting: float, northing: float) -> tuple[float, float]:
    """Convert a UTM easting/northing (metres) in ``zone`` to WGS84 (lat, lon) with pyproj."""
    epsg = (32600 if north else 32700) + zone
    lon, lat = Transformer.from_crs(epsg, 4326, always_xy=True).transform(easting, northing)
    return float(lat), float(lon)


def _band_of(lat: float) -> str:
    return _BANDS[min(max(int((lat + 80) // 8), 0), len(_BANDS) - 1)]


def _from_utm(zone: int, letter: str, easting: float, northing: float) -> Place:
    if not 1 <= zone <= 60:
        raise PlaceError(f"UTM zone {zone} is not 1-60")
    if not 100_000 <= easting <= 900_000:
        raise PlaceError(f"UTM easting {easting:.0f} m is outside 100000-900000 m")
    if not 0 <= northing <= 10_000_000:
        raise PlaceError(f"UTM northing {northing:.0f} m is outside 0-10000000 m")
    lat, lon = utm_to_latlon(zone, letter >= "N", easting, northing)
    band = _band_of(lat)
    low = -80.0 + 8 * _BANDS.index(letter)
    high = 84.0 if letter == "X" else low + 8
    # Half a degree of slack: a point on a band's edge is written with either letter.
    if low - 0.5 <= lat <= high + 0.5:
        return Place(lat, lon, "utm")
    if letter in "NS":
        # "30N 585000 5670000": N/S as the hemisphere rather than the band N (0-8 N) or S.
        lat, lon = utm_to_latlon(zone, letter == "N", easting, northing)
        return Place(lat, lon, "utm")
    raise PlaceError(
        f"UTM northing {northing:.0f} m lies in latitude band {band}, not {letter}: "
        f"check the band letter or the northing"
    )


def _from_mgrs(compact: str) -> Place:
    import mgrs  # only MGRS needs it; a C library, loaded on first use

    m = _MGRS.match(compact)
    assert m is not None
    digits = m[4] + m[5]
    if len(digits) % 2 or len(digits) > 10:
        raise PlaceError(
            f"MGRS {compact}: the easting and northing need the same number of digits (1-5 each)"
        )
    try:
        zone, hemi, easting, northing = mgrs.MGRS().MGRSToUTM(compact)
    except Exception:  # mgrs raises its own MGRSError with the C library's terse text
        raise PlaceError(
            f"MGRS {compact}: grid square {m[3]} does not exist in zone {m[1]}{m[2]}"
        ) from None
    lat, lon = utm_to_latlon(int(zone), hemi == "N", float(easting), float(northing))
    return Place(lat, lon, "mgrs")


def _split_pair(norm: str) -> tuple[str, str]:
    """Split latitude from longitude: at a comma or semicolon, after N/S, before E/W, or halves."""
    for sep in (",", ";"):
        if norm.count(sep) == 1:
            a, b = norm.split(sep)
            return a.strip(), b.strip()
    m = re.match(r"^(.*?[0-9.'\"°]\s*[NS])\s*(.+)$", norm) or re.match(
        r"^([NS].*?)\s*([EW].+)$", norm
    )
    if m:
        return m[1].strip(), m[2].strip()
    m = re.match(r"^(.*?[0-9.'\"°]\s*[EW])\s*(.+)$", norm) or re.match(
        r"^([EW].*?)\s*([NS].+)$", norm
    )
    if m:
        return m[1].strip(), m[2].strip()
    tokens = norm.split(" ")
    if len(tokens) in (2, 4, 6):
        half = len(tokens) // 2
        return " ".join(tokens[:half]), " ".join(tokens[half:])
    raise PlaceError(
        f"cannot tell latitude from longitude in {norm!r}: separate them with a comma "
        f"or give N/S and E/W"
    )


def _angle(part: str, which: str) -> tuple[float, str | None, bool]:
    """One angle: (degrees, hemisphere letter or None, whether minutes were given)."""
    hemi = None
    body = part.strip()
    if body and body[0] in _HEMI:
        hemi, body = body[0], body[1:].strip()
    if body and body[-1] in _HEMI:
        if hemi:
            raise PlaceError(f"{which} {part!r} has two hemisphere letters")
        hemi, body = body[-1], body[:-1].strip()
    negative = body.startswith("-")
    body = body.lstrip("+-").strip()
    numbers = _NUMBER.findall(body)
    leftover = _ANGLE_MARKS.sub("", _NUMBER.sub("", body))
    if not numbers or len(numbers) > 3 or leftover:
        raise PlaceError(f"{which} {part!r} is not degrees, degrees minutes or DMS")
    if any("." in n for n in numbers[:-1]):
        raise PlaceError(f"{which} {part!r}: only the last number may have decimals")
    values = [float(n) for n in numbers]
    for value, unit in zip(values[1:], ("minutes", "seconds"), strict=False):
        if value >= 60:
            raise PlaceError(f"{which} {part!r}: {unit} {value:g} must be below 60")
    degrees = values[0] + sum(v / 60**i for i, v in enumerate(values[1:], start=1))
    if negative and hemi in ("S", "W"):
        raise PlaceError(f"{which} {part!r} is both negative and {hemi}")
    sign = -1.0 if negative or hemi in ("S", "W") else 1.0
    return sign * degrees, hemi, len(values) > 1


def _from_latlon(norm: str) -> Place:
    first, second = _split_pair(norm)
    a, ha, dms_a = _angle(first, "the first coordinate")
    b, hb, dms_b = _angle(second, "the second coordinate")
    if ha in ("E", "W") or hb in ("N", "S"):
        (a, ha), (b, hb) = (b, hb), (a, ha)
    if ha in ("E", "W") or hb in ("N", "S"):
        raise PlaceError("give one latitude (N/S) and one longitude (E/W)")
    if not -90 <= a <= 90:
        raise PlaceError(f"latitude {a:g} is outside -90..90 (latitude comes first)")
    if not -180 <= b <= 180:
        raise PlaceError(f"longitude {b:g} is outside -180..180")
    return Place(a, b, "dms" if dms_a or dms_b else "decimal")
