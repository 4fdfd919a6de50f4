"""TrenchNav's data files, installed with the package (pyproject.toml: [tool.setuptools.package-data]).

- ``robot.yaml``: the one source of the robot's dimensions (`planners.crossing.geometry.load_geometry`);
- ``trenchnav_robot.urdf``: the URDF generated from it (``python -m planners.crossing.urdf``), drawn by the
  dashboard.

They are found with `importlib.resources`, so an installed (non-editable) package finds them as well as a
checkout does.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

ROBOT_YAML_NAME = "robot.yaml"
URDF_NAME = "trenchnav_robot.urdf"


def asset_path(name: str) -> Path:
    """The file `name` of this package as a filesystem path (the package is installed as plain files)."""
    return Path(str(files(__name__).joinpath(name)))
