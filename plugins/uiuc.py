"""UIUC Propeller Data Site files: blade geometry and measured static / wind-tunnel tests.

Reads the raw text files of the UIUC Propeller Database (Brandt, Deters, Ananda,
Dantsker and Selig, https://m-selig.ae.illinois.edu/props/), whitespace separated with
a one-line header:

* ``<prop>_geom.txt``          ``r/R c/R beta`` (beta in deg) -> ``prop_geometry`` rows and
                               one ``propeller`` row;
* ``<prop>_static_<run>.txt``  ``RPM CT CP`` at J = 0       -> ``prop_performance``;
* ``<prop>_<run>_<rpm>.txt``   ``J CT CP eta`` at one rpm    -> ``prop_performance``;

and the flattened CSV form of volumes 1-2 (``volumeN_exp.csv``: ``PropName, BladeName,
Family, B, D, P, J, N, CT, CP, eta``; ``volumeN_geom.csv``: ``BladeName, Family, D, P,
c/R, r/R, beta``; D and P in inches, N in rpm).

Every row is measured (``measured=True``); CT = T/(rho n^2 D^4), CP = P/(rho n^3 D^5).

Names. ``<prop>`` is ``<family>_<D>x<P>`` with optional variant suffixes
(``_3b``/``-3b``/``_3-blade`` for 3 blades, ``_spec2`` for a second specimen). D and P
are inches, except that a diameter above 30 means millimetres (``pl_100x80``,
``ef_130x70``: UIUC keeps the maker's metric name), and a pitch written ``15deg`` is a
blade angle at 75 % radius, so P = 2 pi 0.75 R tan(angle). A file whose name holds no
size (``pl_triturbo_geom.txt``) takes it from its folder name
(``pl-triturbo_2.55x20deg``) when that has one; otherwise the propeller row is left
out and a note says so. Blade count is 2 unless the name says 3 or 4.

Vendors, from the family code (UIUC's own codes): see :data:`FAMILY_VENDOR`. Codes not
in the table keep the code itself, upper-cased, as the vendor (noted per file).

Model names are the file stem without the run and kind parts (``apce_10x7``,
``da4052_5x3.75_3b``); the flattened CSVs are mapped to the same spelling
(``apce 10.0x7.0`` -> ``apce_10x7``) so both forms land on the same parts.

Known defects of the sources (kept, not corrected): in ``volume2_geom.csv`` the
blade ``union 9x7.72`` is the Union U80 (3.15 in, 20 deg) under the nr640 9x20deg
size, and nr640 props appear with a pitch in inches where the text files give degrees.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from rotorbase import units as u

from .base import ReadResult, RowIssue, VendorPlugin

#: UIUC family code -> vendor. Sources: the UIUC Propeller Data Site family pages.
FAMILY_VENDOR = {
    "apce": "APC", "apcsf": "APC", "apcsp": "APC", "apc29ff": "APC", "apcff": "APC", "apccf": "APC",
    "apcmr": "APC", "apc": "APC",
    "ance": "Aeronaut",
    "da4002": "UIUC", "da4022": "UIUC", "da4052": "UIUC", "nr640": "UIUC",  # UIUC research designs
    "gwsdd": "GWS", "gwssf": "GWS",
    "grcp": "Graupner", "grcsp": "Graupner", "grsn": "Graupner",
    "kyosho": "Kyosho",
    "ma": "Master Airscrew", "mae": "Master Airscrew", "magf": "Master Airscrew", "mas": "Master Airscrew",
    "mi": "Micro Invent", "mit": "Micro Invent",
    "kavfk": "Kavan", "zin": "Zinger", "union": "Union", "rusp": "Rev Up",
    "ef": "E-flite", "pl": "Plantraco",
}

_SIZE = re.compile(r"^(?P<d>\d+(?:\.\d+)?)[x_](?P<p>\d+(?:\.\d+)?)(?P<deg>deg)?$")
_BLADES = re.compile(r"^(?:(?P<n>[34])b|(?P<m>[34])-blade|(?P<k>[34])blade)$")


def parse_prop_name(stem: str, folder: str | None = None) -> dict:
    """Family, model, diameter [m], pitch [m] and blade count from a UIUC prop stem.

    ``stem`` is the file stem with the kind and run parts removed (``apce_10x7``,
    ``da4052_5x3.75_3b``, ``nr640_5_15deg``). Missing sizes are taken from ``folder``
    (a folder name like ``pl-triturbo_2.55x20deg``) when given. Unknown parts are None.
    """
    tokens = re.split(r"[_]", stem)
    family = re.split(r"[-_]", tokens[0])[0].lower()
    out = {"family": family, "model": stem, "diameter": None, "pitch": None, "blade_count": 2}
    size_text = None
    rest = tokens[1:]
    # nr640_5_15deg: size split by an underscore.
    if len(rest) >= 2 and re.fullmatch(r"\d+(\.\d+)?", rest[0]) and re.fullmatch(r"\d+(\.\d+)?deg", rest[1]):
        size_text = f"{rest[0]}x{rest[1]}"
        rest = rest[2:]
    elif rest and "x" in rest[0]:
        size_text = rest[0]
        rest = rest[1:]
    for tok in [tokens[0]] + rest:
        for part in re.split(r"[-_]", tok):
            m = _BLADES.match(part.lower())
            if m:
                out["blade_count"] = int(m.group("n") or m.group("m") or m.group("k"))
        m = re.search(r"-(\d)b$", tok.lower())
        if m:
            out["blade_count"] = int(m.group(1))
    if size_text is None and folder:
        fold = folder.split("_", 1)
        if len(fold) == 2:
            size_text = fold[1].split("_")[0]
            for part in re.split(r"[-_]", folder.lower()):
                m = _BLADES.match(part)
                if m:
                    out["blade_count"] = int(m.group("n") or m.group("m") or m.group("k"))
    m = _SIZE.match(size_text.replace("_", "x")) if size_text else None
    if m:
        d = float(m.group("d"))
        d_m = d * (u.MM if d > 30 else u.INCH)  # metric maker names (pl_100x80, ef_130x70)
        if m.group("deg"):
            p_m = 2.0 * math.pi * 0.75 * (d_m / 2.0) * math.tan(math.radians(float(m.group("p"))))
        else:
            p = float(m.group("p"))
            p_m = p * (u.MM if d > 30 else u.INCH)
        out["diameter"], out["pitch"] = d_m, p_m
    return out


def vendor_of(family: str) -> tuple[str, bool]:
    """Vendor for a family code, and whether the code is in :data:`FAMILY_VENDOR`."""
    if family in FAMILY_VENDOR:
        return FAMILY_VENDOR[family], True
    return family.upper(), False


def _number_rows(path: Path, ncol: int, header_names, kind: str):
    """Parse a whitespace table; return (float array rows x ncol, line numbers, issues)."""
    text = path.read_text(encoding="utf-8", errors="replace").splitlines()
    rows, lines, issues = [], [], []
    for ln, line in enumerate(text[1:], start=2):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != ncol:
            issues.append(RowIssue(f"line {ln}", " ".join(header_names), line.strip(), "parse",
                                   f"expected {ncol} numbers ({', '.join(header_names)}), found {len(parts)}; "
                                   "fix or delete the line", kind))
            continue
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            bad = next(p for p in parts if not _is_float(p))
            col = header_names[parts.index(bad)]
            issues.append(RowIssue(f"line {ln}", col, bad, "parse",
                                   f"{bad!r} in column {col} is not a number; fix or delete the line", kind))
            continue
        if not all(math.isfinite(v) for v in vals):
            issues.append(RowIssue(f"line {ln}", " ".join(header_names), line.strip(), "parse",
                                   "non-finite value; fix or delete the line", kind))
            continue
        rows.append(vals)
        lines.append(ln)
    return np.array(rows, dtype=float).reshape(-1, ncol), lines, issues


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


class UiucPlugin(VendorPlugin):
    """UIUC Propeller Data Site: geometry, static and wind-tunnel measurements."""

    name = "uiuc"
    version = "1.0"
    description = "UIUC Propeller Data Site text files (*_geom, *_static_*, J sweeps) and flattened volume CSVs"
    kinds = ("propeller", "prop_geometry", "prop_performance")
    patterns = ("*_geom.txt", "*_static_*.txt", "*_[0-9][0-9][0-9]*.txt", "volume*_exp.csv", "volume*_geom.csv")

    def sniff(self, path: Path) -> bool:
        path = Path(path)
        if not super().sniff(path):
            return False
        try:
            with open(path, encoding="utf-8", errors="replace") as fh:
                head = fh.readline().split()
        except OSError:
            return False
        head = [h.strip(",").lower() for h in head]
        if path.suffix.lower() == ".csv":
            first = head[0].split(",")[0] if head else ""
            return first in ("propname", "bladename")
        return head[:3] in (["r/r", "c/r", "beta"], ["rpm", "ct", "cp"], ["j", "ct", "cp"])

    # ------------------------------------------------------------------ dispatch
    def read(self, path: Path, *, vendor: str | None = None) -> ReadResult:
        from rotorbase.errors import SourceFormatError

        path = Path(path)
        name = path.name
        low = name.lower()
        if low.endswith(".csv"):
            header = path.read_text(encoding="utf-8", errors="replace").splitlines()[:1]
            cols = header[0].split(",") if header else []
            if cols[:1] == ["PropName"]:
                return self._read_exp_csv(path, vendor)
            if cols[:1] == ["BladeName"]:
                return self._read_geom_csv(path, vendor)
            raise SourceFormatError(
                f"{name}: not a UIUC volume CSV (the header must start with PropName or BladeName; got {cols[:3]})"
            )
        stem = path.stem
        if low.endswith("_geom.txt"):
            return self._read_geom(path, stem[: -len("_geom")], vendor)
        m = re.match(r"^(?P<prop>.+)_static_(?P<run>[^_]+)$", stem)
        if m:
            return self._read_static(path, m.group("prop"), m.group("run"), vendor)
        m = re.match(r"^(?P<prop>.+)_(?P<run>[^_]+)_(?P<rpm>\d+)$", stem)
        if m:
            return self._read_sweep(path, m.group("prop"), m.group("run"), float(m.group("rpm")), vendor)
        raise SourceFormatError(
            f"{name}: not a UIUC file name; expected <prop>_geom.txt, <prop>_static_<run>.txt or "
            "<prop>_<run>_<rpm>.txt (e.g. apce_10x7_pg0812_4007.txt)"
        )

    # ------------------------------------------------------------------ helpers
    def _identity(self, path: Path, prop: str, vendor: str | None, notes: list[str]):
        info = parse_prop_name(prop, folder=path.parent.name)
        v, known = vendor_of(info["family"])
        if vendor:
            v = vendor
        elif not known:
            notes.append(f"{path.name}: family code {info['family']!r} is not in the vendor table; "
                         f"vendor set to {v!r} (pass --vendor to name it)")
        if info["diameter"] is None:
            notes.append(f"{path.name}: no diameter in the file or folder name; propeller and diameter left out")
        return info, v

    @staticmethod
    def _source(path: Path) -> str:
        return f"UIUC Propeller Data Site, {path.name}"

    def _propeller_row(self, info, vendor, source, locator="file name"):
        if info["diameter"] is None:
            return pd.DataFrame()
        return pd.DataFrame([{
            "vendor": vendor, "model": info["model"], "diameter": info["diameter"], "pitch": info["pitch"],
            "blade_count": info["blade_count"], "family": info["family"], "source_ref": source,
            "source_row": locator,
        }])

    # ------------------------------------------------------------------ text files
    def _read_geom(self, path, prop, vendor):
        notes: list[str] = []
        info, v = self._identity(path, prop, vendor, notes)
        arr, lines, issues = _number_rows(path, 3, ["r/R", "c/R", "beta"], "prop_geometry")
        src = self._source(path)
        geom = pd.DataFrame({
            "vendor": v, "model": info["model"], "diameter": info["diameter"], "blade_count": info["blade_count"],
            "r_over_r": arr[:, 0], "c_over_r": arr[:, 1], "beta": np.deg2rad(arr[:, 2]),
            "source_ref": src, "source_row": [f"line {ln}" for ln in lines],
        })
        tables = {"prop_geometry": geom}
        prop_row = self._propeller_row(info, v, src)
        if not prop_row.empty:
            tables["propeller"] = prop_row
        return ReadResult(tables=tables, issues=issues, notes=notes)

    def _performance(self, path, prop, vendor, rpm, j, ct, cp, eta, lines, issues, notes):
        info, v = self._identity(path, prop, vendor, notes)
        src = self._source(path)
        perf = pd.DataFrame({
            "vendor": v, "model": info["model"], "diameter": info["diameter"], "pitch": info["pitch"],
            "blade_count": info["blade_count"], "rotational_speed": rpm * u.RPM, "advance_ratio": j,
            "ct": ct, "cp": cp, "efficiency": eta, "measured": True, "source_ref": src,
            "source_row": [f"line {ln}" for ln in lines],
        })
        tables = {"prop_performance": perf}
        prop_row = self._propeller_row(info, v, src)
        if not prop_row.empty:
            tables["propeller"] = prop_row
        return ReadResult(tables=tables, issues=issues, notes=notes)

    def _read_static(self, path, prop, run, vendor):
        notes: list[str] = []
        arr, lines, issues = _number_rows(path, 3, ["RPM", "CT", "CP"], "prop_performance")
        n = arr.shape[0]
        return self._performance(path, prop, vendor, arr[:, 0], np.zeros(n), arr[:, 1], arr[:, 2],
                                 np.zeros(n), lines, issues, notes)

    def _read_sweep(self, path, prop, run, rpm, vendor):
        notes: list[str] = []
        arr, lines, issues = _number_rows(path, 4, ["J", "CT", "CP", "eta"], "prop_performance")
        return self._performance(path, prop, vendor, np.full(arr.shape[0], rpm), arr[:, 0], arr[:, 1],
                                 arr[:, 2], arr[:, 3], lines, issues, notes)

    # ------------------------------------------------------------------ flattened CSVs
    @staticmethod
    def _csv_model(blade_name: str, family: str, blades) -> str:
        """'apce 10.0x7.0' -> 'apce_10x7' (the text-file spelling); 3/4 blades get '_3b'."""
        parts = str(blade_name).strip().split(" ", 1)
        size = parts[1] if len(parts) > 1 else ""
        size = "x".join(_trim(s) for s in size.split("x"))
        model = f"{family}_{size}" if size else str(family)
        if blades is not None and not pd.isna(blades) and int(blades) not in (2,):
            model += f"_{int(blades)}b"
        return model

    def _csv_frame(self, path: Path, required: list[str], kind: str):
        from rotorbase.errors import SourceFormatError

        df = pd.read_csv(path, dtype=str, keep_default_na=False)
        missing = [c for c in required if c not in df.columns]
        if missing:
            raise SourceFormatError(f"{path.name}: missing column(s) {missing}; expected {required}")
        issues, ok = [], np.ones(len(df), dtype=bool)
        nums = {}
        for c in required:
            if c in ("PropName", "BladeName", "Family"):
                continue
            vals = pd.to_numeric(df[c], errors="coerce")
            bad = vals.isna() | ~np.isfinite(vals)
            for i in np.flatnonzero(bad.to_numpy()):
                issues.append(RowIssue(f"line {i + 2}", c, df[c].iloc[i], "parse",
                                       f"{df[c].iloc[i]!r} in column {c} is not a number; fix or delete the row", kind))
            ok &= ~bad.to_numpy()
            nums[c] = vals.to_numpy(dtype=float)
        return df, nums, ok, issues

    def _csv_identity(self, df, nums, ok, vendor, notes, path):
        fam = df["Family"].str.lower().to_numpy()
        vend = []
        unknown = set()
        for f in fam:
            v, known = vendor_of(f)
            if not known:
                unknown.add(f)
            vend.append(vendor or v)
        if unknown and not vendor:
            notes.append(f"{path.name}: family codes {sorted(unknown)} are not in the vendor table; "
                         "their vendor is the code upper-cased")
        return np.array(vend, dtype=object)

    def _read_exp_csv(self, path, vendor):
        req = ["PropName", "BladeName", "Family", "B", "D", "P", "J", "N", "CT", "CP", "eta"]
        df, nums, ok, issues = self._csv_frame(path, req, "prop_performance")
        notes: list[str] = []
        vend = self._csv_identity(df, nums, ok, vendor, notes, path)
        models = np.array([self._csv_model(b, f.lower(), n) for b, f, n in
                           zip(df["BladeName"], df["Family"], nums["B"])], dtype=object)
        src = f"UIUC Propeller Data Site via {path.name}"
        perf = pd.DataFrame({
            "vendor": vend, "model": models, "diameter": nums["D"] * u.INCH, "pitch": nums["P"] * u.INCH,
            "blade_count": nums["B"], "rotational_speed": nums["N"] * u.RPM, "advance_ratio": nums["J"],
            "ct": nums["CT"], "cp": nums["CP"], "efficiency": nums["eta"], "measured": True, "source_ref": src,
            "source_row": [f"line {i + 2}" for i in range(len(df))],
        })[ok].reset_index(drop=True)
        perf["blade_count"] = perf["blade_count"].round().astype("int64")
        props = (perf.drop_duplicates(["vendor", "model"])
                 [["vendor", "model", "diameter", "pitch", "blade_count", "source_ref", "source_row"]].copy())
        props["family"] = [str(m).split("_")[0] for m in props["model"]]
        return ReadResult(tables={"prop_performance": perf, "propeller": props.reset_index(drop=True)},
                          issues=issues, notes=notes)

    def _read_geom_csv(self, path, vendor):
        req = ["BladeName", "Family", "D", "P", "c/R", "r/R", "beta"]
        df, nums, ok, issues = self._csv_frame(path, req, "prop_geometry")
        notes: list[str] = []
        vend = self._csv_identity(df, nums, ok, vendor, notes, path)
        models = np.array([self._csv_model(b, f.lower(), None) for b, f in zip(df["BladeName"], df["Family"])],
                          dtype=object)
        src = f"UIUC Propeller Data Site via {path.name}"
        geom = pd.DataFrame({
            "vendor": vend, "model": models, "diameter": nums["D"] * u.INCH,
            "r_over_r": nums["r/R"], "c_over_r": nums["c/R"], "beta": np.deg2rad(nums["beta"]),
            "source_ref": src, "source_row": [f"line {i + 2}" for i in range(len(df))],
        })[ok].reset_index(drop=True)
        props = pd.DataFrame({"vendor": vend, "model": models, "diameter": nums["D"] * u.INCH,
                              "pitch": nums["P"] * u.INCH, "blade_count": 2,
                              "family": df["Family"].str.lower().to_numpy(), "source_ref": src,
                              "source_row": [f"line {i + 2}" for i in range(len(df))]})[ok]
        props = props.drop_duplicates(["vendor", "model"]).reset_index(drop=True)
        notes.append(f"{path.name}: the geometry CSV has no blade count; 2 assumed for the propeller rows")
        return ReadResult(tables={"prop_geometry": geom, "propeller": props}, issues=issues, notes=notes)


def _trim(number_text: str) -> str:
    """'10.0' -> '10', '4.50' -> '4.5' (UIUC's text-file spelling of sizes)."""
    t = number_text.strip()
    if "." in t:
        t = t.rstrip("0").rstrip(".")
    return t
