"""Markdown tables for the README: Table 2 of Vu et al. (2019) beside rotorbase, the
agriculture quadcopter, and the effect of the mission profile (spraying, forward flight).

Run from the repository root:

    python benchmarks/paper_tables.py            # all tables
    python benchmarks/paper_tables.py --table 2  # only Table 2 (also: quad, profiles)

Everything is computed on the spot from examples/*.toml with the vu2019 laws.
"""

from __future__ import annotations

import argparse
import warnings
from dataclasses import replace
from pathlib import Path

from rotorbase.regressions import load_lawset
from rotorbase.sizing import Mission, size_many
from rotorbase.sizing.mission import Segment
from rotorbase.units import MAH, RPM

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# Table 2 of the paper: quantity, unit, paper, DJI, getter on a SizingResult (in the unit)
TABLE2 = [
    ("GTOW", "g", 21680, 22500, lambda r: r.gtow * 1e3),
    ("Battery capacity", "mAh", 13097, 12000, lambda r: r.battery_capacity / MAH),
    ("Max continuous current (per ESC)", "A", 25.3, 25, lambda r: r.max_continuous_current),
    ("Max power consumption (all motors)", "W", 6252, 6400, lambda r: r.max_power),
    ("Kv", "rpm/V", 113.5, 130, lambda r: r.kv / RPM),
    ("Battery mass", "g", 3326.1, 3700, lambda r: r.battery_mass * 1e3),
    ("Frames and wires", "g", 5425, 5832, lambda r: r.frame_and_wires_mass * 1e3),
    ("ESC mass (no cables)", "g", 23.72, 55, lambda r: r.esc_mass * 1e3),
    ("Motor mass (no cables)", "g", 234.2, 230, lambda r: r.motor_mass * 1e3),
    ("Propeller mass", "g", 59.95, 58, lambda r: r.propeller_mass * 1e3),
]


def _fmt(v):
    return f"{v:,.4g}" if abs(v) < 1000 else f"{v:,.0f}"


def table2(laws) -> str:
    mg1 = Mission.from_toml(EXAMPLES / "mg1.toml")
    variants = [mg1, replace(mg1, electrical_model="paper"), replace(mg1, cd0=0.010), replace(mg1, cd0=0.015)]
    (phys, paper, lo, hi), _ = size_many(variants, laws)
    lines = [
        "| Quantity | Unit | Paper | DJI | rotorbase | vs paper | vs DJI | rotorbase, eq 12 as printed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, unit, p, dji, get in TABLE2:
        v = get(phys)
        lines.append(f"| {name} | {unit} | {_fmt(p)} | {_fmt(dji)} | {_fmt(v)} | {100 * (v / p - 1):+.1f} % | "
                     f"{100 * (v / dji - 1):+.1f} % | {_fmt(get(paper))} |")
    lines += [
        "",
        f"Hover: {phys.hover_rotational_speed / RPM:.0f} rpm, {phys.hover_shaft_power:.0f} W shaft per rotor, "
        f"figure of merit {phys.hover_figure_of_merit:.2f}; tip Mach at max thrust {phys.tip_mach:.2f}; "
        f"{phys.iterations} closure evaluations. GTOW with cd0 = 0.010 / 0.015 instead of 0.012: "
        f"{lo.gtow:.2f} / {hi.gtow:.2f} kg.",
        "",
        "Inputs rotorbase chose where the paper is silent (examples/mg1.toml): N_b = 2, pitch 7 in (DJI 2170), "
        "linear airfoil Cl_alpha = 5.65 /rad, Cd0 = 0.012, b = 1.25 (80 % usable), f = 1.8, I_0 = 1 A, "
        "M_crit = 0.7, ISA sea level; physical electrical model and the paper's motor equations (13)-(14).",
    ]
    return "\n".join(lines)


def agri_quad(laws) -> str:
    quad = Mission.from_toml(EXAMPLES / "agri-quad.toml")
    (r, paper), _ = size_many([quad, replace(quad, electrical_model="paper")], laws)
    lines = ["| Quantity | Unit | rotorbase | rotorbase, eq 12 as printed |", "|---|---|---|---|"]
    for name, unit, _p, _d, get in TABLE2:
        lines.append(f"| {name} | {unit} | {_fmt(get(r))} | {_fmt(get(paper))} |")
    lines += ["", f"Hover {r.hover_rotational_speed / RPM:.0f} rpm, tip Mach at max thrust {r.tip_mach:.2f}, "
              f"battery {r.battery_rule}; inputs as for the MG-1 with Table 1's 4 x 30 in (pitch 10 in), "
              "224 g avionics and 15 min hover (examples/agri-quad.toml)."]
    return "\n".join(lines)


def profiles(laws) -> str:
    quad = Mission.from_toml(EXAMPLES / "agri-quad.toml")
    spray = Mission.from_toml(EXAMPLES / "agri-quad-spraying.toml")
    cases = [
        ("hover 15 min, full payload (agri-quad.toml)", quad),
        ("hover 13.5 min + full throttle 10 % of the time", replace(quad, profile=(Segment("hover", duration=900.0),
                                                                                Segment("full_throttle", share=0.1)))),
        ("forward flight 8 m/s for 15 min, full payload", replace(quad, profile=(Segment("forward", duration=900.0, speed=8.0),))),
        ("spray 1 L/min hovering 10 min, then hover 5 min", replace(spray, profile=(replace(spray.profile[0], speed=0.0), spray.profile[1]))),
        ("spray 1 L/min at 8 m/s 10 min, then hover 5 min (agri-quad-spraying.toml)", spray),
    ]
    res, _ = size_many([m for _, m in cases], laws)
    lines = ["| Mission (agriculture quadcopter, 4 x 30 in, 12S, 10 kg) | GTOW [kg] | capacity [mAh] | battery [kg] | max power [W] |",
             "|---|---|---|---|---|"]
    for (label, _), r in zip(cases, res):
        lines.append(f"| {label} | {r.gtow:.2f} | {r.battery_capacity / MAH:,.0f} | {r.battery_mass:.2f} | {r.max_power:,.0f} |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", choices=["2", "quad", "profiles", "all"], default="all")
    args = ap.parse_args(argv)
    laws = load_lawset("vu2019")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if args.table in ("2", "all"):
            print("### Table 2 (DJI Agras MG-1) vs rotorbase\n")
            print(table2(laws))
            print()
        if args.table in ("quad", "all"):
            print("### Agriculture quadcopter (Table 1 inputs)\n")
            print(agri_quad(laws))
            print()
        if args.table in ("profiles", "all"):
            print("### Mission profiles\n")
            print(profiles(laws))


if __name__ == "__main__":
    main()
