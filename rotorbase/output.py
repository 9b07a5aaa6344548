"""Writing tables for people and for scripts: aligned text, JSON records, CSV.

Used by every command that lists things. CSV cells that a spreadsheet would run as a
formula (starting with ``=``, ``+``, ``-``, ``@``, tab or carriage return, and not a
plain number) are prefixed with a quote, as OWASP recommends.
"""

from __future__ import annotations

import io
import json
import math
import re

import numpy as np
import pandas as pd

_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def neutralise_cell(value):
    """Make one CSV cell safe to open in a spreadsheet."""
    if isinstance(value, str) and value and value[0] in "=+-@\t\r" and not _NUMBER.match(value):
        return "'" + value
    return value


def _jsonable(v):
    if v is None:
        return None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return None if math.isnan(f) or math.isinf(f) else f
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, pd.Timestamp):
        return v.isoformat()
    if v is pd.NaT:
        return None
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [_jsonable(x) for x in v]
    try:
        if pd.isna(v):
            return None
    except (TypeError, ValueError):
        pass
    return v


def records(df: pd.DataFrame) -> list[dict]:
    """DataFrame rows as JSON-ready dicts (NaN -> null, numpy -> Python)."""
    return [{k: _jsonable(v) for k, v in row.items()} for row in df.to_dict(orient="records")]


def to_json(obj) -> str:
    if isinstance(obj, pd.DataFrame):
        obj = records(obj)
    return json.dumps(_jsonable(obj), indent=2, ensure_ascii=False)


def to_csv(df: pd.DataFrame) -> str:
    safe = df.copy()
    for c in safe.columns:
        if safe[c].dtype == object or pd.api.types.is_string_dtype(safe[c]):
            safe[c] = safe[c].map(neutralise_cell)
    buf = io.StringIO()
    # CRLF (RFC 4180) also makes the writer quote a bare CR inside a cell, which a
    # spreadsheet would otherwise read as a row break followed by an unneutralised cell.
    safe.to_csv(buf, index=False, lineterminator="\r\n")
    return buf.getvalue()


def to_text(df: pd.DataFrame, *, floatfmt: str = "{:.4g}") -> str:
    """A plain aligned table (no dependency), NaN shown as '-'."""
    if df.empty:
        return "(no rows)"
    cols = [str(c) for c in df.columns]

    def fmt(v):
        if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA or v is pd.NaT:
            return "-"
        if isinstance(v, (float, np.floating)):
            return floatfmt.format(float(v))
        return str(v)

    body = [[fmt(v) for v in row] for row in df.itertuples(index=False)]
    widths = [max(len(c), *(len(r[i]) for r in body)) for i, c in enumerate(cols)]
    numeric = [pd.api.types.is_numeric_dtype(df[c]) for c in df.columns]

    def line(cells):
        return "  ".join(c.rjust(w) if n else c.ljust(w) for c, w, n in zip(cells, widths, numeric)).rstrip()

    return "\n".join([line(cols), line(["-" * w for w in widths])] + [line(r) for r in body])


def emit(df: pd.DataFrame, fmt: str = "text", **text_kw) -> str:
    """Render ``df`` as 'text', 'json' or 'csv'."""
    if fmt == "json":
        return to_json(df)
    if fmt == "csv":
        return to_csv(df)
    return to_text(df, **text_kw)
