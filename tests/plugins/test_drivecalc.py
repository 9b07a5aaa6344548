"""The DriveCalc plugin (DCbase.dcd) and the pack rule it shares with MotoCalc."""

from __future__ import annotations

import hashlib
import sqlite3
import time

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.errors import SourceFormatError
from rotorbase.plugins import _packs
from rotorbase.plugins.drivecalc import TIP_SPEEDS, DriveCalcPlugin, air_density

SCHEMA = {
    "Motors": "myid integer,tbs smallInt,Name VarChar,Rem VarChar,custom smallInt,meas smallInt,match smallInt,"
              "StatDia double,StatH double,Turns double,WireDia double,Delta smallInt,Imax double,Weight double,"
              "mgear_id integer,mesc_id integer,kV double,Rm double,K double,MvK double,kL double,ts Timestamp",
    "MData": "myid integer,tbs smallInt,motor_id integer,U double,n double,I double,IsNoLoad smallInt,"
             "prop_id integer,Alt integer,Temp double",
    "Props": "myid integer,tbs smallInt,Name VarChar,Dia double,Pitch double,a double,b double,AltThr integer,"
             "TmpThr double,srcThr VarChar,c double,d double,AltPwr integer,TmpPwr double,srcPwr VarChar,"
             "n10N double,n100W double,Folder smallInt,Hub double,MaxRPM integer,match smallInt,Rely integer,"
             "ts Timestamp",
    "Batteries": "myid integer,tbs smallInt,Name VarChar,Rem VarChar,Imax double,Ipeak double,Capacity double,"
                 "Weight double,Ri double,Volt double,ts Timestamp",
    "ESC": "myid integer,tbs smallInt,Name VarChar,Rem VarChar,Imax double,Ipeak double,R double,Weight double,"
           "NiMHmin smallInt,NiMHmax smallInt,LiPomin smallInt,LiPomax smallInt,ts Timestamp",
    "Versioninfo": "version VarChar,myid integer, dbversion, updversion, scrversion, msgversion",
}


def _insert(con, table, rows):
    cols = [c.split()[0] for c in SCHEMA[table].split(",")]
    for r in rows:
        keys = list(r)
        assert set(keys) <= set(cols)
        con.execute(f'INSERT INTO "{table}" ({",".join(keys)}) VALUES ({",".join("?" * len(keys))})',
                    [r[k] for k in keys])


@pytest.fixture()
def dcbase(tmp_path):
    path = tmp_path / "DCbase.dcd"
    con = sqlite3.connect(path)
    for t, cols in SCHEMA.items():
        con.execute(f'CREATE TABLE "{t}" ({cols})')
    _insert(con, "Versioninfo", [{"version": "", "myid": 1, "dbversion": "3.4", "updversion": "up20132.csv"}])
    _insert(con, "Motors", [
        {"myid": 1, "Name": "Kontronik Kora 10-10", "Rem": "Gegie Pr\u00fcfstand", "kV": 1672.2, "Rm": 0.0234,
         "Weight": 125.0, "Imax": 40.0, "StatDia": 0.0, "StatH": 0.0},
        {"myid": 2, "Name": "137x50 11Y450 Kisscatz 9N6P", "Rem": "6pol", "kV": 5624.75, "Rm": 0.097,
         "Weight": 9.0, "Imax": 0.0, "StatDia": 13.7, "StatH": 5.0},
    ])
    _insert(con, "MData", [
        # motor 1: two no-load points; the lowest voltage gives I0
        {"myid": 1, "motor_id": 1, "U": 8.41, "n": 13844, "I": 3.46, "IsNoLoad": 1, "prop_id": 0, "Alt": 0, "Temp": 15},
        {"myid": 2, "motor_id": 1, "U": 6.28, "n": 10323, "I": 2.89, "IsNoLoad": 1, "prop_id": 0, "Alt": 0, "Temp": 0},
        {"myid": 3, "motor_id": 1, "U": 8.15, "n": 12499, "I": 18.22, "IsNoLoad": 0, "prop_id": 7, "Alt": 40, "Temp": 19},
        {"myid": 4, "motor_id": 1, "U": 8.01, "n": 11821, "I": 26.0, "IsNoLoad": 0, "prop_id": 99, "Alt": 40, "Temp": 19},
        {"myid": 5, "motor_id": 2, "U": 7.19, "n": 39315, "I": 0.78, "IsNoLoad": 1, "prop_id": 0, "Alt": 0, "Temp": 15},
        {"myid": 6, "motor_id": 2, "U": 6.9, "n": 36816, "I": 1.43, "IsNoLoad": 0, "prop_id": 0, "Alt": 0, "Temp": 15},
    ])
    _insert(con, "Props", [
        {"myid": 7, "Name": "APC E", "Dia": 10.0, "Pitch": 5.0, "a": 3.3, "b": 2.0, "AltThr": 0, "TmpThr": 15.0,
         "srcThr": "gemessen", "c": 0.02, "d": 3.0, "AltPwr": 0, "TmpPwr": 15.0, "srcPwr": "Messung Pruefstand",
         "MaxRPM": 0},
        {"myid": 8, "Name": "Ramoser 3 Blatt", "Dia": 16.0, "Pitch": 10.0, "a": 10.0, "b": 2.1, "AltThr": 500,
         "TmpThr": 20.0, "srcThr": "DC generated", "c": 0.1, "d": 3.1, "AltPwr": 500, "TmpPwr": 20.0,
         "srcPwr": "DC generated", "MaxRPM": 5000},
        {"myid": 9, "Name": "GWS HD", "Dia": 8.0, "Pitch": 4.0, "a": 0.0, "b": 0.0, "AltThr": 0, "TmpThr": 0.0,
         "srcThr": "", "c": 0.005, "d": 3.0, "AltPwr": 0, "TmpPwr": 0.0, "srcPwr": "cp", "MaxRPM": 0},
    ])
    _insert(con, "Batteries", [
        {"myid": 1, "Name": "Constant voltage", "Rem": None},
        {"myid": 2, "Name": "Kokam 2100SHD", "Rem": "Gegi", "Imax": 31.0, "Ipeak": 42.0, "Capacity": 2100.0,
         "Weight": 40.0, "Ri": 12.0, "Volt": 3.7},
        {"myid": 3, "Name": "Sanyo 1100AE", "Rem": "", "Imax": 20.0, "Ipeak": 30.0, "Capacity": 1100.0,
         "Weight": 30.0, "Ri": 6.0, "Volt": 1.2},
    ])
    _insert(con, "ESC", [
        {"myid": 1, "Name": "YGE 60", "Rem": "", "Imax": 60.0, "Ipeak": 80.0, "R": 0.0, "Weight": 35.0,
         "LiPomin": 2, "LiPomax": 6},
        {"myid": 2, "Name": "10m Ohm DUMMY", "Rem": "", "Imax": 0.0, "Ipeak": 0.0, "R": 10.0, "Weight": 0.0,
         "LiPomin": 0, "LiPomax": 0},
    ])
    con.commit()
    con.close()
    return path


def test_synthetic_motors_and_no_load_rule(dcbase):
    r = DriveCalcPlugin().read(dcbase)
    m = r.tables["motor"].set_index("source_row")
    k = m.loc["Motors myid=1"]
    assert k["vendor"] == "Kontronik" and k["model"] == "Kontronik Kora 10-10"
    assert_allclose([k["kv"], k["mass"], k["winding_resistance"], k["max_current"]],
                    [1672.2 * u.RPM, 0.125, 0.0234, 40.0], rtol=1e-12)
    # I0 from the no-load point at the lowest voltage (6.28 V), not the first entered
    assert_allclose([k["no_load_current"], k["no_load_voltage"]], [2.89, 6.28])
    assert np.isnan(k["stator_diameter"])  # 0 in DriveCalc means blank
    assert k["source_ref"] == "DriveCalc DCbase 3.4 (up20132.csv) Motors.Rem: Gegie Pr\u00fcfstand"
    home = m.loc["Motors myid=2"]
    assert home["vendor"] == "DriveCalc"  # a home-wound motor named by its stator
    assert home["poles"] == 6 and np.isnan(home["max_current"])
    assert_allclose([home["stator_diameter"], home["stator_height"]], [0.0137, 0.005])


def test_synthetic_bench_points_and_orphan_prop(dcbase):
    r = DriveCalcPlugin().read(dcbase)
    b = r.tables["bench_point"].set_index("source_row")
    assert "MData myid=4" not in b.index  # prop_id 99 is not in Props
    issue = [i for i in r.issues if i.source_row == "MData myid=4"]
    assert len(issue) == 1 and issue[0].rule == "reference" and issue[0].kind == "bench_point"
    loaded = b.loc["MData myid=3"]
    assert loaded["propeller_model"] == "APC E 10x5" and loaded["propeller_vendor"] == "APC"
    assert_allclose([loaded["voltage"], loaded["current"], loaded["rotational_speed"]],
                    [8.15, 18.22, 12499 * u.RPM])
    assert not loaded["no_load"] and loaded["measured"]
    assert b.loc["MData myid=2", "no_load"]
    assert pd.isna(b.loc["MData myid=6", "propeller_model"])  # under load, prop not recorded
    assert len(b) == 5


def test_synthetic_prop_fits(dcbase):
    r = DriveCalcPlugin().read(dcbase)
    props = r.tables["propeller"].set_index("source_row")
    assert props.loc["Props myid=8", "blade_count"] == 3
    assert props.loc["Props myid=7", "material"] == "glass-nylon"
    assert_allclose(props.loc["Props myid=8", "max_speed"], 5000 * u.RPM)
    perf = r.tables["prop_performance"]
    assert not perf["source_row"].str.startswith("Props myid=9 ").any()  # no thrust fit, no rows
    apc = perf[perf["source_row"].str.startswith("Props myid=7 ")]
    d = 0.254
    n = np.array(TIP_SPEEDS) / (np.pi * d)
    assert_allclose(apc["rotational_speed"], 2 * np.pi * n)
    rho = air_density(0.0, 15.0)
    assert_allclose(rho, 1.2250, rtol=1e-3)  # ISA sea level
    k = n * 60 / 1000
    assert_allclose(apc["ct"], 3.3 * k**2.0 * u.GRAM_FORCE / (rho * n**2 * d**4), rtol=1e-12)
    assert_allclose(apc["cp"], 0.02 * k**3.0 / (rho * n**3 * d**5), rtol=1e-12)
    assert apc["measured"].all() and (apc["advance_ratio"] == 0).all()
    ram = perf[perf["source_row"].str.startswith("Props myid=8 ")]
    assert not ram["measured"].any()
    assert (ram["rotational_speed"] <= 5000 * u.RPM).all()  # points above MaxRPM dropped
    assert len(ram) == int(np.sum(np.array(TIP_SPEEDS) / (np.pi * 16 * 0.0254) * 60 <= 5000))


def test_synthetic_packs_and_escs(dcbase):
    r = DriveCalcPlugin().read(dcbase)
    bat = r.tables["battery"]
    assert not bat["model"].str.startswith("Constant voltage").any()
    kokam = bat[bat["source_row"].str.startswith("Batteries myid=2 ")].set_index("series")
    assert kokam.index.tolist() == [1, 3, 4, 6] and (kokam["parallel"] == 1).all()
    assert_allclose(kokam["mass"], np.array([1, 3, 4, 6]) * 0.040, rtol=1e-12)
    assert_allclose(kokam["internal_resistance"], np.array([1, 3, 4, 6]) * 0.012, rtol=1e-12)
    assert_allclose(kokam["capacity"], 2100 * 3.6)
    assert_allclose(kokam["c_rating"], 31 / 2.1) and (kokam["chemistry"] == "LiPo").all()
    assert kokam.loc[4, "model"] == "Kokam 2100SHD 4S1P"
    sanyo = bat[bat["source_row"].str.startswith("Batteries myid=3 ")]
    assert len(sanyo) == 1 and sanyo["chemistry"].iloc[0] == "NiMH"
    assert any(_packs.PACK_RULE in n for n in r.notes)
    esc = r.tables["esc"]
    assert esc["model"].tolist() == ["YGE 60"]  # the dummy is not a part
    assert np.isnan(esc["resistance"].iloc[0])  # R = 0 means unknown
    assert (esc["min_cells"].iloc[0], esc["max_cells"].iloc[0]) == (2, 6)


def test_text_in_a_number_column_is_an_issue(dcbase):
    con = sqlite3.connect(dcbase)
    con.execute("UPDATE Motors SET Weight = 'about 9 g' WHERE myid = 2")
    con.commit()
    con.close()
    r = DriveCalcPlugin().read(dcbase)
    bad = [i for i in r.issues if i.rule == "parse"]
    assert [(i.source_row, i.column, i.kind) for i in bad] == [("Motors myid=2", "Motors.Weight", "motor")]
    assert np.isnan(r.tables["motor"].set_index("source_row").loc["Motors myid=2", "mass"])


def test_build_packs_rule_is_general():
    cells = pd.DataFrame({"vendor": ["A", "B"], "model": ["c1", "c2"], "chemistry": ["LiFePO4", "NiCd"],
                          "capacity": [3600.0, 7200.0], "mass": [0.05, 0.02], "internal_resistance": [0.01, 0.02],
                          "source_row": ["r1", "r2"]})
    packs = _packs.build_packs(cells, lithium_configs=((2, 2),), nickel_configs=((6, 1),), mass_overhead=0.1)
    assert packs["model"].tolist() == ["c1 2S2P", "c2 6S1P"]
    assert_allclose(packs["capacity"], [7200.0, 7200.0])
    assert_allclose(packs["internal_resistance"], [0.01, 0.12])
    assert_allclose(packs["mass"], [0.05 * 4 * 1.1, 0.02 * 6 * 1.1])
    assert packs["source_row"].tolist() == ["r1 as 2S2P", "r2 as 6S1P"]


def test_cell_chemistry_rule():
    names = pd.Series(["Kokam 2100", "A123 APR18650", "Konion 1300", "Sanyo 1250SCR", "GP 3700", "Odd"])
    volts = pd.Series([3.7, 3.3, 3.6, 1.2, 1.2, np.nan])
    got = _packs.cell_chemistry(names, volts, pd.Series(["", "", "", "", "", "LiNP"]))
    assert got.tolist() == ["LiPo", "LiFePO4", "Li-ion", "NiCd", "NiMH", "LiFePO4"]


def test_file_is_opened_read_only_and_not_changed(dcbase):
    before = hashlib.sha256(dcbase.read_bytes()).hexdigest()
    DriveCalcPlugin().read(dcbase)
    assert hashlib.sha256(dcbase.read_bytes()).hexdigest() == before
    assert not dcbase.with_name(dcbase.name + "-journal").exists()


def test_views_are_never_read(tmp_path):
    # A hostile file that puts a view where DriveCalc has a table gets a clean error.
    path = tmp_path / "evil.dcd"
    con = sqlite3.connect(path)
    con.execute("CREATE TABLE t (x)")
    con.execute('CREATE VIEW "Motors" AS SELECT x FROM t')
    con.commit()
    con.close()
    with pytest.raises(SourceFormatError, match="without DriveCalc's tables"):
        DriveCalcPlugin().read(path)


def test_not_sqlite(tmp_path):
    path = tmp_path / "DCbase.dcd"
    path.write_bytes(b"not a database at all")
    plugin = DriveCalcPlugin()
    assert not plugin.sniff(path)
    with pytest.raises(SourceFormatError, match="not a SQLite database"):
        plugin.read(path)


def test_conformance_on_synthetic_sample(dcbase):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(DriveCalcPlugin(), dcbase)


# ----------------------------------------------------------------------- real data


@pytest.fixture(scope="module")
def real(shared_data):
    path = shared_data / "drivecalc" / "DCbase.dcd"
    t0 = time.perf_counter()
    result = DriveCalcPlugin().read(path)
    return result, time.perf_counter() - t0


def test_real_counts(real):
    r, _ = real
    m = r.tables["motor"]
    assert len(m) == 2145  # data README: Motors 2,145 rows
    have = m[["kv", "winding_resistance", "mass"]].notna().all(axis=1)
    assert have.sum() == 1989 and (have & m["max_current"].notna()).sum() == 1792
    assert m["no_load_current"].notna().sum() == 2143  # README: no-load points for 2,143 motors
    b = r.tables["bench_point"]
    assert b["no_load"].sum() == 3292
    assert b["propeller_model"].notna().sum() + 22 == 3988  # 3,988 prop-loaded points, 22 orphaned
    orphan_ids = {i.value for i in r.issues if i.rule == "reference"}
    assert orphan_ids == {28, 271, 322}
    assert len(r.tables["propeller"]) == 585
    assert len(r.tables["esc"]) == 386 - 3  # three "mOhm DUMMY" pseudo-ESCs
    cells = 408 - 1  # "Constant voltage" is DriveCalc's lab supply
    nickel = r.tables["battery"]["chemistry"].isin(["NiMH", "NiCd"]).sum()
    assert len(r.tables["battery"]) == nickel + 4 * (cells - nickel)
    for df in r.tables.values():
        assert df["source_row"].is_unique


def test_real_known_rows(real):
    r, _ = real
    m = r.tables["motor"].set_index("source_row").loc["Motors myid=433"]
    assert m["model"] == "Kontronik Kora 10-10" and m["vendor"] == "Kontronik"
    assert_allclose([m["mass"], m["kv"] / u.RPM, m["no_load_current"], m["no_load_voltage"]],
                    [0.125, 1672.194994, 2.89, 6.28], rtol=1e-9)
    p = r.tables["prop_performance"]
    first = p[p["source_row"].str.startswith("Props myid=1 ")]
    assert (first["model"] == "APC E 4.1x4.1").all() and not first["measured"].any()  # "Dr Kiwi"/"DC generated"
    # static CT of a 4.1x4.1 APC E: near the APC PER3 value 0.134 at J=0 (the fit is older
    # data at 200 m altitude; 10 % covers the rpm dependence of the fit exponent)
    assert_allclose(first["ct"].median(), 0.134, rtol=0.1)


def test_real_ingest_is_fast(real):
    _, seconds = real
    assert seconds < 10.0  # the whole database in seconds, not minutes (about 1 s on one core)


def test_real_conformance(shared_data):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(DriveCalcPlugin(), shared_data / "drivecalc" / "DCbase.dcd")
