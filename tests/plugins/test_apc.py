"""The APC plugin: product lists (xlsx / csv) and PER3 performance files."""

from __future__ import annotations

import pandas as pd
import pytest
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.errors import SourceFormatError
from rotorbase.plugins.apc import ApcPlugin, parse_names

PER3 = """\
         10x6-4Blade              (10x6-4.dat)                                 12/24/14

         ====== PERFORMANCE DATA (versus advance ratio and MPH) ======

         PROP RPM =       1000

         V          J           Pe         Ct          Cp          PWR         Torque      Thrust
       (mph)     (Adv Ratio)                                       (Hp)        (In-Lbf)     (Lbf)
         0.0        0.00      0.0000      0.1255      0.0556       0.000       0.005       0.010
         0.5        0.05      0.1192      0.1229      0.0567       0.000       0.005       0.009
         5.3        0.80     -0.0175     -0.0001      0.0062       0.000       0.001       0.000


         PROP RPM =       2000

         V          J           Pe         Ct          Cp          PWR         Torque      Thrust
       (mph)     (Adv Ratio)                                       (Hp)        (In-Lbf)     (Lbf)
         0.0        0.00      0.0000      0.1256      0.0557       0.001       0.019       0.038
       100.5        3.91-NaN     -NaN        -NaN        -NaN        -NaN        -NaN
"""


def test_per3_blocks_and_nan_lines(tmp_path):
    f = tmp_path / "PER3_10x6-4.dat"
    f.write_text(PER3.replace("\n", "\r\n"), encoding="ascii")  # APC writes CRLF
    plugin = ApcPlugin()
    assert plugin.sniff(f)
    r = plugin.read(f)
    p = r.tables["prop_performance"]
    assert len(p) == 4
    assert (p["model"] == "10x6-4").all() and (p["blade_count"] == 4).all()
    assert_allclose(p["rotational_speed"] / u.RPM, [1000, 1000, 1000, 2000])
    assert_allclose(p["ct"], [0.1255, 0.1229, -0.0001, 0.1256])
    assert_allclose(p["efficiency"].iloc[2], -0.0175)
    assert_allclose([p["diameter"].iloc[0], p["pitch"].iloc[0]], [0.254, 6 * 0.0254])
    assert not p["measured"].any()
    assert p["source_row"].tolist() == ["line 9", "line 10", "line 11", "line 18"]
    assert [i.source_row for i in r.issues] == ["line 19"] and r.issues[0].rule == "parse"


def test_per3_rejects_other_text(tmp_path):
    f = tmp_path / "PER3_x.dat"
    f.write_text("hello\n")
    assert not ApcPlugin().sniff(f)
    with pytest.raises(SourceFormatError, match="not an APC PER3"):
        ApcPlugin().read(f)


def test_parse_names():
    g = parse_names(pd.Series(["10x4.5MR", "B5x4E-3-B4", "13.4x13.5-3", "16x7CP", "9x4.5MRF-RH", "ADAPTER RINGS (E)",
                               "14x7", "9.5x5MR-P3"]))
    assert g["is_prop"].tolist() == [True, True, True, True, True, False, True, True]
    assert g["blade_count"].tolist()[:5] == [2, 3, 3, 2, 2] and g["blade_count"].iloc[7] == 2  # "-P3" is Phantom 3
    assert g["family"].tolist()[:5] == ["APC MR", "APC E", "APC Sport", "APC Sport", "APC MR"]
    assert g["family"].iloc[6] == "APC Sport"
    assert g["material"].tolist()[:4] == ["glass-nylon", "glass-nylon", "glass-nylon", "carbon"]
    assert_allclose(g["diameter"].iloc[2], 13.4 * 0.0254)


HEADER = ("Product Name;Product Description;Product Code (SKU);Categories;Price ($);Status;Hub Diameter;"
          "Hub Thickness;Shaft Diameter;Weight;Diameter (INCHES);Pitch (INCHES);Color;UPC Code;"
          "Product Weight (NOT for Shipping Calculations) (LBS) ;"
          "Product Weight (NOT for Shipping Calculations) (grams) ")


def test_product_list_csv(tmp_path):
    f = tmp_path / "PROP-DATA-FILE.csv"
    f.write_text("\n".join([
        HEADER,
        '10x4.5MR;"Multi-Rotor\nUse LPAR06E adapter rings";LP10045MR;Multi Rotor (Electric Only);3.99; ;'
        '0.50 in.;0.4 in.;1/4 in.;0.53 oz.;10;4.5;Grey;1;0.0331;15.0',
        '10x4.5MR-B4;"Bundle\nof four\npropellers";LP10045MR-B4;Bundle (2 CW & 2 CCW);15.96; ;0.5;0.4;x;0.53 oz.;'
        '10;4.5;Grey;1;0.1324;60.1',
        'ADAPTER RINGS (E);Rings;LPAR;Adapter Rings;1.99; ;NA;NA;NA;0.01 oz.;NA;NA;x;1;0.0006;0.3',
        '7x4E(HEXO);"Hexo+ RH, 2 Pack\nOEM part";LP07040E-HEXO;Self Tightening;9.98;Discontinued;0.5;0.3;8mm;'
        'heavy;7;4;Black;1;0.035;15.9',
    ]) + "\n", encoding="utf-8")
    plugin = ApcPlugin()
    assert plugin.sniff(f)
    r = plugin.read(f)
    p = r.tables["propeller"].set_index("model")
    assert p.index.tolist() == ["10x4.5MR", "7x4E(HEXO)"]
    assert_allclose(p.loc["10x4.5MR", "mass"], 0.53 * u.OUNCE, rtol=1e-12)  # per propeller, not the package
    assert p.loc["10x4.5MR", "source_row"] == "line 2"
    assert p.loc["7x4E(HEXO)", "source_row"] == "line 8"  # after 2 + 3 lines of quoted descriptions
    assert_allclose(p.loc["7x4E(HEXO)", "price"], 4.99)  # a 2 Pack: price of one propeller
    assert "discontinued" in p.loc["7x4E(HEXO)", "source_ref"]
    assert pd.isna(p.loc["7x4E(HEXO)", "mass"])
    assert [(i.source_row, i.rule) for i in r.issues] == [("line 8", "parse")]  # "heavy" is no weight
    assert any(n.startswith("1 bundle") for n in r.notes) and any("not propellers" in n for n in r.notes)


def test_fastuav_derivative_is_not_claimed(tmp_path):
    f = tmp_path / "APC_propellers.csv"
    f.write_text("Product Name;Product Code (SKU);Diameter (METERS);Pitch (-)\n10x4.5MR;LP;0.254;0.45\n")
    assert not ApcPlugin().sniff(f)


def test_product_list_xlsx(tmp_path):
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    wb.active.title = "NOMENCLATURE"
    ws = wb.create_sheet("PRODUCT LIST")
    ws.append(["Product Name", "Product Description", "Product Code (SKU)", "Categories", "Price ($)", "Status",
               "Weight (oz.)", "Diameter (INCHES)", "Pitch (INCHES)"])
    ws.append(["12x4.5MR", "Multi-Rotor", "LP12045MR", "Multi Rotor (Electric Only)", 4.5, " ", 0.78,
               '=LEFT(A2,(FIND("x",A2,1)-1))', 4.5])
    ws.append(["12x4.5MR(10)", "Bulk Pack", "LP12045MR(10)", "Bulk Pack (10)", 40.0, " ", 0.78, "12", 4.5])
    ws.append(["15x8C", "Carbon", "LP15080C", "Carbon Fiber", 45.0, " ", 1.2, "15", 8])
    f = tmp_path / "PROP-DATA-FILE_202005.xlsx"
    wb.save(f)
    plugin = ApcPlugin()
    assert plugin.sniff(f)
    p = plugin.read(f).tables["propeller"].set_index("model")
    assert p.index.tolist() == ["12x4.5MR", "15x8C"]
    assert p.loc["12x4.5MR", "source_row"] == "PRODUCT LIST row 2"
    assert_allclose(p.loc["12x4.5MR", "diameter"], 12 * 0.0254)  # from the name; the formula is never run
    assert_allclose(p.loc["15x8C", "mass"], 1.2 * u.OUNCE)
    assert p.loc["15x8C", "material"] == "carbon"
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(plugin, f)


def test_conformance_on_synthetic_per3(tmp_path):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    f = tmp_path / "PER3_10x6-4.dat"
    f.write_text(PER3)
    testing.check_plugin(ApcPlugin(), f)


# ----------------------------------------------------------------------- real data


def test_real_product_lists(shared_data):
    plugin = ApcPlugin()
    old = plugin.read(shared_data / "droneapp_legacy" / "Mass_PROP-DATA-FILE_201812.xlsx")
    new = plugin.read(shared_data / "multirotor_sizing_toombs" / "PROP-DATA-FILE_202005.xlsx")
    # data README: 841 and 896 products; 184 bundles/bulk/six packs, 3 and 14 accessories
    assert len(old.tables["propeller"]) == 841 - 184 - 3
    assert len(new.tables["propeller"]) == 896 - 184 - 14
    for r in (old, new):
        p = r.tables["propeller"]
        assert p["source_row"].is_unique and p["model"].is_unique
        assert not p["model"].str.contains(r"-B4$|\(10\)$|\(6\)$").any()
    mr = new.tables["propeller"].set_index("model").loc["10x4.5MR"]
    assert_allclose(mr["mass"], 0.53 * u.OUNCE, rtol=1e-12)
    assert mr["family"] == "APC MR"


def test_real_per3(shared_data):
    files = sorted((shared_data / "pyprop_usuaero" / "Props").glob("**/PER3_*.dat"))
    assert len(files) >= 140
    plugin = ApcPlugin()
    r = plugin.read(shared_data / "pyprop_usuaero" / "Props" / "apcmr_10x4.5" / "PER3_10x45MR.dat")
    p = r.tables["prop_performance"]
    assert (p["model"] == "10x4.5MR").all()
    static = p[p["advance_ratio"] == 0].set_index(p.loc[p["advance_ratio"] == 0, "rotational_speed"] / u.RPM)
    # the same numbers FAST-UAV's Propeller_Data.csv and APC_propellers_MR.csv carry
    assert_allclose(static.loc[2000.0, ["ct", "cp"]].to_numpy(dtype=float), [0.1102, 0.0428])
    assert p["source_row"].is_unique
    four = plugin.read(shared_data / "pyprop_usuaero" / "Props" / "apc-4blade_10x6" / "PER3_10x6-4.dat")
    assert (four.tables["prop_performance"]["blade_count"] == 4).all()


def test_real_conformance(shared_data):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(ApcPlugin(), shared_data / "pyprop_usuaero" / "Props" / "apcsf_9x3.8" / "PER3_9x38SF.dat")
