"""The map-derived field cache (planners/map_cache.py): incremental updates equal a full recomputation after
random edit sequences, a second plan on the same map recomputes nothing, and a field in use by another caller
is never changed under it."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.grid import Cell, random_map
from planners.improved import ImprovedAStar, repulsive_field, repulsive_spec
from planners.map_cache import FieldCache, FieldSpec, edit_window, edit_windows
from planners.search_kernel import SAT_FIELD


def _brute_sat(mask: np.ndarray) -> np.ndarray:
    """The summed-area table by its definition, sat[y, x] = count of mask[:y, :x] (an independent oracle)."""
    H, W = mask.shape
    out = np.zeros((H + 1, W + 1), np.int64)
    for y in range(H + 1):
        for x in range(W + 1):
            out[y, x] = int(mask[:y, :x].sum())
    return out


# an edit: a rectangle (x, y, w, h) set to obstacle (True) or freed (False)
EDIT = st.tuples(st.integers(0, 29), st.integers(0, 23), st.integers(1, 6), st.integers(1, 6), st.booleans())


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    edits=st.lists(st.lists(EDIT, min_size=1, max_size=3), min_size=1, max_size=8),
    gain=st.sampled_from([0.3, 2.0]),
    radius=st.sampled_from([0.5, 1.5, 3.2]),
    big=st.booleans(),
)
def test_incremental_updates_equal_full_recomputation(seed, edits, gain, radius, big):
    """Each step applies one to three rectangle edits (scattered edits between two plans); with `big` the
    scattered ones are updated cell by cell (`SCATTER_MIN_AREA` lowered so a 30 x 24 map reaches it)."""
    import planners.map_cache as mc

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(mc, "SCATTER_MIN_AREA", 16 if big else 10**9)
        mp.setattr(mc, "FULL_SHARE", 2.0)  # every edit an update, however large (`FULL_SHARE` below)
        _check_edit_sequence(seed, edits, gain, radius)


def _check_edit_sequence(seed, edits, gain, radius):
    rng = np.random.default_rng(seed)
    blocked = rng.random((24, 30)) < 0.25
    cache = FieldCache()
    rep = repulsive_spec(gain, radius)
    cache.get(rep, blocked)
    cache.get(SAT_FIELD, blocked)
    for step in edits:
        blocked = blocked.copy()
        for x, y, w, h, value in step:
            blocked[y : y + h, x : x + w] = value
        got_rep = cache.get(rep, blocked)
        got_sat = cache.get(SAT_FIELD, blocked)
        np.testing.assert_array_equal(got_rep, repulsive_field(blocked, gain, radius))
        np.testing.assert_array_equal(got_sat, _brute_sat(blocked))
    c = cache.counts()
    assert c["full"] == 2  # never recomputed in full: every edit was an update (or a no-op hit)
    assert c["incremental"] + c["hits"] == 2 * len(edits)


def test_summed_area_table_matches_its_definition():
    rng = np.random.default_rng(3)
    m = rng.random((7, 11)) < 0.4
    np.testing.assert_array_equal(SAT_FIELD.compute(m), _brute_sat(m))


def test_edit_window_is_the_bounding_box_of_the_changes():
    a = np.zeros((10, 12), bool)
    b = a.copy()
    assert edit_window(a, b) is None
    b[2, 7] = True
    b[5, 3] = True
    assert edit_window(a, b) == (2, 6, 3, 8)


def test_scattered_edits_are_updated_cell_by_cell():
    a = np.zeros((200, 300), bool)
    b = a.copy()
    b[3, 5] = b[190, 280] = True
    assert edit_windows(a, b) == [(3, 4, 5, 6), (190, 191, 280, 281)]
    b[10:20, 10:20] = True  # a block edit near them: more cells, still a few hundred at most
    assert len(edit_windows(a, b)) == 102
    c = a.copy()
    c[50:80, 50:80] = True  # one compact edit: its box
    assert edit_windows(a, c) == [(50, 80, 50, 80)]


def test_local_update_only_touches_the_reach():
    """A field whose value at a cell is the count of sources within `reach` (a box filter): an edit far from
    a cell leaves it, and the compute runs on a window, not on the whole map."""
    calls: list[tuple[int, int]] = []

    def box(src: np.ndarray) -> np.ndarray:
        calls.append(src.shape)
        p = np.pad(src.astype(np.int64), 2)
        H, W = src.shape
        return sum(p[2 + dy : 2 + dy + H, 2 + dx : 2 + dx + W] for dy in range(-2, 3) for dx in range(-2, 3))

    spec = FieldSpec("box", (), box, reach=2)
    cache = FieldCache()
    m = np.zeros((100, 100), bool)
    cache.get(spec, m)
    m2 = m.copy()
    m2[50, 50] = True
    got = cache.get(spec, m2)
    np.testing.assert_array_equal(got, box(m2))
    assert calls[1] == (9, 9)  # the edit grown by the reach twice: 1 + 2 * 2 * 2 cells a side


def test_second_plan_recomputes_nothing(monkeypatch):
    """A second plan on the same map takes both fields from the cache: the field functions are not called
    again (counted), and the result is the same."""
    import planners.improved as improved
    import planners.map_cache as mc
    import planners.search_kernel as sk
    from planners.warmup import ensure_for

    ensure_for("improved")  # the kernels' warm-up plans on a tiny map of its own: not counted here
    cache = FieldCache()
    monkeypatch.setattr(improved, "CACHE", cache)
    monkeypatch.setattr(sk, "CACHE", cache)
    assert mc.CACHE is not cache
    n = {"rep": 0, "sat": 0}
    real_rep, real_sat = improved.repulsive_field, SAT_FIELD.compute

    def counted_rep(*a, **k):
        n["rep"] += 1
        return real_rep(*a, **k)

    def counted_sat(m):
        n["sat"] += 1
        return real_sat(m)

    monkeypatch.setattr(improved, "repulsive_field", counted_rep)
    monkeypatch.setattr(sk, "SAT_FIELD", FieldSpec(SAT_FIELD.name, (), counted_sat, update=SAT_FIELD.update))
    gm = random_map(60, 50, 0.2, seed=4)
    p = ImprovedAStar()
    r1 = p.plan(gm)
    assert n == {"rep": 1, "sat": 1}
    r2 = p.plan(gm.copy())
    assert n == {"rep": 1, "sat": 1}
    assert cache.counts()["hits"] == 2
    np.testing.assert_array_equal(r1.path, r2.path)
    # an edit: updated in a window (the repulsive field computes on the window only), the plan equals a
    # plan with a fresh cache
    free = np.argwhere(gm.cells == Cell.FREE)
    y, x = free[len(free) // 2]
    gm.set_cell(int(x), int(y), Cell.OBSTACLE)
    r3 = p.plan(gm)
    assert n["sat"] == 1 and n["rep"] == 2
    assert cache.counts()["incremental"] == 2
    monkeypatch.setattr(improved, "CACHE", FieldCache())
    monkeypatch.setattr(sk, "CACHE", improved.CACHE)
    r4 = p.plan(gm)
    np.testing.assert_array_equal(r3.path, r4.path)
    assert r3.metrics["expanded"] == r4.metrics["expanded"]


def test_a_field_in_use_is_not_changed_under_its_holder():
    spec = repulsive_spec(1.0, 1.5)
    cache = FieldCache()
    m = np.zeros((20, 20), bool)
    m[5, 5] = True
    held = cache.get(spec, m)
    before = held.copy()
    m2 = m.copy()
    m2[15, 15] = True
    new = cache.get(spec, m2)
    np.testing.assert_array_equal(held, before)  # the holder's version is intact
    np.testing.assert_array_equal(new, repulsive_field(m2, 1.0, 1.5))
    assert not new.flags.writeable
    assert cache.version(spec) == 1


def test_disabled_cache_computes_every_time():
    cache = FieldCache()
    m = np.zeros((8, 8), bool)
    with cache.enabled(False):
        cache.get(SAT_FIELD, m)
        cache.get(SAT_FIELD, m)
        assert cache.counts() == {"full": 2, "incremental": 0, "hits": 0}
    assert cache.on


def test_threads_asking_for_one_field_at_once_compute_it_once():
    """The dashboard plans a request's planners on threads at once (`app.dashboard.planning.run_planners`):
    callers that ask for the same entry together get one full computation and the same array, and callers on
    two map versions each get their own version's field (the oracle: `repulsive_field` in full)."""
    import threading
    import time

    calls: list[int] = []

    def slow(mask: np.ndarray) -> np.ndarray:
        calls.append(1)
        time.sleep(0.05)  # long enough that the other threads arrive while it computes
        return repulsive_field(mask, 1.0, 1.5)

    spec = FieldSpec("slow_repulsive", (), slow, reach=2)
    cache = FieldCache()
    m = random_map(40, 30, 0.2, 3).cells == Cell.OBSTACLE
    start = threading.Barrier(4)
    got: list[np.ndarray] = []

    def ask() -> None:
        start.wait()
        got.append(cache.get(spec, m.copy()))

    threads = [threading.Thread(target=ask) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and cache.counts() == {"full": 1, "incremental": 0, "hits": 3}
    assert all(g is got[0] for g in got)
    np.testing.assert_array_equal(got[0], repulsive_field(m, 1.0, 1.5))

    # two versions asked for at once (the main plan and an older extras plan): each its own, the held intact
    m2 = m.copy()
    m2[10, 10] = not m2[10, 10]
    held = got[0]
    before = held.copy()
    out: dict[int, np.ndarray] = {}
    both = threading.Barrier(2)

    def ask_version(k: int, mask: np.ndarray) -> None:
        both.wait()
        out[k] = cache.get(spec, mask)

    ts = [threading.Thread(target=ask_version, args=(k, mk)) for k, mk in ((1, m), (2, m2))]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    np.testing.assert_array_equal(out[1], repulsive_field(m, 1.0, 1.5))
    np.testing.assert_array_equal(out[2], repulsive_field(m2, 1.0, 1.5))
    np.testing.assert_array_equal(held, before)


def test_another_map_of_the_same_size_is_computed_in_full_and_equals_the_definition():
    """An edit covering more than `FULL_SHARE` of the map (a new map loaded) is computed in full, not
    updated; a small edit after it is an update again. Oracles: the brute-force table and the field's own
    full computation."""
    from planners.map_cache import FULL_SHARE

    rng = np.random.default_rng(7)
    a = rng.random((40, 50)) < 0.2
    b = rng.random((40, 50)) < 0.2  # differs almost everywhere: its box is the whole map
    assert FULL_SHARE < 1.0
    cache = FieldCache()
    rep = repulsive_spec(2.0, 1.5)
    cache.get(SAT_FIELD, a), cache.get(rep, a)
    np.testing.assert_array_equal(cache.get(SAT_FIELD, b), _brute_sat(b))
    np.testing.assert_array_equal(cache.get(rep, b), repulsive_field(b, 2.0, 1.5))
    assert cache.counts() == {"full": 4, "incremental": 0, "hits": 0}
    c = b.copy()
    c[3, 4] = not c[3, 4]
    np.testing.assert_array_equal(cache.get(SAT_FIELD, c), _brute_sat(c))
    assert cache.counts() == {"full": 4, "incremental": 1, "hits": 0}
    assert cache.version(SAT_FIELD) == 2  # the distinct sources it has held after the first
