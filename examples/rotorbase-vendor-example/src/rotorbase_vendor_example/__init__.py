"""An example third-party rotorbase vendor plugin: ACME Propulsion spec sheets.

ACME Propulsion (a made-up vendor) publishes its catalog as JSON Lines: a first line
describing the catalog, then one JSON object per product, in the units of its printed
spec sheets (ounces, milliohms, rpm/V, inches, millimetres)::

    {"acme_catalog": "2.1", "vendor": "ACME Propulsion", "issued": "2024-03-01", "currency": "USD"}
    {"type": "motor", "sku": "AM-2814-700", "name": "Thrustline 2814 700KV", "kv": 700,
     "weight_oz": 3.88, "rm_mohm": 62, "no_load": {"current_a": 1.1, "voltage_v": 10},
     "max_current_a": 35, "max_power_w": 520, "cells": "3-6S", "stator_mm": "28x14",
     "prop_range_in": [10, 13], "msrp": 39.9}
    {"type": "esc", "sku": "AE-60-HV", "name": "Vector 60A HV",
     "current_a": {"continuous": 60, "burst": 80}, "weight_oz": 2.12, "r_on_mohm": 1.4,
     "cells": "6-12S", "msrp": 89.0}

:class:`AcmePlugin` turns such a file into rotorbase's canonical motor and ESC tables in
SI units. It is a template for writing a plugin: declare metadata, recognise the format
cheaply in ``sniff``, convert at the edge in ``read``, report unreadable values as
``RowIssue`` entries, and leave validation and provenance to rotorbase.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from rotorbase import units
from rotorbase.errors import SourceFormatError
from rotorbase.plugins.base import ReadResult, RowIssue, VendorPlugin

__version__ = "0.1.0"
__all__ = ["AcmePlugin", "sample_path"]

#: Catalog format versions this plugin understands (major version of "acme_catalog").
SUPPORTED_MAJOR = "2"
DEFAULT_VENDOR = "ACME Propulsion"


def sample_path() -> Path:
    """A small ACME catalog shipped with the package (used by the conformance tests)."""
    return Path(str(resources.files(__package__) / "data" / "acme-catalog-2024.jsonl"))


def _numbers(df: pd.DataFrame, column: str, records: pd.Series, issues: list, kind: str) -> pd.Series:
    """Column ``column`` as floats; values that are present but not numbers become RowIssues."""
    if column not in df.columns:
        return pd.Series(np.nan, index=df.index, dtype="float64")
    raw = df[column]
    num = pd.to_numeric(raw, errors="coerce").astype("float64")
    bad = num.isna() & raw.notna()
    for i in np.flatnonzero(bad.to_numpy()):
        issues.append(
            RowIssue(
                source_row=records.iat[i],
                column=column,
                value=raw.iat[i],
                rule="parse",
                message=f"{column} = {raw.iat[i]!r} is not a number; ACME sheets give it as a plain number",
                kind=kind,
            )
        )
    return num


def _cell_range(cells: pd.Series) -> tuple[pd.Series, pd.Series]:
    """'3-6S' -> (3, 6); '6S' -> (6, 6)."""
    parts = cells.astype("str").str.extract(r"^\s*(\d+)\s*(?:-\s*(\d+))?\s*[sS]\s*$")
    low = pd.to_numeric(parts[0], errors="coerce")
    high = pd.to_numeric(parts[1], errors="coerce").fillna(low)
    return low.astype("Int64"), high.astype("Int64")


class AcmePlugin(VendorPlugin):
    """ACME Propulsion JSON Lines catalogs (motors and ESCs)."""

    name = "acme"
    version = __version__
    description = "ACME Propulsion JSON Lines spec sheets (motors, ESCs; oz, mOhm)"
    kinds = ("motor", "esc")
    patterns = ("*.jsonl", "*.acme.json")
    vendor = DEFAULT_VENDOR

    def sniff(self, path: Path) -> bool:
        # Name first (cheap), then only the first line: never parse the whole file here.
        if not super().sniff(path):
            return False
        try:
            with open(path, encoding="utf-8") as fh:
                first = json.loads(fh.readline())
        except (OSError, ValueError):
            return False
        return isinstance(first, dict) and "acme_catalog" in first

    def read(self, path: Path, *, vendor: str | None = None) -> ReadResult:
        path = Path(path)
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except FileNotFoundError:
            raise SourceFormatError(f"{path}: no such file") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise SourceFormatError(f"{path}: cannot read it as UTF-8 text ({exc})") from None
        try:
            header = json.loads(lines[0]) if lines else None
        except ValueError:
            header = None
        if not isinstance(header, dict) or "acme_catalog" not in header:
            raise SourceFormatError(
                f"{path}: line 1 is not an ACME catalog header ({{\"acme_catalog\": \"2.x\", ...}}); "
                f"is this an ACME Propulsion catalog?"
            )
        major = str(header["acme_catalog"]).split(".")[0]
        if major != SUPPORTED_MAJOR:
            raise SourceFormatError(
                f"{path}: ACME catalog format {header['acme_catalog']} is not supported (this plugin reads "
                f"{SUPPORTED_MAJOR}.x); upgrade rotorbase-vendor-example"
            )
        vendor = header.get("vendor") or vendor or self.vendor
        issued = header.get("issued", "undated")

        issues: list[RowIssue] = []
        notes: list[str] = []
        by_type: dict[str, list[dict]] = {"motor": [], "esc": []}
        ignored: dict[str, int] = {}
        for n, line in enumerate(lines[1:], start=2):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
            except ValueError as exc:
                issues.append(RowIssue(f"line {n}", "", line[:80], "parse", f"not valid JSON ({exc})"))
                continue
            kind = rec.get("type") if isinstance(rec, dict) else None
            if kind in by_type:
                rec["_line"] = f"line {n}"
                by_type[kind].append(rec)
            else:
                ignored[str(kind)] = ignored.get(str(kind), 0) + 1
        if ignored:
            notes.append(
                f"{path.name}: ignored records of type " + ", ".join(f"{k} ({v})" for k, v in sorted(ignored.items()))
            )

        tables = {}
        if by_type["motor"]:
            tables["motor"] = self._motors(pd.json_normalize(by_type["motor"]), vendor, issued, issues)
        if by_type["esc"]:
            tables["esc"] = self._escs(pd.json_normalize(by_type["esc"]), vendor, issued, issues)
        return ReadResult(tables=tables, issues=issues, notes=notes)

    @staticmethod
    def _identity(df: pd.DataFrame, vendor: str, issued: str) -> dict:
        sku = df["sku"].astype("str")
        return {
            "vendor": pd.Series(vendor, index=df.index, dtype="str"),
            "model": df["name"].astype("str").str.strip(),
            "source_ref": "ACME Propulsion catalog " + issued + ", SKU " + sku,
        }

    def _motors(self, df: pd.DataFrame, vendor: str, issued: str, issues: list) -> pd.DataFrame:
        loc = df["_line"]
        num = lambda c: _numbers(df, c, loc, issues, "motor")  # noqa: E731
        low, high = _cell_range(df["cells"])
        stator = df["stator_mm"].astype("str").str.extract(r"^\s*([\d.]+)\s*[xX]\s*([\d.]+)\s*$").astype("float64")
        props = df["prop_range_in"].apply(lambda r: r if isinstance(r, list) and len(r) == 2 else [np.nan, np.nan])
        props = pd.DataFrame(props.tolist(), index=df.index, dtype="float64")
        out = {
            **self._identity(df, vendor, issued),
            "price": num("msrp"),
            "kv": num("kv") * units.KV_RPM_PER_V,
            "mass": num("weight_oz") * units.OUNCE,
            "winding_resistance": num("rm_mohm") * units.MOHM,
            "no_load_current": num("no_load.current_a"),
            "no_load_voltage": num("no_load.voltage_v"),
            "max_current": num("max_current_a"),
            "max_power": num("max_power_w"),
            "min_cells": low,
            "max_cells": high,
            "min_prop_diameter": props[0] * units.INCH,
            "max_prop_diameter": props[1] * units.INCH,
            "stator_diameter": stator[0] * units.MM,
            "stator_height": stator[1] * units.MM,
            "source_row": loc.astype("str"),
        }
        return pd.DataFrame(out).reset_index(drop=True)

    def _escs(self, df: pd.DataFrame, vendor: str, issued: str, issues: list) -> pd.DataFrame:
        loc = df["_line"]
        num = lambda c: _numbers(df, c, loc, issues, "esc")  # noqa: E731
        low, high = _cell_range(df["cells"])
        out = {
            **self._identity(df, vendor, issued),
            "price": num("msrp"),
            "continuous_current": num("current_a.continuous"),
            "burst_current": num("current_a.burst"),
            "mass": num("weight_oz") * units.OUNCE,
            "resistance": num("r_on_mohm") * units.MOHM,
            "min_cells": low,
            "max_cells": high,
            "source_row": loc.astype("str"),
        }
        return pd.DataFrame(out).reset_index(drop=True)
