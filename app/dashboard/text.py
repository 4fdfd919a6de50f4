"""Untrusted text into the dashboard's GUI, shown as text and never as markup.

viser renders markdown with raw HTML enabled (no sanitising: a ``<script>`` or an ``<iframe srcdoc=…>`` in a
markdown element runs in every tab) and `add_html` is raw HTML. Every string that comes from a file or a user
(map names, file names, error messages that echo input, parameter values, planner names from the registry)
goes through one of these helpers before it is put into markdown or HTML:

- `md_text(s)` for viser markdown: HTML-special characters become entities and every ASCII punctuation mark
  is backslash-escaped, so no tag, link, image, emphasis, code span, heading, list or table can come out of
  `s`; an empty comment before `.`, `:` and `@` stops GFM's bare-URL links (``www.x``, ``http://x``);
  newlines and other control characters become spaces, so `s` stays on its line.
- `html_text(s)` for HTML (`add_html`, table cells): `html.escape` with quotes.
- `plain_text(s)` for viser notifications, whose title and body the client renders as React text (checked in
  viser 1.1.1's MessageHandler.tsx: strings passed to Mantine's `notifications.show`), so they need no
  escaping — escaping them would show ``&lt;`` literally; control characters are still flattened.

`NAME_DISPLAY_CHARS` caps how much of a name is shown (the rest becomes "…").
"""

from __future__ import annotations

import html
import re
import string

#: How many characters of a map or file name the panels show (the full name stays in the map and its file).
NAME_DISPLAY_CHARS = 120
#: How many characters of one message (a notification or a status line) are shown.
MESSAGE_DISPLAY_CHARS = 1000

_ENTITIES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}
_MD_PUNCT = frozenset(string.punctuation) - set(_ENTITIES)
#: GFM (remark-gfm, as in viser) turns ``www.x``, ``http://x`` and ``a@b.c`` in plain text into links even when
#: their punctuation is backslash-escaped (it finds them in the parsed text). An empty HTML comment before
#: each ``.``, ``:`` and ``@`` splits the text there, so no such link can form; a comment shows nothing.
_NO_AUTOLINK = "<!---->"
_AUTOLINK_PUNCT = frozenset(".:@")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]+")


def _clip(s: str, limit: int | None) -> str:
    if limit is not None and len(s) > limit:
        return s[: max(limit - 1, 0)] + "…"
    return s


def plain_text(s: object, limit: int | None = MESSAGE_DISPLAY_CHARS) -> str:
    """`s` as one line of plain text: control characters (newlines included) become spaces; clipped."""
    return _clip(_CONTROL.sub(" ", str(s)), limit)


def md_text(s: object, limit: int | None = None) -> str:
    """`s` escaped for viser markdown, so that it renders as exactly its own characters, on one line."""
    t = plain_text(s, limit)
    lead = len(t) - len(t.lstrip(" "))
    out = ["&#32;"] * lead  # leading spaces as entities: four of them would start a code block
    for ch in t[lead:]:
        if ch in _ENTITIES:
            out.append(_ENTITIES[ch])
        elif ch in _AUTOLINK_PUNCT:
            out.append(_NO_AUTOLINK + "\\" + ch)
        elif ch in _MD_PUNCT:
            out.append("\\" + ch)
        else:
            out.append(ch)
    return "".join(out)


def clip_name(s: object) -> str:
    """A name as plain one-line text, clipped to `NAME_DISPLAY_CHARS` (escape it for where it goes)."""
    return plain_text(s, NAME_DISPLAY_CHARS)


def md_name(s: object) -> str:
    """A map, file or planner name for markdown: `md_text` clipped to `NAME_DISPLAY_CHARS`."""
    return md_text(s, NAME_DISPLAY_CHARS)


def html_text(s: object, limit: int | None = None) -> str:
    """`s` escaped for HTML text and attribute values."""
    return html.escape(_clip(str(s), limit), quote=True)


__all__ = [
    "MESSAGE_DISPLAY_CHARS",
    "NAME_DISPLAY_CHARS",
    "clip_name",
    "html_text",
    "md_name",
    "md_text",
    "plain_text",
]
