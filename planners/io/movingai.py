"""MovingAI benchmark maps (`.map`) and scenarios (`.scen`), from https://movingai.com/benchmarks/formats.html.

A `.map` file is a header and a character grid:

    type octile
    height 37
    width 37
    map
    @@@@...T..      <- the file's first row is the TOP of the map

`.`, `G` and `S` are passable; every other character is blocked (so trees `T`, water `W` and out-of-bounds
`@` are obstacles). Exactly `height` rows of exactly `width` characters are read after the `map` line
(a trailing ``\\r`` is a line ending); anything after them is ignored. The file's row r becomes our y =
height-1-r (our y axis points up); columns are x in both.

A `.scen` file is ``version 1`` then one problem per line, tab-separated: bucket, map file, map width, map
height, start x, start y, goal x, goal y, optimal length (octile, no corner cutting). The y values are
file rows, so they are flipped into our frame the same way.

MovingAI maps have no start or goal. We take the first problem of a sibling scenario file (``X.map.scen`` or
``X.scen``) when there is one and its cells are free; otherwise the first and last free cells in our frame
(the lowest row's leftmost and the highest row's rightmost free cell).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planners.grid import Cell, GridMap, MapError
from planners.limits import InputLimits, check_size
from planners.text import short_repr

from ._common import MAX_FILE_BYTES, first_last_free, read_limited

PASSABLE = b".GS"


class MapWarning(UserWarning):
    """A one-line note about a map that loaded anyway (e.g. a sibling `.scen` that could not be used)."""


@dataclass(frozen=True)
class Scenario:
    """One `.scen` problem, with start and goal in OUR frame (y up)."""

    bucket: int
    map_name: str
    width: int
    height: int
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float  # optimal octile length (moves 1 and sqrt 2, no corner cutting), grid units
    line: int  # 1-based line in the .scen file


def parse_header(data: bytes, source: str, limits: InputLimits | None = None) -> tuple[int, int, int, int]:
    """The header of `.map` bytes: (height, width, byte offset of the first row, its 1-based line).

    Reads only the header lines, so it works on a prefix of the file; the size is checked against
    `limits` (cells and memory) here, before any row is looked at."""
    header: dict[str, str] = {}
    lines_at: dict[str, int] = {}
    pos, lineno = 0, 0
    while True:
        if pos >= len(data) or lineno >= 64:
            raise MapError("no `map` line after the header", source=source, line=max(lineno, 1), field="map")
        nl = data.find(b"\n", pos)
        end = len(data) if nl < 0 else nl
        raw = data[pos:end]
        pos = end + 1
        lineno += 1
        if lineno == 1 and raw.startswith(b"\xef\xbb\xbf"):
            raw = raw[3:]
        text = raw.strip().decode("ascii", errors="replace")
        if not text:
            continue
        if text == "map":
            break
        key, _, value = text.partition(" ")
        if key not in ("type", "height", "width"):
            raise MapError(
                f"unexpected header line {short_repr(text, 40)} (expected type, height, width, map)",
                source=source,
                line=lineno,
                field="header",
            )
        header[key] = value.strip()
        lines_at[key] = lineno
    if "type" not in header:
        raise MapError("missing `type` line", source=source, line=1, field="type")
    dims = {}
    for key in ("height", "width"):
        if key not in header:
            raise MapError("missing header line", source=source, field=key)
        try:
            dims[key] = int(header[key]) if len(header[key]) <= 20 else 0
        except ValueError:
            dims[key] = 0
        if dims[key] <= 0:
            raise MapError(
                f"must be a positive integer, got {short_repr(header[key])}",
                source=source,
                line=lines_at[key],
                field=key,
            )
    h, w = dims["height"], dims["width"]
    too_big = check_size(w, h, limits)
    if too_big:
        raise MapError(too_big, source=source, line=lines_at["height"], field="height")
    return h, w, pos, lineno + 1


def parse_map(data: bytes, source: str, name: str, limits: InputLimits | None = None) -> GridMap:
    """Parse `.map` bytes into a GridMap whose start/goal are the first and last free cells."""
    h, w, offset, first_line = parse_header(data, source, limits)
    lines = data[offset:].splitlines()
    if len(lines) < h:
        raise MapError(
            f"expected {h} rows after `map`, the file has {len(lines)}",
            source=source,
            line=first_line - 1 + len(lines),
            field="map",
        )
    rows = lines[:h]
    for r, row in enumerate(rows):
        if len(row) != w:
            raise MapError(
                f"row {r + 1} has {len(row)} characters, expected width {w}",
                source=source,
                line=first_line + r,
                field="map",
            )
    chars = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w)
    passable = np.isin(chars, np.frombuffer(PASSABLE, dtype=np.uint8))
    cells = np.where(passable, np.uint8(Cell.FREE), np.uint8(Cell.OBSTACLE))[::-1]  # file row 0 = top
    start, goal = first_last_free(cells, source)
    return GridMap(cells=np.ascontiguousarray(cells), resolution=1.0, start=start, goal=goal, name=name)


def load_movingai(path: str | os.PathLike, *, max_bytes: int = MAX_FILE_BYTES) -> GridMap:
    """Load a `.map`; start/goal from the sibling `.scen`'s first problem if there is one (module docstring)."""
    path = Path(path)
    data = read_limited(path, max_bytes)
    gm = parse_map(data, str(path), path.stem)
    return with_scen_endpoints(gm, path)


def with_scen_endpoints(gm: GridMap, map_path: Path) -> GridMap:
    """Set start/goal to the first problem of `map_path`'s sibling scenario file, if any fits.

    A scenario file that cannot be read or whose first problem is malformed does not stop the map from
    loading: the fallback start and goal stay, and a one-line `MapWarning` says why."""
    for scen in (map_path.with_name(map_path.name + ".scen"), map_path.with_suffix(".scen")):
        if scen.is_file():
            try:
                p = next(iter_scen(read_limited(scen).decode("utf-8", errors="replace"), str(scen)), None)
            except MapError as e:
                warnings.warn(
                    f"{e}; using the first and last free cells as start and goal", MapWarning, stacklevel=2
                )
                break
            if p is not None:
                ok = all(gm.in_bounds(*c) and gm.cells[c[1], c[0]] == Cell.FREE for c in (p.start, p.goal))
                if ok and (p.width, p.height) == (gm.width, gm.height):
                    gm.start, gm.goal = p.start, p.goal
            break
    return gm


def load_scen(path: str | os.PathLike, *, max_bytes: int = MAX_FILE_BYTES) -> list[Scenario]:
    """Parse a `.scen` file; start and goal are converted into our frame (y = height-1-row)."""
    path = Path(path)
    return list(iter_scen(read_limited(path, max_bytes).decode("utf-8", errors="replace"), str(path)))


def iter_scen(text: str, src: str) -> Iterator[Scenario]:
    """The problems of `.scen` text, one at a time (see `load_scen`)."""
    names = ("bucket", "map", "width", "height", "start_x", "start_y", "goal_x", "goal_y", "optimal")
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or (lineno == 1 and line.lower().startswith("version")):
            continue
        parts = line.split("\t") if "\t" in line else line.split()
        if len(parts) != 9:
            raise MapError(
                f"expected 9 fields ({', '.join(names)}), got {len(parts)}",
                source=src,
                line=lineno,
                field="scenario",
            )
        vals: dict[str, int] = {}
        for key, part in zip(names, parts):
            if key in ("map", "optimal"):
                continue
            try:
                vals[key] = int(part)
            except ValueError:
                raise MapError(
                    f"must be an integer, got {short_repr(part)}", source=src, line=lineno, field=key
                ) from None
        try:
            optimal = float(parts[8])
        except ValueError:
            raise MapError(
                f"must be a number, got {short_repr(parts[8])}", source=src, line=lineno, field="optimal"
            ) from None
        w, h = vals["width"], vals["height"]
        for key, lim in (("start_x", w), ("start_y", h), ("goal_x", w), ("goal_y", h)):
            if not 0 <= vals[key] < lim:
                raise MapError(f"{vals[key]} is outside the {w}x{h} map", source=src, line=lineno, field=key)
        yield Scenario(
            bucket=vals["bucket"],
            map_name=parts[1],
            width=w,
            height=h,
            start=(vals["start_x"], h - 1 - vals["start_y"]),
            goal=(vals["goal_x"], h - 1 - vals["goal_y"]),
            optimal=optimal,
            line=lineno,
        )
