"""Errors for bad mission input: every problem names the file, the item and the field.

A :class:`MissionError` carries a list of :class:`Problem`. Pydantic's validation errors are
turned into problems by :func:`problems_from_validation`, which walks the raw input alongside
the error location so that items are labelled the way a planner recognises them
(``routes[1] 'backup-a' waypoints[3]``) and union tags (``hold``, ``look_at``) never leak into
the field path.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

# Messages a model validator writes as "group[i].field: text" (the duplicate-id check) are
# split back into item and field so they read like any other problem.
_LOCATED = re.compile(r"^(?P<group>[A-Za-z_.]+)\[(?P<index>\d+)\]\.(?P<field>\w+): (?P<text>.*)$")
_MAX_INPUT_REPR = 60
# Location segments pydantic adds for the members of a union ("literal['a','b']",
# "constrained-float", "function-after[...]"): not fields of the input, never shown.
_UNION_MEMBER = re.compile(
    r"^(literal\[.*\]|constrained-\w+|function-\w+\[.*\]|int|float|str|bool)$"
)


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input: where (file, item, field) and what (message)."""

    file: str
    item: str
    field: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}: {self.item}: {self.field or '-'}: {self.message}"


class MissionError(Exception):
    """Bad mission input; ``problems`` lists every problem found, each naming where it is."""

    def __init__(self, problems: Sequence[Problem]) -> None:
        if not problems:
            raise ValueError("a MissionError needs at least one problem")
        self.problems: list[Problem] = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    @classmethod
    def single(cls, file: str, item: str, field: str, message: str) -> MissionError:
        """Build an error with one problem."""
        return cls([Problem(file, item, field, message)])


def _label(element: Any) -> str:
    if isinstance(element, dict):
        for key in ("id", "name"):
            value = element.get(key)
            if isinstance(value, str) and value:
                return f" {value[:40]!r}"
    return ""


def _split_location(loc: Sequence[int | str], data: Any) -> tuple[str, str]:
    """Split a pydantic location into (item, field) by walking the raw input beside it."""
    item_parts: list[str] = []
    pending: list[str] = []
    current = data
    for segment in loc:
        if isinstance(segment, int) and isinstance(current, list | tuple):
            name = ".".join(pending) if pending else "item"
            element = current[segment] if 0 <= segment < len(current) else None
            item_parts.append(f"{name}[{segment}]{_label(element)}")
            pending = []
            current = element
        elif isinstance(current, dict) and segment in current:
            pending.append(str(segment))
            current = current[segment]
        elif isinstance(current, dict) and isinstance(segment, str) and "mode" in current:
            continue  # a discriminated union's tag, not a field of the input
        elif isinstance(segment, str) and _UNION_MEMBER.match(segment):
            continue  # one member of a plain union: the field is the one before it
        else:
            pending.append(str(segment))
            current = None
    if not item_parts:
        # No list on the way: the item is the enclosing section, the field its last member.
        if len(pending) <= 1:
            return "mission", ".".join(pending)
        return ".".join(pending[:-1]), pending[-1]
    return " ".join(item_parts), ".".join(pending)


def _is_cascade(error: Any) -> bool:
    """Tell whether an error only repeats that children failed (a list 'too short' after them)."""
    if error.get("type") != "too_short":
        return False
    given = error.get("input")
    minimum = (error.get("ctx") or {}).get("min_length", 0)
    return isinstance(given, list | tuple) and len(given) >= minimum


def _message(error: Any) -> str:
    text = str(error.get("msg", "invalid"))
    for prefix in ("Value error, ", "Assertion failed, "):
        if text.startswith(prefix):
            text = text[len(prefix) :]
    given = error.get("input")
    if error.get("type") not in ("missing", "value_error") and isinstance(
        given, int | float | str | bool
    ):
        shown = repr(given)
        if len(shown) > _MAX_INPUT_REPR:
            shown = shown[:_MAX_INPUT_REPR] + "..."
        text = f"{text} (got {shown})"
    return text


def _too_long(error: Any, loc: Sequence[int | str], data: Any) -> str | None:
    """Say how many items a list holds, the limit, and the first item past it (or None).

    Pydantic's own text ("Tuple should have at most 32 items after validation, not 44") names
    neither the limit's meaning nor an item the user can find in the file.
    """
    if error.get("type") != "too_long":
        return None
    limit = (error.get("ctx") or {}).get("max_length")
    given = data
    for segment in loc:
        if isinstance(segment, int) and isinstance(given, list) and 0 <= segment < len(given):
            given = given[segment]
        elif isinstance(segment, str) and isinstance(given, dict):
            given = given.get(segment)
        else:
            given = None
    if not isinstance(limit, int) or not isinstance(given, list | tuple):
        return None
    what = str(loc[-1]) if loc else "items"
    first = given[limit] if len(given) > limit else None
    return (
        f"{len(given)} {what}; at most {limit} are allowed (the first past the limit is "
        f"{what}[{limit}]{_label(first)})"
    )


def problems_from_validation(error: ValidationError, file: str, data: Any) -> list[Problem]:
    """Turn a pydantic error on ``data`` into problems naming item and field."""
    problems: list[Problem] = []
    for detail in error.errors():
        if _is_cascade(detail):
            continue
        loc = tuple(detail.get("loc", ()))
        item, field = _split_location(loc, data)
        message = _too_long(detail, loc, data) or _message(detail)
        located = _LOCATED.match(message)
        if located and item == "mission":
            group, index = located["group"], int(located["index"])
            element = _walk(data, group.split("."), index)
            item = f"{group}[{index}]{_label(element)}"
            field, message = located["field"], located["text"]
        problems.append(Problem(file, item, field, message))
    problems = _merge_alternatives(problems)
    if not problems:  # every error was a cascade: keep one so nothing is silently accepted
        detail = error.errors()[0]
        item, field = _split_location(tuple(detail.get("loc", ())), data)
        problems.append(Problem(file, item, field, _message(detail)))
    return problems


_GOT = re.compile(r" \(got .*\)$")


def _merge_alternatives(problems: list[Problem]) -> list[Problem]:
    """Join the problems a union gives for one field into one: "should be A; or should be B"."""
    merged: dict[tuple[str, str, str], list[str]] = {}
    for p in problems:
        merged.setdefault((p.file, p.item, p.field), []).append(p.message)
    out = []
    for (file, item, field), messages in merged.items():
        if len(messages) == 1:
            out.append(Problem(file, item, field, messages[0]))
            continue
        got = _GOT.search(messages[-1])
        bare = [_GOT.sub("", m) for m in messages]
        rest = [m.replace("Input should be", "should be", 1) for m in bare[1:]]
        text = "; or ".join([bare[0], *rest]) + (got.group(0) if got else "")
        out.append(Problem(file, item, field, text))
    return out


def _walk(data: Any, keys: Iterable[str], index: int) -> Any:
    current = data
    for key in keys:
        current = current.get(key) if isinstance(current, dict) else None
    if isinstance(current, list) and 0 <= index < len(current):
        return current[index]
    return None
