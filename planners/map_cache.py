"""Fields that depend only on the map, computed once per map version and updated in place after an edit.

A *field* is an array derived from one source mask of the map (e.g. the improved A*'s repulsive field and
the summed-area table of Eq. 2, both from the blocked mask). `FieldCache.get(spec, source)` returns it:

- the first call for a `spec` (its name and parameters: the key, so two parameter settings are two entries)
  computes it in full;
- a call with the same source returns the stored array: a second plan on the same map pays none of the work;
- a call after an edit finds the edit (the cells where the source changed: one byte comparison, about 1 ms
  on a 2048 x 2048 map, with no version number to thread through the callers) and updates the field only in
  the window the edit can reach: the edit's bounding box (or, for a few cells changed far apart, each cell)
  grown by the spec's `reach` (cells), computed from the source in that window grown by `reach` again.
  A spec whose field reaches everywhere from an edit (the summed-area table) gives its own `update`.

The *map version* of an entry (`FieldCache.version(spec)`) counts the distinct sources it has held. The
counters `full`, `incremental` and `hits` say what each call did (the tests and `bench ui` read them).
Results are read-only arrays: a caller that needs to write copies. When a caller still holds the previous
version (another thread's plan), an update writes a copy instead of the array in use.

`CACHE` is the process's cache (the planners use it); `enabled(False)` turns it off for the benchmark's
side-by-side run. This module imports nothing from the planners: the field functions live with their
algorithm (`planners.improved`, `planners.search_kernel`) and any cost layer can define its own spec.
"""

from __future__ import annotations

import contextlib
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from dataclasses import dataclass, field

import numpy as np

#: A window of cells: (y0, y1, x0, x1), half-open.
Window = tuple[int, int, int, int]


@dataclass(frozen=True)
class FieldSpec:
    """What a field is: `compute(source) -> field` in full; an edit changes it only within `reach` cells
    (Chebyshev distance) of the edited cells, unless `update` is given, which then patches the field in place:
    `update(field, old_source, new_source, window)` with the edit's bounding box `window`."""

    name: str
    params: Hashable
    compute: Callable[[np.ndarray], np.ndarray] = field(compare=False, hash=False)
    reach: int = 0
    update: Callable[[np.ndarray, np.ndarray, np.ndarray, Window], None] | None = field(
        default=None, compare=False, hash=False
    )

    @property
    def key(self) -> tuple[str, Hashable]:
        return (self.name, self.params)


@dataclass
class _Entry:
    source: np.ndarray
    value: np.ndarray
    version: int = 0


def edit_window(old: np.ndarray, new: np.ndarray) -> Window | None:
    """The bounding box (y0, y1, x0, x1) of the cells where `old` and `new` differ, or None if equal."""
    return _bbox(old != new)


def _bbox(diff: np.ndarray) -> Window | None:
    rows = np.flatnonzero(diff.any(axis=1))
    if len(rows) == 0:
        return None
    cols = np.flatnonzero(diff[rows[0] : rows[-1] + 1].any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


#: Edits scattered over the map (several clicks between two plans of one planner) are updated cell by cell
#: when there are at most this many changed cells and their bounding box is larger than `SCATTER_MIN_AREA`:
#: one box around two far cells would be most of the map.
SCATTER_MAX_CELLS = 256
SCATTER_MIN_AREA = 64 * 64


def edit_windows(old: np.ndarray, new: np.ndarray) -> list[Window]:
    """The windows to update after `old` became `new`: [] if equal; their bounding box, or one window per
    changed cell when a few cells changed far apart (see `SCATTER_MAX_CELLS`)."""
    diff = old != new
    box = _bbox(diff)
    if box is None:
        return []
    y0, y1, x0, x1 = box
    if (y1 - y0) * (x1 - x0) > SCATTER_MIN_AREA:
        part = diff[y0:y1, x0:x1]
        # counted before listed: a new map differs in millions of cells (np.nonzero of them: 30-90 ms at 4096²)
        if np.count_nonzero(part) <= SCATTER_MAX_CELLS:
            ys, xs = np.nonzero(part)
            return [(int(y) + y0, int(y) + y0 + 1, int(x) + x0, int(x) + x0 + 1) for y, x in zip(ys, xs)]
    return [box]


#: An edit whose windows cover more than this share of the map (another map of the same size, loaded or
#: generated) is computed in full instead of updated: an update of the summed-area table over the whole map
#: costs about twice its computation (the change's own prefix sums), and a window with a reach computes the
#: whole map anyway.
FULL_SHARE = 0.5


def grow(window: Window, by: int, shape: tuple[int, int]) -> Window:
    """`window` grown by `by` cells on each side, clipped to `shape`."""
    y0, y1, x0, x1 = window
    H, W = shape
    return max(y0 - by, 0), min(y1 + by, H), max(x0 - by, 0), min(x1 + by, W)


def local_update(spec: FieldSpec, value: np.ndarray, source: np.ndarray, window: Window) -> None:
    """Recompute a field of finite `reach` in `window` grown by the reach, in place: the field's values there
    depend only on the source within `reach` of them, so the source is cropped to that window grown again
    (cells outside the map count as the map's border does in `compute`: the crop at a map edge is the edge)."""
    out = grow(window, spec.reach, source.shape)
    src = grow(out, spec.reach, source.shape)
    part = spec.compute(source[src[0] : src[1], src[2] : src[3]])
    oy, ox = out[0] - src[0], out[2] - src[2]
    value[out[0] : out[1], out[2] : out[3]] = part[oy : oy + out[1] - out[0], ox : ox + out[3] - out[2]]


def _computed(spec: FieldSpec, source: np.ndarray) -> np.ndarray:
    """The field of `spec` computed in full, read-only."""
    value = np.asarray(spec.compute(source))
    value.flags.writeable = False
    return value


class FieldCache:
    """Map-derived fields per spec (see the module docstring); thread-safe; at most `max_entries` specs."""

    def __init__(self, max_entries: int = 8):
        self.max_entries = max_entries
        self._entries: OrderedDict[tuple[str, Hashable], _Entry] = OrderedDict()
        self._lock = threading.Lock()
        self.on = True
        self.full = 0
        self.incremental = 0
        self.hits = 0

    def get(self, spec: FieldSpec, source: np.ndarray) -> np.ndarray:
        """The field of `spec` for `source` (read-only; see the module docstring)."""
        if not self.on:
            with self._lock:
                self.full += 1
            return spec.compute(source)
        with self._lock:
            e = self._entries.get(spec.key)
            if e is not None and e.source.shape == source.shape and e.source.dtype == source.dtype:
                self._entries.move_to_end(spec.key)
                windows = edit_windows(e.source, source)
                if not windows:
                    self.hits += 1
                    return e.value
                if sum((y1 - y0) * (x1 - x0) for y0, y1, x0, x1 in windows) > FULL_SHARE * source.size:
                    # another map of the same size: computing it in full is cheaper than an update
                    value = _computed(spec, source)
                    e.source[...] = source
                    e.value = value
                    e.version += 1
                    self.full += 1
                    return value
                value = e.value
                # the cache's entry and getrefcount's argument: anyone else holds the previous version
                if sys.getrefcount(value) > 3:
                    value = value.copy()
                else:
                    value.flags.writeable = True
                for y0, y1, x0, x1 in windows:  # disjoint: each sees only its own change
                    if spec.update is not None:
                        spec.update(value, e.source, source, (y0, y1, x0, x1))
                    else:
                        local_update(spec, value, source, (y0, y1, x0, x1))
                    e.source[y0:y1, x0:x1] = source[y0:y1, x0:x1]
                value.flags.writeable = False
                e.value = value
                e.version += 1
                self.incremental += 1
                return value
            value = _computed(spec, source)
            self._entries[spec.key] = _Entry(source.copy(), value)
            self._entries.move_to_end(spec.key)
            while len(self._entries) > self.max_entries:
                self._entries.popitem(last=False)
            self.full += 1
            return value

    def version(self, spec: FieldSpec) -> int | None:
        """How many edits the entry of `spec` has followed since it was computed in full (None: no entry)."""
        with self._lock:
            e = self._entries.get(spec.key)
            return None if e is None else e.version

    def counts(self) -> dict[str, int]:
        with self._lock:
            return {"full": self.full, "incremental": self.incremental, "hits": self.hits}

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self.full = self.incremental = self.hits = 0

    @contextlib.contextmanager
    def enabled(self, on: bool) -> Iterator[None]:
        """Turn the cache on or off for a block (the benchmark's before/after run); entries are dropped."""
        prev = self.on
        self.on = on
        self.clear()
        try:
            yield
        finally:
            self.on = prev
            self.clear()


#: The process's cache of map-derived fields.
CACHE = FieldCache()
