"""The simulator's parts alone: LSPB legs, progress checker, sensor noise, the pose filter."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from weed_core.estimation import PoseFilter
from weed_core.nav import DisplacementProgressChecker, make_checker, profile, sample
from weed_core.robot.config import CompassConfig, GpsConfig, RobotConfig
from weed_core.sensors import Compass, Gps, Noise, Odometry


@settings(max_examples=50, deadline=None)
@given(d=st.floats(0.01, 2000), v=st.floats(0.1, 3.0), a=st.floats(0.2, 3.0))
def test_lspb_starts_and_ends_at_rest_and_never_exceeds_cruise(
    d: float, v: float, a: float
) -> None:
    p = profile(d, v, a)
    assert sample(p, 0.0) == (0.0, 0.0)
    assert sample(p, p.duration_s) == (d, 0.0)
    ts = np.linspace(0.0, p.duration_s, 200)
    s = [sample(p, float(t)) for t in ts]
    pos = [q[0] for q in s]
    assert all(b >= a_ - 1e-9 for a_, b in itertools.pairwise(pos))  # monotone
    assert max(q[1] for q in s) <= v + 1e-9
    # speed is the derivative of distance (central differences)
    dt = ts[1] - ts[0]
    for k in range(1, len(ts) - 1):
        assert abs((pos[k + 1] - pos[k - 1]) / (2 * dt) - s[k][1]) <= a * dt + 1e-6


def test_lspb_triangular_when_the_leg_is_short() -> None:
    p = profile(0.5, 2.0, 1.0)  # 2 m/s needs 4 m to reach: never cruises
    assert math.isclose(p.peak_mps, math.sqrt(0.5))
    assert math.isclose(p.duration_s, 2 * math.sqrt(0.5))
    q = profile(100.0, 2.0, 1.0)
    assert math.isclose(q.duration_s, 100.0 / 2.0 + 2.0)


def test_progress_checker_counts_displacement_not_path_length() -> None:
    c = DisplacementProgressChecker(radius_m=3.0, time_allowance_s=10.0)
    t = 0.0
    # circling with a 1 m radius for 20 s is no progress
    ok = True
    while t < 20.0 and ok:
        ok = c.check(math.cos(t), math.sin(t), t)
        t += 0.1
    assert not ok and 10.0 < t < 10.3
    c.reset()
    # moving 0.5 m/s in a line always resets the baseline before the allowance
    assert all(c.check(0.5 * k, 0.0, float(k)) for k in range(60))
    assert isinstance(make_checker("displacement", 1.0, 1.0), DisplacementProgressChecker)


def test_gps_bias_wanders_with_its_time_constant() -> None:
    cfg = GpsConfig(sigma_m=0.0, bias_sigma_m=1.5, bias_tau_s=60.0)
    g = Gps(cfg, Noise(3))
    xs = []
    t = 0.0
    for _ in range(4 * 3600 * 3):
        xs.append(g.measure(t, 0.0, 0.0)[0])
        t += 0.25
    b = np.asarray(xs)
    assert 1.2 < b.std() < 1.8
    lag = 240  # 60 s at 4 Hz: correlation about 1/e
    r = np.corrcoef(b[:-lag], b[lag:])[0, 1]
    assert 0.25 < r < 0.5


def test_noise_off_gives_exact_sensors() -> None:
    n = Noise(0, enabled=False)
    g = Gps(GpsConfig(), n)
    assert g.measure(0.0, 3.0, 4.0) == (3.0, 4.0)
    assert Compass(CompassConfig(), n).measure(1.0) == 1.0
    cfg = RobotConfig()
    odo = Odometry(cfg.odometry, cfg.module_pivots_m, n)
    # pure translation at 45 deg: every module at 45 deg, both wheels at 1 m/s
    a = math.pi / 4
    vx, vy, w = odo.twist((1.0,) * 6, (a, a, a))
    assert math.isclose(vx, math.cos(a)) and math.isclose(vy, math.sin(a)) and abs(w) < 1e-12


def test_same_seed_same_draws() -> None:
    a, b, c = Noise(5), Noise(5), Noise(6)
    da = [a.normal() for _ in range(5000)]
    assert da == [b.normal() for _ in range(5000)]
    assert da != [c.normal() for _ in range(5000)]


def test_pose_filter_converges_on_a_straight_run() -> None:
    rng = np.random.default_rng(1)
    f = PoseFilter(5.0, -5.0, 0.3, gps_sigma_m=2.0, compass_sigma_rad=math.radians(3))
    x = y = yaw = 0.0
    dt = 0.02
    for k in range(50 * 120):
        vx = 1.0
        x += vx * dt
        f.predict(vx, 0.0, 0.0, 0.0, dt)
        if k % 12 == 0:
            f.update_gps(x + 2 * rng.standard_normal(), y + 2 * rng.standard_normal())
        if k % 5 == 0:
            f.update_compass(yaw + math.radians(2) * rng.standard_normal())
    assert math.hypot(f.x - x, f.y - y) < 1.5
    assert abs(f.yaw - yaw) < math.radians(3)
    assert f.sigma_pos_m < 2.0
    assert f.p00 > 0 and f.p11 > 0 and f.p22 > 0


def test_rejoin_skips_the_stalled_direction_and_known_obstacles() -> None:
    from weed_core.mission.model import HeadingAlongTrack
    from weed_core.nav.routes import LocalRoute, LocalWaypoint, rejoin_index

    def wp(x: float, y: float) -> LocalWaypoint:
        return LocalWaypoint(x, y, "", 0.0, None, HeadingAlongTrack(), 0.8)

    # backup waypoints: just past the fence (east), to the south, further south-west
    r = LocalRoute(1, "b", HeadingAlongTrack(), 0.8, (wp(20, 0), wp(0, -30), wp(-10, -50)))
    goal = (50.0, 0.0)  # the primary's waypoint that could not be reached, to the east
    assert rejoin_index(r, 0, 0, goal, lambda *_: True) == 1
    # a known building between here and the southern waypoint: take the south-western one
    blocked_south = lambda x0, y0, x1, y1: not (x1 == 0 and y1 == -30)  # noqa: E731
    assert rejoin_index(r, 0, 0, goal, blocked_south) == 2
    # nothing else acceptable: fall back to the nearest
    assert rejoin_index(r, 0, 0, goal, lambda *_: False) == 0
