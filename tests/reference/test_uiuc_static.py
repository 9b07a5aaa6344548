"""Validation against the UIUC static propeller measurements (loose, by design).

Source: UIUC Propeller Data Site, volumes 1-2 (Brandt, Deters, Ananda, Dantsker, Selig),
as found in the shared reference data (``pyprop_usuaero/Props``): every propeller with
both a blade-geometry file and static data, solved at each measured rpm with its own
geometry and the calibrated low-Re airfoil (``rotorbase.sizing.airfoil.CALIBRATED``).

Validation, not verification: the tolerance is the issue's target, a median absolute
error of CT and of CP of at most 10 % over all these propellers (peers XROTOR/RCAIDE
reach 14-17 % with a NACA 4412 polar). The airfoil constants were fitted on half of
the propellers (benchmarks/validate_uiuc.py --calibrate); the other half is held out
and its errors are reported by that script. Known defects of the source: the tiny
props (2.5 in GWS) run at Re ~ 1e4, below the range any section model here covers,
and some props were withheld from the shared data on purpose.
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest


@pytest.fixture(scope="module")
def validation(repo):
    spec = importlib.util.spec_from_file_location("validate_uiuc", repo / "benchmarks" / "validate_uiuc.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def props(validation, shared_data):
    return validation.load_props(shared_data)


def test_every_geometry_prop_is_used(props):
    # 115 geometry/static pairs are in the shared data (the README's 119 before props
    # were withheld); fewer means the loader silently dropped some.
    assert len(props) >= 110
    assert sum(p.rpm.size for p in props) >= 1800


def test_median_errors_within_issue_target(validation, props):
    from rotorbase.sizing.airfoil import calibrated_airfoil

    ct, cp, perf = validation.predict(props, calibrated_airfoil())
    assert perf.converged.all()  # 100 % of points (XROTOR: 81 %); a failure would raise
    s = validation.summary(validation.errors(props, ct, cp))
    assert s["ct_median_abs"] <= 10.0, s  # issue target: median |CT error| <= 10 %
    assert s["cp_median_abs"] <= 10.0, s  # issue target: median |CP error| <= 10 %


def test_generic_rotor_converges_on_all_points(validation, props):
    from rotorbase.sizing import bemt
    from rotorbase.sizing.airfoil import calibrated_airfoil

    ct, cp, perf = validation.predict(props, calibrated_airfoil(), generic=True,
                                      generic_options=bemt.GENERIC_CALIBRATED)
    assert perf.converged.all() and np.all(np.isfinite(ct)) and np.all(np.isfinite(cp))
