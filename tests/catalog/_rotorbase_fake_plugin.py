"""Tiny vendor plugins for the catalog tests (faked into the registry, never installed).

``fake`` reads ``<kind>__<anything>.fake``: a CSV whose header holds canonical column
names and SI values, passed to the engine as text so that validation does the coercion.
``boom`` claims ``*.boom`` and raises, like a broken plugin.
"""

from __future__ import annotations

import pandas as pd

from rotorbase.plugins import registry
from rotorbase.plugins.base import ReadResult, RowIssue, VendorPlugin

MOTORS = (
    "vendor,model,kv,mass,winding_resistance,max_current,min_cells,max_cells\n"
    "T-Motor,U8II KV100,10.471975511965978,0.24,0.1,30,6,12\n"
    "T-Motor,U10II KV80,8.377580409572781,0.4,0.08,40,6,12\n"
    "KDE Direct,KDE7208XF-135,14.137166941154069,0.3,0.05,50,6,12\n"
    "KDE Direct,Broken,14.1,-0.3,0.05,50,6,12\n"
)


def write(path, text: str):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


class FakePlugin(VendorPlugin):
    name = "fake"
    version = "9.9"
    description = "test plugin: canonical CSV"
    kinds = ("motor", "esc", "battery", "propeller", "prop_performance", "prop_geometry", "bench_point")
    patterns = ("*.fake",)

    def read(self, path, *, vendor=None):
        kind = path.name.split("__", 1)[0]
        df = pd.read_csv(path, dtype=str, keep_default_na=False, na_values=[""])
        issues = []
        if "bad_cell" in df.columns:  # a cell the plugin itself could not parse
            for i, v in enumerate(df.pop("bad_cell")):
                if isinstance(v, str):
                    issues.append(RowIssue(f"line {i + 2}", "bad_cell", v, "parse", "unreadable cell", kind))
        if vendor and "vendor" not in df.columns:
            df["vendor"] = vendor
        df["source_row"] = [f"line {i + 2}" for i in range(len(df))]
        return ReadResult(tables={kind: df}, issues=issues, notes=["read by the fake plugin"])


class BoomPlugin(VendorPlugin):
    name = "boom"
    version = "0.1"
    description = "test plugin that always fails"
    kinds = ("motor",)
    patterns = ("*.boom",)

    def read(self, path, *, vendor=None):
        raise ZeroDivisionError("the plugin fell over")


class HangPlugin(VendorPlugin):
    name = "hang"
    version = "0.1"
    description = "test plugin that never returns (or dies) on *.hang files"
    kinds = ("motor",)
    patterns = ("*.hang",)

    def read(self, path, *, vendor=None):
        import os
        import time

        if path.read_text().startswith("die"):
            os._exit(3)
        time.sleep(600)


def install() -> None:
    """Make the registry see exactly these two plugins."""
    registry._cache = {
        p.name: registry.PluginInfo(p.name, p, "rotorbase-tests", "0", f"tests:{type(p).__name__}")
        for p in (FakePlugin(), BoomPlugin(), HangPlugin())
    }
    registry._skipped[:] = [("broken", "broken-dist", "ImportError: no module named broken")]
