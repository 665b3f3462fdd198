"""The paper's section 5 maneuvers through the closed loop, and ``weed maneuver``."""

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from weed_core.mission.model import Mission
from weed_core.robot import RobotConfig
from weed_core.robot.maneuver_output import CSV_COLUMNS
from weed_core.robot.maneuvers import MANEUVERS, ManeuverResult, run_maneuver
from weed_core.sim.recorder import MemoryRecorder

PIVOT_RADIUS_M = RobotConfig().pivot_radius_m
assert abs(PIVOT_RADIUS_M - 0.2309) < 1e-4  # the DESIGN number these tests rely on


CLI = (sys.executable, "-m", "app.cli")


@pytest.fixture(scope="module")
def linear_spin() -> ManeuverResult:
    return run_maneuver("linear-spin")


def test_linear_spin_covers_5_m_in_5_s_along_y_while_turning_minus_360_deg(
    linear_spin: ManeuverResult,
) -> None:
    r = linear_spin
    assert r.t_s[-1] == pytest.approx(5.0)
    assert r.y_m[-1] - r.y_m[0] == pytest.approx(5.0, abs=0.03)
    assert abs(r.x_m[-1] - r.x_m[0]) < 0.03
    assert np.max(np.abs(r.x_m)) < 0.08  # it stays on the x = 0 axis throughout
    # The paper's clockwise spin (Z down) is a negative ENU turn.
    assert r.heading_rad[-1] - r.heading_rad[0] == pytest.approx(-2 * math.pi, abs=math.radians(3))


def test_linear_spin_modules_flip_as_they_pass_the_90_deg_limit(
    linear_spin: ManeuverResult,
) -> None:
    r = linear_spin
    lim = math.pi / 2
    assert np.all(np.abs(r.module_angles_rad) <= lim + 1e-12)
    assert np.all(np.abs(r.target_angles_rad) <= lim + 1e-12)
    # Body-relative directions turn a full revolution: each module flips twice, no more
    # (hysteresis: no chatter at the limit).
    changes = np.diff(r.flipped.astype(np.int8), axis=0)
    per_module = np.count_nonzero(changes, axis=0)
    assert list(per_module) == [2, 2, 2]
    # Each flip happens with the module at its stop and sends it to the other side.
    for k, i in zip(*np.nonzero(changes), strict=True):
        before, after = r.target_angles_rad[k, i], r.target_angles_rad[k + 1, i]
        assert abs(before) == pytest.approx(lim, abs=1e-9)
        assert np.sign(after) == -np.sign(before)


def test_no_slip_while_modules_track_their_targets_within_limits(
    linear_spin: ManeuverResult,
) -> None:
    r = linear_spin
    steps = round(0.4 / r.dt_s)
    err = np.max(np.abs(r.target_angles_rad - r.module_angles_rad), axis=1)
    # A target held at the +-90 deg stop (inside the flip hysteresis band) is beyond the limits.
    free = np.all(np.abs(r.target_angles_rad) < math.pi / 2 - 1e-9, axis=1)
    ok = (err < math.radians(2)) & free
    settled = np.array([k >= steps and bool(np.all(ok[k - steps : k + 1])) for k in range(len(ok))])
    assert settled.mean() > 0.3  # the stretches between the flip clusters
    assert np.max(r.slip_mps[settled]) < 0.005
    # During a flip the sweeping module is dragged sideways: that shows as slip.
    assert np.max(r.slip_mps) > 0.1


@pytest.mark.parametrize("name", sorted(MANEUVERS))
def test_module_pivots_stay_0_2309_m_from_the_centroid(name: str) -> None:
    r = run_maneuver(name, duration_s=3.0)
    d = np.hypot(r.module_x_m - r.x_m[:, None], r.module_y_m - r.y_m[:, None])
    assert d == pytest.approx(np.full_like(d, PIVOT_RADIUS_M), abs=1e-9)


def test_curvilinear_spin_follows_its_commands() -> None:
    r = run_maneuver("curvilinear-spin")
    # x at 0.1 m/s for 12 s; y rate rising linearly to 0.1: 0.6 m; one clockwise turn.
    assert r.x_m[-1] == pytest.approx(1.2, abs=0.02)
    assert r.y_m[-1] == pytest.approx(0.6, abs=0.02)
    assert r.heading_rad[-1] - r.heading_rad[0] == pytest.approx(-0.5235 * 12, abs=0.05)
    assert np.max(np.hypot(r.x_m - r.ref_x_m, r.y_m - r.ref_y_m)) < 0.05


def test_panning_body_oscillates_about_the_track_without_flips() -> None:
    r = run_maneuver("panning")
    track = np.arctan2(np.gradient(r.y_m), np.gradient(r.x_m))
    rel = np.remainder(r.heading_rad - track + math.pi, 2 * math.pi) - math.pi
    assert np.max(rel) == pytest.approx(math.radians(45), abs=math.radians(4))
    assert np.min(rel) == pytest.approx(-math.radians(45), abs=math.radians(4))
    assert r.flip_count == 0
    assert np.max(r.slip_mps) < 0.01
    assert r.summary()["distance_m"] == pytest.approx(8.0, abs=0.05)


def test_open_loop_run_is_still_the_closed_drive_loop() -> None:
    # Without the pose correction the flips' slip leaves the robot short of the 5 m: proof the
    # plant, not a formula, moves it.
    r = run_maneuver("linear-spin", track_gain_per_s=0.0)
    assert 4.3 < r.y_m[-1] < 4.9


def test_recorder_gets_header_states_and_summary() -> None:
    rec = MemoryRecorder()
    r = run_maneuver("linear-spin", duration_s=1.0, recorder=rec)
    assert rec.header is not None and rec.header.source == "weed-maneuver"
    Mission.model_validate(rec.header.mission)  # a real mission: the reference path
    assert RobotConfig.model_validate(rec.header.robot_config) == RobotConfig()
    assert len(rec.states) == len(r.t_s) == 51  # 50 Hz plus t = 0
    assert [s.t_s for s in rec.states] == pytest.approx(list(r.t_s))
    assert rec.states[-1].x_m == r.x_m[-1] and rec.states[-1].mode == "maneuver"
    assert [e.kind for e in rec.events] == ["mission_start", "mission_end"]
    assert rec.summary is not None and rec.summary["status"] == "completed"
    assert rec.summary["distance_m"] == pytest.approx(r.summary()["distance_m"])


def test_bad_maneuver_input_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown maneuver 'spin'"):
        run_maneuver("spin")
    with pytest.raises(ValueError, match="duration_s"):
        run_maneuver("panning", duration_s=-1.0)


def test_cli_writes_csv_with_design_columns_and_a_plot(tmp_path: Path) -> None:
    csv_path, png = tmp_path / "ls.csv", tmp_path / "plots" / "ls.png"
    proc = subprocess.run(
        [*CLI, "maneuver", "linear-spin", "--csv", str(csv_path), "--plot", str(png)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert f"plot: {png}" in proc.stdout
    with csv_path.open() as f:
        rows = list(csv.reader(f))
    expected = ["t_s", "x_m", "y_m", "heading_rad"]
    expected += [f"m{i}_{q}" for i in (1, 2, 3) for q in ("x_m", "y_m", "angle_rad")]
    expected += [f"v{j}_mps" for j in range(1, 7)]
    assert rows[0] == expected == list(CSV_COLUMNS)
    assert len(rows) == 252  # header + t = 0 + 250 steps
    last = dict(zip(rows[0], map(float, rows[-1]), strict=True))
    assert last["t_s"] == pytest.approx(5.0) and last["y_m"] == pytest.approx(5.0, abs=0.03)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_cli_refuses_a_bad_duration() -> None:
    proc = subprocess.run(
        [*CLI, "maneuver", "panning", "--duration", "0"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "--duration must be positive" in proc.stderr


def test_cli_out_writes_an_mcap_log_that_reads_back(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    from weed_core.runlog import read_run

    out = tmp_path / "ls.mcap"
    proc = subprocess.run(
        [*CLI, "maneuver", "linear-spin", "--duration", "1", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    with out.open("rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count > 50
    run = read_run(out)
    # one second of linear-spin at 1 m/s along +y, logged as the closed loop drove it
    assert run.duration_s == pytest.approx(1.0, abs=0.05)
    assert run.y_m[-1] == pytest.approx(1.0, abs=0.1) and abs(run.x_m[-1]) < 0.1
    assert np.all(np.abs(run.module_angles_rad) <= np.pi / 2 + 1e-6)
