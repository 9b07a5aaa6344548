"""``rotorbase recommend``: the real builds that fly a mission, ranked. A thin command."""

from __future__ import annotations

from pathlib import Path

import click

OBJECTIVE_HELP = (
    "mass = lightest feasible build; hover-time = longest hover; cost = cheapest (builds with "
    "any unknown price are ranked after every priced build, by mass, and show cost '-'); "
    "pareto = the builds no other beats on GTOW, hover time and cost at once."
)


@click.command("recommend", context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("mission", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--top", "top", default=10, show_default=True, type=click.IntRange(1, 1000), help="Number of builds to list.")
@click.option("--objective", type=click.Choice(["mass", "hover-time", "cost", "pareto"]), default="mass", show_default=True, help=OBJECTIVE_HELP)
@click.option("--catalog", "catalog_dir", type=click.Path(file_okay=False, path_type=Path), envvar="ROTORBASE_CATALOG", default=None, show_envvar=True,
              help="Catalog directory (default: the per-user catalog); the bundled parts are included unless --no-bundled.")
@click.option("--no-bundled", is_flag=True, help="Use only the parts ingested into the catalog directory.")
@click.option("--json", "fmt", flag_value="json", help="Print the builds as a JSON list.")
@click.option("--csv", "fmt", flag_value="csv", help="Print the builds as CSV.")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path), help="Write hover time vs GTOW (PNG).")
@click.option("--exhaustive", is_flag=True, help="Brute force: evaluate every combination (same result, slower).")
@click.option("--explain", "explain_name", metavar="PART", help="Say why the part with this model name is in no build.")
@click.option("--per-motor", default=2, show_default=True, type=click.IntRange(0, 1000), help="Diversity: at most this many listed builds per motor model (0 = no limit); always one per motor-propeller pair.")
@click.option("--prop-model", type=click.Choice(["bemt", "generic"]), default="bemt", show_default=True,
              help="Model for propellers without measured data in the catalog (measured data always wins).")
@click.option("--no-progress", is_flag=True, help="No progress bar.")
def recommend(mission, top, objective, catalog_dir, no_bundled, fmt, plot_path, exhaustive, explain_name, per_motor, prop_model, no_progress):
    """List real motor x propeller x ESC x battery builds that fly MISSION.toml.

    Every build is evaluated with its real parts: the motor's Kv, resistance and no-load
    current (Drela's first-order model) driving the propeller (measured data, else the
    blade-element model from its diameter, pitch and blade count) on the real pack
    under sag; masses closed with the mission's structure and wire fractions into the
    take-off weight (GTOW). A build is
    listed only if it passes every limit: cells within the motor and ESC ranges, ESC
    continuous >= 1.2 x sustained and >= full-throttle current, ESC burst >= 1.1 x and
    battery C-rating >= 1.1 x full-throttle current, motor max current and power,
    thrust-to-weight >= load factor, hover throttle <= limit, tip Mach, propeller within
    75-100 % of the frame diameter and the motor's rated range, and the mission's charge
    <= the usable charge. The top-N is exact for the objective (branch and bound;
    --exhaustive checks it by brute force).

    \b
    Example:  rotorbase recommend examples/agri-quad.toml --top 5 --plot builds.png
    """
    from tqdm import tqdm

    from rotorbase.catalog import Catalog
    from rotorbase.output import emit, to_json
    from rotorbase.sizing.mission import Mission

    from .core import recommend as run
    from .explain import explain_part, plot

    m = Mission.from_toml(mission)
    cat = Catalog.open(catalog_dir, include_bundled=not no_bundled)
    tables = {k: cat.table(k) for k in ("motor", "propeller", "esc", "battery", "prop_performance")}
    bar = None

    def progress(n, total=None):
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, unit=" builds", unit_scale=True, desc="searching", disable=no_progress, leave=False, mininterval=0.5)
        bar.update(n)

    from .evaluate import kernels_cached

    if not kernels_cached():
        click.echo("compiling the build evaluator for this machine (first run only, about 30 s) ...", err=True)
    try:
        rec = run(m, tables, objective=objective, top=top, per_motor=per_motor, exhaustive=exhaustive, prop_model=prop_model, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    if plot_path is not None:
        plot(rec, plot_path)
        click.echo(f"plot written to {plot_path}", err=True)
    if explain_name:
        click.echo(explain_part(rec, explain_name)["text"])
        return
    if fmt == "json":
        click.echo(to_json(rec.builds))
    elif fmt == "csv":
        click.echo(emit(rec.table(), "csv"), nl=False)
    else:
        _text_report(rec, m)
    if not rec.builds:
        where = "above" if fmt is None else "(rerun without --json/--csv to see them)"
        click.echo(f"No build passes every limit: see the combinations rejected per limit {where}, and '--explain PART' for one part.", err=True)


def _text_report(rec, mission):
    from rotorbase.output import to_text

    from .explain import ideal_sizing, nearest_parts

    req = rec.requirements
    click.echo(
        f"{mission.name}: {req.rotor_count} rotors, payload {req.payload_mass:g} kg, {req.min_cells}S, "
        f"load factor {req.load_factor:.2f}, objective {rec.objective}"
    )
    click.echo(to_text(rec.table()) if rec.builds else "(no feasible build)")
    click.echo("\nCombinations rejected per limit (first limit that proves a combination infeasible):")
    click.echo(to_text(rec.rejection_table()))
    r = rec.result
    click.echo(f"total combinations {r.total:,}; fully evaluated {r.evaluated:,}")
    sizing, why = ideal_sizing(mission)
    if sizing is not None:
        click.echo("\nNearest real part to each ideal component (ideal sizing by 'rotorbase size'):")
        click.echo(to_text(nearest_parts(rec, sizing, _laws(mission))))
    else:
        click.echo(f"\n(no ideal sizing to match against: {why})")
    click.echo("\nAssumptions: " + "; ".join(rec.parts.assumptions))


def _laws(mission):
    from rotorbase.regressions import load_lawset

    return load_lawset(mission.laws)
