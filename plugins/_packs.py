"""Battery packs built from single cells: the one rule shared by DriveCalc and MotoCalc.

DriveCalc (``Batteries``) and MotoCalc (``CELL8.DBF``) describe single cells, while the
catalog holds packs people fly. The rule, stated once here and reported in every
``ReadResult.notes`` of a plugin that uses it (:data:`PACK_RULE`):

- Every lithium cell (LiPo, LiHV, Li-ion, LiFePO4) gives the packs 1S1P (the cell
  itself), 3S1P, 4S1P and 6S1P: the configurations of the paper's battery laws
  (Vu et al. 2019, eqs 6-8) and of most multicopters. Larger packs (12S) are series
  strings of these, which the sizing engine builds; more parallel strings are left to
  the user because the databases give no data about them.
- NiMH and NiCd cells give only 1S1P (they are kept as data, not as multicopter packs).
- Pack values, S cells in series and P in parallel:
  capacity = P x cell capacity; resistance = S / P x cell resistance;
  mass = S x P x cell mass x (1 + :data:`PACK_MASS_OVERHEAD`); C ratings are the cell's
  (the current scales with P like the capacity).
- :data:`PACK_MASS_OVERHEAD` is 0: the cell weights in both databases were entered
  from weighed packs divided by their cell count (wrap, tabs and leads are already
  spread over the cells), so an extra allowance would count them twice.

Model names get the configuration appended ("Kokam 2100SHD 3S1P"); the source row
locator too ("Batteries myid=12 as 3S1P").
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Cell chemistries that become multi-cell packs.
LITHIUM = ("LiPo", "LiHV", "Li-ion", "LiFePO4")
#: (series, parallel) configurations built from each lithium cell.
LITHIUM_CONFIGS: tuple[tuple[int, int], ...] = ((1, 1), (3, 1), (4, 1), (6, 1))
#: Configurations built from each nickel cell.
NICKEL_CONFIGS: tuple[tuple[int, int], ...] = ((1, 1),)
#: Extra mass of a pack over the sum of its cells (wrap, tabs, leads), as a fraction.
PACK_MASS_OVERHEAD = 0.0

PACK_RULE = (
    "packs built from single cells: each lithium cell (LiPo/LiHV/Li-ion/LiFePO4) as 1S1P, 3S1P, 4S1P "
    "and 6S1P, each NiMH/NiCd cell as 1S1P only; capacity = P x cell, resistance = S/P x cell, "
    f"mass = S x P x cell x (1 + {PACK_MASS_OVERHEAD:g}), C ratings as the cell's"
)

#: Columns of the cell table that :func:`build_packs` reads (the others pass through).
CELL_COLUMNS = ("vendor", "model", "chemistry", "capacity", "mass", "source_row")


def build_packs(
    cells: pd.DataFrame,
    *,
    lithium_configs=LITHIUM_CONFIGS,
    nickel_configs=NICKEL_CONFIGS,
    mass_overhead: float = PACK_MASS_OVERHEAD,
) -> pd.DataFrame:
    """Battery-table rows for packs built from single cells.

    Parameters
    ----------
    cells : pandas.DataFrame
        One row per cell, canonical battery columns for ONE cell: vendor, model,
        chemistry, capacity [C], mass [kg], source_row, and optionally
        internal_resistance [ohm], c_rating, c_rating_burst [1/h],
        cell_nominal_voltage, cell_max_voltage [V], source_ref, price.
    lithium_configs, nickel_configs : sequence of (series, parallel)
        Configurations built from lithium and from nickel cells.
    mass_overhead : float
        Pack mass over the sum of its cells, as a fraction. [-]

    Returns
    -------
    pandas.DataFrame
        Canonical battery rows (series, parallel, pack capacity, mass, resistance),
        in cell order, the configurations of each cell together.
    """
    missing = [c for c in CELL_COLUMNS if c not in cells.columns]
    if missing:
        raise KeyError(f"build_packs needs cell columns {missing}")
    cells = cells.reset_index(drop=True)
    lith = cells["chemistry"].isin(LITHIUM).to_numpy()
    parts = []
    for mask, configs in ((lith, lithium_configs), (~lith, nickel_configs)):
        idx = np.flatnonzero(mask)
        if idx.size == 0 or not configs:
            continue
        cfg = np.asarray(configs, dtype=np.int64)
        rows = np.repeat(idx, len(cfg))  # each cell, once per configuration
        s = np.tile(cfg[:, 0], idx.size)
        p = np.tile(cfg[:, 1], idx.size)
        part = cells.iloc[rows].reset_index(drop=True)
        part["_order"] = rows * len(cfg) + np.tile(np.arange(len(cfg)), idx.size)
        part["series"] = s
        part["parallel"] = p
        parts.append(part)
    if not parts:
        return cells.iloc[0:0].assign(series=pd.Series(dtype="int64"), parallel=pd.Series(dtype="int64"))
    packs = pd.concat(parts, ignore_index=True).sort_values("_order", kind="stable").drop(columns="_order")
    packs = packs.reset_index(drop=True)
    s = packs["series"].to_numpy(dtype="float64")
    p = packs["parallel"].to_numpy(dtype="float64")
    packs["capacity"] = packs["capacity"].to_numpy(dtype="float64") * p
    packs["mass"] = packs["mass"].to_numpy(dtype="float64") * s * p * (1.0 + mass_overhead)
    if "internal_resistance" in packs.columns:
        packs["internal_resistance"] = packs["internal_resistance"].to_numpy(dtype="float64") * s / p
    config = packs["series"].astype("str") + "S" + packs["parallel"].astype("str") + "P"
    packs["model"] = packs["model"].astype("str") + " " + config
    packs["source_row"] = packs["source_row"].astype("str") + " as " + config
    return packs


#: Name patterns that tell a cell's chemistry when the nominal voltage alone does not.
_LIFEPO4 = r"(?i)fe-?po|lifep|\blife\b|a\s?123|\blfp\b|saphion|\blinp\b"
_LI_ION = r"(?i)li-?ion|konion|18650|21700"
_NICD = r"(?i)ni-?cd|\bKR\b|\d+\s?SCR?\b|\bNC\b"


def cell_chemistry(names: pd.Series, nominal_voltage: pd.Series, declared: pd.Series | None = None) -> pd.Series:
    """Chemistry of single cells from the database's type, their name and nominal voltage.

    Rule (in order): a declared type the schema knows (LiPo, NiMH, NiCd; MotoCalc's
    "LiNP", lithium nano-phosphate, is LiFePO4); a name naming LiFePO4 (A123, FePO,
    LiFe, Saphion) or a nominal voltage of 2.9-3.35 V -> LiFePO4; a name naming Li-ion
    (Li-Ion, Konion, 18650, 21700) -> Li-ion; other cells of 3.5 V or more -> LiPo;
    cells below 2 V -> NiCd when the name says so (NiCd, Sanyo KR/SCR, NC), else NiMH.
    Cells that fit none of these stay empty and the engine rejects them (chemistry
    is required).
    """
    names = names.astype("str").fillna("")
    v = pd.to_numeric(nominal_voltage, errors="coerce")
    out = pd.Series(pd.NA, index=names.index, dtype="str")
    lifepo4 = names.str.contains(_LIFEPO4, regex=True) | v.between(2.9, 3.35)
    li_ion = names.str.contains(_LI_ION, regex=True) & (v >= 3.35)
    out = out.mask(v >= 3.35, "LiPo").mask(li_ion, "Li-ion").mask(lifepo4 & (v >= 2.5), "LiFePO4")
    nickel = v < 2.0
    out = out.mask(nickel, "NiMH").mask(nickel & names.str.contains(_NICD, regex=True), "NiCd")
    if declared is not None:
        d = declared.astype("str").str.strip().replace({"LiNP": "LiFePO4"})
        known = d.isin(["LiPo", "LiHV", "Li-ion", "LiFePO4", "NiMH", "NiCd"])
        out = out.mask(known, d)
    return out
