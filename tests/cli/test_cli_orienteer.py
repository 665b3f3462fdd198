"""``weed orienteer`` on the classic instance files: the answer, and bad files refused by line."""

from __future__ import annotations

import itertools
import json
import math
import time
from pathlib import Path

import pytest

from app.cli import main
from tests.cli_run import weed

DATA = Path(__file__).resolve().parents[1] / "data" / "orienteering"
SET2_32 = DATA / "Tsiligirides_2" / "tsiligirides_problem_2_budget_32.txt"


def test_weed_orienteer_json_on_a_published_instance_reaches_its_best_known_score() -> None:
    r = weed("orienteer", SET2_32, "--json", "--time-limit", "2")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"score", "length", "route"}
    assert out["score"] == 300  # best_known.csv
    pts = [tuple(map(float, ln.split())) for ln in SET2_32.read_text().splitlines()[1:]]
    route = out["route"]
    assert route[0] == 0 and route[-1] == 1 and len(set(route)) == len(route)
    length = sum(math.dist(pts[a][:2], pts[b][:2]) for a, b in itertools.pairwise(route))
    assert out["length"] == pytest.approx(length) and length <= 32
    assert sum(pts[i][2] for i in route) == 300


def test_weed_orienteer_text_names_score_and_route(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["orienteer", str(SET2_32)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("score 300, length ") and "route: 0 " in out


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty: expected a 'Tmax P' line"),
        ("10\n0 0 0\n1 1 0\n", "line 1: expected 2 fields 'Tmax P', got 1"),
        ("ten 1\n0 0 0\n1 1 0\n", "line 1: Tmax: not a number: 'ten'"),
        ("10 2\n0 0 0\n1 1 0\n", "line 1: P: only 1 path is supported, got 2"),
        ("10 1\n0 0 0\n", "1 point(s): need a start and an end"),
        ("10 1\r\n0 0 0\r\n\r\n1 1\r\n", "line 4: expected 3 fields 'x y score', got 2"),
        ("10 1\n0 0 0\n1 1 0\n2 nan 3\n", "line 4: y: not a finite number: 'nan'"),
        ("10 1\n0 0 0\n1 1 0\n2 2 -3\n", "line 4: score: must be >= 0, got -3"),
        ("-1 1\n0 0 0\n1 1 0\n", "line 1: Tmax: must be >= 0"),
        ("1 1\n0 0 0\n5 0 0\n", "shorter than the direct way from start (node 0) to end (node 1)"),
        ("10 1\n0 0 0\n1 1 \xe9\n", "line 3: not plain ASCII text"),
    ],
)
def test_a_bad_instance_exits_2_naming_line_and_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    path = tmp_path / "bad.txt"
    path.write_bytes(text.encode("latin-1"))
    assert main(["orienteer", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"weed orienteer: {path}") and message in err, err


def test_a_huge_file_is_refused_before_it_is_parsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "huge.txt"
    with path.open("wb") as f:
        f.write(b"10 1\n")
        f.seek(200 * 1024 * 1024)  # a 200 MB sparse file: reading it all would take seconds
        f.write(b"0 0 0\n")
    t0 = time.perf_counter()
    assert main(["orienteer", str(path)]) == 2
    assert time.perf_counter() - t0 < 5  # generous under load; reading 200 MB would pass it
    assert "larger than 1048576 bytes" in capsys.readouterr().err


def test_too_many_points_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "many.txt"
    path.write_text("10 1\n" + "0 0 1\n" * 2001)
    assert main(["orienteer", str(path)]) == 2
    assert "2001 points, at most 2000" in capsys.readouterr().err


def test_a_missing_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["orienteer", str(tmp_path / "none.txt")]) == 2
    assert "none.txt: No such file or directory" in capsys.readouterr().err


def test_bad_options_are_named(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["orienteer", str(SET2_32), "--time-limit", "0"]) == 2
    assert "--time-limit: must be > 0, got 0.0" in capsys.readouterr().err
    assert main(["orienteer", str(SET2_32), "--solver", "nope"]) == 2
    assert "solver: unknown 'nope'; known: default, ortools, pyvrp" in capsys.readouterr().err
