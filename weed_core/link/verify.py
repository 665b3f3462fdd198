"""Compare a list read back from the vehicle with the list we sent: is it the same mission?

An upload's last word is the vehicle's single MISSION_ACK of each list, which a vehicle sends
once (MAVSDK's MissionRawServer does) and the protocol gives a ground station no message to ask
for again. When that ack is lost, the vehicle most likely holds the whole list, but only a
read-back can say so (:func:`weed_core.link.transfer.upload_list` downloads the list and calls
:func:`difference`); the list then counts as accepted only if every item is equal.

Equal is as the wire carries it: params and z as float32 (written shortest, :func:`items.f32`),
NaN params ("unset") equal to NaN, x/y as the integers they travel as. ``autocontinue`` is not
compared: a download does not read it (we always send 1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from weed_core.link.items import WireItem, f32

_FIELDS = ("seq", "frame", "command", "params", "x", "y", "z", "mission_type")


def wire_key(item: WireItem) -> tuple[object, ...]:
    """Return ``item``'s fields as the wire carries them, comparable (NaN params as 'nan')."""
    params = tuple("nan" if math.isnan(p) else f32(p) for p in item.params)
    z = "nan" if math.isnan(item.z) else f32(item.z)
    return (item.seq, item.frame, item.command, params, item.x, item.y, z, item.mission_type)


def difference(
    sent: Sequence[WireItem], held: Sequence[WireItem], *, home_item: bool = False
) -> str | None:
    """Return how the list the vehicle ``held`` differs from the one ``sent``; None if equal.

    ``home_item``: item 0 is ArduPilot's home, which the vehicle overwrites with its own
    position, so only its command and frame are compared.
    """
    if len(held) != len(sent):
        return f"the vehicle holds {len(held)} item(s), {len(sent)} were sent"
    for k, (a, b) in enumerate(zip(sent, held, strict=True)):
        ka, kb = wire_key(a), wire_key(b)
        if k == 0 and home_item:
            ka, kb = ka[:3], kb[:3]
        for name, x, y in zip(_FIELDS, ka, kb, strict=False):
            if x != y:
                return f"item {k} differs: {name} {y} on the vehicle, {x} sent"
    return None
