"""Map files in and out: TrenchNav YAML, MovingAI `.map`/`.scen` and ROS map_server YAML + PGM/PNG.

    gm = load_map("maps/map1.yaml")          # any supported format, picked by extension or content
    gm = loads_map(uploaded_bytes, "x.map")  # the same from memory (ROS maps need their image: not here)
    save_map(gm, "out.yaml")                 # our YAML, written atomically
    save_ros(gm, "out.yaml", "png")          # map_server YAML + image

Format detection: a `.map` extension, or text whose first line is ``type <name>``, is MovingAI; otherwise the
text is YAML and must be a mapping with a `grid` key (ours, `yaml_format`) or an `image` key (ROS, `ros`).
Every importer converts into our frame (x right, y up) and ends with ``GridMap.validate``. Errors are
`planners.grid.MapError` with the file, the line when known, and the field. The limits of
`planners.limits.InputLimits` (`limits=` overrides them) are checked before any work: files bigger than
`max_file_bytes` are rejected before they are read, maps of more than `max_cells` cells (or an estimated
`max_memory_bytes`) before their cells are built, from the `.map` header, the YAML rows or the image header.
YAML is read by `planners.safe_yaml.HardenedLoader` (no anchors or aliases, nesting at most
`max_yaml_depth`). `parse_upload` reads an upload, a `.zip` included (`archive`). See maps/README.md.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from planners.grid import GridMap, MapError
from planners.limits import LIMITS, InputLimits

from . import movingai, ros, yaml_format
from ._common import MAX_FILE_BYTES, YamlDoc, read_limited, remove_stale_temps, write_atomic
from .archive import is_zip, load_archive
from .movingai import MapWarning, Scenario, load_movingai, load_scen
from .ros import save_ros

__all__ = [
    "LIMITS",
    "MAX_FILE_BYTES",
    "InputLimits",
    "MapWarning",
    "Scenario",
    "dumps_yaml",
    "load_map",
    "load_movingai",
    "load_scen",
    "loads_map",
    "parse_upload",
    "remove_stale_temps",
    "save_map",
    "save_ros",
    "write_atomic",
]

_MOVINGAI_HEAD = re.compile(rb"\A(?:\xef\xbb\xbf)?\s*type[ \t]+\S")
_IMAGE_EXT = (".pgm", ".png", ".ppm", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff")


def load_map(
    path: str | os.PathLike, *, max_bytes: int | None = None, limits: InputLimits | None = None
) -> GridMap:
    """Load a map file of any supported format (module docstring) into a validated GridMap."""
    lim = limits or LIMITS
    max_bytes = lim.max_file_bytes if max_bytes is None else max_bytes
    path = Path(path)
    data = read_limited(path, max_bytes)
    gm = _load(data, str(path), path.name, max_bytes, lim, ros.disk_opener(path.parent, max_bytes))
    if _is_movingai(data, path.name):
        gm = movingai.with_scen_endpoints(gm, path)
    return gm.validate(source=str(path))


def loads_map(
    data: str | bytes,
    name: str,
    *,
    max_bytes: int | None = None,
    limits: InputLimits | None = None,
    open_image: ros.ImageOpener | None = None,
) -> GridMap:
    """Like `load_map`, from memory; `name` (a file name) is the error source and hints the format.

    A ROS map_server YAML needs `open_image` (see `archive`) to reach its image; without it, a clear
    MapError."""
    lim = limits or LIMITS
    max_bytes = lim.max_file_bytes if max_bytes is None else max_bytes
    raw = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    if len(raw) > max_bytes:
        raise MapError(
            f"data of {len(raw)} bytes exceeds the limit of {max_bytes} bytes", source=name, field="file"
        )
    return _load(raw, name, name, max_bytes, lim, open_image).validate(source=name)


def parse_upload(filename: str, content: bytes, *, limits: InputLimits | None = None) -> GridMap:
    """An uploaded file: a `.zip` (one map, and a ROS map's image: `archive.load_archive`) or one map file
    (`loads_map`). Every refusal is a one-line MapError naming the file and, where it applies, the limit."""
    if filename.lower().endswith(".zip") or is_zip(content):
        return load_archive(content, filename, load_one=loads_map, limits=limits)
    return loads_map(content, filename, limits=limits)


def save_map(gm: GridMap, path: str | os.PathLike) -> None:
    """Write `gm` as our YAML, atomically (temporary file in the same directory, then os.replace)."""
    write_atomic(path, dumps_yaml(gm).encode("utf-8"))


def dumps_yaml(gm: GridMap) -> str:
    """`gm` as our YAML text (see `yaml_format`)."""
    return yaml_format.dumps(gm)


def _is_movingai(data: bytes, name: str) -> bool:
    return name.lower().endswith(".map") or bool(_MOVINGAI_HEAD.match(data[:256]))


def _load(
    data: bytes,
    source: str,
    name: str,
    max_bytes: int,
    limits: InputLimits,
    open_image: ros.ImageOpener | None,
) -> GridMap:
    lower = name.lower()
    stem = Path(name).stem
    if lower.endswith(_IMAGE_EXT):
        raise MapError(
            "this is an image: load the ROS map_server YAML that names it", source=source, field="file"
        )
    if lower.endswith(".scen"):
        raise MapError(
            "this is a MovingAI scenario file: load the .map it refers to", source=source, field="file"
        )
    if _is_movingai(data, name):
        return movingai.parse_map(data, source, stem, limits)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise MapError(f"not UTF-8 text (byte {e.start})", source=source, line=line, field="file") from None
    doc = YamlDoc(text, source, limits)
    if "grid" in doc:
        return yaml_format.parse(doc, stem, limits)
    if "image" in doc:
        return ros.parse(doc, None, stem, max_bytes=max_bytes, limits=limits, open_image=open_image)
    raise MapError(
        "not a map: expected a `grid` key (TrenchNav YAML, maps/README.md) or an `image` key "
        "(ROS map_server YAML)",
        source=source,
        line=1,
        field="grid",
    )
