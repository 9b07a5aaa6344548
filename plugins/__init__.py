"""Vendor plugins: the contract (:class:`VendorPlugin`, :class:`ReadResult`,
:class:`RowIssue`), discovery through the ``rotorbase.vendors`` entry points
(:mod:`rotorbase.plugins.registry`), the conformance kit
(:func:`rotorbase.plugins.testing.check_plugin`) and the built-in plugins."""

from .base import ReadResult, RowIssue, VendorPlugin

__all__ = ["ReadResult", "RowIssue", "VendorPlugin"]
