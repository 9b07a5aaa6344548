"""Faults: a real SIGKILL mid-ingest, concurrent writers, plugins that raise, hang or die."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from rotorbase.catalog import Catalog
from rotorbase.errors import PluginWarning
from rotorbase.plugins import registry
from rotorbase.plugins.base import ReadResult, VendorPlugin

from . import fuzzcases as fc

REPO = Path(__file__).resolve().parents[2]

# The child ingests and says when it starts, so that the kill lands inside the ingest.
CHILD = textwrap.dedent(
    """
    import sys
    from rotorbase.catalog import Catalog
    cat = Catalog.open(sys.argv[1], include_bundled=False)
    print("start", flush=True)
    cat.ingest(sys.argv[2:], plugin="csv")
    print("done", flush=True)
    """
)


def _spawn(catalog: Path, *files: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", CHILD, str(catalog), *map(str, files)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _state(cat: Catalog) -> pd.DataFrame:
    return cat.table("motor").sort_values(["source_file", "vendor", "model"], kind="stable").reset_index(drop=True)


@pytest.mark.slow
def test_sigkill_mid_ingest_leaves_the_previous_catalog_intact(tmp_path):
    """SIGKILL a process ingesting 60,000 parts at random moments (several times)."""
    cat = fc.seeded_catalog(tmp_path)
    big = fc.write_synthetic_motors(tmp_path / "src" / "big.csv", 60_000, seed=1)
    before = _state(cat)
    rng = random.Random(4)
    kills = 0
    for attempt in range(4):
        proc = _spawn(cat.root, big)
        assert proc.stdout.readline().strip() == "start", proc.stderr.read()
        time.sleep(rng.uniform(0.0, 1.5))  # the ingest itself takes about 1-3 s here
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.communicate(timeout=60)  # waits, and closes the pipes
        reopened = Catalog.open(cat.root, include_bundled=False)
        now = _state(reopened)
        if proc.returncode == -signal.SIGKILL and len(now) == len(before):
            pd.testing.assert_frame_equal(now, before)  # killed before the swap: nothing changed
        else:  # the swap of CURRENT happened before the kill: the whole file is in, or nothing
            assert len(now) == len(before) + 60_000
            pd.testing.assert_frame_equal(now[now["source_file"] == "seed.csv"].reset_index(drop=True),
                                          before[before["source_file"] == "seed.csv"].reset_index(drop=True))
            before = now
    assert kills >= 2, "the ingest finished before most kills: make the file bigger"
    # the debris of killed writers does not stop the next writer, who cleans it up
    report = Catalog.open(cat.root, include_bundled=False).ingest([big], plugin="csv")
    assert report.accepted == 60_000
    assert len(_state(cat)) == 3 + 60_000
    staging = cat.root / "staging"
    assert not staging.exists() or not [p for p in staging.iterdir() if p.is_dir()]


@pytest.mark.slow
def test_two_processes_ingesting_at_once_lose_nothing(tmp_path):
    cat = fc.seeded_catalog(tmp_path)
    a = fc.write_synthetic_motors(tmp_path / "src" / "a.csv", 20_000, seed=2, vendors=7)
    b = fc.write_synthetic_motors(tmp_path / "src" / "b.csv", 15_000, seed=3, vendors=5)
    procs = [_spawn(cat.root, a), _spawn(cat.root, b)]
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0 and "done" in out, err
    got = _state(cat)
    counts = got["source_file"].value_counts().to_dict()
    assert counts == {"seed.csv": 3, "a.csv": 20_000, "b.csv": 15_000}


# ---------------------------------------------------------------- misbehaving plugins
class _Base(VendorPlugin):
    version = "0.1"
    description = "a misbehaving plugin for the hardening tests"
    kinds = ("motor",)


class RaisingPlugin(_Base):
    name = "raises"
    patterns = ("*.raise",)

    def read(self, path, vendor=None):
        raise ZeroDivisionError("the plugin divided by zero")


class HangingPlugin(_Base):
    name = "hangs"
    patterns = ("*.hang",)

    def read(self, path, vendor=None):
        time.sleep(3600)


class DyingPlugin(_Base):
    name = "dies"
    patterns = ("*.die",)

    def read(self, path, vendor=None):
        os._exit(3)  # takes its process down with it


class GarbagePlugin(_Base):
    name = "garbage"
    patterns = ("*.garbage",)

    def read(self, path, vendor=None):
        return ReadResult(tables={"motor": "not a frame", "warp_core": pd.DataFrame({"x": [1]})},
                          issues=["not an issue"], notes=[object()])


@pytest.fixture()
def misbehaving(monkeypatch):
    real = dict(registry.plugins())
    monkeypatch.setattr(registry, "_cache", {
        **real,
        **{p.name: registry.PluginInfo(p.name, p, "rotorbase-hardening-tests", "0", f"tests:{type(p).__name__}")
           for p in (RaisingPlugin(), HangingPlugin(), DyingPlugin(), GarbagePlugin())},
    })


def test_a_raising_or_garbage_plugin_is_isolated_and_the_other_files_go_on(tmp_path, misbehaving):
    cat = fc.seeded_catalog(tmp_path)
    src = tmp_path / "mixed"
    fc.write_synthetic_motors(src / "good.csv", 10, seed=5)
    (src / "x.raise").write_text("whatever")
    (src / "x.garbage").write_text("whatever")
    with pytest.warns(PluginWarning, match="divided by zero"):
        report = cat.ingest([src])
    status = {Path(f.path).name: f for f in report.files}
    assert status["good.csv"].status == "ingested" and status["good.csv"].accepted == 10
    assert status["x.raise"].status == "failed" and "ZeroDivisionError" in status["x.raise"].error
    assert status["x.garbage"].status == "ingested" and status["x.garbage"].accepted == 0
    assert any("not a DataFrame" in n for n in status["x.garbage"].notes)
    assert len(_state(cat)) == 3 + 10


@pytest.mark.slow
def test_a_hanging_or_dying_plugin_is_stopped_by_the_timeout(tmp_path, misbehaving):
    """Only with ``timeout`` (``catalog ingest --timeout S``) is read() run in a child process."""
    cat = fc.seeded_catalog(tmp_path)
    src = tmp_path / "mixed"
    fc.write_synthetic_motors(src / "good.csv", 10, seed=5)
    (src / "x.hang").write_text("whatever")
    (src / "x.die").write_text("whatever")
    t0 = time.monotonic()
    with pytest.warns(PluginWarning):
        report = cat.ingest([src], timeout=5.0)
    assert time.monotonic() - t0 < 60  # 5 s for the hang plus the other files, on a loaded machine
    status = {Path(f.path).name: f for f in report.files}
    assert status["good.csv"].accepted == 10
    assert status["x.hang"].status == "failed" and "did not finish within 5 s" in status["x.hang"].error
    assert status["x.die"].status == "failed" and "died" in status["x.die"].error
    assert len(_state(cat)) == 3 + 10


def test_a_hanging_plugin_is_abandoned_by_the_default_watchdog(tmp_path, misbehaving, monkeypatch):
    """Without --timeout the read runs in this process, in a thread watched by READ_WATCHDOG."""
    from rotorbase.catalog import ingest as ingest_module

    monkeypatch.setattr(ingest_module, "READ_WATCHDOG", 1.0)
    cat = fc.seeded_catalog(tmp_path)
    src = tmp_path / "mixed"
    fc.write_synthetic_motors(src / "good.csv", 10, seed=5)
    (src / "x.hang").write_text("whatever")
    t0 = time.monotonic()
    with pytest.warns(PluginWarning):
        report = cat.ingest([src])
    assert time.monotonic() - t0 < 60  # 1 s for the hang plus the other file, on a loaded machine
    status = {Path(f.path).name: f for f in report.files}
    assert status["good.csv"].accepted == 10
    assert status["x.hang"].status == "failed" and "did not finish within 1 s" in status["x.hang"].error
    assert len(_state(cat)) == 3 + 10


def test_cli_ingest_has_a_timeout_option():
    from click.testing import CliRunner

    from rotorbase.cli import cli

    res = CliRunner().invoke(cli, ["catalog", "ingest", "--help"])
    assert res.exit_code == 0 and "--timeout" in res.output
