"""Validation of the motor + propeller model against measured bench tables (loose).

Source: ../shared/data (T-Motor and KDE manufacturer tables of the Toombs lists, CTU-MRS
tables, the MIT KDE2814XF-775 tests, dronebuildcalc's FPV tables), read by
benchmarks/validate_bench.py. This is validation, not verification: the motor
parameters are mostly fallback laws, the propellers are known only by diameter, pitch
and blade count, and the tables carry their own rounding and typos. Skipped when the
data is absent.

Tolerances: the issue's aim is a median absolute error <= 15 % per quantity. The
shipped carbon-class calibration is fitted on these tables, so the in-sample medians
(9 % thrust, 10 % current) are checked against 12 %; the honest number is the
leave-one-source-out cross-validation (17 % thrust, 15 % current), checked against
20 % so that a regression in the model or in a loader fails the test.
"""

from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest


@pytest.fixture(scope="module")
def vb(repo):
    spec = importlib.util.spec_from_file_location("validate_bench", repo / "benchmarks" / "validate_bench.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["validate_bench"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def points(vb, shared_data):
    return vb.load_all(shared_data)


def test_every_source_is_read(points):
    counts = points.groupby("source").size()
    assert {"toombs KD", "toombs TM", "ctu", "mit", "dronebuildcalc"} <= set(counts.index)
    assert counts.min() >= 50 and len(points) > 1200


def test_in_sample_median_errors(vb, points):
    s = vb.summary(vb.predict(points, "generic"))
    assert s.loc["all", "thrust MdAE [%]"] <= 12.0
    assert s.loc["all", "current MdAE [%]"] <= 12.0


@pytest.mark.slow
def test_cross_validated_median_errors(vb, points):
    s = vb.cross_validation(points)
    assert s.loc["all", "thrust MdAE [%]"] <= 20.0
    assert s.loc["all", "current MdAE [%]"] <= 20.0


def test_shipped_calibration_is_the_fit(vb, points):
    from rotorbase.sizing.recommend.propeller import CLASS_CALIBRATION

    fit = vb.fit_calibration(points)
    # The constants are rounded to 3 digits in the source.
    np.testing.assert_allclose(fit["carbon"], CLASS_CALIBRATION["carbon"], rtol=5e-3)
