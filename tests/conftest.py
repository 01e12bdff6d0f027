"""Shared fixtures: parameter sets and LibreOffice recalculations (expensive, so once per
session and shared by the tests that read them)."""
from __future__ import annotations

import pytest

from sheetsim.engine import simulate
from sheetsim.params import load_params

VEHICLES = ("convertible", "midsize", "suv")


@pytest.fixture(scope="session")
def convertible():
    return load_params("convertible")


@pytest.fixture(scope="session")
def workbook_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("workbooks")


# the convertible template and its run, once a module (the figure, animation and report tests)
@pytest.fixture(scope="module")
def params():
    return load_params("convertible")


@pytest.fixture(scope="module")
def run(params):
    return simulate(params)
