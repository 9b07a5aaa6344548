"""Where things live: the user's catalog directory and the shared reference data."""

from __future__ import annotations

import os
from pathlib import Path

CATALOG_ENV = "ROTORBASE_CATALOG"


def default_catalog_dir() -> Path:
    """The catalog directory: ``$ROTORBASE_CATALOG`` or the per-user data directory."""
    env = os.environ.get(CATALOG_ENV)
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_data_dir("rotorbase", appauthor=False)) / "catalog"
