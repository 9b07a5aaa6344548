"""Errors and warnings of rotorbase.

Every error a user can cause derives from :class:`RotorbaseError` and also from the
built-in exception it resembles, so ``except ValueError`` keeps working. Messages name
the offending value, the valid options and the fix; the CLI prints them as one
paragraph and exits 1.
"""

from __future__ import annotations


class RotorbaseError(Exception):
    """Base class of every error rotorbase raises on purpose."""


class UnitError(RotorbaseError, ValueError):
    """A quantity has no unit, a wrong unit, or cannot be parsed."""


class CatalogError(RotorbaseError, RuntimeError):
    """The catalog store cannot be read or written."""


class CatalogValidationError(RotorbaseError, ValueError):
    """Rows of a vendor table break the canonical schema or the physics.

    ``report`` holds one record per failing row, column, value and rule.
    """

    def __init__(self, message: str, report=None):
        super().__init__(message)
        self.report = report


class UnknownPartError(RotorbaseError, KeyError):
    """A part asked for by name is not in the catalog."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class PluginError(RotorbaseError, RuntimeError):
    """A vendor plugin cannot be loaded, or cannot read a file it was given."""


class PluginContractError(PluginError, AssertionError):
    """A vendor plugin breaks the contract checked by ``check_plugin``."""


class SourceFormatError(RotorbaseError, ValueError):
    """A vendor file is not in the format its plugin expects (names file and fix)."""


class MissionError(RotorbaseError, ValueError):
    """A mission file has a missing, unknown or out-of-range key."""


class LawError(RotorbaseError, ValueError):
    """A component law cannot be defined, fitted or evaluated."""


class SizingError(RotorbaseError, RuntimeError):
    """The sizing loop cannot produce a design (e.g. the mass spiral diverges)."""


class ConvergenceError(SizingError):
    """A solver did not converge; raised instead of returning a silent guess."""


class RecommendError(RotorbaseError, RuntimeError):
    """No build can be recommended, with the reasons."""


class RotorbaseWarning(UserWarning):
    """Base class of the warnings a user can act on."""


class ExtrapolationWarning(RotorbaseWarning):
    """A law or model is used outside the domain it was fitted on."""


class PluginWarning(RotorbaseWarning):
    """A vendor plugin was skipped (it failed to import or broke the contract)."""


class DuplicatePartWarning(RotorbaseWarning):
    """The same vendor and model appear more than once in one source."""
