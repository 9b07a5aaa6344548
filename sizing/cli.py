"""``rotorbase size``, ``rotorbase sensitivity`` (and ``rotor``, from rotor_cli): thin commands.

Parsing and printing only; the physics is in rotorbase.sizing.closure and its steps.
"""

from __future__ import annotations

import math
from pathlib import Path

import click
import numpy as np

from rotorbase.errors import RotorbaseError
from rotorbase.output import emit, to_json
from rotorbase.units import INCH, MAH, MINUTE, parse_range


# display unit of a --vary variable -> (SI unit to parse in, factor SI -> display)
_DISPLAY = {"kg": ("kg", 1.0), "min": ("s", MINUTE), "in": ("m", INCH), "W": ("W", 1.0), "m": ("m", 1.0), "": ("", 1.0)}


def __getattr__(name):
    # `rotorbase rotor` is H4's group in rotor_cli.py, re-exported here (COMMANDS maps
    # "rotor" to this module); imported on use so that `size` never depends on it.
    if name == "rotor":
        from .rotor_cli import rotor

        return rotor
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _mission(path):
    from .mission import Mission

    return Mission.from_toml(path)


@click.command("size")
@click.argument("mission", required=False, type=click.Path(dir_okay=False))
@click.option("--laws", help='Law set: "vu2019" (default: the mission\'s `laws`) or a fitted laws JSON.')
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON (units in the key names).")
@click.option("--defaults", is_flag=True, help="Print every mission key with its default, unit and range, and exit.")
@click.option("--csv", "as_csv", is_flag=True, help="With --defaults: the table as CSV.")
def size(mission, laws, as_json, defaults, as_csv):
    """Size a multicopter for MISSION.toml: the smallest closing take-off mass and its parts.

    \b
    rotorbase size examples/mg1.toml
    rotorbase size examples/agri-quad-spraying.toml --json
    rotorbase size --defaults
    """
    if defaults:
        from .mission import defaults_table

        fmt = "json" if as_json else "csv" if as_csv else "text"
        click.echo(emit(defaults_table(), fmt))
        return
    if mission is None:
        raise click.UsageError("give a MISSION.toml (or --defaults)")
    from .closure import size as run

    result = run(_mission(mission), laws)
    if as_json:
        click.echo(to_json(result.to_dict()))
        return
    click.echo(report(result))


def report(r) -> str:
    """The readable report of a SizingResult."""
    import pandas as pd

    d = r.to_dict()
    n = r.rotor_count
    lines = [
        f"{r.mission}: GTOW {r.gtow:.3f} kg ({r.iterations} closure evaluations, laws {r.laws}, "
        f"{r.electrical_model} electrical model, {r.motor_model} motor model)",
        "",
    ]
    parts = pd.DataFrame(
        [
            ("payload", 1, r.payload_mass),
            ("avionics", 1, r.avionics_mass),
            (f"battery {r.cells}S {r.battery_capacity / MAH:.0f} mAh", 1, r.battery_mass),
            ("motor", n, r.motor_mass),
            ("ESC", n, r.esc_mass),
            ("propeller", n, r.propeller_mass),
            ("structure", 1, r.structure_mass),
            ("wires", 1, r.wire_mass),
        ],
        columns=["part", "count", "each [g]"],
    )
    parts["each [g]"] = parts["each [g]"] * 1e3
    parts["total [g]"] = parts["count"] * parts["each [g]"]
    lines += [emit(parts, "text", floatfmt="{:.1f}"), ""]
    rows = [
        ("battery capacity", d["battery_capacity_mAh"], "mAh", r.capacity_rule),
        ("battery", r.cells, "S", r.battery_rule),
        ("battery voltage (nominal)", d["battery_voltage_V"], "V", "hover bus %.2f V" % d["hover_bus_voltage_V"]),
        ("battery max current", d["battery_max_current_A"], "A", "limit %.0f A at C-rating" % d["battery_current_limit_A"]),
        ("max continuous current per ESC", d["max_continuous_current_A"], "A", ""),
        ("max power, all motors", d["max_power_W"], "W", "electrical input at max thrust"),
        ("max thrust, all rotors", d["max_thrust_N"], "N", "load factor %.3g" % d["load_factor"]),
        ("Kv", d["kv_rpm_per_V"], "rpm/V", r.kv_rule),
        ("max rpm", d["max_rpm"], "rpm", ""),
        ("hover rpm", d["hover_rpm"], "rpm", "throttle %.2f" % d["hover_throttle"]),
        ("hover power (battery)", d["hover_power_W"], "W", "shaft %.0f W per rotor, FM %.2f" % (d["hover_shaft_power_W"], d["hover_figure_of_merit"])),
        ("hover time at take-off mass", d["hover_time_min"], "min", ""),
        ("tip Mach at max thrust", d["tip_mach"], "-", "diameter %.3g in, pitch %.3g in" % (d["diameter_in"], d["pitch_in"])),
        ("resistances battery/ESC/motor", d["battery_resistance_mOhm"], "mOhm", "%.2f / %.2f mOhm" % (d["esc_resistance_mOhm"], d["motor_resistance_mOhm"])),
    ]
    lines += [emit(pd.DataFrame(rows, columns=["quantity", "value", "unit", "note"]), "text", floatfmt="{:.4g}"), ""]
    lines += ["profile:", emit(r.segments_frame(), "text", floatfmt="{:.4g}"), ""]
    for c in r.checks:
        lines.append(f"check {c['check']}: {c['value']:.3g} (limit {c['limit']:.3g}) {'ok' if c['ok'] else 'EXCEEDED'}")
    return "\n".join(lines)


def _parse_vary(spec: str):
    from .mission import VARIABLES

    if "=" not in spec:
        raise click.BadParameter(f"{spec!r}: write NAME=LO:HI, e.g. payload=5kg:15kg", param_hint="--vary")
    name, rng = (s.strip() for s in spec.split("=", 1))
    if name not in VARIABLES:
        import difflib

        close = difflib.get_close_matches(name, list(VARIABLES), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise click.BadParameter(f"{name!r} cannot be varied{hint}; choose from {', '.join(VARIABLES)}", param_hint="--vary")
    unit = VARIABLES[name][1]
    si_unit, factor = _DISPLAY[unit]
    lo, hi = parse_range(rng, si_unit, what=f"--vary {name}")
    if lo is None or hi is None:
        raise click.BadParameter(f"{spec!r}: give both ends, e.g. {name}=LO:HI", param_hint="--vary")
    return name, lo, hi, unit, factor


@click.command("sensitivity")
@click.argument("mission", type=click.Path(dir_okay=False))
@click.option("--vary", "varies", multiple=True, required=True,
              help="NAME=LO:HI with units, e.g. payload=5kg:15kg, flight_time=5min:20min, diameter=20in:30in (repeatable).")
@click.option("--steps", default=5, show_default=True, type=click.IntRange(2, 200), help="Values per variable.")
@click.option("--laws", help="Law set name or fitted laws JSON (default: the mission's).")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False), help="Write sensitivity.png, hover_time.png and mass_breakdown.png here.")
@click.option("--cells", "cells_list", default="6,12", show_default=True, help="Cell counts of the hover-time plot (with --plot).")
@click.option("--json", "as_json", is_flag=True, help="Output JSON records.")
@click.option("--csv", "as_csv", is_flag=True, help="Output CSV.")
def sensitivity(mission, varies, steps, laws, plot_dir, cells_list, as_json, as_csv):
    """GTOW of MISSION.toml against each varied input (the paper's Fig. 16), as a table.

    Each --vary changes one input over LO:HI in --steps values, the others kept; the
    missions are sized together (vectorised). Points that do not close show the reason.

    \b
    rotorbase sensitivity examples/agri-quad.toml --vary payload=5kg:15kg --vary flight_time=5min:20min
    rotorbase sensitivity examples/mg1.toml --vary diameter=18in:26in --plot figs/
    """
    import pandas as pd

    from .closure import size_many
    from .mission import VARIABLES

    base = _mission(mission)
    specs = [_parse_vary(v) for v in varies]
    missions, labels = [], []
    for name, lo, hi, unit, factor in specs:
        for v in np.linspace(lo, hi, steps):
            missions.append(base.with_value(name, float(v)))
            labels.append((name, float(v) / factor, unit or "-"))
    results, failures = size_many(missions, laws, errors="coerce")
    rows = []
    for k, ((name, value, unit), r) in enumerate(zip(labels, results)):
        row = {"variable": name, "value": value, "unit": unit, "meaning": VARIABLES[name][2]}
        if r is None:
            row.update({"gtow [kg]": math.nan, "battery capacity [mAh]": math.nan, "battery mass [kg]": math.nan,
                        "max power [W]": math.nan, "hover time [min]": math.nan, "note": _short(failures.get(k))})
        else:
            row.update({"gtow [kg]": r.gtow, "battery capacity [mAh]": r.battery_capacity / MAH,
                        "battery mass [kg]": r.battery_mass, "max power [W]": r.max_power,
                        "hover time [min]": r.hover_time / MINUTE, "note": "" if r.ok else "limit exceeded"})
        rows.append(row)
    table = pd.DataFrame(rows)
    fmt = "json" if as_json else "csv" if as_csv else "text"
    click.echo(emit(table, fmt))
    if plot_dir:
        from . import closure, plots

        out = Path(plot_dir)
        paths = [plots.sensitivity_plot(table.dropna(subset=["gtow [kg]"]), out / "sensitivity.png", title=base.name)]
        curves = {}
        try:
            cells = [int(c) for c in cells_list.split(",") if c.strip()]
        except ValueError:
            raise click.BadParameter(f"{cells_list!r}: give cell counts like 6,12", param_hint="--cells") from None
        times = np.linspace(0.5, 1.5, 6) * base.flight_time
        ms = [base.with_value("cells", c).with_value("flight_time", t) for c in cells for t in times]
        res, _ = size_many(ms, laws, errors="coerce")
        for j, c in enumerate(cells):
            chunk = [r for r in res[j * len(times):(j + 1) * len(times)] if r is not None]
            curves[f"{c}S LiPo"] = ([r.gtow for r in chunk], [r.hover_time / MINUTE for r in chunk])
        paths.append(plots.hover_time_plot(curves, out / "hover_time.png", title=base.name))
        try:
            design = closure.size(base, laws)
            paths.append(plots.mass_breakdown_plot(design.mass_breakdown(), out / "mass_breakdown.png", title=f"{base.name}: GTOW {design.gtow:.2f} kg"))
        except RotorbaseError as exc:
            click.echo(f"no mass breakdown: {exc}", err=True)
        for p in paths:
            click.echo(f"wrote {p}", err=True)


def _short(exc) -> str:
    if exc is None:
        return "does not close"
    text = str(exc)
    return text.split(". Residuals")[0]
