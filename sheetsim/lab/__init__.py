"""Crash-lab test data: ISO-MME tests (ISO/TS 13499, or any channel file of one), CSVs of
lab channels in the dialects labs export, CSVs of Simulation columns, TDMS and MDF files
(optional extras), each a row of one table of readers (``readers.READERS``), read,
mapped onto model columns (units and SAE J211 -> sheetsim signs), CFC filtered
(SAE J211-1 / ISO 6487), time zero found: all on the test's own time base.  Putting a test
onto a run's time base is ``sheetsim.compare`` (``sheetsim.load_test``):

    from sheetsim.lab import read_test, cfc_filter
    from sheetsim.compare import load_test
    test = load_test("examples/corkscrew_test", ps, cfc=60, t0_from="10ZERO000000EV00:2.5")

docs/lab.md describes the format handled, the mapping file, the filter and time zero.
"""
from .cfc import cfc_filter, coefficients, design_frequency, gain, pad_length
from .codes import DEFAULT_MAPPING, ChannelCode
from .filterclass import FilterClass, filter_class
from .isomme import Channel, LabTest, read_isomme
from .load import ProcessedTest, describe, process
from .mapping import MapEntry, Mapping, load_mapping
from .readers import READERS, Known, Reader, read_test, reader_for, source_kind
from .simcsv import SimulationTest, load_test_data, parse_frame
from .timezero import first_crossing, parse_t0_from
from .write import ChannelData, write_isomme

__all__ = ["Channel", "ChannelCode", "ChannelData", "DEFAULT_MAPPING", "FilterClass", "Known", "LabTest", "MapEntry",
           "Mapping", "READERS", "Reader", "SimulationTest", "load_test_data", "parse_frame", "reader_for",
           "cfc_filter", "coefficients", "describe", "design_frequency", "filter_class", "first_crossing", "gain",
           "load_mapping", "pad_length", "parse_t0_from", "process", "ProcessedTest", "read_isomme", "read_test",
           "source_kind", "write_isomme"]
