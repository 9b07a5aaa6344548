"""Units at the edges: parse what people write, convert to SI, show domain units.

Inside rotorbase every number is SI (kg, m, s, A, V, ohm, rad, W, N, J, and C for
charge). Vendor files and users speak grams, inches, ounces, mAh, rpm and mOhm; this
module converts at ingestion and in the CLI, using pint's registry so that any unit
pint knows is accepted ("10 kg", "22000 g", "30 in", "762 mm", "15 min").
"""

from __future__ import annotations

import functools
import math
import re

from .errors import UnitError

# Exact conversion factors used on hot paths (vectorised ingestion); pint is used for
# parsing free text, these for columns whose unit is known.
GRAM = 1e-3  # kg
OUNCE = 0.028349523125  # kg (avoirdupois)
INCH = 0.0254  # m
MM = 1e-3  # m
MAH = 3.6  # C (A*s) per mAh
MOHM = 1e-3  # ohm
RPM = 2.0 * math.pi / 60.0  # rad/s per rpm
KV_RPM_PER_V = RPM  # (rad/s)/V per rpm/V
GRAM_FORCE = 9.80665e-3  # N
POUND_FORCE = 4.4482216152605  # N
HORSEPOWER = 745.69987158227022  # W (mechanical)
INCH_POUND_FORCE = INCH * POUND_FORCE  # N*m
MINUTE = 60.0  # s
STANDARD_GRAVITY = 9.80665  # m/s^2


@functools.lru_cache(maxsize=1)
def registry():
    """The shared pint registry (created on first use, never at import)."""
    import pint

    ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    ureg.define("mAh = milliampere * hour")
    ureg.define("Ah = ampere * hour")
    ureg.define("gf = gram_force")
    ureg.define("rpm_per_V = revolution / minute / volt")
    return ureg


_NUMBER_ONLY = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")

# Spelling people use that pint reads differently or not at all.
_ALIASES = {
    "rpm/V": "rpm_per_V",
    "rpm/v": "rpm_per_V",
    "kv": "rpm_per_V",
    "mohm": "milliohm",
    "mOhm": "milliohm",
    "mΩ": "milliohm",
    "Ω": "ohm",
    "in.": "inch",
    '"': "inch",
    "inches": "inch",
    "L/min": "liter/minute",
    "l/min": "liter/minute",
}


def _normalise(text: str) -> str:
    t = text.strip()
    for a, b in sorted(_ALIASES.items(), key=lambda kv: -len(kv[0])):
        if t.endswith(a):
            t = t[: -len(a)] + b
            break
    return t


def parse_quantity(value, unit: str, *, what: str = "value") -> float:
    """Parse ``value`` (e.g. ``"10 kg"``) and return its magnitude in ``unit`` (SI).

    Parameters
    ----------
    value : str or float
        Text with a unit (``"22 in"``, ``"1 L/min"``) or a bare number, which is only
        accepted when ``unit`` is dimensionless.
    unit : str
        The unit to convert to, as pint spells it (``"kg"``, ``"m"``, ``"s"``).
    what : str
        Name of the quantity for error messages (a mission key, a CLI option).

    Returns
    -------
    float
        The magnitude in ``unit``.
    """
    ureg = registry()
    target = ureg.Unit(_normalise(unit)) if unit else ureg.dimensionless
    if isinstance(value, bool):
        raise UnitError(f"{what}: {value!r} is not a quantity; write it as a number with a unit, e.g. \"1 {unit}\"")
    if isinstance(value, (int, float)):
        if target.dimensionless:
            return float(value)
        raise UnitError(
            f"{what} = {value!r} has no unit; write it with one, e.g. {what} = \"{value} {unit}\" "
            f"(any unit of the same dimension is accepted)"
        )
    if not isinstance(value, str):
        raise UnitError(f"{what}: expected text such as \"1 {unit}\", got {type(value).__name__} {value!r}")
    if _NUMBER_ONLY.match(value) and not target.dimensionless:
        raise UnitError(f"{what} = {value!r} has no unit; write it as \"{value.strip()} {unit}\"")
    try:
        q = ureg.Quantity(_normalise(value))
    except Exception as exc:  # pint raises many types for bad text
        raise UnitError(f"{what} = {value!r} cannot be read as a quantity ({exc}); write e.g. \"1 {unit}\"") from None
    if not hasattr(q, "to"):
        q = ureg.Quantity(float(q), "dimensionless")
    try:
        mag = q.to(target).magnitude
    except Exception:
        raise UnitError(
            f"{what} = {value!r} has unit '{q.units:~}', which cannot be converted to '{target:~}'; "
            f"give it in {unit} or a unit of the same dimension"
        ) from None
    mag = float(mag)
    if not math.isfinite(mag):
        raise UnitError(f"{what} = {value!r} is not a finite number")
    return mag


def parse_range(text: str, unit: str, *, what: str = "range") -> tuple[float | None, float | None]:
    """Parse ``"LO:HI"`` (either side may be empty) into SI bounds.

    A side without a unit takes the other side's unit, so ``"100:200 rpm/V"``,
    ``"5kg:15kg"`` and ``":300g"`` all work. Bare numbers are read in ``unit``.
    """
    if ":" not in text:
        raise UnitError(f"{what} = {text!r}: write a range as LO:HI, e.g. 100:200 (either side may be empty)")
    lo_t, hi_t = (s.strip() for s in text.split(":", 1))
    unit_of = lambda s: re.sub(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*", "", s)  # noqa: E731
    shared = unit_of(hi_t) or unit_of(lo_t)

    def one(s):
        if not s:
            return None
        if not unit_of(s):
            s = f"{s} {shared or unit}"
        return parse_quantity(s, unit, what=what)

    lo, hi = one(lo_t), one(hi_t)
    if lo is not None and hi is not None and lo > hi:
        raise UnitError(f"{what} = {text!r}: the low end is above the high end; write LO:HI")
    return lo, hi
