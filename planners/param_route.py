"""One parameter route: every user override becomes a config object here.

`apply_overrides(groups, overrides)` is the one function that turns ``{group: {key: value}}`` into
``{group: config}``: it parses and range-checks each value (`params.with_overrides`, whose dataclasses also
run their own ``__post_init__`` rules), then checks the cross-field rules of a planner group at once, the way
the planner itself does when it is built (e.g. the improved A*'s ``open_threshold <= sparse_threshold``,
`GridPlanner.check`). Every refusal is one `ParamError` line naming ``group.key``. Callers: ``trenchnav
plan --set`` (via `split_assignments`), the dashboard's `AppState.set_param` and parameter import
(`app/dashboard/state.py`), so the CLI and the dashboard refuse the same thing with the same words.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .params import ParamError, with_overrides
from .registry import planner_info, planner_names


def _in_group(group: str, e: ParamError) -> ParamError:
    """`e` with its key prefixed by the group (``group.key: message``)."""
    out = ParamError(f"{group}.{e.key}", str(e))
    out.args = (f"{group}.{e}",)  # exactly the field's own line, prefixed
    return out


def check_cross_fields(group: str, cfg: Any) -> Any:
    """Check `cfg`'s rules between fields now: a registered global planner's config by building the planner
    (its `check`); the other groups check theirs when their dataclass is built. Raises `ParamError` naming
    the field (without the group); returns `cfg`."""
    if group in planner_names():
        info = planner_info(group)
        if isinstance(cfg, info.config_cls):
            info.factory(cfg)
    return cfg


def apply_overrides(
    groups: Mapping[str, type | Any],
    overrides: Mapping[str, Mapping[str, Any]],
    *,
    qualify: bool = True,
) -> dict[str, Any]:
    """``{group: config}`` for every group of `groups` (a config class, whose defaults are used, or a config
    instance to start from), with ``overrides[group]`` applied and its cross-field rules checked. An unknown
    group, an unknown key, a bad value or a broken rule raises one `ParamError` line ``group.key: ...``
    (``key: ...`` with ``qualify=False``, for the flat keys of `planners.dwa.config.split_overrides`, whose
    every key belongs to exactly one group)."""
    for g in overrides:
        if g not in groups:
            known = ", ".join(groups) if groups else "none"
            raise ParamError(str(g), f"unknown parameter group; known: {known}")
    out: dict[str, Any] = {}
    for g, base in groups.items():
        ov = dict(overrides.get(g) or {})
        try:
            if isinstance(base, type):
                cfg = with_overrides(base(), ov)
            else:  # an instance was checked when it was built
                cfg = with_overrides(base, ov) if ov else base
            out[g] = check_cross_fields(g, cfg)
        except ParamError as e:
            if not qualify:
                raise
            raise _in_group(g, e) from None
    return out


def split_assignments(
    assignments: Mapping[str, Any], groups: Mapping[str, Any], default_group: str
) -> dict[str, dict[str, Any]]:
    """The CLI's flat ``--set`` dict split by group: ``group.key`` goes to `group` when it is one of
    `groups`, any other key to `default_group`."""
    out: dict[str, dict[str, Any]] = {}
    for k, v in assignments.items():
        g, dot, rest = k.partition(".")
        if dot and g in groups and rest:
            out.setdefault(g, {})[rest] = v
        else:
            out.setdefault(default_group, {})[k] = v
    return out
