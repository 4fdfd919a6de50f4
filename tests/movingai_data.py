"""Where the MovingAI benchmark data lives: the repository's maps/movingai/ (or $TRENCHNAV_MOVINGAI), defined
once in app/paths.py. Missing data is an error, never a skip."""

from __future__ import annotations

from pathlib import Path

from app.paths import MOVINGAI_DIR as MOVINGAI
from app.paths import movingai_dir

__all__ = ["MOVINGAI", "maps_with_scen", "movingai_dir"]


def maps_with_scen() -> list[Path]:
    d = movingai_dir()
    return sorted(p for p in d.glob("*.map") if (d / (p.name + ".scen")).exists())
