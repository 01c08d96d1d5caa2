"""Data files shipped with `shared.maps` (a package so that wheels include them as package data).

``zywiec_airspace.geojson``: an illustrative no-fly zone above the city of Żywiec (0-1200 m AMSL),
used by ``stratos-gcs demo``. It is not an official airspace structure.
"""

from importlib.resources import files
from pathlib import Path


def data_path(name: str) -> Path:
    """Filesystem path of a shipped data file, e.g. ``data_path("zywiec_airspace.geojson")``."""
    return Path(str(files(__name__) / name))
