"""The measured fleet: NHTSA's Light Vehicle Inertial Parameter Database (LVIPD), shipped as
``sheetsim/params/data/lvipd.csv`` (its provenance and licence note beside it, ``data/README.md``).

``rows()`` is every measured configuration as printed (495: loaded, ballasted and with
outriggers too); ``search`` finds rows by name, model year and body (``sheetsim fleet``);
``vehicles()`` is the fleet a regression may learn from: one entry per vehicle (VIN), from its
unloaded, unballasted rows without outriggers that have all three inertias, repeated
measurements of one vehicle averaged (``params.fleet_fit``).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from ..errors import ParamError

DATA = Path(__file__).resolve().parent / "data" / "lvipd.csv"

# the database's body codes, in words
BODY_CODES = {
    "2S": "two-door sedan", "4S": "four-door sedan", "2C": "two-door coupe", "3H": "three-door hatchback",
    "5H": "five-door hatchback", "SW": "station wagon", "MP": "multipurpose vehicle (SUV)", "PU": "pickup",
    "VN": "van",
}
# the groups a regression is fitted by (docs/sources.md S3.5)
GROUP_OF_CODE = {"2S": "car", "4S": "car", "2C": "car", "3H": "car", "5H": "car", "SW": "car",
                 "MP": "mpv", "PU": "pickup", "VN": "van"}
GROUP_WORDS = {"car": "cars (2S, 2C, 3H, 4S, 5H, SW)", "mpv": "multipurpose vehicles (MP)",
               "pickup": "pickups (PU)", "van": "vans (VN)"}
# body names in words -> (code or None, group); a convertible is a car with no code of its own:
# the fleet has none (2C is a coupe)
BODY_WORDS = {
    "convertible": (None, "car"), "cabriolet": (None, "car"), "cabrio": (None, "car"), "roadster": (None, "car"),
    "car": (None, "car"), "sedan": ("4S", "car"), "saloon": ("4S", "car"), "four-door": ("4S", "car"),
    "two-door": ("2S", "car"), "coupe": ("2C", "car"), "hatchback": ("3H", "car"), "hatch": ("3H", "car"),
    "wagon": ("SW", "car"), "estate": ("SW", "car"), "station-wagon": ("SW", "car"),
    "suv": ("MP", "mpv"), "mpv": ("MP", "mpv"), "multipurpose": ("MP", "mpv"), "4x4": ("MP", "mpv"),
    "pickup": ("PU", "pickup"), "pick-up": ("PU", "pickup"), "truck": ("PU", "pickup"),
    "van": ("VN", "van"), "minivan": ("VN", "van"),
}


@dataclass(frozen=True)
class Body:
    """A body named on the command line: the fleet's code (None for a convertible), its
    regression group and the words given."""
    code: str | None
    group: str
    word: str

    @property
    def convertible(self) -> bool:
        return self.code is None and self.word in ("convertible", "cabriolet", "cabrio", "roadster")


def parse_body(text: str, option: str = "--body") -> Body:
    """A body in words or as one of the fleet's codes (``4S``, ``sedan``, ``convertible``)."""
    word = str(text).strip()
    if word.upper() in BODY_CODES:
        code = word.upper()
        return Body(code, GROUP_OF_CODE[code], code)
    key = word.lower().replace(" ", "-").replace("_", "-")
    if key in BODY_WORDS:
        code, group = BODY_WORDS[key]
        return Body(code, group, key)
    raise ParamError(f"{option} {text!r}: expected a body code ({', '.join(BODY_CODES)}) or a word "
                     f"({', '.join(BODY_WORDS)})")


@dataclass(frozen=True)
class Row:
    """One measured configuration, as the database prints it (None where it is blank)."""
    model_year: int
    vehicle: str
    vehicle_no: str
    ipmd_version: str
    body_type: str
    occupants: float | None
    ballast_n: str
    drive_axle: str
    wheelbase_m: float | None
    track_front_m: float | None
    track_rear_m: float | None
    roof_height_m: float | None
    weight_n: float | None
    mass_kg: float | None
    length_m: float | None
    cg_from_front_axle_m: float | None
    cg_height_m: float | None
    pitch_kg_m2: float | None
    roll_kg_m2: float | None
    yaw_kg_m2: float | None
    vin: str
    test_date: str
    comment: str

    @property
    def name(self) -> str:
        return f"{self.model_year} {self.vehicle}"

    @property
    def outriggers(self) -> bool:
        return "outrigger" in self.comment.lower()

    @property
    def unloaded(self) -> bool:
        """No occupants, no ballast, no outriggers: the vehicle's own inertias."""
        return self.occupants == 0 and self.ballast_n.strip() == "0" and not self.outriggers

    @property
    def load(self) -> str:
        """The load in words: unloaded, N occupants, ballast (N or GVWR), outriggers."""
        said = []
        if self.occupants is None:
            said.append("occupants not given")
        elif self.occupants:
            said.append(f"{self.occupants:g} occupant{'s' if self.occupants != 1 else ''}")
        ballast = self.ballast_n.strip()
        if ballast and ballast != "0":
            said.append(f"ballast {ballast} N" if _number(ballast) is not None else f"ballast to {ballast}")
        if self.outriggers:
            said.append("outriggers")
        return ", ".join(said) or "unloaded"

    @property
    def has_inertias(self) -> bool:
        return None not in (self.roll_kg_m2, self.pitch_kg_m2, self.yaw_kg_m2)

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["body"] = BODY_CODES.get(self.body_type, self.body_type)
        out["load"] = self.load
        return out


def _number(text: str):
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


_TEXT = ("vehicle", "vehicle_no", "ipmd_version", "body_type", "ballast_n", "drive_axle", "vin", "test_date", "comment")


@lru_cache(maxsize=1)
def rows() -> tuple[Row, ...]:
    """Every row of the database, in its order."""
    out = []
    with open(DATA, encoding="utf-8", newline="") as f:
        for record in csv.DictReader(f):
            values = {}
            for field in fields(Row):
                text = (record.get(field.name) or "").strip()
                if field.name == "model_year":
                    values[field.name] = int(text)
                elif field.name in _TEXT:
                    values[field.name] = "" if text == "N/A" and field.name != "vehicle" else text
                else:
                    values[field.name] = _number(text) if text else None
            out.append(Row(**values))
    return tuple(out)


def search(query: str = "", body: str | None = None, unloaded: bool = False) -> list[Row]:
    """Rows whose model year and name hold every word of ``query`` (case-insensitive), of the
    ``body`` (a code or a word, ``parse_body``); with ``unloaded`` only the unloaded rows."""
    words = str(query).lower().split()
    want = parse_body(body) if body is not None else None
    found = []
    for row in rows():
        text = f"{row.model_year} {row.vehicle}".lower()
        if not all(w in text for w in words):
            continue
        if want is not None and (row.body_type != want.code if want.code else GROUP_OF_CODE.get(row.body_type) != want.group):
            continue
        if unloaded and not row.unloaded:
            continue
        found.append(row)
    return found


@dataclass(frozen=True)
class Measured:
    """One measured vehicle as a regression sees it: the mean of its unloaded rows with inertias."""
    name: str
    body_type: str
    group: str
    vin: str
    n_rows: int
    mass: float
    track_f: float
    track_r: float
    wheelbase: float
    cg_height: float          # above the ground
    a_cg: float               # c.g. behind the front axle
    roof_height: float | None
    length: float | None
    I_roll: float
    I_pitch: float
    I_yaw: float

    @property
    def track(self) -> float:
        return (self.track_f + self.track_r) / 2


@lru_cache(maxsize=1)
def vehicles() -> tuple[Measured, ...]:
    """The unloaded fleet, one entry per vehicle (VIN; repeated measurements averaged)."""
    by_vin: dict[str, list[Row]] = {}
    for row in rows():
        needed = (row.mass_kg, row.wheelbase_m, row.track_front_m, row.track_rear_m, row.cg_height_m,
                  row.cg_from_front_axle_m)
        if row.unloaded and row.has_inertias and None not in needed:
            by_vin.setdefault(row.vin or row.name, []).append(row)
    out = []
    for vin, group in by_vin.items():
        def mean(attr):
            values = [getattr(r, attr) for r in group if getattr(r, attr) is not None]
            return sum(values) / len(values) if values else None

        first = group[0]
        out.append(Measured(first.name, first.body_type, GROUP_OF_CODE[first.body_type], vin, len(group),
                            mean("mass_kg"), mean("track_front_m"), mean("track_rear_m"), mean("wheelbase_m"),
                            mean("cg_height_m"), mean("cg_from_front_axle_m"), mean("roof_height_m"),
                            mean("length_m"), mean("roll_kg_m2"), mean("pitch_kg_m2"), mean("yaw_kg_m2")))
    return tuple(out)
