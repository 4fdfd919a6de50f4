"""A corpus of hostile map and parameter files (issue 11), built in code: each entry is a file a user could
upload or pass to the CLI, and the word its one-line refusal must contain (the field, the limit or the file).

- `MAP_FILES`: single files (`planners.io.load_map` / `loads_map`, *Upload map*, ``trenchnav plan FILE``);
- `ZIP_FILES`: ``.zip`` uploads (`app.dashboard.state.parse_map`, *Upload map*);
- `PARAM_FILES`: parameter files (*Import params*).
"""

from __future__ import annotations

import io
import struct
import zipfile
import zlib
from dataclasses import dataclass

from PIL import Image


@dataclass(frozen=True)
class Hostile:
    name: str  # the file name (its extension picks the format)
    data: bytes
    needle: str  # the refusal names this (a field, a limit or a word of the reason)


# ------------------------------------------------------------------------------------------ YAML
def laughs(levels: int = 9, key: str = "resolution") -> bytes:
    """The "billion laughs": 9 levels of 9 aliases each (~406 bytes, 9^9 'lol's when expanded)."""
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    names = "abcdefghijklmnopqrstuvwxyz"
    for i in range(1, levels):
        prev, cur = names[i - 1], names[i]
        lines.append(f"{cur}: &{cur} [{','.join(['*' + prev] * 9)}]")
    lines.append(f"{key}: *{names[levels - 1]}")
    return ("\n".join(lines) + "\n").encode()


TINY_HEAD = 'name: t\nresolution: 1.0\nstart: [0, 0]\ngoal: [2, 0]\nlegend: {".": free, "#": obstacle}\n'


def deep(depth: int, key: str = "origin") -> bytes:
    return (
        TINY_HEAD.replace("resolution: 1.0\n", "")
        + f"resolution: 1.0\n{key}: "
        + "[" * depth
        + "]" * depth
        + "\ngrid: |\n  ...\n"
    ).encode()


def block_deep(depth: int) -> bytes:
    """Nesting in block style: a list of lists, one level per line."""
    lines = [TINY_HEAD.rstrip("\n"), "grid: |", "  ...", "dynamic:"]
    for i in range(depth):
        lines.append("  " * (i + 1) + "-")
    lines[-1] += " 1"
    return ("\n".join(lines) + "\n").encode()


ANCHORED = (
    TINY_HEAD.replace("start: [0, 0]", "start: &s [0, 0]").replace("goal: [2, 0]", "goal: *s")
    + "grid: |\n  ...\n"
).encode()


# ------------------------------------------------------------------------------------------ MovingAI
def movingai(width: int, height: int, rows: bool = True) -> bytes:
    head = f"type octile\nheight {height}\nwidth {width}\nmap\n".encode()
    return head + ((b"." * width + b"\n") * height if rows else b"")


# ------------------------------------------------------------------------------------------ images
def png_header(width: int, height: int) -> bytes:
    """A PNG signature and IHDR chunk (correct CRC) claiming width x height grey pixels, then IEND."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body))
            + kind
            + body
            + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
        )

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IEND", b"")


def bmp_header(width: int, height: int) -> bytes:
    """A real 4x4 BMP whose header is patched to claim width x height (Pillow's decompression-bomb check)."""
    buf = io.BytesIO()
    Image.new("L", (4, 4), 254).save(buf, format="BMP")
    b = bytearray(buf.getvalue())
    b[18:22] = struct.pack("<i", width)
    b[22:26] = struct.pack("<i", height)
    return bytes(b)


def pgm(width: int, height: int, maxval: int = 255, body: bytes | None = None) -> bytes:
    head = f"P5\n{width} {height}\n{maxval}\n".encode()
    return head + (body if body is not None else bytes([254]) * (width * height))


def truncated_png(size: int = 64) -> bytes:
    buf = io.BytesIO()
    Image.effect_noise((size, size), 60).save(buf, format="PNG")  # noise: does not compress to nothing
    data = buf.getvalue()
    return data[: len(data) // 2]


def ros_yaml(image: str) -> bytes:
    return (
        f"image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    ).encode()


# ------------------------------------------------------------------------------------------ zips
def make_zip(members: dict[str, bytes], compression: int = zipfile.ZIP_DEFLATED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def lying_zip(declared: int) -> bytes:
    """A zip of one `.map` whose local and central headers both claim `declared` unpacked bytes."""
    data = bytearray(make_zip({"m.map": movingai(64, 64)}))
    for sig, off in ((b"PK\x03\x04", 22), (b"PK\x01\x02", 24)):
        i = data.find(sig)
        data[i + off : i + off + 4] = struct.pack("<I", declared)
    return bytes(data)


def ros_zip(image_name: str, image: bytes, ref: str | None = None) -> bytes:
    return make_zip({"site.yaml": ros_yaml(ref or image_name), image_name: image})


#: The 22 kB zip of issue 11: a 4096 x 4000 MovingAI map.
def big_map_zip() -> bytes:
    return make_zip({"big.map": movingai(4096, 4000)})


def map_files() -> list[Hostile]:
    return [
        Hostile("laughs.yaml", laughs(), "anchors and aliases"),
        Hostile("laughs-grid.yaml", laughs(key="grid"), "anchors and aliases"),
        Hostile("anchors.yaml", ANCHORED, "anchors and aliases"),
        Hostile("deep-flow.yaml", deep(500), "nested more than"),
        Hostile("deep-flow-999.yaml", deep(999), "nested more than"),
        Hostile("deep-block.yaml", block_deep(300), "nested more than"),
        Hostile("huge-header.map", movingai(100_000, 100_000, rows=False), "height"),
        Hostile("huge-width.map", movingai(10**15, 1, rows=False), "height"),
        Hostile("4096x4000.map", movingai(4096, 4000), "limit of"),
        Hostile(
            "long-value.yaml",
            TINY_HEAD.replace("name: t", "name: [" + "1, " * 200_000 + "1]").encode() + b"grid: |\n  ...\n",
            "name",
        ),
        Hostile("node-row.yaml", TINY_HEAD.encode() + b"grid:\n  - [1, 2, 3]\n", "grid"),
    ]


def zip_files() -> list[Hostile]:
    noise = truncated_png()
    return [
        Hostile("big.zip", big_map_zip(), "limit of"),
        Hostile(
            "bomb.zip",
            make_zip({"m.map": movingai(64, 64), "zeros.bin": bytes(40 * 1024 * 1024)}),
            "declared",
        ),
        Hostile("lying-small.zip", lying_zip(10), "damaged"),
        Hostile("lying-big.zip", lying_zip(2**31), "declared"),
        Hostile("laughs.zip", make_zip({"laughs.yaml": laughs()}), "anchors and aliases"),
        Hostile("pgm-huge.zip", ros_zip("site.pgm", pgm(100_000, 100_000, body=b"")), "limit of"),
        Hostile("png-huge.zip", ros_zip("site.png", png_header(100_000, 100_000)), "limit of"),
        Hostile("png-20k.zip", ros_zip("site.png", png_header(20_000, 20_000)), "limit of"),
        Hostile("bmp-huge.zip", ros_zip("site.bmp", bmp_header(30_000, 30_000)), "image"),
        Hostile("pgm-maxval0.zip", ros_zip("site.pgm", pgm(8, 8, maxval=0)), "image"),
        Hostile("pgm-maxval70000.zip", ros_zip("site.pgm", pgm(8, 8, maxval=70000)), "image"),
        Hostile("pgm-short.zip", ros_zip("site.pgm", pgm(64, 64, body=b"\xfe" * 100)), "image"),
        Hostile("png-truncated.zip", ros_zip("site.png", noise), "image"),
        Hostile("escape-abs.zip", ros_zip("site.pgm", pgm(8, 8), ref="/etc/hostname"), "leaves the archive"),
        Hostile(
            "escape-up.zip",
            ros_zip("site.pgm", pgm(8, 8), ref="../../../../etc/hostname"),
            "leaves the archive",
        ),
        Hostile(
            "escape-win.zip",
            ros_zip("site.pgm", pgm(8, 8), ref="C:\\\\Windows\\\\x.png"),
            "leaves the archive",
        ),
        Hostile("missing-member.zip", ros_zip("site.pgm", pgm(8, 8), ref="other.pgm"), "not in the archive"),
        Hostile("not-a-zip.zip", b"PK\x03\x04" + b"\x00" * 100, "zip"),
    ]


def param_files() -> list[Hostile]:
    return [
        Hostile("laughs.yaml", laughs(key="dwa"), "anchors and aliases"),
        Hostile("anchor.yaml", b"dwa: &d {v_max: 1}\nimproved: *d\n", "anchors and aliases"),
        Hostile("deep.yaml", b"dwa: " + b"[" * 600 + b"]" * 600 + b"\n", "nested more than"),
        Hostile("long.yaml", b"dwa: {dt: [" + b"1, " * 200_000 + b"1]}\n", "dt"),
    ]
