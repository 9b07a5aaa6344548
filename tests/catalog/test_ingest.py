"""Ingestion: plugin choice, failures isolated per file, directories walked, plugin
issues and provenance, the report."""

from __future__ import annotations

import json
import sys
import time

import pytest

import _rotorbase_fake_plugin as fakeplug
from rotorbase.catalog import Catalog
from rotorbase.errors import CatalogError, PluginError, PluginWarning


def _cat(tmp_path) -> Catalog:
    return Catalog.open(tmp_path / "cat", include_bundled=False)


def test_failing_plugin_is_reported_and_others_go_on(tmp_path, fake_plugins, motor_file):
    bad = fakeplug.write(tmp_path / "src" / "x.boom", "whatever")
    with pytest.warns(PluginWarning, match="plugin boom 0.1 could not read"):
        rep = _cat(tmp_path).ingest([bad, motor_file])
    failed, ok = rep.files
    assert failed.status == "failed" and "plugin boom 0.1 could not read x.boom" in failed.error
    assert "ZeroDivisionError: the plugin fell over" in failed.error
    assert ok.status == "ingested" and ok.accepted == 3
    assert len(_cat(tmp_path).table("motor")) == 3


def test_directory_walk_skips_unclaimed_files(tmp_path, fake_plugins, motor_file):
    fakeplug.write(motor_file.parent / "readme.txt", "not data")
    fakeplug.write(motor_file.parent / ".hidden.fake", "vendor,model\n")
    fakeplug.write(motor_file.parent / "sub" / "esc__e.fake", "vendor,model,continuous_current,mass\nHW,E1,40,0.05\n")
    rep = _cat(tmp_path).ingest([motor_file.parent])
    status = {f.source_file: f.status for f in rep.files}
    assert status == {"motor__tmotor.fake": "ingested", "readme.txt": "skipped", "esc__e.fake": "ingested"}
    assert rep.accepted == 4 and rep.rejected == 1


def test_explicit_unclaimed_file_fails_with_the_fix(tmp_path, fake_plugins):
    f = fakeplug.write(tmp_path / "notes.txt", "x")
    rep = _cat(tmp_path).ingest([f])
    assert rep.files[0].status == "failed" and "--plugin" in rep.files[0].error


def test_missing_path_and_unknown_plugin_are_user_errors(tmp_path, fake_plugins, motor_file):
    with pytest.raises(CatalogError, match="no such file"):
        _cat(tmp_path).ingest([tmp_path / "nope.fake"])
    with pytest.raises(PluginError, match="no vendor plugin named 'nope'"):
        _cat(tmp_path).ingest([motor_file], plugin="nope")
    assert not (tmp_path / "cat" / "CURRENT").exists()


def test_plugin_named_explicitly_reads_any_name(tmp_path, fake_plugins):
    f = fakeplug.write(tmp_path / "motor__x.csv", "vendor,model,kv,mass\nA,a,10,0.1\n")
    rep = _cat(tmp_path).ingest([f], plugin="fake")
    assert rep.files[0].plugin == "fake" and rep.accepted == 1


def test_vendor_option_fills_missing_vendor(tmp_path, fake_plugins):
    f = fakeplug.write(tmp_path / "motor__novendor.fake", "model,kv,mass\nA1,10,0.1\n")
    cat = _cat(tmp_path)
    cat.ingest([f], vendor="ACME")
    assert cat.table("motor")["vendor"].tolist() == ["ACME"]


def test_plugin_issues_become_rejected_rows(tmp_path, fake_plugins):
    f = fakeplug.write(tmp_path / "motor__issues.fake", "vendor,model,kv,mass,bad_cell\nA,a,10,0.1,\nA,b,10,0.1,=1+1\n")
    cat = _cat(tmp_path)
    rep = cat.ingest([f])
    k = rep.files[0].kinds["motor"]
    assert k.rejected == 1 and any(r.rule == "parse" for r in k.reasons)
    rej = cat.rejected("motor")
    assert rej[["source_row", "rule", "value"]].values.tolist() == [["line 3", "parse", "=1+1"]]
    assert json.loads(rej["row"].iloc[0])["model"] == "b"  # the original row is kept with the reason
    assert cat.table("motor")["model"].tolist() == ["a"]  # a row with an unreadable cell is not accepted
    assert rep.files[0].notes[0] == "read by the fake plugin"


def test_flagged_row_counted_once_whatever_else_fails(tmp_path, fake_plugins):
    f = fakeplug.write(tmp_path / "motor__both.fake", "vendor,model,kv,mass,bad_cell\nA,a,10,-1,x\nA,b,10,0.1,\n")
    rep = _cat(tmp_path).ingest([f])
    k = rep.files[0].kinds["motor"]
    assert (k.accepted, k.rejected) == (1, 1)
    assert {r.rule for r in k.reasons} == {"parse", "mass_positive"}


def test_report_shapes(tmp_path, fake_plugins, motor_file):
    rep = _cat(tmp_path).ingest([motor_file])
    d = rep.to_dict()
    assert d["accepted"] == 3 and d["rejected"] == 1 and d["files"][0]["kinds"][0]["kind"] == "motor"
    reason = d["files"][0]["kinds"][0]["reasons"][0]
    assert reason["rule"] == "mass_positive" and reason["rows"] == 1 and "line 5" in reason["example"]
    fr = rep.to_frame()
    assert fr[["kind", "accepted", "rejected"]].values.tolist() == [["motor", 3, 1]]


def test_nothing_to_ingest_writes_no_snapshot(tmp_path, fake_plugins):
    d = tmp_path / "empty"
    d.mkdir()
    rep = _cat(tmp_path).ingest([d])
    assert rep.files == [] and rep.snapshot is None


@pytest.mark.skipif(sys.platform == "win32", reason="the test plugin is faked through fork")
def test_hanging_or_dying_plugin_is_isolated_by_timeout(tmp_path, fake_plugins, motor_file):
    hang = fakeplug.write(tmp_path / "src" / "a.hang", "sleep")
    die = fakeplug.write(tmp_path / "src" / "b.hang", "die")
    t = time.perf_counter()
    with pytest.warns(PluginWarning):
        rep = _cat(tmp_path).ingest([hang, die, motor_file], timeout=2.0)
    assert time.perf_counter() - t < 60  # 2 s timeout, generous for a loaded machine
    h, d, ok = rep.files
    assert h.status == "failed" and "did not finish within 2 s" in h.error
    assert d.status == "failed" and "process died (exit code 3)" in d.error
    assert ok.status == "ingested" and ok.accepted == 3 and len(_cat(tmp_path).table("motor")) == 3


def test_isolated_read_returns_the_same_rows(tmp_path, fake_plugins, motor_file):
    a = _cat(tmp_path)
    a.ingest([motor_file], timeout=60)
    b = Catalog.open(tmp_path / "other", include_bundled=False)
    b.ingest([motor_file])
    cols = ["vendor", "model", "kv", "mass", "source_row"]
    assert a.table("motor")[cols].equals(b.table("motor")[cols])
