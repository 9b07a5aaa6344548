"""Fixtures of the catalog tests: fake plugins and small vendor files."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import _rotorbase_fake_plugin as fakeplug  # noqa: E402

from rotorbase.plugins import registry  # noqa: E402


@pytest.fixture()
def fake_plugins(monkeypatch):
    """The registry sees only the fake plugins (restored after the test)."""
    monkeypatch.setattr(registry, "_cache", None)
    monkeypatch.setattr(registry, "_skipped", [])
    fakeplug.install()
    return fakeplug


@pytest.fixture()
def motor_file(tmp_path) -> Path:
    p = tmp_path / "src" / "motor__tmotor.fake"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(fakeplug.MOTORS)
    return p
