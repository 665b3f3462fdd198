"""Write a maneuver as CSV (the DESIGN columns) and draw it to scale like the paper's figures."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from weed_core.robot.maneuvers import ManeuverResult

CSV_COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_m",
    "y_m",
    "heading_rad",
    *(f"m{i}_{q}" for i in (1, 2, 3) for q in ("x_m", "y_m", "angle_rad")),
    *(f"v{j}_mps" for j in range(1, 7)),
)


def write_csv(result: ManeuverResult, path: str | Path) -> Path:
    """Write one row per control step; module angles are relative to the body (rad)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for k in range(len(result.t_s)):
            row = [result.t_s[k], result.x_m[k], result.y_m[k], result.heading_rad[k]]
            for i in range(3):
                row += [
                    result.module_x_m[k, i],
                    result.module_y_m[k, i],
                    result.module_angles_rad[k, i],
                ]
            row += list(result.wheel_speeds_mps[k])
            writer.writerow([f"{float(v):.6f}" for v in row])
    return out


def plot(result: ManeuverResult, path: str | Path, snapshots: int = 11) -> Path:
    """Draw the centroid and the three module paths to scale, with the robot at intervals.

    Like the paper's Figures 11, 12 and 14: equal axes in metres, the pivot triangle drawn
    ``snapshots`` times along the run, each module's wheel axis as a short bar so flips show.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7.0, 7.0), dpi=110)
    colours = ("tab:red", "tab:green", "tab:blue")
    for i in range(3):
        ax.plot(
            result.module_x_m[:, i],
            result.module_y_m[:, i],
            color=colours[i],
            lw=0.9,
            label=f"module {i + 1}",
        )
    ax.plot(result.x_m, result.y_m, color="black", lw=1.6, label="centroid")
    ax.plot(result.ref_x_m, result.ref_y_m, color="grey", lw=0.8, ls="--", label="reference")
    n = len(result.t_s)
    bar_m = 0.06  # half length of the drawn wheel axis
    for k in sorted({round(j * (n - 1) / max(1, snapshots - 1)) for j in range(snapshots)}):
        xs = [*result.module_x_m[k], result.module_x_m[k, 0]]
        ys = [*result.module_y_m[k], result.module_y_m[k, 0]]
        ax.plot(xs, ys, color="0.35", lw=0.8)
        ax.plot(result.x_m[k], result.y_m[k], "o", color="black", ms=2.5)
        for i in range(3):
            yaw = result.heading_rad[k] + result.module_angles_rad[k, i]
            cx, cy = result.module_x_m[k, i], result.module_y_m[k, i]
            dx, dy = bar_m * math.cos(yaw), bar_m * math.sin(yaw)
            ax.plot([cx - dx, cx + dx], [cy - dy, cy + dy], color=colours[i], lw=2.2)
    s = result.summary()
    ax.set_title(
        f"{result.name}: {s['duration_s']:.1f} s, {s['distance_m']:.2f} m, "
        f"turn {math.degrees(s['turn_rad']):.0f} deg, {s['module_flips']} module flips"
    )
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
