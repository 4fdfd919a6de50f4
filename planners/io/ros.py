"""The ROS map_server format: a YAML file next to a PGM or PNG image (http://wiki.ros.org/map_server).

    image: map.pgm            # relative to the YAML's directory (or absolute)
    resolution: 0.05          # metres per pixel
    origin: [-10.0, -10.0, 0.0]   # pose [x, y, yaw] of the lower-left pixel's outer corner
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary             # optional: trinary (default), scale or raw
    start: [3, 4]             # optional, TrenchNav's own: cell [x, y] in our frame (y up)
    goal: [40, 12]            # optional, TrenchNav's own

Reading follows ROS 1 map_server's image_loader.cpp pixel by pixel:

1. colour average: the mean of the channels; in `trinary` mode (or with no alpha) the alpha channel is
   averaged in too, in `scale` mode it is left out (map_server's own quirk, kept).
2. ``if negate: avg = 255 - avg``.
3. `raw`: the occupancy value is the (truncated) average itself; 0..100 are occupancy percentages, anything
   else (255 in practice) is unknown (-1), as Nav2 documents.
4. otherwise p = (255 - avg) / 255: occupied (100) if p > occupied_thresh, free (0) if p < free_thresh,
   else unknown (-1) in `trinary` mode, or in `scale` mode for a fully transparent pixel; an opaque
   in-between pixel in `scale` mode gets 1 + 98 * (p - free_thresh) / (occupied_thresh - free_thresh).

Occupancy values become our cells the way costmap_2d's static layer reads them with its defaults
(``lethal_cost_threshold: 100``, ``trinary_costmap: true``): 100 -> OBSTACLE, -1 -> UNKNOWN, everything else
(0..99) -> FREE. The image's row 0 is the top, so image row r is our y = height-1-r.

Deviations, documented: palette images are read by colour (map_server reads the palette *index*); an RGB
image without alpha counts as opaque (map_server reads its blue channel as alpha in `scale` mode); 16-bit and
other exotic image modes are rejected.

Writing (`save_ros`) produces what map_saver does: trinary values 0 (occupied), 254 (free) and 205 (unknown),
with ``negate: 0, occupied_thresh: 0.65, free_thresh: 0.196``, which read back to exactly the same cells.
STEP cells are written as occupied (ROS has no steps) and dynamic obstacles are not written.
"""

from __future__ import annotations

import io
import os
import re
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np

from planners.grid import Cell, GridMap, MapError
from planners.limits import InputLimits, check_size
from planners.text import one_line, short_repr

from ._common import (
    MAX_FILE_BYTES,
    YamlDoc,
    first_last_free,
    read_cell,
    read_float,
    read_origin,
    write_atomic,
    yaml_float,
    yaml_str,
)

MODES = ("trinary", "scale", "raw")
REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
#: map_saver's values, and the ones `save_ros` writes.
OCCUPIED_PIXEL, FREE_PIXEL, UNKNOWN_PIXEL = 0, 254, 205
SAVER_OCCUPIED_THRESH, SAVER_FREE_THRESH = 0.65, 0.196


#: `open_image(image) -> (bytes, name)`: the image's bytes and the name errors give it. Raises MapError.
ImageOpener = Callable[[str], tuple[bytes, str]]


def disk_opener(base_dir: Path, max_bytes: int = MAX_FILE_BYTES) -> ImageOpener:
    """Open `image:` as a file relative to `base_dir` (or absolute): the CLI reading the operator's own files."""

    def open_image(image: str) -> tuple[bytes, str]:
        img_path = Path(image) if os.path.isabs(image) else base_dir / image
        if not img_path.is_file():
            raise MapError(
                f"image file {short_repr(str(img_path), 200)} not found (it is relative to the YAML's directory)",
                field="image",
            )
        try:
            size = img_path.stat().st_size
            if size > max_bytes:
                raise MapError(
                    f"image file of {size} bytes exceeds the limit of {max_bytes} bytes", field="image"
                )
            return img_path.read_bytes(), str(img_path)
        except OSError as e:
            raise MapError(
                f"cannot read image {short_repr(str(img_path), 200)}: {e.strerror}", field="image"
            ) from None

    return open_image


def parse(
    doc: YamlDoc,
    base_dir: Path | None,
    default_name: str,
    *,
    max_bytes: int = MAX_FILE_BYTES,
    limits: InputLimits | None = None,
    open_image: ImageOpener | None = None,
) -> GridMap:
    """Build a validated GridMap from a parsed map_server YAML (a mapping with an `image` key).

    The image is read through `open_image` (`planners.io.archive` keeps it inside a zip), else from disk
    relative to `base_dir` (`disk_opener`)."""
    src = doc.source
    for key in REQUIRED:
        doc.require(
            key, "a ROS map_server YAML needs image, resolution, origin, negate, occupied_thresh, free_thresh"
        )

    def err(key: str):
        return lambda msg: doc.error(key, msg)

    image = doc.values["image"]
    if not isinstance(image, str) or not image:
        raise doc.error("image", f"must be an image file name, got {short_repr(image)}")
    resolution = read_float(doc.values["resolution"], err("resolution"), positive=True)
    origin = read_origin(doc.values["origin"], err("origin"))
    negate = doc.values["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise doc.error("negate", f"must be 0 or 1, got {short_repr(negate)}")
    occ_th = read_float(doc.values["occupied_thresh"], err("occupied_thresh"), lo=0.0, hi=1.0)
    free_th = read_float(doc.values["free_thresh"], err("free_thresh"), lo=0.0, hi=1.0)
    if free_th > occ_th:
        raise doc.error("free_thresh", f"must not exceed occupied_thresh ({occ_th}), got {free_th}")
    mode = doc.values.get("mode", "trinary")
    if mode not in MODES:
        raise doc.error("mode", f"must be one of {', '.join(MODES)}, got {short_repr(mode)}")
    name = doc.values.get("name", default_name)
    if not isinstance(name, str):
        raise doc.error("name", f"must be text, got {short_repr(name)}")

    if open_image is None:
        if base_dir is None:
            raise doc.error(
                "image",
                f"a ROS map YAML refers to the image file {short_repr(image)}, which cannot be resolved "
                "from an in-memory upload: upload a .zip holding the YAML and its image",
            )
        open_image = disk_opener(base_dir, max_bytes)
    try:
        data, img_name = open_image(image)
    except MapError as e:
        raise doc.error("image", e.detail) from None
    occupancy = read_occupancy(
        data,
        mode=mode,
        negate=bool(negate),
        occupied_thresh=occ_th,
        free_thresh=free_th,
        max_bytes=max_bytes,
        source=src,
        line=doc.line("image"),
        name=img_name,
        limits=limits,
    )
    cells = occupancy_to_cells(occupancy)[::-1]  # image row 0 is the top
    del occupancy
    cells = np.ascontiguousarray(cells)
    start, goal = first_last_free(cells, src)
    if "start" in doc:
        start = read_cell(doc.values["start"], err("start"))
    if "goal" in doc:
        goal = read_cell(doc.values["goal"], err("goal"))
    gm = GridMap(cells=cells, resolution=resolution, start=start, goal=goal, name=name, origin=origin)
    try:
        gm.validate()
    except MapError as e:
        raise MapError(e.detail, source=src, line=doc.line(e.field or ""), field=e.field) from None
    return gm


def image_header_size(data: bytes) -> tuple[int, int, int] | None:
    """(width, height, bands) from a PNG's IHDR or a PNM's (P1-P6) header, read by hand, so that the cell and
    memory limits are checked before Pillow looks at the image (and before its own decompression-bomb
    check). None for other formats (Pillow reads their header; its bomb check is then caught)."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 26 and data[12:16] == b"IHDR":
        w, h = struct.unpack(">II", data[16:24])
        bands = {0: 1, 2: 3, 3: 3, 4: 2, 6: 4}.get(data[25], 4)
        return w, h, bands
    m = _PNM_HEAD.match(data[:4096])
    if m:
        kind = m.group(1)[1:2]
        bands = 3 if kind in b"36" else 1
        return int(m.group(2)), int(m.group(3)), bands
    return None


_PNM_HEAD = re.compile(rb"\A(P[1-6])(?:\s+|#[^\n]*\n)+([0-9]{1,12})(?:\s+|#[^\n]*\n)+([0-9]{1,12})")


def read_occupancy(
    img: bytes | Path,
    *,
    mode: str,
    negate: bool,
    occupied_thresh: float,
    free_thresh: float,
    max_bytes: int = MAX_FILE_BYTES,
    source: str = "",
    line: int | None = None,
    name: str | None = None,
    limits: InputLimits | None = None,
) -> np.ndarray:
    """map_server's occupancy values (int16: -1 unknown, 0..100) of an image, in IMAGE row order (top first).

    Steps 1-4 of the module docstring, vectorised over the whole image. `img` is the image's bytes (or a
    path); `name` is what errors call it. The size is checked against `limits` before decoding, and every
    decoding failure is a one-line MapError."""
    from PIL import Image

    if isinstance(img, Path | str):
        name = name or str(img)
        img = disk_opener(Path("."), max_bytes)(str(img))[0]
    shown = short_repr(name or "image", 200)

    def fail(msg: str) -> MapError:
        return MapError(msg, source=source, line=line, field="image")

    if len(img) > max_bytes:
        raise fail(f"image {shown} of {len(img)} bytes exceeds the limit of {max_bytes} bytes")
    head = image_header_size(img)
    if head is not None:
        too_big = check_size(head[0], head[1], limits, image_bands=head[2])
        if too_big:
            raise fail(f"image {shown}: {too_big}")
    try:
        im = Image.open(io.BytesIO(img))  # lazy: reads the header only
    except Image.DecompressionBombError as e:
        raise fail(f"image {shown}: {e}") from None
    except (
        Exception
    ) as e:  # Pillow raises many kinds for a bad header (OSError, ValueError, SyntaxError, ...)
        raise fail(f"cannot read image {shown}: {one_line(str(e))[:160]}") from None
    with im:
        w, h = im.size
        too_big = check_size(w, h, limits, image_bands=len(im.getbands()))
        if too_big:
            raise fail(f"image {shown}: {too_big}")
        try:
            im.load()
            if im.mode == "1":
                im = im.convert("L")
            elif im.mode == "P":
                im = im.convert("RGBA" if "transparency" in im.info else "RGB")
            elif im.mode == "LA":  # SDL_image, which map_server uses, expands grey+alpha to RGBA
                im = im.convert("RGBA")
            if im.mode not in ("L", "RGB", "RGBA"):
                raise fail(f"unsupported image mode {im.mode!r} (use 8-bit grey, RGB or RGBA)")
            a = np.asarray(im, dtype=np.float64)
        except MapError:
            raise
        except Exception as e:  # truncated or corrupt pixel data
            raise fail(f"cannot read image {shown}: {one_line(str(e))[:160]}") from None
    has_alpha = a.ndim == 3 and a.shape[2] == 4
    if a.ndim == 2:
        avg = a
        alpha = np.full(a.shape, 255.0)
    else:
        n = a.shape[2]
        avg_channels = n if (mode == "trinary" or not has_alpha) else n - 1
        avg = a[:, :, :avg_channels].sum(axis=2) / avg_channels
        alpha = a[:, :, n - 1] if has_alpha else np.full(avg.shape, 255.0)
    if negate:
        avg = 255.0 - avg
    if mode == "raw":
        value = np.trunc(avg).astype(np.int16)
        return np.where((value >= 0) & (value <= 100), value, -1).astype(np.int16)
    p = (255.0 - avg) / 255.0
    occ = np.full(p.shape, -1, dtype=np.int16)
    occ[p > occupied_thresh] = 100
    occ[p < free_thresh] = 0
    if mode == "scale":
        mid = (p <= occupied_thresh) & (p >= free_thresh) & (alpha >= 1.0)
        if occupied_thresh > free_thresh:
            ratio = (p[mid] - free_thresh) / (occupied_thresh - free_thresh)
            occ[mid] = (1 + 98 * ratio).astype(np.int16)
        else:
            occ[mid] = 1
    return occ


def occupancy_to_cells(occ: np.ndarray) -> np.ndarray:
    """Occupancy values -> our cells, as costmap_2d's static layer with its defaults: 100 obstacle, -1 unknown,
    anything else free."""
    cells = np.full(occ.shape, np.uint8(Cell.FREE), dtype=np.uint8)
    cells[occ >= 100] = Cell.OBSTACLE
    cells[occ == -1] = Cell.UNKNOWN
    return cells


# ================================================================================================ writing
def cells_to_pixels(gm: GridMap) -> np.ndarray:
    """Our cells -> map_saver trinary pixels, in IMAGE row order (top first). Steps are occupied."""
    px = np.full(gm.cells.shape, FREE_PIXEL, dtype=np.uint8)
    px[(gm.cells == Cell.OBSTACLE) | (gm.cells == Cell.STEP)] = OCCUPIED_PIXEL
    px[gm.cells == Cell.UNKNOWN] = UNKNOWN_PIXEL
    return np.ascontiguousarray(px[::-1])


def save_ros(gm: GridMap, yaml_path: str | os.PathLike, image_format: str = "pgm") -> Path:
    """Write `gm` as a map_server YAML plus an image (`<yaml stem>.pgm` or `.png`) beside it, atomically.

    Returns the image path. Reading the pair back gives the same cells, except that steps become obstacles."""
    from PIL import Image

    if image_format not in ("pgm", "png"):
        raise MapError(f"must be 'pgm' or 'png', got {image_format!r}", field="image_format")
    gm.validate()
    yaml_path = Path(yaml_path)
    img_path = yaml_path.with_name(yaml_path.stem + "." + image_format)
    buf = io.BytesIO()
    Image.fromarray(cells_to_pixels(gm), mode="L").save(buf, format="PPM" if image_format == "pgm" else "PNG")
    ox, oy, oyaw = gm.origin
    text = (
        "\n".join(
            [
                f"image: {yaml_str(img_path.name)}",
                f"resolution: {yaml_float(gm.resolution)}",
                f"origin: [{yaml_float(ox)}, {yaml_float(oy)}, {yaml_float(oyaw)}]",
                "negate: 0",
                f"occupied_thresh: {yaml_float(SAVER_OCCUPIED_THRESH)}",
                f"free_thresh: {yaml_float(SAVER_FREE_THRESH)}",
                "mode: trinary",
                "# TrenchNav extras (ignored by ROS): cells [x, y] with y up",
                f"name: {yaml_str(gm.name)}",
                f"start: [{gm.start[0]}, {gm.start[1]}]",
                f"goal: [{gm.goal[0]}, {gm.goal[1]}]",
            ]
        )
        + "\n"
    )
    write_atomic(img_path, buf.getvalue())
    write_atomic(yaml_path, text.encode("utf-8"))
    return img_path
