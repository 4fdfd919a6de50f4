"""`trenchnav bench yards`: the plumbing on a small run (one seed, the bundled yard and the no-way maps)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration  # runs the CLI in a subprocess (see tests/conftest.py)

ROOT = Path(__file__).resolve().parents[3]
EXE = Path(sys.executable).parent / "trenchnav"


def test_bench_yards_json_small():
    assert EXE.exists(), f"the console script {EXE} is not installed: run scripts/setup.sh"
    p = subprocess.run(
        [str(EXE), "bench", "yards", "--seeds", "1", "--yards", "0", "--jobs", "1", "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert set(out["way"]) == {"yard_clutter"}
    for loc in ("dwa", "improved-dwa"):
        s = out["way"]["yard_clutter"][loc]
        assert s["n"] == 1 and s["success_rate"] == 1.0 and s["collisions"] == 0
        # no collision, so the exact footprint kept clear of the crates (and of the workers, if it saw them)
        assert 0.0 < s["min_clearance_static_m"] < 2.0
        assert s["min_clearance_dynamic_m"] is None or s["min_clearance_dynamic_m"] > 0.0
        assert s["failures"] == []  # the one episode reached the goal
    # the robot preset (default): trench_narrow's 1.0 m lane is a way for the 0.74 m footprint (bench trench)
    assert out["preset"] == "robot" and set(out["no_way"]) == {"no_way_gap"}
    for name, per in out["no_way"].items():
        for loc, s in per.items():
            assert s["no_path_rate"] == 1.0, (name, loc)
            assert s["passage"] is not None and s["passage"]["width_m"] == pytest.approx(0.9)
            assert s["failures"] == []  # every episode ended no_path, as expected there
    assert out["no_way"]["no_way_gap"]["dwa"]["passage"]["cell"] == [30, 19]


def test_stats_lists_each_episode_that_missed_its_expected_end():
    """`_stats` names the failed seeds (to replay them) and counts the rest as before."""
    from app.benches.yards import _stats

    def row(seed, reason, t, dyn):
        return {
            "seed": seed, "reason": reason, "success": reason == "goal", "collisions": int(reason == "collision"),
            "time_s": t, "wall_s": 1.0, "min_clearance_static": 0.2, "min_clearance_dynamic": dyn, "passage": None,
        }  # fmt: skip

    s = _stats([row(0, "goal", 80.0, 0.5), row(1, "collision", 47.1, -0.01), row(2, "stuck", 190.0, 0.3)])
    assert s["success_rate"] == pytest.approx(1 / 3) and s["collisions"] == 1
    assert [(f["seed"], f["reason"], f["t_s"]) for f in s["failures"]] == [
        (1, "collision", 47.1),
        (2, "stuck", 190.0),
    ]
    assert s["failures"][0]["min_clearance_dynamic_m"] == -0.01
    # a no-way map expects no_path: there a goal would be the failure
    s = _stats([row(0, "no_path", 0.0, 1.0), row(1, "goal", 80.0, 1.0)], "no_path")
    assert [f["seed"] for f in s["failures"]] == [1]
