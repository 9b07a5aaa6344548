"""Validation of the motor + propeller model against measured bench tables (loose).

Source: ../shared/data (T-Motor and KDE manufacturer tables of the Toombs lists, CTU-MRS
tables, the MIT KDE2814XF-775 tests, dronebuildcalc's FPV tables), read by
benchmarks/validate_bench.py. This is validation, not verification: the motor
parameters are mostly fallback laws, the propellers are known only by diameter, pitch
and blade count, and the tables carry their own rounding and typos. Skipped when the
data is absent.

Tolerances: the issue's aim is a median absolute error <= 15 % per quantity. The only
constants fitted on these tables are the two carbon-class factors, so the honest
figure is the leave-one-source-out cross-validation (12.4 % thrust, 12.8 % current
today): it is checked against the aim itself, 15 %. The in-sample medians (7.7 % and
9.8 %) are checked against 9 % and 11 %, about one point above today's values, so that
a regression in the model or in a loader fails while rounding-level changes do not.
The BEMT path has no constant fitted on the bench (9.8 % and 9.4 %): it is checked
against the aim.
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
    # Measured 7.7 % and 9.8 %: about a point of slack, so a regression shows.
    assert s.loc["all", "thrust MdAE [%]"] <= 9.0
    assert s.loc["all", "current MdAE [%]"] <= 11.0


@pytest.mark.slow
def test_cross_validated_median_errors_meet_the_aim(vb, points):
    s = vb.cross_validation(points)
    # The aim (15 %), on the honest figure; measured 12.4 % and 12.8 %.
    assert s.loc["all", "thrust MdAE [%]"] <= 15.0
    assert s.loc["all", "current MdAE [%]"] <= 15.0


@pytest.mark.slow
def test_bemt_path_meets_the_aim(vb, points):
    s = vb.summary(vb.predict(points, "bemt"))
    # The default model, fitted on nothing here: the aim (15 %); measured 9.8 % and 9.4 %.
    assert s.loc["all", "thrust MdAE [%]"] <= 15.0
    assert s.loc["all", "current MdAE [%]"] <= 15.0


def test_shipped_calibration_is_the_fit(vb, points):
    from rotorbase.sizing.recommend.propeller import CLASS_CALIBRATION

    fit = vb.fit_calibration(points)
    # The constants are rounded to 3 digits in the source.
    np.testing.assert_allclose(fit["carbon"], CLASS_CALIBRATION["carbon"], rtol=5e-3)


def test_shipped_generic_model_is_the_uiuc_fit(vb, shared_data):
    from rotorbase.sizing.recommend import propeller as P

    f = vb.generic_fit(shared_data)
    # Constants are written with 5 decimals (CT, CP: absolute 1e-5) and 3 (Re exponents).
    np.testing.assert_allclose(f["ct"], P.GENERIC_CT, atol=1e-5)
    np.testing.assert_allclose(f["cp"], P.GENERIC_CP, atol=1e-5)
    np.testing.assert_allclose(f["re_exponent"], P.GENERIC_RE_EXPONENT, atol=1e-3)
    np.testing.assert_allclose(f["blade_exponent"], P.GENERIC_BLADE_EXPONENT, atol=5e-3)  # 2 decimals
    # The P/D clip is the fitted span to 2 decimals; the CT Reynolds clip is the 5-95 %
    # span of n D^2 of the static points to one significant digit (0.18 -> 0.2, 1.8 -> 2).
    np.testing.assert_allclose(f["pd_range"], P.GENERIC_PD_RANGE, atol=0.005)
    np.testing.assert_allclose([f["re_span"][0], f["re_span"][2]], P.GENERIC_RE_CLIP["ct"], rtol=0.15)
    # The quadratic removes the straight line's bias at multirotor pitch (P/D < 0.4).
    assert abs(f["errors"]["ct"][1]) < 0.05 < f["errors"]["ct_line"][1]
