"""Turn values into strict JSON data: models and dataclasses to dicts, NaN and inf to null.

Responses are encoded with ``allow_nan=False`` (NaN is not JSON and browsers refuse it), so
anything that may carry a non-finite float (a summary, event data, an estimate) goes through
:func:`json_safe` first.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from pydantic import BaseModel


def json_safe(value: Any) -> Any:
    """Return ``value`` as JSON-ready data with every non-finite float replaced by None."""
    if isinstance(value, BaseModel):
        return json_safe(value.model_dump(mode="json"))
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: json_safe(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
