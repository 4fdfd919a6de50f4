"""Parameters as small dataclasses: one place for each value, its range, unit and source.

Every tunable is declared with `param(...)`, which stores the range, unit, source and help text in the
dataclass field's metadata. The CLI's ``--set key=value``, the benchmarks and the dashboard's sliders are all
generated from this metadata, so a parameter lives in exactly one place.

    @dataclass(frozen=True)
    class MyConfig:
        gain: float = param(1.0, lo=0.0, hi=10.0, unit="grid units", source="our choice: ...", help="...")
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields
from typing import Any, get_type_hints

from .text import one_line, short_repr


class ParamError(ValueError):
    """A one-line error naming the parameter (the field)."""

    def __init__(self, key: str, message: str):
        self.key = key
        shown = key if isinstance(key, str) and len(key) <= 64 and key.isprintable() else short_repr(key, 64)
        super().__init__(one_line(f"{shown}: {message}"))


@dataclass(frozen=True)
class ParamSpec:
    name: str
    type: type
    default: Any
    lo: float | None
    hi: float | None
    unit: str
    source: str
    help: str
    choices: tuple[Any, ...] | None
    step: float | None


def param(
    default: Any,
    *,
    lo: float | None = None,
    hi: float | None = None,
    unit: str = "",
    source: str = "",
    help: str = "",
    choices: tuple[Any, ...] | None = None,
    step: float | None = None,
) -> Any:
    """Declare a dataclass field with its range (inclusive), unit, source and help text."""
    return dataclasses.field(
        default=default,
        metadata={
            "lo": lo,
            "hi": hi,
            "unit": unit,
            "source": source,
            "help": help,
            "choices": choices,
            "step": step,
        },
    )


def specs(cfg_or_cls: Any) -> list[ParamSpec]:
    cls = cfg_or_cls if isinstance(cfg_or_cls, type) else type(cfg_or_cls)
    hints = get_type_hints(cls)
    out = []
    for f in fields(cls):
        m = f.metadata
        out.append(
            ParamSpec(
                name=f.name,
                type=hints[f.name],
                default=f.default,
                lo=m.get("lo"),
                hi=m.get("hi"),
                unit=m.get("unit", ""),
                source=m.get("source", ""),
                help=m.get("help", ""),
                choices=m.get("choices"),
                step=m.get("step"),
            )
        )
    return out


def _coerce(spec: ParamSpec, value: Any) -> Any:
    t = spec.type
    key = spec.name
    if t is bool:
        if isinstance(value, bool):
            return value
        s = str(value).strip().lower()
        if s in ("1", "true", "yes", "on"):
            return True
        if s in ("0", "false", "no", "off"):
            return False
        raise ParamError(key, f"expected true or false, got {short_repr(value)}")
    if t is int:
        if isinstance(value, bool):
            raise ParamError(key, f"expected an integer, got {short_repr(value)}")
        try:
            f = float(value)
        except (TypeError, ValueError):
            raise ParamError(key, f"expected an integer, got {short_repr(value)}") from None
        if not math.isfinite(f) or f != int(f):
            raise ParamError(key, f"expected an integer, got {short_repr(value)}")
        return int(f)
    if t is float:
        if isinstance(value, bool):
            raise ParamError(key, f"expected a number, got {short_repr(value)}")
        try:
            f = float(value)
        except (TypeError, ValueError):
            raise ParamError(key, f"expected a number, got {short_repr(value)}") from None
        if math.isnan(f):
            raise ParamError(key, "is NaN; expected a number")
        if math.isinf(f):
            raise ParamError(key, f"must be finite, got {short_repr(value)}")
        return f
    if t is str:
        return str(value)
    raise ParamError(key, f"unsupported parameter type {t}")


def check_value(spec: ParamSpec, value: Any) -> Any:
    """Coerce and range-check one value; raise `ParamError` naming the key."""
    v = _coerce(spec, value)
    if spec.choices is not None and v not in spec.choices:
        raise ParamError(
            spec.name, f"must be one of {', '.join(map(str, spec.choices))}; got {short_repr(v)}"
        )
    unit = f" {spec.unit}" if spec.unit else ""
    if spec.lo is not None and v < spec.lo:
        raise ParamError(spec.name, f"must be >= {spec.lo}{unit}, got {v}")
    if spec.hi is not None and v > spec.hi:
        raise ParamError(spec.name, f"must be <= {spec.hi}{unit}, got {v}")
    return v


def validate(cfg: Any) -> Any:
    """Check every field of a config instance against its spec; returns cfg."""
    for s in specs(cfg):
        check_value(s, getattr(cfg, s.name))
    return cfg


def with_overrides(cfg: Any, overrides: dict[str, Any]) -> Any:
    """A copy of `cfg` with `overrides` applied. Unknown keys and out-of-range values raise `ParamError`."""
    by_name = {s.name: s for s in specs(cfg)}
    changes = {}
    for k, v in overrides.items():
        if k not in by_name:
            known = ", ".join(sorted(by_name)) if by_name else "none (this has no parameters)"
            raise ParamError(k, f"unknown parameter; known: {known}")
        changes[k] = check_value(by_name[k], v)
    return validate(dataclasses.replace(cfg, **changes))


def parse_assignments(items: list[str] | None) -> dict[str, str]:
    """Parse ``["k=v", ...]`` (the CLI's ``--set``) into a dict; a malformed item raises `ParamError`."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise ParamError(item, "expected KEY=VALUE")
        k, v = item.split("=", 1)
        k = k.strip()
        if not k:
            raise ParamError(item, "expected KEY=VALUE")
        out[k] = v.strip()
    return out


def as_dict(cfg: Any) -> dict[str, Any]:
    return {f.name: getattr(cfg, f.name) for f in fields(cfg)}
