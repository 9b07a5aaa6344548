"""MotoCalc 8 dBase databases: ``MOTOR8.DBF``, ``ESC8.DBF`` and ``CELL8.DBF``.

Read with ``dbfread``; which table a file holds is decided from its field names
(MOTORNAME, ESCNAME, CELLNAME), not its file name. Weights are in ounces (converted
to kg), resistances in ohm, currents in A, Kv in rpm/V. MotoCalc stores 0 for a
blank field; every such 0 is read as unknown.

- ``MOTOR8.DBF`` -> ``motor``: MOTORSTANT (Kv), IDLECRRENT (no-load current; the
  voltage it was measured at is not stored), ARMATTANCE (Rm), WEIGHT. Only brushless
  motors (BRUSHLESS true or unknown) by default: brushed motors are counted in the
  notes and left out (``MotoCalcPlugin(include_brushed=True)`` keeps them).
- ``ESC8.DBF`` -> ``esc``: MAXCURRENT (continuous), RESISTANCE, WEIGHT. Brushed speed
  controllers (BRUSHLESS false) are left out like brushed motors; MotoCalc's
  pseudo-controllers ("Direct Connection", "On/Off Switch", "Bench Test Control")
  are not parts and are left out.
- ``CELL8.DBF`` -> ``battery``: single cells (CAPACITY mAh, INTERTANCE ohm/cell,
  WEIGHT oz/cell, VOLTAGE, CELLTYPE, CRATING = continuous C) turned into packs by the
  rule shared with DriveCalc (:data:`rotorbase.plugins._packs.PACK_RULE`); chemistry
  from CELLTYPE (LiNP = LiFePO4), else from the name and voltage
  (:func:`rotorbase.plugins._packs.cell_chemistry`).

Vendor: the brand at the start of the name when it is a known brand
(:data:`rotorbase.plugins._util.BRANDS`, which also joins "Great Planes", "Castle
Creations", "Thunder Power"), else the first word of the name when it is a word
(letters only), else "MotoCalc" ("11T Car Motor (est)"). ``--vendor`` overrides.
Row locators are "record N" (1-based, as MotoCalc lists them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from rotorbase import units as u
from rotorbase.errors import SourceFormatError

from . import _packs
from ._util import brand_of, fmt_number, is_pseudo_part, unique_models, zero_blank_reader
from .base import ReadResult, VendorPlugin

VENDOR = "MotoCalc"
_KIND_OF_FIELD = {"MOTORNAME": "motors", "ESCNAME": "escs", "CELLNAME": "cells"}


def _lenient_parser():
    import dbfread

    class LenientParser(dbfread.FieldParser):
        """dbfread's parser, but a number field that is not a number comes back as its
        text (reported as a RowIssue) instead of failing the whole file."""

        def parseN(self, field, data):
            try:
                return super().parseN(field, data)
            except ValueError:
                return self.decode_text(data.strip())

        parseF = parseN

    return LenientParser


def _open(path: Path, *, load: bool):
    import dbfread

    try:
        probe = dbfread.DBF(path, load=False, ignore_missing_memofile=True)
        # MotoCalc is a Windows program; files that declare plain ASCII are cp1252 text.
        enc = "cp1252" if probe.encoding in ("ascii", "us-ascii") else probe.encoding
        if not load:
            return probe
        return dbfread.DBF(path, load=True, encoding=enc, char_decode_errors="replace",
                           ignore_missing_memofile=True, parserclass=_lenient_parser())
    except Exception as exc:  # dbfread raises many types (struct.error, ValueError, ...) on damaged files
        raise SourceFormatError(f"{Path(path).name}: not a readable dBase file ({type(exc).__name__}: {exc})") from None


def _table_of(field_names) -> str | None:
    names = {f.upper() for f in field_names}
    return next((t for f, t in _KIND_OF_FIELD.items() if f in names), None)


def _vendor(names: pd.Series) -> pd.Series:
    first = names.str.split().str[0].fillna("")
    word = first.str.fullmatch(r"[A-Za-z][A-Za-z&.\-]*")
    return brand_of(names, first.where(word, VENDOR))


class MotoCalcPlugin(VendorPlugin):
    """MotoCalc 8 dBase files (MOTOR8, ESC8, CELL8)."""

    name = "motocalc"
    version = "1.0"
    description = "MotoCalc 8 dBase files MOTOR8/ESC8/CELL8.DBF (ounces): motors, ESCs, cells as packs"
    kinds = ("motor", "esc", "battery")
    patterns = ("*.dbf",)
    vendor = VENDOR

    def __init__(self, *, include_brushed: bool = False):
        self.include_brushed = include_brushed

    def sniff(self, path: Path) -> bool:
        p = Path(path)
        if p.suffix.lower() != ".dbf":
            return False
        try:
            return _table_of(_open(p, load=False).field_names) is not None
        except SourceFormatError:
            return False

    def read(self, path: Path, *, vendor: str | None = None) -> ReadResult:
        p = Path(path)
        table = _open(p, load=True)
        kind = _table_of(table.field_names)
        if kind is None:
            raise SourceFormatError(
                f"{p.name}: a dBase file without MotoCalc's name field (MOTORNAME, ESCNAME or CELLNAME); "
                f"its fields are {', '.join(table.field_names)}"
            )
        try:
            df = pd.DataFrame(list(table.records), columns=table.field_names)
        except (ValueError, TypeError) as exc:
            raise SourceFormatError(f"{p.name}: a record cannot be decoded ({exc})") from None
        df.columns = [c.upper() for c in df.columns]
        df["source_row"] = np.char.add("record ", np.arange(1, len(df) + 1).astype(str))
        notes = []
        if table.deleted:
            notes.append(f"{len(table.deleted)} deleted record(s) skipped; record numbers count live records")
        issues: list = []
        catalog_kind, rows = getattr(self, f"_{kind}")(df, f"MotoCalc 8 {p.name}", vendor, notes, issues)
        return ReadResult(tables={catalog_kind: rows}, issues=issues, notes=notes)

    # ------------------------------------------------------------------ tables

    def _brushed(self, df, what, notes):
        flag = df["BRUSHLESS"] if "BRUSHLESS" in df.columns else pd.Series(None, index=df.index, dtype=object)
        # True, False or None (unknown): only an explicit False is brushed
        brushed = flag.astype("boolean").eq(False).fillna(False).to_numpy(dtype=bool)
        if self.include_brushed or not brushed.any():
            return np.zeros(len(df), dtype=bool)
        notes.append(f"{int(brushed.sum())} brushed {what} left out (brushless only by default; "
                     f"MotoCalcPlugin(include_brushed=True) keeps them)")
        return brushed

    def _motors(self, df, ref, vendor, notes, issues):
        name = df["MOTORNAME"].astype("str").str.strip().fillna("")
        drop = self._brushed(df, "motors", notes)
        num = zero_blank_reader(df, table="", source_row=df["source_row"], kind="motor", issues=issues)
        kv = num("MOTORSTANT")
        table = pd.DataFrame(
            {
                "vendor": vendor or _vendor(name),
                "model": unique_models(name, fmt_number(kv, "rpm/V")),
                "kv": kv * u.KV_RPM_PER_V,
                "mass": num("WEIGHT") * u.OUNCE,
                "winding_resistance": num("ARMATTANCE"),
                "no_load_current": num("IDLECRRENT"),
                "source_ref": ref,
                "source_row": df["source_row"],
            }
        ).loc[~drop]
        return "motor", table.reset_index(drop=True)

    def _escs(self, df, ref, vendor, notes, issues):
        name = df["ESCNAME"].astype("str").str.strip().fillna("")
        pseudo = is_pseudo_part(name).to_numpy()
        if pseudo.any():
            notes.append(f"{int(pseudo.sum())} pseudo-controller(s) left out ({', '.join(name[pseudo])})")
        drop = self._brushed(df, "speed controllers", notes) | pseudo
        num = zero_blank_reader(df, table="", source_row=df["source_row"], kind="esc", issues=issues)
        imax = num("MAXCURRENT")
        table = pd.DataFrame(
            {
                "vendor": vendor or _vendor(name),
                "model": unique_models(name, fmt_number(imax, "A")),
                "continuous_current": imax,
                "resistance": num("RESISTANCE"),
                "mass": num("WEIGHT") * u.OUNCE,
                "source_ref": ref,
                "source_row": df["source_row"],
            }
        ).loc[~drop]
        return "esc", table.reset_index(drop=True)

    def _cells(self, df, ref, vendor, notes, issues):
        name = df["CELLNAME"].astype("str").str.strip().fillna("")
        num = zero_blank_reader(df, table="", source_row=df["source_row"], kind="battery", issues=issues)
        volt = num("VOLTAGE")
        declared = df["CELLTYPE"].astype("str") if "CELLTYPE" in df.columns else None
        cells = pd.DataFrame(
            {
                "vendor": vendor or _vendor(name),
                "model": unique_models(name, fmt_number(df["CAPACITY"], "mAh")),
                "chemistry": _packs.cell_chemistry(name, volt, declared),
                "capacity": num("CAPACITY") * u.MAH,
                "mass": num("WEIGHT") * u.OUNCE,
                "internal_resistance": num("INTERTANCE"),
                "c_rating": num("CRATING"),
                "cell_nominal_voltage": volt,
                "source_ref": ref + " (pack built from the cell)",
                "source_row": df["source_row"],
            }
        )
        packs = _packs.build_packs(cells)
        notes.append(f"{len(cells)} cells -> {len(packs)} packs; " + _packs.PACK_RULE)
        return "battery", packs
