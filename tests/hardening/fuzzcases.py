"""Fuzz cases for the ingest path, shared by the tests and ``benchmarks/fuzz_report.py``.

A case is a data file (bytes) and its TOML mapping (text) for the ``csv`` plugin, built
from a well-formed motor table by one of several mutations: nasty cell values (NaN,
infinities, 1e308, 1e400, formulas, unicode, units in cells), duplicate keys, missing or
unknown columns, swapped or unknown units in the mapping, other encodings (UTF-16,
latin-1), truncation at a random byte, random binary, or nothing at all.
:func:`check_case` ingests one case through the real ``Catalog.ingest`` and asserts the
guarantees; it returns which outcome it saw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from hypothesis import strategies as st

from rotorbase.catalog import Catalog
from rotorbase.errors import RotorbaseError

HEADER = ["vendor", "model", "kv_rpm_per_V", "mass_g", "rm_mohm", "io_A", "imax_A"]
MAPPING = """kind = "motor"
[columns]
vendor = "vendor"
model = "model"
kv = {{ column = "kv_rpm_per_V", unit = "{kv_unit}" }}
mass = {{ column = "mass_g", unit = "{mass_unit}" }}
winding_resistance = {{ column = "{rm_column}", unit = "mOhm" }}
no_load_current = {{ column = "io_A", unit = "A" }}
max_current = "imax_A"
"""
GOOD_MAPPING = MAPPING.format(kv_unit="rpm/V", mass_unit="g", rm_column="rm_mohm")
SEED_ROWS = [
    ["Seed", "S2814 KV700", "700", "112", "85", "0.6", "30"],
    ["Seed", "S4114 KV400", "400", "152", "120", "0.5", "25"],
    ["Seed", "S6215 KV180", "180", "380", "95", "0.8", "40"],
]

NASTY_CELLS = [
    "", " ", "nan", "NaN", "inf", "-inf", "Infinity", "1e308", "1e400", "-1e400", "1e-400", "0", "-5",
    "=cmd|' /C calc'!A0", "+1+1", "@SUM(A1)", "-2+3", "=1+1", "\t=1", "'=1", '"=HYPERLINK(""http://x"",""y"")"',
    "12,5", "1.234,5", "35 g", "35 kg", "35 parsec", "0x1F", "1_000", "½", "٣", "\u202e12", "\x00", "10" * 400,
    "../../etc/passwd", "DROP TABLE motor;", "${jndi:ldap://x}", "%s%s%n", "\ufeff12", "12\r",
]

text_cell = st.one_of(st.sampled_from(NASTY_CELLS), st.text(max_size=12))
num_cell = st.one_of(
    st.sampled_from(NASTY_CELLS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**30, 10**30).map(str),
    st.floats(1, 2000).map(lambda x: f"{x:.4g}"),
)


@st.composite
def motor_rows(draw, min_rows=0, max_rows=12):
    """Rows of the motor table: mostly plausible, some cells replaced by nasty ones."""
    n = draw(st.integers(min_rows, max_rows))
    rows = []
    for i in range(n):
        good = [draw(st.sampled_from(["Acme", "Zeta", "Ünïcode Motors"])), f"M{i:03d}",
                f"{draw(st.floats(50, 3000)):.1f}", f"{draw(st.floats(20, 900)):.1f}",
                f"{draw(st.floats(5, 500)):.1f}", f"{draw(st.floats(0.1, 3)):.2f}", f"{draw(st.floats(5, 120)):.1f}"]
        for j in draw(st.sets(st.integers(0, 6), max_size=3)):
            good[j] = draw(text_cell if j < 2 else num_cell)
        rows.append(good)
    if rows and draw(st.booleans()):  # duplicate keys: the same vendor and model again
        rows.append(list(draw(st.sampled_from(rows))))
    return rows


def csv_text(header, rows, delimiter=",") -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, delimiter=delimiter, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


@dataclass
class Case:
    kind: str       # the mutation, for the report
    data: bytes
    mapping: str
    rows: int | None  # data rows when the table is well formed (for the row-accounting check)


@st.composite
def cases(draw):
    """One fuzz case of any mutation."""
    kind = draw(st.sampled_from(["cells", "cells", "encoding", "truncated", "binary", "empty",
                                 "units", "missing-column", "bad-mapping", "delimiter"]))
    rows = draw(motor_rows())
    text = csv_text(HEADER, rows)
    mapping = GOOD_MAPPING
    # a bare CR or LF in a cell is a line break to a text reader: no longer the same rows
    n = None if any(("\r" in c or "\n" in c) for r in rows for c in r) else len(rows)
    if kind == "encoding":
        enc = draw(st.sampled_from(["utf-16", "utf-16-le", "latin-1", "cp1252", "utf-8-sig", "utf-32"]))
        data = text.encode(enc, errors="replace")
        n = None  # a UTF-16 file read as latin-1 is not the same table any more
    elif kind == "truncated":
        raw = text.encode("utf-8", errors="surrogatepass")
        data = raw[: draw(st.integers(0, max(len(raw) - 1, 0)))]
        n = None
    elif kind == "binary":
        data = draw(st.binary(max_size=600))
        n = None
    elif kind == "empty":
        data = draw(st.sampled_from([b"", b"\n", b"\n\n\n", ",".join(HEADER).encode() + b"\n", b"\xef\xbb\xbf"]))
        n = None if data.strip(b"\n\xef\xbb\xbf") == b"" else 0
    elif kind == "units":  # swapped (a length for a mass) or unknown units in the mapping
        kv_unit, mass_unit = draw(st.sampled_from([("g", "rpm/V"), ("rpm/V", "mm"), ("rpm/V", "furlong/fortnight"),
                                                   ("bogons", "g"), ("rpm/V", ""), ("rpm/V", "kg"), ("1/min/V", "oz")]))
        mapping = MAPPING.format(kv_unit=kv_unit, mass_unit=mass_unit, rm_column="rm_mohm")
        data = text.encode("utf-8", errors="surrogatepass")
        n = None
    elif kind == "missing-column":
        mapping = MAPPING.format(kv_unit="rpm/V", mass_unit="g", rm_column=draw(st.sampled_from(["Rm", "rm", "", "99"])))
        data = text.encode("utf-8", errors="surrogatepass")
        n = None
    elif kind == "bad-mapping":
        mapping = draw(st.sampled_from(["", "kind = 3", 'kind = "warp-drive"', "[columns]\nmodel = 'model'",
                                        GOOD_MAPPING.replace("[columns]", "[columns"), GOOD_MAPPING + "\nevil = true\n",
                                        GOOD_MAPPING.replace('kind = "motor"', 'kind = "motor"\nskip_rows = -1')]))
        data = text.encode("utf-8", errors="surrogatepass")
        n = None
    elif kind == "delimiter":
        data = csv_text(HEADER, rows, delimiter=draw(st.sampled_from([";", "\t", "|"]))).encode("utf-8", errors="surrogatepass")
    else:
        data = text.encode("utf-8", errors="surrogatepass")
    return Case(kind, data, mapping, n)


def seeded_catalog(root: Path) -> Catalog:
    """A catalog holding one good source (``seed.csv``), the contents every case must not harm."""
    src = root / "src"
    src.mkdir(parents=True, exist_ok=True)
    (src / "seed.csv").write_text(csv_text(HEADER, SEED_ROWS), encoding="utf-8")
    (src / "seed.toml").write_text(GOOD_MAPPING, encoding="utf-8")
    cat = Catalog.open(root / "catalog", include_bundled=False)
    report = cat.ingest([src / "seed.csv"], plugin="csv")
    assert report.accepted == len(SEED_ROWS), report.to_frame()
    return cat


def _snapshot(cat: Catalog) -> tuple[str, pd.DataFrame]:
    current = (cat.root / "CURRENT").read_text().strip()
    df = cat.table("motor").sort_values(["source_file", "vendor", "model"], kind="stable").reset_index(drop=True)
    return current, df


def check_case(cat: Catalog, work: Path, case: Case) -> str:
    """Ingest ``case`` into ``cat`` and assert every guarantee; returns the outcome.

    Outcomes: "ingested" (some rows in), "empty" (read, nothing accepted), "failed" (the
    file is reported failed with a reason), "error" (a RotorbaseError: a user error).
    """
    work.mkdir(parents=True, exist_ok=True)
    data, mapping = work / "fuzz.csv", work / "fuzz.toml"
    data.write_bytes(case.data)
    mapping.write_text(case.mapping, encoding="utf-8")
    before_id, before = _snapshot(cat)
    seed_before = before[before["source_file"] == "seed.csv"].reset_index(drop=True)
    try:
        report = cat.ingest([data], plugin="csv")
    except RotorbaseError as exc:
        assert str(exc).strip(), "a RotorbaseError must carry a message"
        outcome, report = "error", None
    # Any other exception propagates: the caller counts it as a traceback.
    after_id, after = _snapshot(cat)
    seed_after = after[after["source_file"] == "seed.csv"].reset_index(drop=True)
    pd.testing.assert_frame_equal(seed_after, seed_before)  # the good source is never harmed
    if report is None:
        assert after_id == before_id
        pd.testing.assert_frame_equal(after, before)
        return outcome
    (fr,) = report.files
    if fr.status == "failed":
        assert fr.error and len(fr.error) > 10, fr
        assert after_id == before_id, "a failed file must not change the catalog"
        pd.testing.assert_frame_equal(after, before)
        return "failed"
    assert fr.status == "ingested", fr
    fuzz_rows = after[after["source_file"] == "fuzz.csv"]
    assert len(fuzz_rows) == fr.accepted
    values = fuzz_rows[["kv", "mass"]].to_numpy(dtype=float)
    assert (values > 0).all() and all(math.isfinite(v) for v in values.ravel()), "impossible values were accepted"
    if fr.accepted + fr.rejected:
        rejected = cat.rejected("motor", source="fuzz.csv")
        # each rejected row has its reasons kept; an accepted row may also carry a cell
        # problem (an optional column left missing), which is kept but is no rejection
        not_kept = set(rejected["source_row"]) - set(fuzz_rows["source_row"])
        assert len(not_kept) == fr.rejected, (len(not_kept), fr.rejected)
        assert rejected["rule"].notna().all() and rejected["message"].str.len().gt(0).all()
    if case.rows is not None:  # a well-formed table: every row is accounted for, kept or rejected
        assert fr.accepted + fr.rejected == case.rows, (fr.accepted, fr.rejected, case.rows)
    return "ingested" if fr.accepted else "empty"


def write_synthetic_motors(path: Path, n: int, *, seed: int = 0, vendors: int = 50, chunk: int = 200_000) -> Path:
    """A plausible motor table of ``n`` rows (``path``) with its mapping beside it.

    Written in chunks, so that generating a million rows needs little memory.
    """
    import numpy as np

    rng = np.random.default_rng(seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(HEADER) + "\n")
        for start in range(0, n, chunk):
            k = min(chunk, n - start)
            idx = np.arange(start, start + k)
            pd.DataFrame(
                {
                    "vendor": pd.Series(idx % vendors).map(lambda v: f"Vendor{v:03d}"),
                    "model": "M" + pd.Series(idx).astype(str),
                    "kv": rng.uniform(50, 3000, k).round(1),
                    "mass": rng.uniform(20, 900, k).round(1),
                    "rm": rng.uniform(5, 500, k).round(1),
                    "io": rng.uniform(0.1, 3, k).round(2),
                    "imax": rng.uniform(5, 120, k).round(1),
                }
            ).to_csv(fh, header=False, index=False, lineterminator="\n")
    path.with_suffix(".toml").write_text(GOOD_MAPPING, encoding="utf-8")
    return path
