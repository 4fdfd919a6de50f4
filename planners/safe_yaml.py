"""The one YAML loader for files users give us (maps, ROS map YAML, parameter files), and `short_repr`.

PyYAML's `safe_load` is safe from code execution but not from hostile sizes: a 406-byte "billion laughs"
file (nested anchors and aliases) builds a structure whose repr is gigabytes, and YAML nested a few hundred
levels deep overflows Python's recursion. `HardenedLoader` refuses, while composing and before anything is
constructed:

- anchors and aliases (``&x`` / ``*x``): they have no legitimate use in a map or parameter file;
- collections nested deeper than `InputLimits.max_yaml_depth` (32).

It also reads YAML 1.2 floats (``5e-2``, ``1.0e5``: an exponent without a dot or without a sign), which YAML
1.1 (PyYAML) would read as strings. Scanning and parsing use libyaml when it is there (C speed); composing is
PyYAML's own Python composer, with the checks above.

Every refusal is a `YamlInputError` with a one-line message and the 1-based line; the map and parameter
readers turn it into their own one-line errors.
"""

from __future__ import annotations

import re
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.events import AliasEvent, CollectionStartEvent, ScalarEvent
from yaml.resolver import Resolver

from .limits import LIMITS
from .text import one_line, short_repr

__all__ = ["HardenedLoader", "YamlInputError", "compose", "load", "short_repr"]

ANCHOR_MESSAGE = "YAML anchors and aliases (&x / *x) are not allowed"


class YamlInputError(ValueError):
    """A one-line refusal of YAML input, with the 1-based `line` (or None)."""

    def __init__(self, message: str, line: int | None = None):
        self.detail = one_line(message)
        self.line = line
        super().__init__(self.detail + (f", line {line}" if line is not None else ""))


# ------------------------------------------------------------------------------------------ the loader
class _Resolver(Resolver):
    """PyYAML's resolver (YAML 1.1) plus YAML 1.2 floats with an exponent: 5e-2, 1.0e5, .5E3."""


_Resolver.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9][0-9_]*)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

try:  # libyaml's scanner and parser when present
    from yaml._yaml import CParser as _Parser  # type: ignore[attr-defined]

    _C = True
except ImportError:  # pragma: no cover - PyYAML without libyaml
    from yaml.parser import Parser as _Parser  # type: ignore[assignment]

    _C = False


class _HardenedComposer(Composer):
    max_depth: int = LIMITS.max_yaml_depth

    def compose_node(self, parent, index):  # type: ignore[override]
        event = self.peek_event()
        line = event.start_mark.line + 1 if event.start_mark is not None else None
        if isinstance(event, AliasEvent) or (
            isinstance(event, ScalarEvent | CollectionStartEvent) and event.anchor is not None
        ):
            raise YamlInputError(ANCHOR_MESSAGE, line)
        if isinstance(event, CollectionStartEvent):
            self._depth = getattr(self, "_depth", 0) + 1
            try:
                if self._depth > self.max_depth:
                    raise YamlInputError(
                        f"YAML nested more than {self.max_depth} levels deep (the limit)", line
                    )
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1
        return super().compose_node(parent, index)


if _C:

    class HardenedLoader(_HardenedComposer, _Parser, SafeConstructor, _Resolver):  # type: ignore[misc]
        """A SafeLoader that refuses anchors, aliases and deep nesting while composing (module docstring)."""

        def __init__(self, stream, max_depth: int | None = None):
            _Parser.__init__(self, stream)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            _Resolver.__init__(self)
            self.max_depth = LIMITS.max_yaml_depth if max_depth is None else int(max_depth)
            self._depth = 0

else:  # pragma: no cover
    from yaml.reader import Reader
    from yaml.scanner import Scanner

    class HardenedLoader(Reader, Scanner, _Parser, _HardenedComposer, SafeConstructor, _Resolver):  # type: ignore[no-redef]
        def __init__(self, stream, max_depth: int | None = None):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            _Parser.__init__(self)
            Composer.__init__(self)
            SafeConstructor.__init__(self)
            _Resolver.__init__(self)
            self.max_depth = LIMITS.max_yaml_depth if max_depth is None else int(max_depth)
            self._depth = 0


def yaml_error(e: yaml.YAMLError) -> YamlInputError:
    """A PyYAML error as one line with its line number."""
    mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
    problem = getattr(e, "problem", None) or (str(e).splitlines() or [type(e).__name__])[0]
    return YamlInputError(f"invalid YAML: {problem}", mark.line + 1 if mark is not None else None)


def compose(loader: HardenedLoader) -> yaml.Node | None:
    """The loader's single document node; every failure is a `YamlInputError`."""
    try:
        return loader.get_single_node()
    except YamlInputError:
        raise
    except yaml.YAMLError as e:
        raise yaml_error(e) from None
    except RecursionError:  # cannot happen below max_depth; kept as a one-line error all the same
        raise YamlInputError("YAML nested too deeply") from None


def load(text: str | bytes, max_depth: int | None = None) -> Any:
    """Like `yaml.safe_load`, with the refusals of the module docstring (raises `YamlInputError`)."""
    loader = HardenedLoader(text, max_depth=max_depth)
    try:
        node = compose(loader)
        if node is None:
            return None
        try:
            return loader.construct_document(node)
        except yaml.YAMLError as e:
            raise yaml_error(e) from None
    finally:
        loader.dispose()
