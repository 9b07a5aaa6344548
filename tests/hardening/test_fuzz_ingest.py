"""Ingest fuzzing through the real path: Catalog.ingest + the csv mapping plugin.

Properties (see tests/hardening/fuzzcases.py): never an exception other than a
RotorbaseError with a message; the catalog's earlier contents unchanged and readable; a
failed file changes nothing; every row of a well-formed table is either accepted or
rejected with a rule and a message; no impossible value (NaN, inf, <= 0) is accepted.
"""

from __future__ import annotations

import itertools

from hypothesis import HealthCheck, given, settings

from . import fuzzcases as fc

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
_counter = itertools.count()


@SETTINGS
@given(case=fc.cases())
def test_any_file_gives_a_report_never_a_traceback(tmp_path_factory, case):
    root = tmp_path_factory.mktemp("fuzz")
    cat = fc.seeded_catalog(root)
    fc.check_case(cat, root / "work", case)


def test_fuzz_many_cases_into_one_catalog(tmp_path):
    """The same catalog survives a run of hostile files in a row (state carries over)."""
    cat = fc.seeded_catalog(tmp_path)
    outcomes = []

    @settings(max_examples=40, deadline=None, database=None)
    @given(case=fc.cases())
    def run(case):
        outcomes.append(fc.check_case(cat, tmp_path / f"work{next(_counter)}", case))

    run()
    assert len(outcomes) >= 20 and set(outcomes) <= {"ingested", "empty", "failed", "error"}


def test_known_nasty_values_are_rejected_with_their_rule(tmp_path):
    rows = [["Acme", f"N{i}", kv, "100", "50", "0.5", "20"]
            for i, kv in enumerate(["nan", "inf", "-inf", "1e400", "-5", "0", "=cmd|' /C calc'!A0", "+1+1", "@SUM(A1)"])]
    rows.append(["Acme", "GOOD", "900", "100", "50", "0.5", "20"])
    rows.append(["Acme", "GOOD", "901", "100", "50", "0.5", "20"])  # duplicate key
    case = fc.Case("cells", fc.csv_text(fc.HEADER, rows).encode(), fc.GOOD_MAPPING, len(rows))
    cat = fc.seeded_catalog(tmp_path)
    assert fc.check_case(cat, tmp_path / "w", case) == "ingested"
    got = cat.table("motor", filters={"vendor": "Acme"})
    assert list(got["model"]) == ["GOOD"]
    rej = cat.rejected("motor", source="fuzz.csv")
    assert set(rej["source_row"]) == {f"line {i}" for i in range(2, 11)} | {"line 12"}
    assert "duplicate" in set(rej["rule"])
    # formulas are kept as text in the rejected rows, never evaluated
    assert (rej["value"] == "=cmd|' /C calc'!A0").any()
