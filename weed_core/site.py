"""Where the project places what has no place of its own: Copehill Down (``DESIGN.md``).

A new mission in the editor starts here (the browser reads it from ``/api/config``), and the
synthetic logs (maneuvers, the replay demo, test logs) are drawn around it. Approximate: the
competition site of the paper, not a surveyed point.
"""

from __future__ import annotations

DEFAULT_ORIGIN_LAT = 51.18
DEFAULT_ORIGIN_LON = -2.03
