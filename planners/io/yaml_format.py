"""TrenchNav's own map format: one YAML file, the grid drawn as text rows. Documented in maps/README.md.

    name: map1                      # optional, defaults to the file name without extension
    resolution: 1.0                 # metres per cell (required)
    origin: [0.0, 0.0, 0.0]         # optional world pose [x, y, yaw] of cell (0, 0)'s outer corner
    start: [1, 1]                   # required, cell [x, y] in our frame (y up)
    goal: [18, 18]                  # required
    legend:                         # optional; the default is {".": free, "#": obstacle, "?": unknown}
      ".": free
      "#": obstacle
      "?": unknown
      "a": {step: 0.1}              # a step (convex obstacle) 0.1 m high
    grid: |                         # required: TOP ROW FIRST, so the file's first row is y = height-1
      ....#
      ..a.#
    dynamic:                        # optional moving obstacles
      - {path: [[1, 2], [8, 2]], speed: 0.2, radius: 0.4, phase: 0.0}

The reader builds the cells with one table look-up over the whole grid (numpy), so a 4096 x 4096 map loads in
about a second; every error names the file, the 1-based line and the field (for an unknown character also the
column). The writer emits floats in their shortest exact form, so load -> save -> load is exact.
"""

from __future__ import annotations

import string

import numpy as np
import yaml

from planners.grid import Cell, DynamicObstacle, GridMap, MapError
from planners.limits import InputLimits, check_size
from planners.text import short_repr

from ._common import (
    YamlDoc,
    read_cell,
    read_float,
    read_origin,
    source_line,
    yaml_float,
    yaml_str,
)

DEFAULT_LEGEND: dict[str, str] = {".": "free", "#": "obstacle", "?": "unknown"}
KINDS: dict[str, Cell] = {"free": Cell.FREE, "obstacle": Cell.OBSTACLE, "unknown": Cell.UNKNOWN}
REQUIRED = ("resolution", "start", "goal", "grid")
KNOWN_KEYS = ("name", "resolution", "origin", "start", "goal", "legend", "grid", "dynamic")
DYNAMIC_KEYS = ("path", "speed", "radius", "phase")
#: Characters the writer gives to step heights, in order (ascending height). 87 distinct heights at most.
STEP_CHARS = "".join(
    c
    for c in string.ascii_lowercase + string.ascii_uppercase + string.digits + string.punctuation
    if c not in '.#?"\\'
)
_BAD = 255  # look-up table value for "not in the legend"


# ================================================================================================ reading
def parse(doc: YamlDoc, default_name: str, limits: InputLimits | None = None) -> GridMap:
    """Build a validated GridMap from a parsed YAML document that has a `grid` key."""
    src = doc.source
    for key in doc.values:
        if key not in KNOWN_KEYS:
            raise doc.error(
                key if len(key) <= 64 else short_repr(key),
                f"unknown key (known keys: {', '.join(KNOWN_KEYS)})",
            )
    for key in REQUIRED:
        doc.require(key, "see maps/README.md")

    def err(key: str):
        return lambda msg: doc.error(key, msg)

    name = doc.values.get("name", default_name)
    if not isinstance(name, str):
        raise doc.error("name", f"must be text, got {short_repr(name)}")
    resolution = read_float(doc.values["resolution"], err("resolution"), positive=True)
    origin = read_origin(doc.values["origin"], err("origin")) if "origin" in doc else (0.0, 0.0, 0.0)
    start = read_cell(doc.values["start"], err("start"))
    goal = read_cell(doc.values["goal"], err("goal"))
    legend = _parse_legend(doc)
    cells, heights = _parse_grid(doc, legend, limits)
    dynamic, dyn_lines = _parse_dynamic(doc)

    gm = GridMap(
        cells=cells,
        resolution=resolution,
        start=start,
        goal=goal,
        heights=heights,
        dynamic=dynamic,
        name=name,
        origin=origin,
    )
    try:
        gm.validate()
    except MapError as e:  # attach the line of the offending key
        fld = e.field or ""
        line = dyn_lines.get(fld.split(".")[0]) if fld.startswith("dynamic") else doc.line(fld.split(".")[0])
        raise MapError(e.detail, source=src, line=line, field=e.field) from None
    return gm


def _parse_legend(doc: YamlDoc) -> dict[str, tuple[Cell, float]]:
    """The legend as {character: (kind, height)}; each entry is checked on its own line."""
    if "legend" not in doc:
        return {ch: (KINDS[kind], 0.0) for ch, kind in DEFAULT_LEGEND.items()}
    node = doc.nodes["legend"]
    if not isinstance(node, yaml.MappingNode) or not node.value:
        raise doc.error("legend", "must be a non-empty mapping of single characters to kinds")
    out: dict[str, tuple[Cell, float]] = {}
    for key_node, value_node in node.value:
        line = key_node.start_mark.line + 1
        ch = str(key_node.value) if isinstance(key_node, yaml.ScalarNode) else ""
        if len(ch) != 1 or not ch.isascii() or not ch.isprintable() or ch.isspace():
            raise doc.error(
                "legend",
                f"keys must be single printable ASCII characters (quote them), got {short_repr(ch)}",
                line,
            )
        if ch in out:
            raise doc.error("legend", f"character {ch!r} is defined twice", line)
        kind = doc.construct(value_node)
        if isinstance(kind, str) and kind in KINDS:
            out[ch] = (KINDS[kind], 0.0)
        elif kind == "step" or (isinstance(kind, dict) and set(kind) == {"step"} and kind["step"] is None):
            raise doc.error(
                "legend", f"step character {ch!r} needs a height in metres: write {{step: 0.15}}", line
            )
        elif isinstance(kind, dict) and set(kind) == {"step"}:
            h = read_float(
                kind["step"],
                lambda m, ch=ch, line=line: doc.error("legend", f"step height of {ch!r} {m}", line),
                positive=True,
            )
            out[ch] = (Cell.STEP, h)
        else:
            raise doc.error(
                "legend",
                f"{ch!r} must map to free, obstacle, unknown or {{step: HEIGHT_M}}, got {short_repr(kind)}",
                line,
            )
    return out


def _parse_grid(
    doc: YamlDoc, legend: dict[str, tuple[Cell, float]], limits: InputLimits | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Rows (top first) -> cells/heights in our frame (row 0 at the bottom)."""
    node = doc.nodes["grid"]
    rows, lines, cols = _grid_rows(doc, node)
    if not rows or not rows[0]:
        raise doc.error("grid", "is empty: give at least one row of cells")
    width = len(rows[0])
    too_big = check_size(width, len(rows), limits)
    if too_big:
        raise doc.error("grid", too_big)
    for i, row in enumerate(rows):
        if len(row) != width:
            raise doc.error(
                "grid", f"ragged rows: row {i + 1} has {len(row)} cells, the first row has {width}", lines[i]
            )
    kind_lut = np.full(256, _BAD, dtype=np.uint8)
    height_lut = np.zeros(256, dtype=np.float64)
    for ch, (kind, h) in legend.items():
        kind_lut[ord(ch)] = int(kind)
        height_lut[ord(ch)] = h
    joined = "".join(rows)
    if joined.isascii():
        raw = np.frombuffer(joined.encode("ascii"), dtype=np.uint8)
        bad = np.flatnonzero(kind_lut[raw] == _BAD)
        first_bad = int(bad[0]) if bad.size else None
    else:  # a non-ASCII character is never in the legend
        first_bad = next(i for i, c in enumerate(joined) if not c.isascii())
    if first_bad is not None:
        r, c = divmod(first_bad, width)
        raise doc.error(
            "grid",
            f"unknown character {joined[first_bad]!r} at row {r + 1}, column {cols[r] + c + 1} "
            f"(not in the legend: {''.join(legend)})",
            lines[r],
        )
    codes = raw.reshape(len(rows), width)
    cells = kind_lut[codes][::-1]
    heights = height_lut[codes][::-1]
    return np.ascontiguousarray(cells), np.ascontiguousarray(heights)


def _grid_rows(doc: YamlDoc, node: yaml.Node) -> tuple[list[str], list[int | None], list[int]]:
    """The grid's rows, the 1-based file line of each (None if unknown) and each row's starting column."""
    if isinstance(node, yaml.ScalarNode) and node.tag.endswith(":str"):
        if node.style == ">":
            raise doc.error(
                "grid", "a folded block (>) joins the rows: write the grid as a literal block (grid: |)"
            )
        rows = node.value.split("\n")
        if rows and rows[-1] == "":
            rows.pop()
        if node.style == "|":
            first = node.start_mark.line + 2
            lines: list[int | None] = [first + i for i in range(len(rows))]
            # Every row of a literal block has the block's indentation (more would be spaces in the row).
            text = source_line(doc.text, first)
            indent = len(text) - len(text.lstrip(" "))
            cols = [indent] * len(rows)
            return rows, lines, cols
        if len(rows) > 1 or " " in node.value:
            raise doc.error(
                "grid", "write the grid as a literal block (grid: |) or a list of strings, one per row"
            )
        return rows, [node.start_mark.line + 1], [node.start_mark.column + (1 if node.style else 0)]
    if isinstance(node, yaml.SequenceNode):
        rows, lines, cols = [], [], []
        for item in node.value:
            if not (isinstance(item, yaml.ScalarNode) and item.tag.endswith(":str")):
                raise MapError(
                    f"each row must be a string, got {short_repr(doc.construct(item))}",
                    source=doc.source,
                    line=item.start_mark.line + 1,
                    field="grid",
                )
            rows.append(item.value)
            lines.append(item.start_mark.line + 1)
            cols.append(item.start_mark.column + (1 if item.style else 0))
        return rows, lines, cols
    raise doc.error("grid", "must be text rows: a literal block (grid: |) or a list of strings")


def _parse_dynamic(doc: YamlDoc) -> tuple[list[DynamicObstacle], dict[str, int]]:
    """The `dynamic` list; returns the obstacles and the line of each item (for later range errors)."""
    if "dynamic" not in doc or doc.values["dynamic"] is None:
        return [], {}
    node, items = doc.nodes["dynamic"], doc.values["dynamic"]
    if not isinstance(items, list):
        raise doc.error("dynamic", "must be a list of {path, speed, radius, phase}")
    out, lines = [], {}
    for i, (item, item_node) in enumerate(zip(items, node.value)):
        where = f"dynamic[{i}]"
        line = item_node.start_mark.line + 1
        lines[where] = line

        def err(key: str, where=where, line=line):
            return lambda msg: MapError(msg, source=doc.source, line=line, field=f"{where}.{key}")

        if not isinstance(item, dict):
            raise MapError(
                "must be a mapping {path, speed, radius, phase}", source=doc.source, line=line, field=where
            )
        for key in item:
            if key not in DYNAMIC_KEYS:
                raise MapError(
                    f"unknown key {short_repr(key)} (known: {', '.join(DYNAMIC_KEYS)})",
                    source=doc.source,
                    line=line,
                    field=where,
                )
        for key in ("path", "speed", "radius"):
            if key not in item:
                raise MapError("missing required key", source=doc.source, line=line, field=f"{where}.{key}")
        path = item["path"]
        if not (isinstance(path, list) and all(isinstance(p, list) and len(p) == 2 for p in path)):
            raise err("path")(f"must be a list of [x, y] points in grid units, got {short_repr(path)}")
        pts = [(read_float(p[0], err("path")), read_float(p[1], err("path"))) for p in path]
        speed = read_float(item["speed"], err("speed"))
        radius = read_float(item["radius"], err("radius"))
        phase = item.get("phase")
        phase = None if phase is None else read_float(phase, err("phase"))
        out.append(DynamicObstacle(path=pts, speed=speed, radius=radius, phase=phase))
    return out, lines


# ================================================================================================ writing
def dumps(gm: GridMap) -> str:
    """The map as our YAML text (the map is validated first, so what is written loads back equal)."""
    gm.validate()
    off_step = ~gm.steps() & (gm.heights != 0)
    if off_step.any():
        y, x = (int(v) for v in np.argwhere(off_step)[0])
        raise MapError(
            f"cell ({x}, {y}) is not a step but has height {gm.heights[y, x]}: heights live on "
            "step cells only",
            field="heights",
        )
    step_heights = np.unique(gm.heights[gm.steps()])
    if step_heights.size > len(STEP_CHARS):
        raise MapError(
            f"{step_heights.size} distinct step heights; the format holds at most {len(STEP_CHARS)}",
            field="heights",
        )
    chars = np.zeros(256, dtype=np.uint8)  # kind -> character, for the non-step kinds
    chars[int(Cell.FREE)], chars[int(Cell.OBSTACLE)], chars[int(Cell.UNKNOWN)] = ord("."), ord("#"), ord("?")
    text = chars[gm.cells]
    step_char = {float(h): STEP_CHARS[i] for i, h in enumerate(step_heights)}
    if step_heights.size:
        st = gm.steps()
        idx = np.searchsorted(step_heights, gm.heights[st])
        text[st] = np.frombuffer(STEP_CHARS.encode(), dtype=np.uint8)[idx]
    rows = [bytes(r).decode("ascii") for r in text[::-1]]  # top row first

    ox, oy, oyaw = gm.origin
    out = [
        "# TrenchNav grid map: format in maps/README.md. Grid rows are TOP ROW FIRST (first row: y = "
        f"{gm.height - 1}).",
        f"name: {yaml_str(gm.name)}",
        f"resolution: {yaml_float(gm.resolution)}  # metres per cell",
        f"origin: [{yaml_float(ox)}, {yaml_float(oy)}, {yaml_float(oyaw)}]",
        f"start: [{gm.start[0]}, {gm.start[1]}]",
        f"goal: [{gm.goal[0]}, {gm.goal[1]}]",
        "legend:",
        '  ".": free',
        '  "#": obstacle',
        '  "?": unknown',
    ]
    for h, ch in step_char.items():
        out.append(f"  {yaml_str(ch)}: {{step: {yaml_float(h)}}}  # metres")
    out.append(f"grid: |  # {gm.width} x {gm.height}")
    out.extend("  " + r for r in rows)
    if not gm.dynamic:
        out.append("dynamic: []")
    else:
        out.append("dynamic:  # path in grid units, speed m/s, radius m")
        for d in gm.dynamic:
            pts = ", ".join(f"[{yaml_float(x)}, {yaml_float(y)}]" for x, y in d.path)
            item = f"  - {{path: [{pts}], speed: {yaml_float(d.speed)}, radius: {yaml_float(d.radius)}"
            if d.phase is not None:
                item += f", phase: {yaml_float(d.phase)}"
            out.append(item + "}")
    return "\n".join(out) + "\n"
