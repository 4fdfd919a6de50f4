"""The limits every map and parameter file is checked against before any work: one definition, shared by the
CLI's loaders (`planners.io.load_map`), in-memory loads (`loads_map`), the dashboard's *Upload map* and
*Import params* (`planners.io.archive.parse_upload`) and `GridMap.validate`. Documented in maps/README.md.

This module imports nothing from the rest of `planners`, so `planners.grid` and `planners.io` can both use
it. Each refusal is one line that names the limit and the value (see `planners.io`).
"""

from __future__ import annotations

from dataclasses import dataclass

from .params import param
from .text import MESSAGE_CHARS

MIB = 1024 * 1024


@dataclass(frozen=True)
class InputLimits:
    """What a map or parameter file may ask for. Defaults admit a 2000 x 2000 site map (4 M cells) in every
    format, with margin, and refuse a 4096 x 4000 map that a 22 kB zip can declare."""

    max_file_bytes: int = param(
        64 * MIB,
        lo=1,
        hi=1 << 40,
        unit="bytes",
        source="our choice: a 2048 x 2048 map is at most ~13 MB in any supported format (RGB PPM); "
        "64 MiB leaves room for comments and uncompressed images",
        help="largest map file read from disk (checked with stat, before reading)",
    )
    max_unpacked_bytes: int = param(
        16 * MIB,
        lo=1,
        hi=1 << 40,
        unit="bytes",
        source="our choice: covers every member a 2048 x 2048 map needs (RGB PPM 12.6 MB, YAML or "
        ".map 4.3 MB); a zip's declared sizes and the bytes actually read are both held to it",
        help="largest total a .zip upload may unpack to",
    )
    max_cells: int = param(
        2048 * 2048,
        lo=1,
        hi=1 << 32,
        unit="cells",
        source="issue 11: operators upload 2000 x 2000 site maps (0.05 m, 100 m x 100 m); 2048 x 2048 is "
        "the next power of two. Checked from the .map header, the YAML rows or the image header",
        help="largest map, width x height",
    )
    max_memory_bytes: int = param(
        512 * MIB,
        lo=1,
        hi=1 << 44,
        unit="bytes",
        source="our choice: the estimated peak of loading a 2048 x 2048 RGBA image (~270 MB, "
        "`memory_estimate`) with margin, on a 2-core server shared by several users",
        help="largest estimated memory one map load may take",
    )
    max_yaml_depth: int = param(
        32,
        lo=2,
        hi=1000,
        unit="levels",
        source="our choice: our maps nest 4 levels (dynamic -> item -> path -> point), parameter files 2; "
        "deeper YAML is refused before Python's recursion limit is near",
        help="deepest nesting of YAML collections",
    )
    message_chars: int = param(
        MESSAGE_CHARS,
        lo=16,
        hi=10_000,
        unit="characters",
        source="our choice: one notification line",
        help="longest echo of an input value in an error message (`short_repr`)",
    )


#: The limits in force. Every loader takes ``limits=`` to override them for one call.
LIMITS = InputLimits()

#: Bytes a loaded `GridMap` holds per cell: `cells` (uint8) + `heights` (float64).
GRIDMAP_BYTES_PER_CELL = 9
#: Working bytes per pixel of `planners.io.ros.read_occupancy` beyond the decoded image (float64 mean,
#: alpha and p arrays, int16 occupancy, three boolean masks, the uint8 cells).
IMAGE_WORK_BYTES_PER_PIXEL = 8 + 8 + 8 + 2 + 3 + 1
#: Working bytes per cell of the text readers (the row strings and their joined copy, the codes, the
#: look-up results) beyond the GridMap.
TEXT_WORK_BYTES_PER_CELL = 4


def memory_estimate(cells: int, *, image_bands: int = 0) -> int:
    """The estimated peak memory (bytes) of loading a map of `cells` cells; an image with `image_bands`
    channels is decoded once (uint8) and converted to float64 once (see `IMAGE_WORK_BYTES_PER_PIXEL`)."""
    if image_bands:
        per = GRIDMAP_BYTES_PER_CELL + image_bands * (1 + 8) + IMAGE_WORK_BYTES_PER_PIXEL
    else:
        per = GRIDMAP_BYTES_PER_CELL + TEXT_WORK_BYTES_PER_CELL
    return cells * per


def check_size(
    width: int, height: int, limits: InputLimits | None = None, *, image_bands: int = 0
) -> str | None:
    """None if a `width` x `height` map is within the cell and memory limits, else the one-line reason."""
    lim = limits or LIMITS
    cells = int(width) * int(height)
    if cells > lim.max_cells:
        return f"map of {width}x{height} = {cells} cells exceeds the limit of {lim.max_cells} cells"
    mem = memory_estimate(cells, image_bands=image_bands)
    if mem > lim.max_memory_bytes:
        return (
            f"loading a map of {width}x{height} cells would take about {mem // MIB} MiB, over the limit "
            f"of {lim.max_memory_bytes // MIB} MiB"
        )
    return None
