"""Design studies: a grid or sample of missions, sized (and recommended) in bulk.

A sweep file (TOML) names a base mission and the inputs to vary::

    base = "agri-quad.toml"            # relative to the sweep file
    chunk = 8                          # missions per task (default 8)

    [grid]                             # every combination (cartesian product)
    payload = { from = "4 kg", to = "16 kg", steps = 7 }
    flight_time = ["8 min", "12 min", "16 min", "20 min", "25 min"]
    rotor_count = [4, 6, 8]

    [sample]                           # or: a space-filling sample (scipy.stats.qmc)
    n = 256
    method = "sobol"                   # sobol | lhs | random
    seed = 1
    payload = { from = "4 kg", to = "16 kg" }

    [recommend]                        # optional: top builds per mission
    top = 3
    objective = "mass"

The variables are those of :data:`rotorbase.sizing.mission.VARIABLES`; each value is
written with its unit. Missions run in chunks, serially or on dask.distributed (the
optional extra ``rotorbase[dask]``); every chunk is one pure function call on plain
data, so both give identical results. Finished chunks are written to
``<out>.partial/`` as they complete, so an interrupted sweep resumes where it stopped;
the final table (one row per mission) is written atomically.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from rotorbase.errors import MissionError, RotorbaseError, SizingError
from rotorbase.units import parse_quantity, registry

SAMPLE_METHODS = ("sobol", "lhs", "random")


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep: the base mission data and the list of variations (SI values)."""

    base: dict  # the base mission as parsed TOML (unit strings)
    base_source: str
    variables: tuple[str, ...]
    points: tuple[tuple[float, ...], ...]  # one tuple of SI values per mission
    chunk: int = 8
    recommend: dict = field(default_factory=dict)
    source: str = "sweep"

    @property
    def size(self) -> int:
        return len(self.points)

    def fingerprint(self) -> str:
        """Identifies the study, so that a resume never mixes two different sweeps."""
        blob = json.dumps(
            {"base": self.base, "variables": self.variables, "points": self.points, "recommend": self.recommend},
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def tasks(self) -> list[list[dict]]:
        """The missions as chunks of plain records ``{mission_id, <var>: SI value}``."""
        records = [{"mission_id": i, **dict(zip(self.variables, p))} for i, p in enumerate(self.points)]
        return [records[i : i + self.chunk] for i in range(0, len(records), self.chunk)]


def _si_unit(unit: str):
    if not unit:
        return ""
    return str(registry().Quantity(1.0, unit).to_base_units().units)


def _variable(name: str, where: str):
    from rotorbase.sizing.mission import VARIABLES, _did_you_mean

    if name not in VARIABLES:
        raise MissionError(f"{where}: cannot vary {name!r}; the variables are: {', '.join(VARIABLES)}{_did_you_mean(name, VARIABLES)}")
    _attr, unit, _doc = VARIABLES[name]
    return _si_unit(unit)


def _value(raw, unit: str, what: str) -> float:
    if unit:
        return parse_quantity(raw, unit, what=what)
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise MissionError(f"{what} = {raw!r}: expected a plain number")
    return float(raw)


def _axis(name: str, spec, unit: str, where: str, *, need_steps: bool) -> tuple[float, float, int] | list[float]:
    what = f"{where}.{name}"
    if isinstance(spec, list):
        if not spec:
            raise MissionError(f"{what}: the list of values is empty")
        return [_value(v, unit, what) for v in spec]
    if isinstance(spec, dict):
        unknown = set(spec) - {"from", "to", "steps"}
        if unknown or "from" not in spec or "to" not in spec:
            raise MissionError(f"{what}: write {{ from = ..., to = ..., steps = N }} (got keys {sorted(spec)})")
        lo, hi = _value(spec["from"], unit, what), _value(spec["to"], unit, what)
        if hi < lo:
            raise MissionError(f"{what}: 'from' ({spec['from']}) is above 'to' ({spec['to']})")
        steps = spec.get("steps")
        if need_steps:
            if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
                raise MissionError(f"{what}.steps = {steps!r}: give a whole number of steps >= 1")
            return list(np.linspace(lo, hi, steps)) if steps > 1 else [lo]
        return (lo, hi, 0)
    raise MissionError(f"{what} = {spec!r}: give a list of values or {{ from = ..., to = ..., steps = N }}")


def load_sweep(path) -> Sweep:
    """Read a sweep file; errors name the key, the value and the fix."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise MissionError(f"cannot read sweep file {p}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise MissionError(f"{p}: not valid TOML ({exc})") from None
    unknown = set(data) - {"base", "chunk", "grid", "sample", "recommend", "mission"}
    if unknown:
        raise MissionError(f"{p}: unknown keys {sorted(unknown)}; a sweep has base (or [mission]), chunk, [grid] or [sample], [recommend]")
    if ("base" in data) == ("mission" in data):
        raise MissionError(f"{p}: give the base mission either as base = \"FILE.toml\" or as a [mission] table (one of the two)")
    if "base" in data:
        base_path = (p.parent / str(data["base"])).resolve()
        try:
            base = tomllib.loads(base_path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise MissionError(f"{p}: base = {data['base']!r}: cannot read {base_path.name}: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise MissionError(f"{p}: base mission {base_path.name} is not valid TOML ({exc})") from None
        base_source = str(base_path)
    else:
        base, base_source = dict(data["mission"]), f"{p}[mission]"
    if ("grid" in data) == ("sample" in data):
        raise MissionError(f"{p}: give exactly one of [grid] (all combinations) or [sample] (n points)")
    chunk = data.get("chunk", 8)
    if not isinstance(chunk, int) or isinstance(chunk, bool) or chunk < 1:
        raise MissionError(f"{p}: chunk = {chunk!r}: give a whole number of missions per task >= 1")
    if "grid" in data:
        grid = data["grid"]
        names = tuple(grid)
        if not names:
            raise MissionError(f"{p}: [grid] is empty; add variables such as payload = [\"4 kg\", \"8 kg\"]")
        axes = [_axis(n, grid[n], _variable(n, f"{p} [grid]"), f"[grid]", need_steps=True) for n in names]
        points = tuple(tuple(float(v) for v in combo) for combo in itertools.product(*axes))
    else:
        sample = dict(data["sample"])
        n = sample.pop("n", None)
        method = sample.pop("method", "sobol")
        seed = sample.pop("seed", 0)
        if not isinstance(n, int) or isinstance(n, bool) or n < 1:
            raise MissionError(f"{p}: [sample] n = {n!r}: give the number of missions, a whole number >= 1")
        if method not in SAMPLE_METHODS:
            raise MissionError(f"{p}: [sample] method = {method!r}; choose one of {', '.join(SAMPLE_METHODS)}")
        names = tuple(sample)
        if not names:
            raise MissionError(f"{p}: [sample] names no variable; add e.g. payload = {{ from = \"4 kg\", to = \"16 kg\" }}")
        bounds = [_axis(v, sample[v], _variable(v, f"{p} [sample]"), "[sample]", need_steps=False) for v in names]
        if any(isinstance(b, list) for b in bounds):
            raise MissionError(f"{p}: [sample] variables take a range {{ from = ..., to = ... }}, not a list")
        unit_points = _unit_sample(method, n, len(names), seed)
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        points = tuple(tuple(float(x) for x in row) for row in lo + unit_points * (hi - lo))
    rec = dict(data.get("recommend", {}))
    unknown = set(rec) - {"top", "objective", "catalog", "include_bundled"}
    if unknown:
        raise MissionError(f"{p}: [recommend] unknown keys {sorted(unknown)}; it takes top, objective, catalog, include_bundled")
    if rec and "catalog" in rec:
        rec["catalog"] = str((p.parent / rec["catalog"]).resolve())
    return Sweep(base, base_source, names, points, chunk, rec, str(p))


def _unit_sample(method: str, n: int, d: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    if method == "sobol":
        # scramble keeps the points space-filling for any n (n need not be a power of 2).
        return qmc.Sobol(d, scramble=True, seed=seed).random(n)
    if method == "lhs":
        return qmc.LatinHypercube(d, seed=seed).random(n)
    return np.random.default_rng(seed).random((n, d))


# ----------------------------------------------------------------------- the work
def run_chunk(chunk: list[dict], base: dict, base_source: str, recommend: dict, tables=None) -> pd.DataFrame:
    """Size (and recommend) one chunk of missions. Pure: plain data in, a table out.

    A mission that cannot be sized is a row with ``status`` "no-closure" or "error" and
    its message, never an exception: one bad corner of a study must not stop the rest.
    """
    from rotorbase.sizing.closure import size
    from rotorbase.sizing.mission import Mission

    base_mission = Mission.from_dict(base, source=base_source, default_name=Path(base_source).stem)
    rows = []
    for rec in chunk:
        row = dict(rec)
        try:
            mission = base_mission
            for name, value in rec.items():
                if name != "mission_id":
                    mission = mission.with_value(name, value)
            result = size(mission)
            row.update({k: v for k, v in result.to_dict().items() if _scalar(v)})
            row["status"], row["message"] = "ok", ""
            if recommend:
                row.update(_recommend_columns(mission, result, recommend, tables))
        except SizingError as exc:
            row["status"], row["message"] = "no-closure", str(exc)
        except RotorbaseError as exc:
            row["status"], row["message"] = "error", str(exc)
        rows.append(row)
    return pd.DataFrame(rows)


def _scalar(v) -> bool:
    return v is None or isinstance(v, (int, float, str, bool, np.integer, np.floating))


def _recommend_columns(mission, sizing_result, options: dict, tables) -> dict:
    from rotorbase.sizing.recommend import recommend_builds

    top = int(options.get("top", 3))
    result = recommend_builds(mission, tables=tables, top=top, objective=options.get("objective", "mass"), sizing=sizing_result)
    out = {"feasible_builds": int(result.feasible_count)}
    builds = result.builds_records()
    for i in range(top):
        b = builds[i] if i < len(builds) else None
        pre = f"build{i + 1}_"
        out[pre + "motor"] = f"{b['motor']['vendor']} {b['motor']['model']}" if b else None
        out[pre + "propeller"] = f"{b['propeller']['vendor']} {b['propeller']['model']}" if b else None
        out[pre + "esc"] = f"{b['esc']['vendor']} {b['esc']['model']}" if b else None
        out[pre + "battery"] = (
            f"{b['battery']['packs']} x {b['battery']['vendor']} {b['battery']['model']}" if b else None
        )
        out[pre + "gtow_kg"] = b["gtow_kg"] if b else math.nan
        out[pre + "hover_time_min"] = b["hover_time_min"] if b else math.nan
    return out


def _load_tables(recommend: dict):
    """The catalog part tables for the recommender, read once and shipped to workers."""
    if not recommend:
        return None
    from rotorbase.catalog import Catalog

    cat = Catalog.open(recommend.get("catalog"), include_bundled=recommend.get("include_bundled", True))
    return {k: cat.table(k) for k in ("motor", "propeller", "esc", "battery", "prop_performance")}


# --------------------------------------------------------------------- the runner
def _atomic_parquet(df: pd.DataFrame, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    df.to_parquet(tmp, index=False)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _partial_dir(out: Path) -> Path:
    return out.with_name(out.name + ".partial")


def _done_chunks(partial: Path, fingerprint: str) -> dict[int, Path]:
    meta = partial / "SWEEP.json"
    if not meta.exists():
        return {}
    info = json.loads(meta.read_text())
    if info.get("fingerprint") != fingerprint:
        raise MissionError(
            f"{partial} holds partial results of a different sweep (its inputs changed); "
            f"delete that folder or run with --restart to start over"
        )
    return {int(f.stem.split("-")[1]): f for f in partial.glob("chunk-*.parquet")}


def run_sweep(sweep: Sweep, out, *, scheduler: str | None = None, restart: bool = False, progress: bool = False) -> pd.DataFrame:
    """Run ``sweep``, writing ``out`` (Parquet); resume from ``<out>.partial`` if there.

    Parameters
    ----------
    scheduler : None, "local", "local:N" or a scheduler address
        None runs serially in this process; "local[:N]" starts a dask LocalCluster of
        N worker processes (default: the machine's cores); anything else is the address
        of a running dask scheduler (``tcp://host:8786``).
    """
    import shutil

    out = Path(out)
    partial = _partial_dir(out)
    if restart and partial.exists():
        shutil.rmtree(partial)
    fp = sweep.fingerprint()
    done = _done_chunks(partial, fp)
    partial.mkdir(parents=True, exist_ok=True)
    (partial / "SWEEP.json").write_text(json.dumps({"fingerprint": fp, "source": sweep.source, "missions": sweep.size}))
    tasks = sweep.tasks()
    todo = [(i, t) for i, t in enumerate(tasks) if i not in done]
    bar = _bar(progress, total=sweep.size, initial=sum(len(tasks[i]) for i in done))
    tables = _load_tables(sweep.recommend) if todo else None

    def finished(i, df):
        _atomic_parquet(df, partial / f"chunk-{i:06d}.parquet")
        if bar is not None:
            bar.update(len(tasks[i]))

    try:
        if scheduler is None:
            for i, t in todo:
                finished(i, run_chunk(t, sweep.base, sweep.base_source, sweep.recommend, tables))
        else:
            _run_dask(todo, sweep, tables, scheduler, finished)
    finally:
        if bar is not None:
            bar.close()
    parts = [pd.read_parquet(f) for f in sorted(partial.glob("chunk-*.parquet"))]
    result = pd.concat(parts, ignore_index=True).sort_values("mission_id", kind="stable").reset_index(drop=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    _atomic_parquet(result, out)
    shutil.rmtree(partial)
    return result


def _bar(progress: bool, total: int, initial: int):
    if not progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="mission", desc="sweep", mininterval=0.5, file=None)


def _run_dask(todo, sweep: Sweep, tables, scheduler: str, finished) -> None:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise RotorbaseError(
            "--scheduler needs dask.distributed, an optional extra: pip install 'rotorbase[dask]' "
            "(or run without --scheduler to sweep serially)"
        ) from None
    cluster = None
    if scheduler == "local" or scheduler.startswith("local:"):
        n = scheduler.partition(":")[2]
        if n and not n.isdigit():
            raise RotorbaseError(f"--scheduler {scheduler!r}: write local or local:N with N a number of workers")
        workers = int(n) if n else (os.cpu_count() or 1)
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise RotorbaseError(f"cannot reach the dask scheduler at {scheduler!r} ({exc}); start one or use --scheduler local") from None
    try:
        shared = client.scatter(tables, broadcast=True) if tables is not None else None
        futures = {}
        for i, t in todo:
            fut = client.submit(run_chunk, t, sweep.base, sweep.base_source, sweep.recommend, shared, pure=False)
            futures[fut] = i
        for fut in as_completed(futures):
            finished(futures[fut], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
