"""Tests of the UIUC Propeller Data Site plugin on small files written in its formats."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotorbase.errors import SourceFormatError
from rotorbase.plugins.uiuc import FAMILY_VENDOR, UiucPlugin, parse_prop_name

INCH = 0.0254
RPM = 2 * math.pi / 60

GEOM = """r/R    c/R     beta
0.15   0.138   37.86
0.20   0.154   45.82
0.25   0.175   x44.19
1.00   0.020   10.00
"""
STATIC = """RPM        CT        CP
 1975   0.0981   0.0547
 2292   0.1001   0.0543
 2632   0.1015
"""
SWEEP = """J       CT       CP       eta
0.144   0.1041   0.0521   0.287
0.178   0.1019   0.0520   0.348
"""


@pytest.fixture()
def files(tmp_path):
    d = tmp_path / "apce_10x7"
    d.mkdir()
    (d / "apce_10x7_geom.txt").write_text(GEOM)
    (d / "apce_10x7_static_pg0811.txt").write_text(STATIC)
    (d / "apce_10x7_pg0812_4007.txt").write_text(SWEEP)
    t = tmp_path / "pl-triturbo_2.55x20deg"
    t.mkdir()
    (t / "pl_triturbo_geom.txt").write_text("r/R c/R beta\n0.15 0.33 24.4\n1.0 0.1 10.0\n")
    return tmp_path


def test_geometry_file(files):
    res = UiucPlugin().read(files / "apce_10x7" / "apce_10x7_geom.txt")
    geo = res.tables["prop_geometry"]
    assert list(geo["r_over_r"]) == [0.15, 0.20, 1.00]  # the bad line is an issue, not a row
    assert_allclose(geo["beta"], np.deg2rad([37.86, 45.82, 10.0]))
    assert geo["source_row"].tolist() == ["line 2", "line 3", "line 5"]
    (issue,) = res.issues
    assert issue.source_row == "line 4" and issue.column == "beta" and issue.value == "x44.19"
    prop = res.tables["propeller"].iloc[0]
    assert prop["vendor"] == "APC" and prop["model"] == "apce_10x7" and prop["blade_count"] == 2
    assert_allclose([prop["diameter"], prop["pitch"]], [10 * INCH, 7 * INCH])


def test_static_and_sweep_files(files):
    p = UiucPlugin()
    st = p.read(files / "apce_10x7" / "apce_10x7_static_pg0811.txt")
    perf = st.tables["prop_performance"]
    assert len(perf) == 2 and len(st.issues) == 1 and st.issues[0].source_row == "line 4"
    assert_allclose(perf["rotational_speed"], np.array([1975, 2292]) * RPM)
    assert (perf["advance_ratio"] == 0).all() and perf["measured"].all()
    sw = p.read(files / "apce_10x7" / "apce_10x7_pg0812_4007.txt").tables["prop_performance"]
    assert_allclose(sw["rotational_speed"], 4007 * RPM)
    assert_allclose(sw["advance_ratio"], [0.144, 0.178])
    assert_allclose(sw["efficiency"], [0.287, 0.348])


def test_size_from_folder_and_degree_pitch(files):
    res = UiucPlugin().read(files / "pl-triturbo_2.55x20deg" / "pl_triturbo_geom.txt")
    prop = res.tables["propeller"].iloc[0]
    assert_allclose(prop["diameter"], 2.55 * INCH)
    # a pitch in degrees is the blade angle at 75 % radius: P = 2 pi 0.75 R tan(angle)
    assert_allclose(prop["pitch"], 2 * math.pi * 0.75 * 1.275 * INCH * math.tan(math.radians(20)))
    assert prop["vendor"] == "Plantraco"


@pytest.mark.parametrize("stem, d_in, p_in, blades", [
    ("apce_10x7", 10, 7, 2),
    ("da4052_5x3.75_3b", 5, 3.75, 3),
    ("gwsdd_2.5x0.8_spec2", 2.5, 0.8, 2),
    ("pl_100x80", 100 / 25.4, 80 / 25.4, 2),  # metric maker name: > 30 means mm
])
def test_parse_prop_name(stem, d_in, p_in, blades):
    info = parse_prop_name(stem)
    assert_allclose([info["diameter"], info["pitch"]], [d_in * INCH, p_in * INCH])
    assert info["blade_count"] == blades


def test_nr640_degrees_and_4_blades():
    info = parse_prop_name("nr640_9_15deg_4b")
    assert info["blade_count"] == 4
    assert_allclose(info["pitch"], 2 * math.pi * 0.75 * 4.5 * INCH * math.tan(math.radians(15)))


def test_flattened_csvs(tmp_path):
    exp = tmp_path / "volume1_exp.csv"
    exp.write_text(
        "PropName,BladeName,Family,B,D,P,J,N,CT,CP,eta\n"
        "apce 10.0x7.0 - 2,apce 10.0x7.0,apce,2,10.0,7.0,0.0,4000.0,0.1,0.05,0.0\n"
        "da4022 5.0x3.75 - 3,da4022 5.0x3.75,da4022,3,5.0,3.75,0.2,5000.0,0.09,abc,0.3\n"
    )
    res = UiucPlugin().read(exp)
    perf = res.tables["prop_performance"]
    assert perf["model"].tolist() == ["apce_10x7"]  # same spelling as the text files
    assert res.issues[0].column == "CP" and res.issues[0].source_row == "line 3"
    geom = tmp_path / "volume1_geom.csv"
    geom.write_text("BladeName,Family,D,P,c/R,r/R,beta\napce 10.0x7.0,apce,10.0,7.0,0.138,0.15,37.86\n")
    g = UiucPlugin().read(geom)
    assert g.tables["prop_geometry"]["model"].tolist() == ["apce_10x7"]
    assert_allclose(g.tables["propeller"]["diameter"], 10 * INCH)


def test_sniff_and_bad_names(tmp_path):
    p = UiucPlugin()
    f = tmp_path / "apce_10x7_geom.txt"
    f.write_text(GEOM)
    assert p.sniff(f)
    other = tmp_path / "notes_geom.txt"
    other.write_text("hello world\n")
    assert not p.sniff(other)
    weird = tmp_path / "whatever.txt"
    weird.write_text(GEOM)
    with pytest.raises(SourceFormatError, match="not a UIUC file name"):
        p.read(weird)


def test_vendor_table_covers_the_families_of_the_validation_set():
    for fam in ("apce", "apcsf", "apcsp", "gwsdd", "grcp", "kyosho", "ma", "da4002", "nr640"):
        assert fam in FAMILY_VENDOR


def test_conformance_kit(files):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(UiucPlugin(), files / "apce_10x7" / "apce_10x7_pg0812_4007.txt")


def test_real_uiuc_files_parse_cleanly(shared_data):
    p = UiucPlugin()
    files = sorted((shared_data / "pyprop_usuaero" / "Props").glob("*/*.txt"))
    assert len(files) > 1000
    for f in files[::25]:
        assert p.sniff(f), f.name
        res = p.read(f)
        assert not res.issues, (f.name, res.issues[:2])
