"""Battery configurations: which packs may be combined in series and parallel."""

from __future__ import annotations

import numpy as np

from rotorbase.sizing.recommend.parts import prepare_parts
from rotorbase.sizing.recommend.synthetic import synthetic_catalog

from .conftest import small_requirements


def test_smart_packs_are_never_wired_in_series():
    cat = synthetic_catalog(10, 8, 12, 6, seed=4)
    bat = cat["battery"].copy()
    bat["series"] = 6
    bat["max_series_packs"] = [1 if i % 2 == 0 else None for i in range(len(bat))]
    bat["max_series_packs"] = bat["max_series_packs"].astype("Int64")
    req = small_requirements(min_cells=6, max_cells=12)
    parts = prepare_parts(cat["motor"], cat["propeller"], cat["esc"], bat, req)
    b = parts.battery
    smart = np.isin(b["pack"], np.flatnonzero(bat["max_series_packs"].eq(1).fillna(False).to_numpy()))
    assert smart.any() and (~smart).any()
    # A smart pack appears only alone in series (6S); the others also as 2 x 6S = 12S.
    assert set(b["series_packs"][smart]) == {1}
    assert set(b["series"][smart]) == {6}
    assert 2 in set(b["series_packs"][~smart])
