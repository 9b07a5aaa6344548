"""rotorbase: propulsion-part catalog, component laws, sizing and recommendation.

The parts, each a subpackage: :mod:`rotorbase.catalog` (the parts database),
:mod:`rotorbase.plugins` (vendor formats), :mod:`rotorbase.regressions` (component
laws), :mod:`rotorbase.sizing` (BEMT rotor, electrical chain, GTOW closure and the
recommender), :mod:`rotorbase.datasets` (the bundled catalog). Nothing is read or
discovered at import.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("rotorbase")
except _metadata.PackageNotFoundError:  # running from a source tree without install
    __version__ = "0.0.0+unknown"
