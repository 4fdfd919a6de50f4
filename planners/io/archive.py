"""A map uploaded as a `.zip`: one map file (`.yaml`, `.yml` or `.map`) and, for a ROS map, the image its
`image:` names. Read in memory: nothing is unpacked to disk.

Limits (`planners.limits.InputLimits`), each refused with one line naming the limit and the value:

- the sum of the members' declared sizes, and separately the bytes actually read (a header can lie:
  members are read in chunks with a counter that stops at the limit), are at most `max_unpacked_bytes`;
- a `.map` member's header is read first and its size checked (`max_cells`, `max_memory_bytes`) before the
  rest is unpacked; an image's header is checked before it is decoded (`planners.io.ros`).

A ROS YAML's `image:` is resolved relative to the YAML's directory *inside the archive*. An absolute path, or
one that leaves the archive (``../``), is refused before anything is opened, with the same message whether
or not such a file exists anywhere; errors name archive members, never a path on the server.
"""

from __future__ import annotations

import io
import posixpath
import re
import zipfile
from collections.abc import Callable

from planners.grid import GridMap, MapError
from planners.limits import LIMITS, InputLimits
from planners.text import one_line, short_repr

from . import movingai

MAP_SUFFIXES = (".yaml", ".yml", ".map")
CHUNK = 64 * 1024
_DRIVE = re.compile(r"\A[A-Za-z]:")


def is_zip(content: bytes) -> bool:
    """True when `content` starts like a zip archive (a local file header or an empty archive's end record)."""
    return content[:4] in (b"PK\x03\x04", b"PK\x05\x06")


def load_archive(
    content: bytes, name: str, *, load_one: Callable[..., GridMap], limits: InputLimits | None = None
) -> GridMap:
    """The validated GridMap of a zip holding exactly one map file (module docstring). `load_one` reads that
    file: `planners.io.loads_map` (given by `planners.io.parse_upload`, so this module needs no import of the
    package that imports it)."""
    lim = limits or LIMITS

    def fail(msg: str) -> MapError:
        return MapError(msg, source=name, field="file")

    try:
        zf = zipfile.ZipFile(io.BytesIO(content))
    except Exception as e:  # BadZipFile, but also ValueError/OSError/EOFError from a damaged directory
        raise fail(f"not a zip archive ({type(e).__name__}: {one_line(str(e))[:120]})") from None
    with zf:
        infos = [i for i in zf.infolist() if not i.is_dir()]
        declared = sum(max(0, i.file_size) for i in infos)
        if declared > lim.max_unpacked_bytes:
            raise fail(
                f"unpacks to {declared} bytes (declared), over the limit of {lim.max_unpacked_bytes} bytes"
            )
        maps = [i for i in infos if i.filename.lower().endswith(MAP_SUFFIXES)]
        if len(maps) != 1:
            raise fail(f"must hold exactly one .yaml, .yml or .map file, found {len(maps)}")
        for i in infos:  # nothing is unpacked to disk, but a member named to escape is refused all the same
            ref = i.filename.replace("\\", "/")
            if ref.startswith("/") or _DRIVE.match(ref) or ".." in ref.split("/"):
                raise fail(f"unsafe path in the archive: {short_repr(i.filename)}")
        members = {posixpath.normpath(i.filename): i for i in infos}
        read_so_far = [0]

        def read(info: zipfile.ZipInfo, check_prefix=None) -> bytes:
            """The member's bytes, read in chunks; the running total over all members stays within the limit.
            `check_prefix(first_chunk)` may refuse the member before the rest is unpacked."""
            member = short_repr(info.filename, 120)
            buf = bytearray()
            try:
                with zf.open(info) as f:
                    while True:
                        chunk = f.read(CHUNK)
                        if not chunk:
                            break
                        read_so_far[0] += len(chunk)
                        if read_so_far[0] > lim.max_unpacked_bytes:
                            raise fail(
                                f"unpacks to more than {lim.max_unpacked_bytes} bytes (the limit) while "
                                f"reading member {member}, whose header declares {info.file_size} bytes"
                            )
                        if check_prefix is not None and not buf:
                            check_prefix(chunk)
                        buf += chunk
            except MapError:
                raise
            except Exception as e:  # BadZipFile (bad CRC, lying sizes), zlib.error, encrypted, EOFError, ...
                raise fail(
                    f"member {member} is damaged ({type(e).__name__}: {one_line(str(e))[:120]})"
                ) from None
            return bytes(buf)

        map_info = maps[0]
        map_name = posixpath.normpath(map_info.filename)
        source = f"{name}/{map_name}"
        check = None
        if map_name.lower().endswith(".map"):

            def check(prefix: bytes) -> None:
                movingai.parse_header(prefix, source, lim)

        data = read(map_info, check)

        def open_image(image: str) -> tuple[bytes, str]:
            ref = image.replace("\\", "/")
            joined = posixpath.normpath(posixpath.join(posixpath.dirname(map_name), ref))
            escapes = (
                ref.startswith("/")
                or _DRIVE.match(ref) is not None
                or joined == ".."
                or joined.startswith("../")
            )
            if escapes:
                raise MapError(
                    f"{short_repr(image)} leaves the archive: the image must be a member of {name}, "
                    f"named relative to {map_name}",
                    field="image",
                )
            info = members.get(joined)
            if info is None:
                raise MapError(
                    f"{short_repr(image)} is not in the archive (no member {short_repr(joined)})",
                    field="image",
                )
            return read(info), f"{name}/{joined}"

        return load_one(data, source, limits=lim, open_image=open_image)
