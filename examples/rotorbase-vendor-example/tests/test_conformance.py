"""The plugin's own tests: rotorbase's conformance kit, then what is specific to ACME."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotorbase import units
from rotorbase.errors import SourceFormatError
from rotorbase.plugins.testing import check_plugin, iter_checks
from rotorbase_vendor_example import AcmePlugin, sample_path

CHECKS = list(iter_checks(AcmePlugin(), sample_path()))


def test_conformance():
    check_plugin(AcmePlugin(), sample_path())


@pytest.mark.parametrize("check", [c for _, c in CHECKS], ids=[n for n, _ in CHECKS])
def test_each_contract_check(check):
    check()


def test_units_converted_exactly():
    motors = AcmePlugin().read(sample_path()).tables["motor"].set_index("model")
    m = motors.loc["Thrustline 2814 700KV"]
    # The factors are exact definitions, so only float rounding separates the values.
    np.testing.assert_allclose(m["mass"], 3.88 * units.OUNCE, rtol=1e-12)
    np.testing.assert_allclose(m["kv"], 700 * 2 * np.pi / 60, rtol=1e-12)
    np.testing.assert_allclose(m["winding_resistance"], 0.062, rtol=1e-12)
    np.testing.assert_allclose([m["stator_diameter"], m["stator_height"]], [0.028, 0.014], rtol=1e-12)
    assert (m["min_cells"], m["max_cells"]) == (3, 6)


def test_defective_record_is_an_issue_not_an_error():
    res = AcmePlugin().read(sample_path())
    assert [(i.source_row, i.column, i.value, i.rule) for i in res.issues] == [("line 7", "weight_oz", "TBD", "parse")]
    # The rest of that record is still there for validation to report completely.
    row = res.tables["motor"].set_index("source_row").loc["line 7"]
    assert np.isnan(row["mass"]) and row["max_power"] == 4000.0
    assert any("accessory (1)" in n for n in res.notes)


def test_other_json_lines_are_not_claimed(tmp_path):
    other = tmp_path / "events.jsonl"
    other.write_text(json.dumps({"event": "login"}) + "\n")
    assert not AcmePlugin().sniff(other)
    with pytest.raises(SourceFormatError, match="not an ACME catalog header"):
        AcmePlugin().read(other)


def test_unsupported_format_version(tmp_path):
    f = tmp_path / "future.jsonl"
    f.write_text(json.dumps({"acme_catalog": "3.0"}) + "\n")
    with pytest.raises(SourceFormatError, match="3.0 is not supported"):
        AcmePlugin().read(f)
