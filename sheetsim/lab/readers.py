"""The one door for test files: ``READERS``, one row per format, each saying how it recognises
a file or folder, how it reads it and what it refuses. ``read_test(path, known)`` asks the rows
in order and the first that recognises ``path`` reads it, so what a test file is gets decided
here, once; a new format is a new row.

Order matters where two rows could claim one path: a piece of an ISO-MME test before any
other file; NHTSA's EV5 and UDS-1992 (a folder or zip holding their files) before ISO-MME,
which takes any other folder or zip; a CSV of Simulation columns before one of lab channels,
which takes any other file.

``known`` is what the caller knows of the columns it wants (names, units, the channel
mapping): only the Simulation-column CSV needs it, to be told from a CSV of lab channels, and
without it (``sheetsim lab info``) a CSV is read as lab channels. The lab knows no model:
the names are passed in.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import SheetsimError
from .channels import LabTest
from .ev5 import is_ev5, read_ev5
from .isomme import looks_like_isomme, read_isomme
from .labcsv import read_lab_csv
from .mapping import Mapping
from .mdf import read_mdf
from .pieces import is_piece, whole_test
from .simcsv import SimulationTest, is_simulation_csv, read_simulation_csv
from .tdms import read_tdms
from .uds import is_uds, read_uds


@dataclass(frozen=True)
class Known:
    """The caller's columns (names, column -> unit) and channel mapping."""

    columns: tuple = ()
    units_of: dict | None = None
    mapping: Mapping | None = None


@dataclass(frozen=True)
class Reader:
    kind: str
    recognises: Callable[[Path, Known | None], bool]
    read: Callable[[Path, Known | None], LabTest | SimulationTest]
    refuses: str                     # what it refuses, in words (docs/lab.md says it at length)


def _suffix(*suffixes):
    return lambda path, known: path.is_file() and path.suffix.lower() in suffixes


def _read_piece(path: Path, known) -> LabTest:
    mme, note = whole_test(path)
    test = read_isomme(mme)
    test.notes.insert(0, note)
    return test


def _is_simulation_csv(path: Path, known) -> bool:
    return bool(known and known.columns) and path.is_file() and is_simulation_csv(path, known.columns, known.mapping)


READERS = (
    Reader("ISO-MME", lambda path, known: is_piece(path), _read_piece,
           "a channel file or .chn with no .mme beside its Channel folder, or several and none named like it"),
    Reader("EV5", lambda path, known: is_ev5(path), lambda path, known: read_ev5(path),
           "no '----- EV5 -----' or '----- END -----', no INSTRUMENTATION, a record not of 20 fields, a bad "
           "CURNO/NFP/NLP, more than 110,000 points a curve, a signal file past its stated points, a zip bomb"),
    Reader("UDS-1992", lambda path, known: is_uds(path), lambda path, known: read_uds(path),
           "not whole 512-byte records, FILEVER not UDS-1992, a NUMFORM other than SUN or PC (VAX), FILEFORM not "
           "CHANFORM, a record without its tag, NFP/NLP not the points the data records hold"),
    Reader("ISO-MME", lambda path, known: looks_like_isomme(path), lambda path, known: read_isomme(path),
           "no .mme or .chn, a malformed header line, a count or timing that disagrees, a channel file past "
           "its declared samples, a zip bomb, an encrypted or unreadable member, a link out of the folder"),
    Reader("TDMS", _suffix(".tdms"), lambda path, known: read_tdms(path),
           "a file npTDMS cannot read, no numeric channel, no channel with a time base"),
    Reader("MDF", _suffix(".mf4", ".mf3", ".mdf"), lambda path, known: read_mdf(path),
           "a file asammdf cannot read, no channel with a master (time) channel"),
    Reader("Simulation CSV", _is_simulation_csv,
           lambda path, known: read_simulation_csv(path, known.columns, known.units_of),
           "a column that is no Simulation column, a non-number, times that do not increase, a unit it cannot convert"),
    Reader("CSV", lambda path, known: path.is_file(), lambda path, known: read_lab_csv(path),
           "no t column, a repeated column, a non-number, times that do not increase"),
)


def reader_for(path, known: Known | None = None) -> Reader:
    """The first row of READERS that recognises ``path``."""
    path = Path(path)
    if not path.exists():
        raise SheetsimError(f"{path}: no such file or folder")
    for reader in READERS:
        if reader.recognises(path, known):
            return reader
    raise SheetsimError(f"{path}: not a test file sheetsim reads (an ISO-MME test, an NHTSA EV5 or UDS-1992 test, "
                        "a CSV, a TDMS or MDF file)")


def source_kind(path, known: Known | None = None) -> str:
    """What ``read_test`` reads ``path`` as ("ISO-MME", "CSV", ...)."""
    return reader_for(path, known).kind


def read_test(path, known: Known | None = None) -> LabTest | SimulationTest:
    """The test at ``path`` as its row of READERS reads it: a LabTest (unmapped, unfiltered),
    or a SimulationTest for a CSV of the ``known`` Simulation columns."""
    path = Path(path)
    return reader_for(path, known).read(path, known)
