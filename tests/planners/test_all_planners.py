"""Properties every registered planner must have, parametrized over `planner_names()` (a planner merged
later is picked up without touching this file). Stochastic planners (registered ``stochastic=True``) run with their
budget fields (iterations, ants, ...) scaled down by `planners.kinds.small_budget`.

On seeded random maps (`planners.grid.random_map`): a path runs from start to goal, every segment passes
`los_exact` (the collision rule), the metrics are the common set of `planners.metrics`, and `visgraph` (the
exact Euclidean shortest path) is never longer than a valid path of any planner. An unreachable goal is
found=False for every planner; the same config (and seed) gives the same path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from planners.geometry import los_exact
from planners.grid import Cell, GridMap, random_map
from planners.kinds import budget_fields, is_stochastic, small_budget
from planners.metrics import path_length
from planners.params import ParamError, param, specs
from planners.planning_grid import planning_grid
from planners.registry import PlannerInfo, make_planner, planner_info, planner_names
from planners.result import PlanStatus

NAMES = planner_names()
REFERENCE = "visgraph"
#: The metric keys every planner reports (planners/metrics.py).
COMMON_KEYS = {
    "expanded",
    "generated",
    "length",
    "length_m",
    "turns",
    "turn_deg",
    "min_clearance",
    "min_clearance_m",
    "time_ms",
    "search_reused",
    "cost",
}
#: Config values documented to break the collision rule in one known way: the paper's baseline A*
#: (`corner=allow`) lets a diagonal step squeeze between two diagonally touching obstacles
#: (docs/global_planning.md). Such a planner's segments must pass `los_exact` or be exactly such a step.
SQUEEZE_CONFIG = ("corner", "allow")
#: 40 seeded random maps: sides 8-24, densities 0.1-0.35 (some with start and goal disconnected).
MAPS = [
    random_map(8 + 4 * (s % 5), 8 + 4 * ((s * 3) % 5), (0.1, 0.2, 0.3, 0.35)[s % 4], seed=100 + s)
    for s in range(40)
]


def overrides(name: str) -> dict:
    return small_budget(name, 0.1)


def plan(name: str, gm: GridMap, extra: dict | None = None):
    return make_planner(name, {**overrides(name), **(extra or {})}).plan(gm)


def squeezes(name: str) -> bool:
    cfg = planner_info(name).config_cls()
    return getattr(cfg, SQUEEZE_CONFIG[0], None) == SQUEEZE_CONFIG[1]


def is_squeeze(blocked: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """A unit diagonal step between cell centres whose two orthogonal neighbours are both blocked."""
    d = b - a
    if not (np.all(a == np.round(a)) and abs(d[0]) == 1 and abs(d[1]) == 1):
        return False
    x, y = int(a[0]), int(a[1])
    return bool(blocked[y, x + int(d[0])] and blocked[y + int(d[1]), x])


def segments_ok(gm: GridMap, path: np.ndarray, allow_squeeze: bool = False) -> bool:
    blocked = planning_grid(gm).blocked
    for a, b in zip(path[:-1], path[1:]):
        if los_exact(blocked, float(a[0]), float(a[1]), float(b[0]), float(b[1])):
            continue
        if not (allow_squeeze and is_squeeze(blocked, a, b)):
            return False
    return True


@pytest.fixture(scope="module")
def reference():
    return [make_planner(REFERENCE).plan(gm) for gm in MAPS]


@pytest.mark.parametrize("name", NAMES)
def test_paths_run_start_to_goal_collision_free_with_the_common_metrics(name, reference):
    n_found = 0
    for gm in MAPS:
        r = plan(name, gm)
        assert set(r.metrics) == COMMON_KEYS, (name, sorted(set(r.metrics) ^ COMMON_KEYS))
        assert r.planner == name
        if not r.found:
            assert len(r.path) == 0 and r.metrics["length"] is None, (name, gm.name)
            continue
        n_found += 1
        p = np.asarray(r.path, dtype=np.float64)
        assert p.ndim == 2 and p.shape[1] == 2 and len(p) >= 1
        assert tuple(p[0]) == gm.start and tuple(p[-1]) == gm.goal, (name, gm.name)
        raw = np.asarray(r.raw_path)
        assert tuple(raw[0]) == gm.start and tuple(raw[-1]) == gm.goal, (name, gm.name)
        assert segments_ok(gm, p, allow_squeeze=squeezes(name)), (name, gm.name)
        assert r.metrics["length"] == pytest.approx(path_length(p), abs=1e-9), (name, gm.name)
        assert r.metrics["length_m"] == pytest.approx(r.metrics["length"] * gm.resolution, abs=1e-9)
        assert r.metrics["time_ms"] >= 0 and r.metrics["expanded"] >= 0
    # not vacuous: even a stochastic planner on a small budget solves a quarter of the solvable maps
    assert n_found >= sum(vg.found for vg in reference) // 4, (name, n_found)


@pytest.mark.parametrize("name", NAMES)
def test_visgraph_is_never_longer_than_a_valid_path(name, reference):
    n = 0
    for gm, vg in zip(MAPS, reference):
        r = plan(name, gm)
        if not r.found or not segments_ok(gm, np.asarray(r.path, dtype=np.float64)):
            continue  # not a path under the collision rule (e.g. a squeeze): nothing to compare
        assert vg.found, (name, gm.name)
        assert vg.metrics["length"] <= r.metrics["length"] + 1e-9, (name, gm.name)
        n += 1
    assert n >= 1, name


def enclosed_goal() -> GridMap:
    """The goal inside a closed ring of obstacles (no diagonal gap either)."""
    cells = np.zeros((10, 10), np.uint8)
    cells[5:10, 5:10] = Cell.OBSTACLE
    cells[6:9, 6:9] = Cell.FREE
    return GridMap(cells=cells, start=(0, 0), goal=(7, 7), name="enclosed")


def walled_off() -> GridMap:
    """A solid wall across the whole map on a seeded random background."""
    gm = random_map(14, 12, 0.15, seed=7)
    gm.cells[:, 6] = Cell.OBSTACLE
    return gm


@pytest.mark.parametrize("name", NAMES)
def test_an_unreachable_goal_is_not_found(name):
    for gm in (enclosed_goal(), walled_off()):
        r = plan(name, gm)
        assert not r.found, (name, gm.name)
        # a stochastic planner cannot prove there is no path: it stops on its budget
        want = PlanStatus.BUDGET_EXHAUSTED if is_stochastic(name) else PlanStatus.NO_PATH
        assert r.status is want, (name, gm.name, r.status)
        assert len(r.path) == 0 and r.metrics["length"] is None, (name, gm.name)
        assert set(r.metrics) == COMMON_KEYS, name


@pytest.mark.parametrize("name", NAMES)
def test_the_same_config_and_seed_give_the_same_path(name):
    extra = {"seed": 12345} if is_stochastic(name) else {}
    for gm in MAPS[:6]:
        a, b = plan(name, gm, extra), plan(name, gm, extra)
        assert a.found == b.found, (name, gm.name)
        assert np.array_equal(a.path, b.path), (name, gm.name)
        assert np.array_equal(a.raw_path, b.raw_path), (name, gm.name)
        assert a.metrics["length"] == b.metrics["length"], (name, gm.name)


# ----------------------------------------------------------------------------------- planners.kinds
@dataclass(frozen=True)
class _BudgetConfig:
    seed: int = param(0, lo=0, hi=100)
    iterations: int = param(100, lo=1, hi=10_000)
    ants: int = param(50, lo=1, hi=1000)
    ga_generations: int = param(10, lo=0, hi=100)
    population: int = param(50, lo=2, hi=1000)
    max_steps: int = param(0, lo=0, hi=10)
    waypoints: int = param(4, lo=1, hi=10)
    step: float = param(2.0, lo=0.1, hi=10.0)


#: Declared traits (`planners.registry.register`); `max_steps` is an int field but not declared a budget.
_BUDGET = PlannerInfo(
    "fake-budget",
    factory=lambda cfg: None,
    config_cls=_BudgetConfig,
    summary="test only",
    stochastic=True,
    budget_fields=("iterations", "ants", "ga_generations", "population"),
)


def test_small_budget_scales_only_the_budget_fields_within_their_ranges():
    assert is_stochastic(_BUDGET)
    assert [s.name for s in budget_fields(_BUDGET)] == [
        "iterations",
        "ants",
        "ga_generations",
        "population",
    ]
    assert small_budget(_BUDGET, 0.1) == {
        "iterations": 10,
        "ants": 5,
        "ga_generations": 1,
        "population": 5,
    }
    # at least 1 and the field's own minimum (population >= 2); a value at the default is left out
    assert small_budget(_BUDGET, 0.02) == {
        "iterations": 2,
        "ants": 1,
        "ga_generations": 1,
        "population": 2,
    }
    assert small_budget(_BUDGET, 1.0) == {}


def test_the_small_budgets_of_every_registered_planner_are_valid_overrides():
    for name in NAMES:
        for f in (0.02, 0.1):
            make_planner(name, small_budget(name, f))  # in range: no ParamError
        assert is_stochastic(name) == ("seed" in planner_info(name).config_cls.__dataclass_fields__)
    assert not is_stochastic("astar") and small_budget("astar") == {}


def test_the_declared_traits_of_every_registered_planner_match_its_config():
    """Declarations can't rot: a stochastic planner has a seed field, its budget fields are int fields of its
    Config, and a planner with a seed field is declared stochastic (a seedless random planner, or a seeded
    deterministic one, would break table3's runs per seed)."""
    for name in planner_names(kind=None):
        info = planner_info(name)
        by_name = {s.name: s for s in specs(info.config_cls)}
        assert info.stochastic == ("seed" in by_name), name
        assert len(set(info.budget_fields)) == len(info.budget_fields), name
        for b in info.budget_fields:
            assert b in by_name and by_name[b].type is int and b != "seed", (name, b)
        assert info.budget_fields or not info.stochastic, name  # a stochastic planner has a budget


def test_an_unknown_setting_is_a_one_line_error_naming_it_for_every_planner():
    for name in NAMES:
        with pytest.raises(ParamError, match=r"^no_such_key: unknown parameter; known: ") as err:
            make_planner(name, {"no_such_key": "1"})
        msg = str(err.value)
        assert "\n" not in msg
        fields = planner_info(name).config_cls.__dataclass_fields__
        # the message lists the planner's own parameters, or says it has none
        assert all(f in msg for f in fields) if fields else msg.endswith("none (this has no parameters)")
