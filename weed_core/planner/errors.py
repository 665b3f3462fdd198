"""Errors of the planner: bad planning input named by item and field, and a cancelled plan."""

from __future__ import annotations


class PlanError(Exception):
    """A plan cannot be made from this input; says which item and field, and why.

    ``item`` is the mission item in the words the user sees (``obstacles``, ``survey``,
    ``interest area 'market'``, ``options``), ``field`` the field of it (``area``, ``budget_s``)
    or empty, ``message`` what is wrong and what to change.
    """

    def __init__(self, item: str, field: str, message: str) -> None:
        self.item = item
        self.field = field
        self.message = message
        super().__init__(f"{item}: {field or '-'}: {message}")


class PlanCancelled(PlanError):  # noqa: N818 - a cancel is not an error of the input
    """The caller's cancel event was set; planning stopped at the next check."""

    def __init__(self, stage: str) -> None:
        super().__init__("plan", "", f"cancelled during {stage}")
        self.stage = stage
