"""Where the real test data lives (`../shared/data` next to the checkout, or $STRATOS_DATA_DIR)."""

from __future__ import annotations

import os
from pathlib import Path

_REPO_ROOT = Path(__file__).resolve().parent.parent


def shared_data_dir() -> Path:
    """The folder holding real data (``srtm/N49E019.hgt``); may not exist on a user's machine."""
    env = os.environ.get("STRATOS_DATA_DIR")
    return Path(env) if env else _REPO_ROOT.parent / "shared" / "data"


def srtm_dir() -> Path:
    """The SRTM tile folder: $STRATOS_SRTM_DIR, else ``shared_data_dir()/srtm``."""
    env = os.environ.get("STRATOS_SRTM_DIR")
    return Path(env) if env else shared_data_dir() / "srtm"
