"""Figures of a sizing study (matplotlib, Agg backend): GTOW sensitivity (the paper's
Fig. 16), hover time against GTOW for battery configurations (Fig. 14) and the mass
breakdown of a design (Fig. 18). Each function writes one PNG and returns its path.
"""

from __future__ import annotations

from pathlib import Path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def sensitivity_plot(table, path, *, title=""):
    """GTOW against each varied input, one panel per input (Fig. 16 of Vu et al. 2019).

    Parameters
    ----------
    table : DataFrame  Rows of ``rotorbase sensitivity``: ``variable``, ``value``,
                       ``unit``, ``gtow [kg]``.
    path : path        PNG to write.
    """
    plt = _pyplot()
    names = list(dict.fromkeys(table["variable"]))
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    for ax, name in zip(axes[0], names):
        t = table[table["variable"] == name]
        unit = t["unit"].iloc[0]
        ax.plot(t["value"], t["gtow [kg]"], "o-", color="tab:blue")
        ax.set_xlabel(f"{name} [{unit}]" if unit and unit != "-" else name)
        ax.set_ylabel("GTOW [kg]")
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or "GTOW sensitivity")
    fig.tight_layout()
    return _save(fig, path, plt)


def hover_time_plot(curves, path, *, title=""):
    """Hover time against GTOW, one curve per battery configuration (Fig. 14).

    Parameters
    ----------
    curves : dict label -> (gtow [kg] sequence, hover time [min] sequence)
    path : path  PNG to write.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for label, (g, t) in curves.items():
        ax.plot(g, t, "o-", label=label)
    ax.set_xlabel("GTOW [kg]")
    ax.set_ylabel("hover time [min]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title(title or "Hover time vs GTOW by battery configuration")
    fig.tight_layout()
    return _save(fig, path, plt)


def mass_breakdown_plot(breakdown, path, *, title=""):
    """Mass breakdown of a design as a horizontal bar chart with shares (Fig. 18).

    Parameters
    ----------
    breakdown : dict name -> mass [kg]  (SizingResult.mass_breakdown())
    path : path  PNG to write.
    """
    plt = _pyplot()
    names = list(breakdown)
    kg = [breakdown[n] for n in names]
    total = sum(kg)
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    bars = ax.barh(names, kg, color="tab:green")
    for b, v in zip(bars, kg):
        ax.text(b.get_width(), b.get_y() + b.get_height() / 2, f" {v:.2f} kg ({100 * v / total:.1f} %)", va="center")
    ax.invert_yaxis()
    ax.set_xlabel("mass [kg]")
    ax.set_xlim(0, max(kg) * 1.45)
    ax.set_title(title or f"Mass breakdown, GTOW {total:.2f} kg")
    fig.tight_layout()
    return _save(fig, path, plt)


def _save(fig, path, plt):
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=120)
    plt.close(fig)
    return p
