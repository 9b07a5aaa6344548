"""Small helpers shared by the built-in format plugins (FAST-UAV, DriveCalc, MotoCalc, APC).

Everything here is vectorised over a column: brand recognition in free-text part
names, "0 means blank" handling, model names made unique within one file, and text
decoding of old databases whose text is sometimes UTF-8 and sometimes latin-1.
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from rotorbase.errors import SourceFormatError

#: Known brands of propulsion parts, as spelled at the start of part names in the
#: DriveCalc and MotoCalc databases (lower-case alias -> the brand's usual spelling).
#: Aliases are matched at the start of a name and must not run on into more letters,
#: so "AX 2308N" is "AX" but "AXI 2820/10" is "AXI"; digits may follow ("HXT2730").
BRANDS: dict[str, str] = {
    # motors (and brands that also make ESCs or packs)
    "actro": "Actro", "aeo-rc": "AEO-RC", "aero-nuts": "Aero-Nuts", "align": "Align",
    "arc": "ARC", "astro": "Astro Flight", "astro flight": "Astro Flight", "aveox": "Aveox",
    "axi": "AXI", "model motors": "Model Motors", "bosch": "Bosch", "bp": "BP Hobbies",
    "castle": "Castle Creations", "castle creations": "Castle Creations", "cermark": "Cermark",
    "cobra": "Cobra", "conrad": "Conrad", "cox": "Cox", "danlion": "Danlion", "derkum": "Derkum",
    "derkun": "Derkum", "dinopower": "Dinopower", "dualsky": "Dualsky", "duci": "Duci",
    "dymond": "Dymond", "dynam": "Dynam", "dys": "DYS", "e-flite": "E-flite", "eflite": "E-flite",
    "e-power": "E-Power", "e-sky": "E-Sky", "elerc": "ELERC", "emax": "EMAX", "e-max": "EMAX",
    "emp": "EMP", "esskay": "Esskay", "exceed": "Exceed", "feigao": "Feigao",
    "flight-8": "Flight-8", "flyduino": "Flyduino", "flyware": "Flyware", "fsd": "FSD",
    "fusion": "Fusion", "graupner": "Graupner", "grp.": "Graupner", "grp": "Graupner",
    "grayson": "Grayson Hobby", "graysonhobby": "Grayson Hobby", "grayson-welgard": "Grayson Hobby",
    "great planes": "Great Planes", "greatplanes": "Great Planes", "gws": "GWS", "hacker": "Hacker",
    "het": "HET", "hextronik": "Hextronik", "himark": "Himark", "himax": "Himax", "himaxx": "Himax",
    "himodel": "HiModel", "hk": "HobbyKing", "hobbyking": "HobbyKing", "hurricane": "Hurricane",
    "hxt": "HXT", "hype": "Hype", "hyperion": "Hyperion", "ikarus": "Ikarus",
    "infinite": "Infinite", "ipower": "iPower", "iflight": "iFlight", "jamara": "Jamara",
    "jeti": "Jeti", "justgofly": "Justgofly", "kd": "KD", "kda": "KDA", "keda": "KEDA",
    "kde": "KDE Direct", "kdedirect": "KDE Direct", "komodo": "Komodo", "kontronik": "Kontronik",
    "kyosho": "Kyosho", "leomotion": "LEOMOTION", "leopard": "Leopard", "lipolice": "Lipolice",
    "littlescreamers": "Littlescreamers", "littlescreamer": "Littlescreamers", "lmt": "LMT",
    "lrp": "LRP", "mabuchi": "Mabuchi", "magnum": "Magnum", "maxcim": "MaxCim",
    "maxflight": "MaxFlight", "medusa": "Medusa", "mega": "Mega", "mfly": "Mfly",
    "microdan": "MicroDAN", "mig": "MIG", "modelcraft": "Modelcraft", "motrolfly": "Motrolfly",
    "multiplex": "Multiplex", "mpx": "Multiplex", "multistar": "Multistar", "mvvs": "MVVS",
    "mystery": "Mystery", "neu": "Neu Motors", "neumotors": "Neu Motors", "ntm": "NTM",
    "o.s.": "O.S. Engines", "o.s.motor": "O.S. Engines", "overskyrc": "OverskyRC",
    "park zone": "ParkZone", "parkzone": "ParkZone", "peggy": "Peggy", "pelikan": "Pelikan",
    "phasor": "Phasor", "pichler": "Pichler", "pjs": "PJS", "plettenberg": "Plettenberg",
    "poly-tec": "Poly-Tec", "polytec": "Poly-Tec", "pulso": "Pulso", "purple power": "Purple Power",
    "python": "Python", "racestar": "Racestar", "razor": "Razor", "rc-timer": "RCTimer",
    "rctimer": "RCTimer", "rc timer": "RCTimer", "rcer": "RCer", "reaper": "Reaper",
    "rimfire": "RimFire", "ripmax": "Ripmax", "robbe": "Robbe", "rotostar": "Rotostar",
    "rvm": "RVM", "satria": "Satria", "scorpion": "Scorpion", "sfw": "SFW", "shp": "SHP",
    "simprop": "Simprop", "spitz": "Spitz", "strong power": "Strong Power",
    "strongpower": "Strong Power", "sunnysky": "SunnySky", "sunnysky/ep": "SunnySky",
    "suppo": "Suppo", "supertigre": "SuperTigre", "surpass": "Surpass", "t-motor": "T-Motor",
    "t2m": "T2M", "tarot": "Tarot", "tenshock": "Tenshock", "tmo": "TMO", "topstar": "TopStar",
    "torcman": "Torcman", "torcster": "Torcster", "towerpro": "TowerPro", "turborix": "Turborix",
    "turnigy": "Turnigy", "typhoon": "Typhoon", "uberall": "Uberall", "velkom": "Velkom",
    "venom": "Venom", "waypoint": "Waypoint", "welgard": "Welgard", "westport": "Westport",
    "wildquick": "WildQuick", "xpower": "XPower",
    # ESCs
    "hobbywing": "Hobbywing", "yge": "YGE", "schulze": "Schulze", "jive": "Jive", "kosmik": "Kosmik",
    "walkera": "Walkera",
    "tarling": "Tarling", "microdrive": "Microdrive", "jomar": "Jomar", "airtronics": "Airtronics",
    "model electronics": "Model Electronics", "lofty pursuits": "Lofty Pursuits", "zippy": "Zippy",
    # batteries
    "kokam": "Kokam", "thunder power": "Thunder Power", "sls": "SLS", "mz-power": "MZ-Power",
    "polyquest": "PolyQuest", "flightpower": "FlightPower", "xcell": "XCell", "e-tec": "E-Tec",
    "e-tech": "E-Tec", "konion": "Sony", "sony": "Sony", "panasonic": "Panasonic", "sanyo": "Sanyo",
    "gp": "GP", "a123": "A123", "rhino": "Rhino", "litronics": "Litronics", "tanic": "Tanic",
    "select-energy": "Select-Energy", "rockamp": "RockAmp", "tattu": "Tattu", "gens ace": "Gens ace",
    "gens-ace": "Gens ace", "hecell": "Hecell", "maxx products": "Maxx Products", "sr": "SR Batteries",
    "elite": "Elite", "intellect": "Intellect", "fullymax": "Fullymax",
    # propellers
    "apc": "APC", "aeronaut": "Aeronaut", "ramoser": "Ramoser", "menz": "Menz", "menz-s": "Menz",
    "mejzlik": "Mejzlik", "fiala": "Fiala", "master airscrew": "Master Airscrew", "xoar": "Xoar",
    "hq": "HQProp", "gemfan": "Gemfan", "haoye": "Haoye", "freudenthaler": "Freudenthaler",
    "günther": "Günther", "gunther": "Günther", "rfm": "RFM", "dji": "DJI", "biela": "Biela",
    "zagi": "Zagi", "maxx": "Maxx Products", "em": "EM", "pp-rc": "PP-RC", "wemotech": "Wemotech",
}

#: Names of pseudo-parts that the simulators ship to model a lab supply or a bypass,
#: not parts anyone can buy (compared case-insensitively; "dummy" anywhere also counts).
PSEUDO_PARTS = frozenset({"constant voltage", "on/off switch", "direct connection", "bench test control"})


@lru_cache(maxsize=1)
def _brand_regex() -> re.Pattern:
    alts = sorted(BRANDS, key=len, reverse=True)
    return re.compile(r"^\s*(" + "|".join(re.escape(a) for a in alts) + r")(?![a-zäöüß])", re.IGNORECASE)


def brand_of(names: pd.Series, default: str | pd.Series) -> pd.Series:
    """The brand at the start of each part name, else ``default``.

    Parameters
    ----------
    names : pandas.Series of str
        Free-text part names as the source writes them ("Kontronik Kora 10-10").
    default : str or pandas.Series
        Brand for names that start with no known brand (a scalar or one per name).

    Returns
    -------
    pandas.Series of str
    """
    found = names.astype("str").str.extract(_brand_regex(), expand=False).str.lower().map(BRANDS)
    if isinstance(default, pd.Series):
        return found.fillna(default.astype("str"))
    return found.fillna(default)


def is_pseudo_part(names: pd.Series) -> pd.Series:
    """True for the simulators' pseudo-parts (constant-voltage supply, dummies, bypasses)."""
    low = names.astype("str").str.strip().str.lower()
    return low.isin(PSEUDO_PARTS) | low.str.contains("dummy", regex=False)


_NOT_GIVEN = ("", "nan", "na", "n/a", "none", "null", "-")


def to_number(values: pd.Series, *, column: str, source_row: pd.Series, kind: str, issues: list,
              zero_is_blank: bool = False) -> pd.Series:
    """Numbers of a source column; text that is not a number becomes a RowIssue.

    Parameters
    ----------
    values : pandas.Series
        The column as read (numbers, or text such as "12.5" or "12,5").
    column : str
        The source's column name, for the issue report.
    source_row : pandas.Series of str
        Row locators, aligned with ``values``.
    kind : str
        Catalog kind the rows are meant for.
    issues : list
        RowIssues are appended here, one per unreadable value (the value is left empty).
    zero_is_blank : bool
        Read 0 and negative placeholders as unknown (see :func:`zero_blank_reader`).

    Returns
    -------
    pandas.Series of float
    """
    if pd.api.types.is_bool_dtype(values) or not pd.api.types.is_numeric_dtype(values):
        text = values.astype("str").str.strip()
        text = text.where(~text.str.fullmatch(r"[-+]?\d+,\d+", na=False), text.str.replace(",", ".", regex=False))
        x = pd.to_numeric(text, errors="coerce").astype("float64")
        given = text.notna() & ~text.str.lower().isin(_NOT_GIVEN)
        bad = (given & x.isna()).to_numpy()
        if bad.any():
            from .base import RowIssue

            src = pd.Series(source_row).astype("str").to_numpy()
            for i in np.flatnonzero(bad):  # only the unreadable values, for the report
                issues.append(RowIssue(src[i], column, values.iloc[i], "parse",
                                       f"{column} = {values.iloc[i]!r} is not a number; the value is left empty", kind))
    else:
        x = values.astype("float64")
    return x.where(x > 0) if zero_is_blank else x


def zero_blank_reader(df: pd.DataFrame, *, table: str, source_row: pd.Series, kind: str, issues: list):
    """``num(column)``: a column of a simulator database as numbers, 0 read as unknown.

    DriveCalc and MotoCalc store 0 (or a negative placeholder) for a field nobody
    filled in; reading it as a real 0 would make the engine reject a part for a
    physics reason it does not have. Text that is not a number becomes a RowIssue
    naming ``table.column`` (:func:`to_number`).
    """

    def num(column: str) -> pd.Series:
        if column not in df.columns:
            return pd.Series(np.nan, index=df.index)
        return to_number(df[column], column=f"{table}.{column}" if table else column, source_row=source_row, kind=kind,
                         issues=issues, zero_is_blank=True)

    return num


def unique_models(model: pd.Series, *suffixes: pd.Series) -> pd.Series:
    """Append the given distinguishing values to model names that repeat in one file.

    Sources list winding or current variants of one product under one name (maxon EC
    windings, Turnigy K-Force 120/150 A); the catalog keys parts by (vendor, model), so
    the variants get the values that tell them apart, e.g. "EC 13 (2380 rpm/V, 12 V)".
    Names that do not repeat are left as the source writes them.
    """
    model = model.astype("str").str.strip()
    dup = model.duplicated(keep=False)
    if not dup.any() or not suffixes:
        return model
    tag = suffixes[0].astype("str")
    for s in suffixes[1:]:
        tag = tag + ", " + s.astype("str")
    return model.where(~dup, model + " (" + tag + ")")


def fmt_number(values: pd.Series, unit: str = "") -> pd.Series:
    """Numbers as short text for model names and notes ("2380 rpm/V")."""
    x = pd.to_numeric(values, errors="coerce")
    text = x.map(lambda v: f"{v:g}" if np.isfinite(v) else "?").astype("str")
    return text + (f" {unit}" if unit else "")


def decode(raw: bytes) -> str:
    """Text of old vendor databases: UTF-8 when it decodes, else latin-1 (never fails)."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def read_text(path: Path) -> str:
    """The whole text of ``path`` (UTF-8 with BOM, else latin-1), newlines normalised."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise SourceFormatError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    text = decode(raw).lstrip("\ufeff")
    return text.replace("\r\n", "\n").replace("\r", "\n")


def head_text(path: Path, size: int = 4096) -> str:
    """The first ``size`` bytes of ``path`` as text, for sniffing (empty on error)."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(size)
    except OSError:
        return ""
    return decode(raw).lstrip("\ufeff")
