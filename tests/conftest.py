"""Shared fixtures.

Tests that read the third-party reference data in ``../shared/data`` (next to the
repository, or wherever ``ROTORBASE_SHARED_DATA`` points) use the ``shared_data``
fixture and are skipped, with the reason, when it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def shared_data_dir() -> Path | None:
    env = os.environ.get("ROTORBASE_SHARED_DATA")
    candidates = [Path(env)] if env else []
    candidates.append(REPO.parent / "shared" / "data")
    for c in candidates:
        if c.is_dir() and (c / "README.md").exists():
            return c
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = shared_data_dir()
    if d is None:
        pytest.skip("third-party reference data (../shared/data or $ROTORBASE_SHARED_DATA) is not available")
    return d


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture()
def catalog_dir(tmp_path, monkeypatch) -> Path:
    """An empty catalog directory, also set as the default through the environment."""
    d = tmp_path / "catalog"
    monkeypatch.setenv("ROTORBASE_CATALOG", str(d))
    return d
