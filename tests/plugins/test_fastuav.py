"""The FAST-UAV (SizingLab) catalogue plugin: synthetic files and the real catalogues."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from rotorbase import units as u
from rotorbase.errors import SourceFormatError
from rotorbase.plugins.fastuav import FastUavPlugin, lipo_cells

MOTORS_HEADER = ("TYPE;Model;Kv_rpm_v;Kv_SI;Pole_number;Io_A;R_ohm;Mass_g;Imax_A;No_s;Voltage;Kt_Nm_A;Tnom_Nm;"
                 "Eta_efficiency;Icc_A;I_opt_A;Cf_Nm;Tmax_Nm;Estim -->;Mass_SL_g;Resistance_SL_ohm;Cf_SL_Nm")


def _write(path, lines):
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


@pytest.fixture()
def motors_csv(tmp_path):
    # Two windings of one maxon motor share a model name; the estimate columns hold
    # absurd values that must never reach the catalog.
    return _write(tmp_path / "Motors_Data.csv", [
        MOTORS_HEADER,
        "AXI;AXI 2808/16 GOLD LINE;1820;190.59;14;2;0.075;76;25;3;11.1;0.005;0.07;78;148;17;0.01;0.13;;999;205297;9",
        "maxon EC;EC 13 brushless;5000;523.6;2;0.168;0.021;19;4.08;1.6;6;0.0019;0.003;80;285;1;0.0003;0.005;;888;99999;8",
        "maxon EC;EC 13 brushless;2380;249.2;2;0.0786;0.091;19;2.06;3.2;12;0.004;0.003;80;131;1;0.0003;0.005;;777;88888;7",
    ])


def test_motors_vendor_columns_only(motors_csv):
    r = FastUavPlugin().read(motors_csv)
    m = r.tables["motor"]
    assert list(m["vendor"]) == ["AXI", "maxon EC", "maxon EC"]
    assert_allclose(m["mass"], [0.076, 0.019, 0.019], rtol=1e-12)  # exact g -> kg
    assert_allclose(m["kv"], np.array([1820, 5000, 2380]) * 2 * np.pi / 60, rtol=1e-12)
    assert_allclose(m["winding_resistance"], [0.075, 0.021, 0.091], rtol=1e-12)  # R_ohm, not Resistance_SL_ohm
    assert not {"Mass_SL_g", "Resistance_SL_ohm", "Cf_SL_Nm", "Kv_SI"} & set(m.columns)
    assert not np.isin([999, 888, 777, 205297, 99999, 88888], m.select_dtypes("number").to_numpy()).any()
    assert m["source_row"].tolist() == ["line 2", "line 3", "line 4"]
    # the repeated maxon name gets its winding values appended; the AXI name is untouched
    assert m["model"].tolist() == ["AXI 2808/16 GOLD LINE", "EC 13 brushless (5000 rpm/V, 6 V)",
                                   "EC 13 brushless (2380 rpm/V, 12 V)"]
    # largest LiPo count not above the rated voltage: 11.1 V -> 3S, 6 V -> 1S, 12 V -> 3S
    assert m["max_cells"].tolist() == [3, 1, 3]
    assert_allclose(m["max_voltage"], [11.1, 6.0, 12.0])


def test_lipo_cells_floor_is_exact_on_nominal_multiples():
    v = pd.Series([3.7, 7.4, 11.1, 14.8, 22.2, 44.4, 3.0, 6.0, 48.0])
    assert lipo_cells(v).tolist() == [1, 2, 3, 4, 6, 12, pd.NA, 1, 12]


def test_batteries_cells_parallel_and_built_names(tmp_path):
    f = _write(tmp_path / "Batteries_Data.csv", [
        "TYPE;Model;Voltage_V;Capacity_mAh;Discharge_Rate_C;Max_Burst_Discharge_Rate_C;Weight_g;Max_burst_current_A",
        "TATTU;TATTU;22.2;10000;25;50;1300;",
        "ProLiteX;TP5000-6SPX25L;22.2;5000;25;50;705;250",
        "Acme;Acme 4S2P 10000;14.8;10000;20;40;1100;400",
        "KOKAM;KOKAM SLPB98188216P;3.7;108000;20;30;870;",
    ])
    b = FastUavPlugin().read(f).tables["battery"]
    assert b["series"].tolist() == [6, 6, 4, 1]
    assert b["parallel"].tolist() == [1, 1, 2, 1]  # "98188216P" is a part number, not 98 million in parallel
    assert b["model"].iloc[0] == "TATTU 10000mAh 6S1P 25C"
    assert_allclose(b["capacity"], np.array([10000, 5000, 10000, 108000]) * 3.6)  # mAh -> C, exact
    assert_allclose(b["mass"], [1.3, 0.705, 1.1, 0.87])
    assert (b["chemistry"] == "LiPo").all()
    assert "internal_resistance" not in b.columns  # the source has none


def test_propeller_data_rpm_recovered_from_v_and_j(tmp_path):
    # One block of a 10x4.5 MR prop at 5000 rpm: V [mph] = J n D / 0.44704, rounded to
    # 0.1 mph as in the file; the plugin must get 5000 rpm back.
    d = 10 * 0.0254
    n = 5000 / 60
    js = np.round(np.arange(0, 0.6, 0.05), 2)
    lines = ["TYPE;Model;BETA;J_adv-ratio;V_mph;Efficiency;Ct;Cp;PWR_Hp;Torque_In-Lbf;Thrust_Lbf;DIAMETER_IN;Ct*;Cp*"]
    for j in js:
        v = round(j * n * d / 0.44704, 1)
        lines.append(f"APC MR;APC MR;0.45;{j};{v};0.5;0.11;0.044;0.01;0.5;1.0;10;0.1;0.04")
    # a second block (J restarts) at 3000 rpm
    for j in js:
        v = round(j * 3000 / 60 * d / 0.44704, 1)
        lines.append(f"APC MR;APC MR;0.45;{j};{v};0.5;0.11;0.044;0.01;0.5;1.0;10;0.1;0.04")
    r = FastUavPlugin().read(_write(tmp_path / "Propeller_Data.csv", lines))
    p = r.tables["prop_performance"]
    assert_allclose(p["rotational_speed"].iloc[: len(js)], 5000 * u.RPM)
    assert_allclose(p["rotational_speed"].iloc[len(js):], 3000 * u.RPM)
    assert (p["model"] == "10x4.5MR").all() and (p["vendor"] == "APC").all()
    assert not p["measured"].any()
    assert_allclose(p["pitch"], 4.5 * 0.0254)
    assert p["source_row"].is_unique


def test_unreadable_number_is_an_issue(tmp_path):
    f = _write(tmp_path / "ESC_data.csv", ["TYPE;Model;I_max_A;Mass_g;V_max_V;Power_max_W",
                                           "YGE;YGE 60;60;49,5;22.2;1332", "YGE;YGE 90;90;heavy;44.4;3996"])
    r = FastUavPlugin().read(f)
    e = r.tables["esc"]
    assert_allclose(e["mass"].iloc[0], 0.0495)  # a decimal comma is still a number
    assert np.isnan(e["mass"].iloc[1])
    assert [(i.source_row, i.column, i.value, i.rule) for i in r.issues] == [("line 3", "Mass_g", "heavy", "parse")]


def test_apc_static_coefficients_from_thrust_and_torque(tmp_path):
    head = ("LINE;COMP;TYPE;RPM;DIAMETER(IN);PITCH(IN);BLADE(nb);THRUST(LBF);POWER(HP);TORQUE(IN.LBF);Cp;Ct;"
            "AREA(m^2);THRUST(N);POWER(W);ANGLE;EFF;N.D")
    f = _write(tmp_path / "APC_STATIC.csv", [
        head,
        "1;1;MR;1000;10;4.5;2;0.03;0.01;0.02;0.04;0.11;0.05;0.13;7.457;0.45;60;10000",
        "2;1;MR;10000;10;4.5;2;3.33;0.36;2.30;0.05;0.12;0.05;14.81;268;0.45;60;100000",
        "3;2;NULL;9000;9;6;3;2.50;0.30;2.00;0.07;0.14;0.04;11.12;224;0.67;60;81000",
    ])
    p = FastUavPlugin().read(f).tables["prop_performance"]
    assert p["model"].tolist() == ["10x4.5MR", "10x4.5MR", "9x6-3"]
    d, n = 0.254, 10000 / 60
    # 1000 rpm: 0.03 lbf is coarser than the printed 0.11, so the printed values are kept
    assert_allclose([p["ct"].iloc[0], p["cp"].iloc[0]], [0.11, 0.04])
    assert_allclose(p["ct"].iloc[1], 3.33 * u.POUND_FORCE / (1.225 * n**2 * d**4), rtol=1e-12)
    assert_allclose(p["cp"].iloc[1], 2 * np.pi * 2.30 * u.INCH_POUND_FORCE / (1.225 * n**2 * d**5), rtol=1e-12)
    assert p["blade_count"].tolist() == [2, 2, 3] and (p["advance_ratio"] == 0).all()


def test_header_decides_not_the_name(tmp_path, motors_csv):
    renamed = tmp_path / "whatever.csv"
    renamed.write_bytes(motors_csv.read_bytes())
    plugin = FastUavPlugin()
    assert plugin.sniff(renamed)
    assert "motor" in plugin.read(renamed).tables
    other = _write(tmp_path / "Motors_Data_other.csv", ["a;b;c", "1;2;3"])
    assert not plugin.sniff(other)
    with pytest.raises(SourceFormatError, match="not one of the FAST-UAV catalogues"):
        plugin.read(other)


def test_conformance_on_synthetic_sample(motors_csv):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(FastUavPlugin(), motors_csv)


# ----------------------------------------------------------------------- real data


@pytest.fixture(scope="module")
def fast(shared_data):
    d = shared_data / "fastuav"
    plugin = FastUavPlugin()
    return {f: plugin.read(d / f) for f in ("Motors_Data.csv", "ESC_data.csv", "Batteries_Data.csv",
                                             "APC_propellers.csv", "APC_propellers_MR.csv", "Propeller_Data.csv")}


def test_real_row_counts(fast):
    # data README: 204 motors, 74 ESCs, 131 packs, 791 APC products, 52 MR props, 2,820 points
    assert len(fast["Motors_Data.csv"].tables["motor"]) == 204
    assert len(fast["ESC_data.csv"].tables["esc"]) == 74
    assert len(fast["Batteries_Data.csv"].tables["battery"]) == 131
    assert len(fast["Propeller_Data.csv"].tables["prop_performance"]) == 2820
    # 57 "Bundle" rows + one six-pack (9x5(6)) left out, counted in the notes
    props = fast["APC_propellers.csv"].tables["propeller"]
    assert len(props) == 791 - 58
    assert any(n.startswith("58 bundle") for n in fast["APC_propellers.csv"].notes)
    mr = fast["APC_propellers_MR.csv"]
    assert len(mr.tables["propeller"]) == 50 and "prop_performance" not in mr.tables
    for r in fast.values():
        for df in r.tables.values():
            assert df["source_row"].is_unique


def test_real_known_rows(fast):
    m = fast["Motors_Data.csv"].tables["motor"].set_index("model")
    kde = m.loc["KDE2814XF-775"]
    assert kde["vendor"] == "KDEDirect"
    assert_allclose(kde["mass"], 0.095, rtol=1e-12)
    # SizingLab's own Kv_SI column (81.15781022 rad/s/V) checks the rpm/V conversion
    assert_allclose(kde["kv"], 81.15781022, rtol=1e-9)
    assert kde["poles"] == 12 and kde["max_cells"] == 3
    # the scaling-law resistances reach 205,297 ohm; the vendor ones stay below 10 ohm
    assert m["winding_resistance"].max() < 10.0
    e = fast["ESC_data.csv"].tables["esc"].set_index("model").loc["YGE 60 HV"]
    assert_allclose([e["continuous_current"], e["mass"], e["max_voltage"]], [60, 0.049, 44.4])
    assert e["max_cells"] == 12
    b = fast["Batteries_Data.csv"].tables["battery"].set_index("model").loc["TP5000-6SPX25L"]
    assert (b["series"], b["parallel"]) == (6, 1)
    assert_allclose([b["capacity"], b["mass"], b["c_rating"], b["c_rating_burst"]], [18000.0, 0.705, 25, 50])


def test_real_apc_list(fast):
    p = fast["APC_propellers.csv"].tables["propeller"].set_index("model")
    mr = p.loc["10x4.5MR"]
    assert_allclose(mr["mass"], 0.53 * u.OUNCE, rtol=1e-12)  # "0.53 oz." per propeller
    assert_allclose([mr["diameter"], mr["pitch"]], [0.254, 4.5 * 0.0254])
    assert mr["family"] == "APC MR" and mr["blade_count"] == 2
    assert p.loc["10x6-4", "blade_count"] == 4 and p.loc["13.4x13.5-3", "blade_count"] == 3
    assert p.loc["28x20C(P-51)", "material"] == "carbon"
    assert not p.index.str.contains(r"-B4$").any()


def test_real_propeller_data_rpm(fast):
    p = fast["Propeller_Data.csv"].tables["prop_performance"]
    rpm = p["rotational_speed"] / u.RPM
    # every recovered block speed is a whole thousand, as in APC's PER3 tables
    assert_allclose(np.mod(rpm, 1000.0), 0.0, atol=1e-6)
    first = p.iloc[0]
    assert first["model"] == "10x4.5MR"
    assert_allclose(rpm.iloc[0], 2000.0)
    # APC's PER3 file for this prop prints Ct 0.1102, Cp 0.0428 at J=0, 2000 rpm
    assert_allclose([first["ct"], first["cp"]], [0.1102, 0.0428])


def test_real_apc_static(shared_data):
    r = FastUavPlugin().read(shared_data / "droneapp_legacy" / "APC_STATIC-data-all-props.csv")
    p = r.tables["prop_performance"]
    assert len(p) == 9498 and p["source_row"].is_unique  # data README: 9,498 rows, 485 props
    mr = p[p["model"] == "10x4.5MR"].set_index(p.loc[p["model"] == "10x4.5MR", "rotational_speed"] / u.RPM)
    # APC's PER3 file of the same prop prints Ct 0.1154 at 10,000 rpm, J = 0; the
    # recomputed value agrees to the 0.01 lbf rounding of the thrust (about 0.3 % here)
    assert_allclose(mr.loc[10000.0, "ct"], 0.1154, rtol=5e-3)


def test_real_conformance(shared_data):
    testing = pytest.importorskip("rotorbase.plugins.testing")
    testing.check_plugin(FastUavPlugin(), shared_data / "fastuav" / "Motors_Data.csv")
