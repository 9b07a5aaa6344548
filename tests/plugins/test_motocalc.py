"""The MotoCalc 8 dBase plugin: hand-written dBase files and the real MOTOR8/ESC8/CELL8."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.errors import SourceFormatError
from rotorbase.plugins import _packs
from rotorbase.plugins.motocalc import MotoCalcPlugin


def write_dbf(path, fields, records):
    """A minimal dBase III file (dbfread reads it; it cannot write one).

    ``fields``: (name, type C/N/L, length, decimals); ``records``: tuples of values.
    """
    reclen = 1 + sum(f[2] for f in fields)
    header = struct.pack("<B3BIHH20x", 3, 124, 1, 1, len(records), 32 + 32 * len(fields) + 1, reclen)
    desc = b"".join(struct.pack("<11sc4xBB14x", n.encode(), t.encode(), ln, dec) for n, t, ln, dec in fields)
    body = b""
    for rec in records:
        body += b" "
        for (_, t, ln, dec), v in zip(fields, rec):
            if t == "C":
                body += str(v).encode("cp1252").ljust(ln)[:ln]
            elif t == "N":
                text = "" if v is None else (v if isinstance(v, str) else f"{v:.{dec}f}")
                body += text.encode().rjust(ln)
            else:
                body += {True: b"T", False: b"F", None: b"?"}[v]
    path.write_bytes(header + desc + b"\r" + body + b"\x1a")
    return path


MOTOR_FIELDS = [("MOTORNAME", "C", 40, 0), ("MOTORSTANT", "N", 10, 2), ("IDLECRRENT", "N", 10, 5),
                ("ARMATTANCE", "N", 10, 5), ("WEIGHT", "N", 10, 5), ("BRUSHLESS", "L", 1, 0),
                ("OUTRUNNER", "L", 1, 0)]


@pytest.fixture()
def motor_dbf(tmp_path):
    return write_dbf(tmp_path / "MOTOR8.DBF", MOTOR_FIELDS, [
        ("11T Car Motor (est)", 5930, 3.91, 0.04, 5.5, False, False),
        ("Aveox 1406/2Y", 3000, 2.7, 0.018, 6.9, True, False),
        ("Great Planes Rimfire 42-50-800", 800, 1.2, 0.05, 7.1, True, True),
        ("Günther Blue 1", 1000, 0.0, 0.1, 1.0, None, False),
    ])


def test_motors_brushless_only_and_ounces(motor_dbf):
    r = MotoCalcPlugin().read(motor_dbf)
    m = r.tables["motor"]
    assert m["model"].tolist() == ["Aveox 1406/2Y", "Great Planes Rimfire 42-50-800", "Günther Blue 1"]
    assert m["vendor"].tolist() == ["Aveox", "Great Planes", "Günther"]
    assert_allclose(m["mass"], np.array([6.9, 7.1, 1.0]) * 0.028349523125, rtol=1e-12)  # avoirdupois oz
    assert_allclose(m["kv"], np.array([3000, 800, 1000]) * 2 * np.pi / 60, rtol=1e-12)
    assert np.isnan(m["no_load_current"].iloc[2])  # 0 = blank in MotoCalc
    assert m["source_row"].tolist() == ["record 2", "record 3", "record 4"]
    assert any("1 brushed motors left out" in n for n in r.notes)
    everything = MotoCalcPlugin(include_brushed=True).read(motor_dbf).tables["motor"]
    assert len(everything) == 4 and everything["vendor"].iloc[0] == "MotoCalc"  # "11T" is not a brand


def test_unreadable_number_is_an_issue(tmp_path):
    f = write_dbf(tmp_path / "MOTOR8.DBF", MOTOR_FIELDS, [("Hacker A20-20L", 1000, 0.5, 0.1, "n.a.", True, True)])
    r = MotoCalcPlugin().read(f)
    assert np.isnan(r.tables["motor"]["mass"].iloc[0])
    assert [(i.source_row, i.column, i.rule) for i in r.issues] == [("record 1", "WEIGHT", "parse")]


def test_escs_and_pseudo_controllers(tmp_path):
    f = write_dbf(tmp_path / "ESC8.DBF", [("ESCNAME", "C", 40, 0), ("RESISTANCE", "N", 10, 5),
                                          ("MAXCURRENT", "N", 10, 5), ("WEIGHT", "N", 10, 5),
                                          ("HIGHRATE", "L", 1, 0), ("BRUSHLESS", "L", 1, 0)], [
        ("Castle Creations Phoenix 60", 0.003, 60, 1.2, True, True),
        ("Direct Connection", 0.0, 0, 0, True, None),
        ("Astro 204", 0.005, 50, 1.1, True, False),
    ])
    r = MotoCalcPlugin().read(f)
    e = r.tables["esc"]
    assert e["model"].tolist() == ["Castle Creations Phoenix 60"]
    assert e["vendor"].iloc[0] == "Castle Creations"
    assert_allclose([e["resistance"].iloc[0], e["continuous_current"].iloc[0], e["mass"].iloc[0]],
                    [0.003, 60.0, 1.2 * u.OUNCE])


def test_cells_become_packs_by_the_shared_rule(tmp_path):
    f = write_dbf(tmp_path / "CELL8.DBF", [("CELLNAME", "C", 40, 0), ("CAPACITY", "N", 10, 3),
                                           ("INTERTANCE", "N", 10, 5), ("WEIGHT", "N", 10, 5),
                                           ("VOLTAGE", "N", 10, 3), ("CELLTYPE", "C", 4, 0),
                                           ("CRATING", "N", 10, 3)], [
        ("Kokam 2100SHD", 2100, 0.0114, 2.37, 3.7, "LiPo", 20),
        ("Sanyo 1250SCR", 1250, 0.007, 1.3, None, "NiCd", None),
    ])
    r = MotoCalcPlugin().read(f)
    b = r.tables["battery"]
    kokam = b[b["model"].str.startswith("Kokam")].set_index("series")
    assert kokam.index.tolist() == list(s for s, _ in _packs.LITHIUM_CONFIGS)
    assert_allclose(kokam["mass"], kokam.index.to_numpy() * 2.37 * u.OUNCE, rtol=1e-12)
    assert_allclose(kokam["internal_resistance"], kokam.index.to_numpy() * 0.0114, rtol=1e-12)
    assert_allclose(kokam["c_rating"], 20.0)
    sanyo = b[b["model"].str.startswith("Sanyo")]
    assert sanyo["model"].tolist() == ["Sanyo 1250SCR 1S1P"] and sanyo["chemistry"].iloc[0] == "NiCd"
    assert any(_packs.PACK_RULE in n for n in r.notes)


def test_field_names_decide_not_the_file_name(tmp_path, motor_dbf):
    other = tmp_path / "renamed.dbf"
    other.write_bytes(motor_dbf.read_bytes())
    assert MotoCalcPlugin().sniff(other)
    odd = write_dbf(tmp_path / "MOTOR8_other.DBF", [("NAME", "C", 10, 0)], [("x",)])
    assert not MotoCalcPlugin().sniff(odd)
    with pytest.raises(SourceFormatError, match="without MotoCalc's name field"):
        MotoCalcPlugin().read(odd)
    junk = tmp_path / "junk.dbf"
    junk.write_bytes(b"\x00" * 7)
    with pytest.raises(SourceFormatError, match="not a readable dBase file"):
        MotoCalcPlugin().read(junk)


def test_conformance_on_synthetic_sample(motor_dbf):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(MotoCalcPlugin(), motor_dbf)


# ----------------------------------------------------------------------- real data


@pytest.fixture(scope="module")
def real(shared_data):
    d = shared_data / "pyprop_usuaero"
    plugin = MotoCalcPlugin()
    return {n: plugin.read(d / n) for n in ("MOTOR8.DBF", "ESC8.DBF", "CELL8.DBF")}


def test_real_counts(real):
    m = real["MOTOR8.DBF"].tables["motor"]
    assert len(m) == 2698  # data README: 3,202 motors, 2,698 brushless
    assert any(n.startswith("504 brushed motors") for n in real["MOTOR8.DBF"].notes)
    e = real["ESC8.DBF"].tables["esc"]
    assert len(e) == 181 - 20 - 3  # 20 brushed controllers, 3 pseudo-controllers
    b = real["CELL8.DBF"].tables["battery"]
    lith = (b["series"] > 1).sum() // 3  # each lithium cell gives 3 multi-cell packs
    assert len(b) == 252 + 3 * lith
    assert b.groupby("chemistry")["series"].max().to_dict()["NiCd"] == 1
    for r in real.values():
        for df in r.tables.values():
            assert df["source_row"].is_unique


def test_real_known_rows(real):
    m = real["MOTOR8.DBF"].tables["motor"].set_index("model").loc["Aveox 1406/2Y"]
    assert_allclose([m["mass"], m["kv"] / u.RPM, m["winding_resistance"], m["no_load_current"]],
                    [6.9 * 0.028349523125, 3000.0, 0.018, 2.7], rtol=1e-12)
    cell = real["CELL8.DBF"].tables["battery"].set_index("model").loc["Kokam 2100SHD 6S1P"]
    assert_allclose([cell["mass"], cell["internal_resistance"], cell["capacity"]],
                    [6 * 2.37 * u.OUNCE, 6 * 0.0114, 2100 * 3.6], rtol=1e-12)


def test_real_conformance(shared_data):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(MotoCalcPlugin(), shared_data / "pyprop_usuaero" / "ESC8.DBF")
