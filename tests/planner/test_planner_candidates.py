"""Interest cells and candidate scan points: range, line of sight, each cell counted once."""

from __future__ import annotations

import numpy as np
import pytest
from planner_maps import mission

from weed_core.planner.candidates import (
    choose_candidates,
    covered_value,
    identification_range_m,
    interest_cells,
)
from weed_core.planner.geometry import build_geometry
from weed_core.robot.config import RobotConfig


def test_identification_ranges_are_the_design_figures() -> None:
    camera = RobotConfig().camera
    assert identification_range_m(camera, "ied") == pytest.approx(16.1, abs=0.1)
    assert identification_range_m(camera, "person") == pytest.approx(48.0, abs=0.5)
    assert identification_range_m(camera, "vehicle") == pytest.approx(102.0, abs=1.0)


def test_house_between_hides_the_cells_behind_it() -> None:
    # An interest strip at x = 60..80 with a house at x = 40..44 in front of part of it.
    m = mission([(42, 0, 4, 12)], interest=[("yard", 70, 0, 20, 120, 1.0)])
    geom = build_geometry(m, 1.3)
    cells = interest_cells(m, geom, 48.0)
    cands = choose_candidates(geom, cells, 48.0, 50, (0.0, 0.0), 1000.0)
    at = np.array([30.0, 0.0])
    from weed_core.planner.candidates import _coverage

    (seen,) = _coverage(geom, at[None, :], cells, 48.0)
    seen_xy = cells.xy[seen]
    hidden = (np.abs(cells.xy[:, 1]) < 5) & (np.hypot(*(cells.xy - at).T) < 48.0)
    assert hidden.any()
    assert not np.isin(np.flatnonzero(hidden), seen).any()  # behind the house: not covered
    assert (np.abs(seen_xy[:, 1]) > 8).all() and len(seen) > 0  # past its sides: covered
    # Every cell of the strip is still seen from some candidate (from the side).
    assert covered_value(cells, cands.covers) == pytest.approx(cells.total)


def test_a_cell_counts_once_however_many_scans_see_it() -> None:
    m = mission(interest=[("market", 50, 50, 30, 30, 6.0)])
    geom = build_geometry(m, 1.3)
    cells = interest_cells(m, geom, 48.0)
    assert cells.total == pytest.approx(6.0, rel=0.05)  # the value spread over the cells
    cands = choose_candidates(geom, cells, 48.0, 50, (0.0, 0.0), 1000.0)
    every = covered_value(cells, list(cands.covers) * 3)
    assert every == pytest.approx(covered_value(cells, cands.covers))
    assert every <= cells.total + 1e-9
    # Prizes are marginal: their sum is the union's value, not the sum of each cover's value.
    assert cands.prize.sum() == pytest.approx(covered_value(cells, cands.covers))
    own = sum(float(cells.value[c].sum()) for c in cands.covers)
    assert own > cands.prize.sum() or len(cands.covers) == 1


def test_prizes_never_overrate_a_subset_of_the_candidates() -> None:
    m = mission(
        [(60, 60, 10, 10), (20, 90, 8, 20)],
        interest=[("a", 50, 70, 60, 40, 3.0), ("b", -60, -40, 30, 30, 1.0)],
    )
    geom = build_geometry(m, 1.3)
    cells = interest_cells(m, geom, 16.1)
    cands = choose_candidates(geom, cells, 16.1, 80, (0.0, 0.0), 1000.0)
    rng = np.random.default_rng(3)
    for _ in range(50):
        pick = rng.random(len(cands.prize)) < 0.5
        chosen = [c for c, p in zip(cands.covers, pick, strict=True) if p]
        assert cands.prize[pick].sum() <= covered_value(cells, chosen) + 1e-9


def test_valued_point_of_interest_is_a_cell_and_value_zero_is_ignored() -> None:
    from mission_samples import at

    lat, lon = at(80, 0)
    lat0, lon0 = at(-80, 0)
    pois = [
        {"id": "well", "lat": lat, "lon": lon, "value": 4.0},
        {"id": "sign", "lat": lat0, "lon": lon0, "value": 0.0},
    ]
    m = mission(points_of_interest=pois)
    geom = build_geometry(m, 1.3)
    cells = interest_cells(m, geom, 48.0)
    assert len(cells.xy) == 1 and cells.total == 4.0
    assert np.hypot(*(cells.xy[0] - [80, 0])) < 0.01
