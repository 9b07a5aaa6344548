"""Tables about laws for people: summaries with units, and two law sets side by side.

Pure functions from laws to DataFrames; the CLI and the report script render them.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd

from .laws import Law, unit_factor
from .lawset import ROLES, LawSet

#: role -> (law feature the comparison grid runs over, label)
ROLE_INPUT = {
    "motor_mass": "max_power",
    "motor_resistance": "mass",
    "motor_no_load_current": "mass",
    "esc_resistance": "continuous_current",
    "esc_mass": "continuous_current",
    "battery_resistance": "capacity",
    "battery_mass": "capacity",
    "propeller_mass": "diameter",
}


def coef_text(coef: dict) -> str:
    """``name=value, ...`` with 5 significant digits."""
    return ", ".join(f"{k}={v:.5g}" for k, v in coef.items())


def domain_text(law: Law, group=None) -> str:
    """The validity domain of one group in the law's units: ``feature lo-hi unit; ...``."""
    dom = law.domain_of(group)
    parts = []
    for j, f in enumerate(law.features):
        if f in dom:
            fac = unit_factor(law.feature_units[j])
            lo, hi = dom[f]
            parts.append(f"{f} {lo / fac:.4g}-{hi / fac:.4g} {law.feature_units[j]}")
    return "; ".join(parts)


def law_rows(law: Law, role: str | None = None) -> list[dict]:
    """One row per (law, group): form, units, coefficients, n, R^2, spread, domain, source."""
    st = law.stats_dict()
    rows = []
    for g in law.groups or (None,):
        gst = st.get("groups", {}).get(str(g), {}) if g is not None else st
        ci = gst.get("ci", {})
        rows.append(
            {
                "role": role or law.role or "",
                "law": law.name,
                "group": "" if g is None else f"{law.group}={g}",
                "form": law.form if law.form != "polynomial" else f"polynomial({law.degree})",
                "y [unit] vs x [unit]": f"{law.target} [{law.target_unit}] vs "
                + ", ".join(f"{f} [{un or '-'}]" for f, un in zip(law.features, law.feature_units)),
                "coefficients": coef_text(law.coef(g)) if law.is_fitted else "(to fit)",
                "95% CI": "; ".join(f"{k} {lo:.4g}..{hi:.4g}" for k, (lo, hi) in ci.items()),
                "kappa": law.technology_factor,
                "n": gst.get("n"),
                "outliers": gst.get("n_outliers"),
                "R2 fit space": gst.get("r2_fit"),
                "R2": gst.get("r2", gst.get("r2_printed")),
                "RMSE [target unit]": gst.get("rmse"),
                "spread [log]": gst.get("spread", law.spread),
                "domain": domain_text(law, g),
                "origin": law.origin,
                "source": law.source,
            }
        )
    return rows


def lawset_table(lawset: LawSet, *, all_laws: bool = True) -> pd.DataFrame:
    """Summary of a law set: the role laws first, then the other laws it holds."""
    rows = []
    used = set()
    for role in sorted(lawset.roles, key=list(ROLES).index):
        name = lawset.roles[role]
        rows += law_rows(lawset.laws[name], role)
        used.add(name)
    if all_laws:
        for name, law in lawset.laws.items():
            if name not in used:
                rows += law_rows(law, "")
    return pd.DataFrame(rows)


def exclusion_table(law: Law) -> pd.DataFrame:
    """Rows left out of a fitted law: filtered out, and excluded per column and reason."""
    st = law.stats_dict()
    rows = []
    if st.get("n_filtered"):
        rows.append({"law": law.name, "column": "(filters)", "reason": "outside the law's filters", "rows": st["n_filtered"]})
    for e in st.get("exclusions", []):
        rows.append({"law": law.name, "column": e["column"], "reason": e["reason"], "rows": e["count"]})
    if st.get("n_outliers"):
        rows.append({"law": law.name, "column": law.target, "reason": "outlier of the robust fit", "rows": st["n_outliers"]})
    return pd.DataFrame(rows, columns=["law", "column", "reason", "rows"])


def _feature_domain(law: Law, feature: str, group=None):
    doms = [law.domain_of(g) for g in ((group,) if group is not None else (law.groups or (None,)))]
    vals = [d[feature] for d in doms if feature in d]
    if not vals:
        return None
    return min(v[0] for v in vals), max(v[1] for v in vals)


def _grid(lo: float, hi: float, n: int) -> np.ndarray:
    if lo > 0 and hi / lo > 3:
        return np.geomspace(lo, hi, n)
    return np.linspace(lo, hi, n)


def compare_lawsets(a: LawSet, b: LawSet, *, points: int = 5, series=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Coefficients side by side, and predictions over the common domain.

    Returns ``(coefficients, predictions)``; ``predictions`` is long-form (one row per
    role, group and input value, with the input and output units as columns). The grid
    of each role runs over the intersection of the two laws' domains of the role's input
    (the known one when only one law has a domain); battery laws are compared per cell
    count the two sets share (grouped laws) or at ``series`` (default 3, 4, 6). Roles
    whose two laws are the same law are listed once (set "both") and not predicted.
    """
    coef_rows, pred_rows = [], []
    na, nb = (a.name, b.name) if a.name != b.name else (f"{a.name} (1)", f"{b.name} (2)")
    keys = ("role", "law", "group", "form", "coefficients", "kappa", "n", "R2", "domain", "origin")
    for role in ROLES:
        if role not in a.roles or role not in b.roles:
            continue
        la, lb = a.law(role), b.law(role)
        same = replace(la, name=lb.name, origin=lb.origin) == lb  # same curve, whatever its provenance
        for law, which in (((la, "both"),) if same else ((la, na), (lb, nb))):
            for r in law_rows(law, role):
                coef_rows.append({"set": which, **{k: r[k] for k in keys}})
        feat = ROLE_INPUT[role]
        ref = lb if feat in lb.features else la
        if same or feat not in ref.features:
            continue
        unit = ref.feature_units[ref.features.index(feat)]
        fac = unit_factor(unit)
        tunit = ref.target_unit
        tfac = unit_factor(tunit)
        groups = [None]
        if role.startswith("battery"):
            shared = [g for g in la.groups if any(str(g) == str(h) for h in lb.groups)] if la.group == lb.group == "series" else []
            groups = shared or list(series or (3, 4, 6))
        for g in groups:
            da = _feature_domain(la, feat, g if la.group else None) if feat in la.features else None
            db = _feature_domain(lb, feat, g if lb.group else None) if feat in lb.features else None
            doms = [d for d in (da, db) if d is not None]
            if not doms:
                continue
            lo, hi = max(d[0] for d in doms), min(d[1] for d in doms)
            if lo >= hi:
                continue
            lo = max(lo, hi * 1e-2)  # a printed domain starting at 0: start the grid above it
            x = _grid(lo, hi, points)
            if role.startswith("battery"):
                ya = a._battery(role, x, np.full(x.shape, int(g)))
                yb = b._battery(role, x, np.full(x.shape, int(g)))
            else:
                ya, yb = a.predict(role, **{feat: x}), b.predict(role, **{feat: x})
            for xi, yai, ybi in zip(x, np.atleast_1d(ya), np.atleast_1d(yb)):
                pred_rows.append(
                    {
                        "role": role,
                        "group": "" if g is None else f"series={g}",
                        "input": feat,
                        "input_unit": unit,
                        "x": xi / fac,
                        na: yai / tfac,
                        nb: ybi / tfac,
                        "unit": tunit,
                        "ratio": yai / ybi if ybi else math.nan,
                    }
                )
    return pd.DataFrame(coef_rows), pd.DataFrame(pred_rows)


def prediction_tables(preds: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """Split long-form predictions into one table per role and group, units in headers."""
    out = []
    if preds.empty:
        return out
    sets = [c for c in preds.columns if c not in ("role", "group", "input", "input_unit", "x", "unit", "ratio")]
    for (role, group), d in preds.groupby(["role", "group"], sort=False):
        inp, iu, tu = d["input"].iloc[0], d["input_unit"].iloc[0], d["unit"].iloc[0]
        t = pd.DataFrame({f"{inp} [{iu}]": d["x"].to_numpy()})
        for s_ in sets:
            t[f"{s_} [{tu}]"] = d[s_].to_numpy()
        t["ratio [-]"] = d["ratio"].to_numpy()
        out.append((f"{role}" + (f" ({group})" if group else ""), t))
    return out
