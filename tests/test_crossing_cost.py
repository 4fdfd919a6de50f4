"""Crossing costs for the global planner (`planners.crossing.cost`)."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from planners.crossing.classify import IMPASSABLE, STRATEGY_1, STRATEGY_2
from planners.crossing.cost import CrossingCostConfig, crossing_duration, step_cost_grid, strategy_for
from planners.crossing.simulator import plan_crossing
from planners.params import ParamError, specs, with_overrides


def _grid():
    heights = np.zeros((4, 5))
    mask = np.zeros((4, 5), dtype=bool)
    for (y, x), h in {(0, 1): 0.10, (1, 2): 0.20, (2, 3): 0.35, (3, 4): 0.10}.items():
        mask[y, x] = True
        heights[y, x] = h
    heights[3, 0] = 0.5  # not a step cell: ignored
    return heights, mask


def test_step_costs_are_the_simulated_durations_as_lengths():
    heights, mask = _grid()
    cfg = CrossingCostConfig()
    blocked, extra = step_cost_grid(heights, mask, 0.1, cfg)
    assert blocked.dtype == bool and extra.dtype == np.float64
    assert blocked.tolist() == (mask & (heights > 0.30)).tolist()
    for y, x in zip(*np.nonzero(mask & ~blocked)):
        plan = plan_crossing(float(heights[y, x]))
        assert plan.passable
        assert extra[y, x] == pytest.approx(plan.duration * cfg.equivalent_speed / 0.1)
    assert (extra[~mask] == 0).all() and extra[2, 3] == 0  # nothing off steps; blocked cells are blocked
    assert extra[0, 1] == extra[3, 4]  # same height, same cost
    assert extra[1, 2] > extra[0, 1] > 0


def test_cost_scales_with_resolution_and_equivalent_speed():
    heights, mask = _grid()
    _, e1 = step_cost_grid(heights, mask, 0.1)
    _, e2 = step_cost_grid(heights, mask, 0.05)
    assert np.allclose(e2, 2 * e1)
    slow = with_overrides(CrossingCostConfig(), {"equivalent_speed": "0.25"})
    _, e3 = step_cost_grid(heights, mask, 0.1, slow)
    assert np.allclose(e3, e1 / 4)


def test_h_max_of_the_config_decides_obstacles():
    heights, mask = _grid()
    low = with_overrides(CrossingCostConfig(), {"h_max": "0.15"})
    blocked, _ = step_cost_grid(heights, mask, 0.1, low)
    assert blocked.tolist() == (mask & (heights > 0.15)).tolist()
    assert strategy_for(0.2, low) == IMPASSABLE


@pytest.mark.parametrize(
    "h, expected",
    [
        (0.0, STRATEGY_1),
        (0.1, STRATEGY_1),
        (0.15, STRATEGY_2),
        (0.3, STRATEGY_2),
        (0.3001, IMPASSABLE),
        (0.35, IMPASSABLE),
    ],
)
def test_strategy_for(h, expected):
    assert strategy_for(h) == expected


def test_crossing_duration_is_infinite_when_refused():
    assert math.isinf(crossing_duration(0.35))
    assert 10 < crossing_duration(0.2) < 120


def test_bad_inputs_name_the_field():
    heights, mask = _grid()
    with pytest.raises(ParamError) as e:
        step_cost_grid(heights[:3], mask, 0.1)
    assert e.value.key == "heights"
    for res in (0, -0.1, float("nan")):
        with pytest.raises(ParamError) as e:
            step_cost_grid(heights, mask, res)
        assert e.value.key == "resolution"
    heights[0, 1] = -0.1
    with pytest.raises(ParamError) as e:
        step_cost_grid(heights, mask, 0.1)
    assert e.value.key == "height"


def test_no_steps_no_cost():
    blocked, extra = step_cost_grid(np.zeros((3, 3)), np.zeros((3, 3), dtype=bool), 0.1)
    assert not blocked.any() and not extra.any()


def test_config_fields_are_documented_params():
    for s in specs(CrossingCostConfig):
        assert s.unit and s.source and s.help and s.lo is not None and s.hi is not None
    assert CrossingCostConfig().h_max == pytest.approx(0.30)


def _dijkstra(blocked, extra, start, goal):
    """4-connected, unit moves plus the extra cost of entering a cell (a small, obviously right oracle)."""
    H, W = blocked.shape
    dist = {start: 0.0}
    prev = {}
    pq = [(0.0, start)]
    while pq:
        d, (x, y) = heapq.heappop(pq)
        if (x, y) == goal:
            path = [goal]
            while path[-1] != start:
                path.append(prev[path[-1]])
            return d, path[::-1]
        if d > dist[(x, y)]:
            continue
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < W and 0 <= ny < H and not blocked[ny, nx]:
                nd = d + 1.0 + extra[ny, nx]
                if nd < dist.get((nx, ny), math.inf):
                    dist[(nx, ny)] = nd
                    prev[(nx, ny)] = (x, y)
                    heapq.heappush(pq, (nd, (nx, ny)))
    return math.inf, []


@pytest.mark.parametrize("detour_rows, crosses", [(0, True), (3, False)])
def test_the_costs_make_a_planner_cross_only_unavoidable_steps(detour_rows, crosses):
    """A corridor (0.5 m cells) blocked by one 20 cm step: with walls all round it is crossed; with a short open
    detour around it, the detour is cheaper than the crossing's equivalent length and is taken."""
    W, H = 12, 1 + 2 * detour_rows
    walls = np.zeros((H, W), dtype=bool)
    heights = np.zeros((H, W))
    mask = np.zeros((H, W), dtype=bool)
    y0 = detour_rows
    mask[y0, 6] = True
    heights[y0, 6] = 0.2
    if detour_rows:
        walls[y0 + 1 : y0 + 3, 6] = True  # a wall beside the step, the detour goes round it
    blocked, extra = step_cost_grid(heights, mask, 0.5)
    cost, path = _dijkstra(walls | blocked, extra, (0, y0), (W - 1, y0))
    assert path, "no path"
    assert ((6, y0) in path) == crosses
    if crosses:
        assert cost == pytest.approx(W - 1 + extra[y0, 6])
