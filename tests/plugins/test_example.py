"""The example third-party plugin package, found through its installed entry point.

CI installs it with ``pip install ./examples/rotorbase-vendor-example``; without that the
tests skip with the reason.
"""

from __future__ import annotations

import warnings
from importlib import metadata

import pytest

from rotorbase.errors import PluginWarning
from rotorbase.plugins import registry
from rotorbase.plugins.testing import check_plugin

DIST = "rotorbase-vendor-example"


@pytest.fixture(scope="module")
def acme():
    eps = [ep for ep in metadata.entry_points(group=registry.GROUP) if ep.name == "acme"]
    if not eps:
        pytest.skip(f"{DIST} is not installed (pip install ./examples/rotorbase-vendor-example)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PluginWarning)  # other plugins still being written
        found = registry.refresh()
    assert "acme" in found, f"the acme plugin was skipped: {registry.skipped()}"
    return found["acme"]


def test_found_through_its_entry_point(acme):
    assert acme.distribution == DIST
    assert acme.entry_point == "rotorbase_vendor_example:AcmePlugin"
    assert type(acme.plugin).__module__ == "rotorbase_vendor_example"


def test_passes_the_conformance_kit(acme):
    from rotorbase_vendor_example import sample_path

    check_plugin(acme.plugin, sample_path())


def test_sniffed_for_its_files(acme, tmp_path):
    from rotorbase_vendor_example import sample_path

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PluginWarning)
        assert registry.for_path(sample_path()).name == "acme"


def test_ingested_into_a_catalog(acme, catalog_dir):
    from rotorbase.catalog import Catalog
    from rotorbase_vendor_example import sample_path

    cat = Catalog.open(catalog_dir, include_bundled=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PluginWarning)
        report = cat.ingest([sample_path()])
    motors = cat.table("motor")
    escs = cat.table("esc")
    # The sample has 6 motors (one, line 7, with an unreadable weight) and 4 ESCs.
    assert len(escs) == 4 and len(motors) == 5
    assert "Heavylift 8120 100KV" not in set(motors["model"])
    assert (motors["plugin"] == "acme").all() and (motors["plugin_version"] == acme.plugin.version).all()
    assert report.rejected >= 1
