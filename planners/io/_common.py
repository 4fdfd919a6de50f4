"""Helpers shared by the map formats: a YAML mapping that remembers line numbers, checked value readers,
float formatting that YAML reads back exactly, and atomic file writes.

Every reader raises `planners.grid.MapError` naming the source, the 1-based line (when known) and the field.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import re
import secrets
import stat
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from planners.grid import MapError
from planners.limits import LIMITS, InputLimits
from planners.safe_yaml import HardenedLoader, YamlInputError, compose, short_repr

#: Files larger than this are rejected before they are read (`InputLimits.max_file_bytes`, maps/README.md).
MAX_FILE_BYTES = LIMITS.max_file_bytes


class YamlDoc:
    """A YAML document whose top level is a mapping; keeps each value, its node and its 1-based line.

    Lines come from the nodes' marks (``yaml`` compose step), so errors can point at the offending key.
    Duplicate top-level keys are an error (PyYAML would silently keep the last one). Parsed with
    `planners.safe_yaml.HardenedLoader`: anchors, aliases and deep nesting are refused before anything is
    built."""

    def __init__(self, text: str, source: str, limits: InputLimits | None = None):
        self.source = source
        self.text = text
        self.values: dict[str, Any] = {}
        self.nodes: dict[str, yaml.Node] = {}
        self.lines: dict[str, int] = {}
        loader = HardenedLoader(text, max_depth=(limits or LIMITS).max_yaml_depth)
        try:
            root = compose(loader)
            if root is None:
                raise MapError("the file is empty", source=source)
            if not isinstance(root, yaml.MappingNode):
                raise MapError(
                    "expected a YAML mapping of keys (name, resolution, grid, ...)",
                    source=source,
                    line=root.start_mark.line + 1,
                )
            for key_node, value_node in root.value:
                line = key_node.start_mark.line + 1
                if not isinstance(key_node, yaml.ScalarNode):
                    raise MapError("keys must be plain names", source=source, line=line)
                key = str(key_node.value)
                if len(key) > 64:
                    raise MapError(f"unknown key {short_repr(key)}", source=source, line=line)
                if key in self.values:
                    raise MapError(
                        f"duplicate key (first on line {self.lines[key]})",
                        source=source,
                        line=line,
                        field=key,
                    )
                self.nodes[key] = value_node
                self.lines[key] = line
                self.values[key] = loader.construct_object(value_node, deep=True)
        except YamlInputError as e:
            raise MapError(e.detail, source=source, line=e.line) from None
        except yaml.YAMLError as e:  # from constructing a value (e.g. an unknown tag)
            mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
            problem = getattr(e, "problem", None) or str(e).splitlines()[0]
            raise MapError(
                f"invalid YAML: {problem}", source=source, line=mark.line + 1 if mark is not None else None
            ) from None
        finally:
            loader.dispose()

    def __contains__(self, key: str) -> bool:
        return key in self.values

    def construct(self, node: yaml.Node) -> Any:
        """The Python value of a sub-node (safe types only; the node was checked by the hardened loader)."""
        return yaml.constructor.SafeConstructor().construct_object(node, deep=True)

    def line(self, key: str) -> int | None:
        return self.lines.get(key)

    def error(self, key: str, message: str, line: int | None = None) -> MapError:
        return MapError(
            message, source=self.source, line=line if line is not None else self.lines.get(key), field=key
        )

    def require(self, key: str, what: str) -> Any:
        if key not in self.values:
            raise MapError(f"missing required key ({what})", source=self.source, field=key)
        return self.values[key]


def source_line(text: str, line: int) -> str:
    """The 1-based `line` of `text` (empty if out of range)."""
    lines = text.splitlines()
    return lines[line - 1] if 1 <= line <= len(lines) else ""


# ------------------------------------------------------------------------------------------ value readers
def is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def read_float(
    v: Any, err: Any, *, positive: bool = False, lo: float | None = None, hi: float | None = None
) -> float:
    """`v` as a finite float; `err(message)` builds the MapError."""
    if not is_number(v):
        raise err(f"must be a number, got {short_repr(v)}")
    f = float(v)
    if not math.isfinite(f):
        raise err(f"must be a finite number, got {f}")
    if positive and not f > 0:
        raise err(f"must be > 0, got {f}")
    if (lo is not None and f < lo) or (hi is not None and f > hi):
        raise err(f"must be in [{lo}, {hi}], got {f}")
    return f


def read_cell(v: Any, err: Any) -> tuple[int, int]:
    """`v` as a cell [x, y] of two integers."""
    if not (
        isinstance(v, list | tuple)
        and len(v) == 2
        and all(isinstance(c, int) and not isinstance(c, bool) for c in v)
    ):
        raise err(f"must be a cell [x, y] of two integers, got {short_repr(v)}")
    return int(v[0]), int(v[1])


def read_origin(v: Any, err: Any) -> tuple[float, float, float]:
    """`v` as [x, y] or [x, y, yaw] finite numbers (metres, metres, radians)."""
    if not (isinstance(v, list | tuple) and len(v) in (2, 3) and all(is_number(c) for c in v)):
        raise err(f"must be [x, y] or [x, y, yaw] numbers, got {short_repr(v)}")
    vals = [float(c) for c in v] + ([0.0] if len(v) == 2 else [])
    if not all(math.isfinite(c) for c in vals):
        raise err(f"must be finite numbers, got {short_repr(v)}")
    return vals[0], vals[1], vals[2]


# ------------------------------------------------------------------------------------------ writing
def yaml_float(x: float) -> str:
    """A float as YAML text that reads back to exactly the same float.

    Python's repr is the shortest exact form; YAML 1.1 (PyYAML) only reads exponents with a dot in the
    mantissa, so ``1e-05`` becomes ``1.0e-05``."""
    r = repr(float(x))
    if "e" in r and "." not in r:
        r = r.replace("e", ".0e")
    return r


def yaml_str(s: str) -> str:
    """A string as a double-quoted YAML scalar (PyYAML's own emitter, so every character round-trips)."""
    return yaml.safe_dump(s, allow_unicode=True, default_style='"', width=1 << 30).rstrip("\n")


#: The temporary files `write_atomic` makes: ``.NAME.XXXXXXXX.tmp`` beside the target (8 random characters).
#: A process killed between writing and renaming leaves one behind; `remove_stale_temps` cleans them up.
TEMP_PATTERN = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")


def write_atomic(path: str | os.PathLike, data: bytes | str) -> None:
    """Write `data` to `path` atomically: a temporary file in the same directory, fsync, then os.replace.

    A failure at any point leaves the previous file untouched and no temporary file behind. The new file
    keeps the permission bits of the regular file it replaces; a new file gets 0666 minus the umask (as
    `open` would make it, so usually 0644), not the 0600 of `tempfile.mkstemp`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode("utf-8")
    try:
        old = os.lstat(path)
        keep_mode = stat.S_IMODE(old.st_mode) if stat.S_ISREG(old.st_mode) else None
    except FileNotFoundError:
        keep_mode = None
    fd, tmp = _open_temp(path)
    try:
        if keep_mode is not None:
            os.fchmod(fd, keep_mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _open_temp(path: Path) -> tuple[int, str]:
    """Create ``.NAME.XXXXXXXX.tmp`` beside `path` exclusively, mode 0666 minus the umask."""
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    for _ in range(100):
        tmp = str(path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp")
        try:
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no free temporary file name", str(path.parent))


def remove_stale_temps(directory: str | os.PathLike, older_than_s: float) -> list[Path]:
    """Delete `write_atomic`'s leftover temporary files in `directory` (not below it) that are older than
    `older_than_s` seconds. Only regular files whose name matches `TEMP_PATTERN` are touched; symbolic links
    are never followed or removed. Returns the removed paths."""
    removed: list[Path] = []
    now = time.time()
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for e in entries:
        if not TEMP_PATTERN.match(e.name):
            continue
        try:
            if not e.is_file(follow_symlinks=False):
                continue
            if now - e.stat(follow_symlinks=False).st_mtime < older_than_s:
                continue
            os.unlink(e.path)
        except OSError:
            continue
        removed.append(Path(e.path))
    return removed


def first_last_free(cells: np.ndarray, source: str) -> tuple[tuple[int, int], tuple[int, int]]:
    """The first and last FREE cells in (y, x) order in our frame: bottom-left-most and top-right-most rows."""
    ys, xs = np.nonzero(cells == 0)
    if ys.size == 0:
        raise MapError("the map has no free cell for a start and a goal", source=source, field="grid")
    return (int(xs[0]), int(ys[0])), (int(xs[-1]), int(ys[-1]))


def read_limited(path: Path, max_bytes: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of `path`; files bigger than `max_bytes` are rejected before reading."""
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise MapError("is not a file", source=str(path), field="file")
    except OSError as e:
        raise MapError(f"cannot read: {e.strerror}", source=str(path), field="file") from None
    if size > max_bytes:
        raise MapError(
            f"file of {size} bytes exceeds the limit of {max_bytes} bytes", source=str(path), field="file"
        )
    return path.read_bytes()
