"""Where the MovingAI benchmark data lives: ../shared/data/movingai beside the repository (CI lays shared/
there too). Missing data is an error, never a skip."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MOVINGAI = Path(os.environ.get("TRENCHNAV_MOVINGAI", ROOT.parent / "shared" / "data" / "movingai"))


def movingai_dir() -> Path:
    if not MOVINGAI.is_dir():
        raise FileNotFoundError(
            f"MovingAI data not found at {MOVINGAI}: put shared/ beside the repository or set TRENCHNAV_MOVINGAI"
        )
    return MOVINGAI


def maps_with_scen() -> list[Path]:
    d = movingai_dir()
    return sorted(p for p in d.glob("*.map") if (d / (p.name + ".scen")).exists())
