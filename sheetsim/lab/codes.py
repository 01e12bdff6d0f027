"""ISO/TS 13499 channel codes: decoding the 16 characters, the filter class, how a code's
direction maps onto sheetsim's signs, and the built-in mapping of the usual rollover
channels to model columns.

Code layout (RED B 1.6.2, as read by open ISO-MME readers): 1 test object, 2 position,
3-6 main location, 7-8 / 9-10 / 11-12 fine locations 1-3, 13-14 physical dimension,
15 direction, 16 filter class.

Signs (docs/model.md section 2, "Test data axes"): SAE J211 axes are x forward, y right,
z down; sheetsim's are X forward, Y left, Z up. A rotation keeps its sign about x and y
(J211 roll + = right side down = left side up; J211 pitch + about y right = nose up) and
flips about z; a linear quantity keeps its sign along x and flips along y and z. Direction
digits 1/2/3 are X/Y/Z with the sign opposite to J211.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

CODE_RE = re.compile(r"^[0-9A-Z]{16}$")

TEST_OBJECTS = {**{str(k): f"vehicle {k}" for k in range(1, 10)}, "0": "undefined", "B": "fixed barrier",
                "C": "component", "D": "dummy", "H": "linear impactor", "M": "mobile barrier", "P": "pendulum",
                "S": "sled", "T": "test rig"}
POSITIONS = {"0": "undefined", "1": "front left", "2": "front middle", "3": "front right", "4": "middle left",
             "5": "middle middle", "6": "middle right", "7": "rear left", "8": "rear middle", "9": "rear right"}
MAIN_LOCATIONS = {"VEHC": "vehicle", "WARC": "wheel arch", "WHEL": "wheel", "SUUN": "suspension unit",
                  "SUDO": "suspension dome", "SUHO": "suspension housing", "SUSM": "suspension mount",
                  "AXLE": "axle", "ROPS": "rollover protection system", "ROOF": "roof", "SEAT": "seat",
                  "BPIL": "B-pillar", "APIL": "A-pillar", "SILB": "sill beam", "FLOR": "floor", "ENGN": "engine",
                  "RAMP": "ramp", "ZERO": "time zero", "TIRS": "time reference signal", "SENS": "sensor",
                  "TEST": "test signal", "GRND": "ground", "HEAD": "head", "NECK": "neck", "CHST": "chest",
                  "THSP": "thoracic spine", "LUSP": "lumbar spine", "PELV": "pelvis", "FEMR": "femur",
                  "TIBI": "tibia", "0000": "undefined"}
FINE_LOCATIONS = {"00": "-", "CG": "c.g.", "LE": "left", "RI": "right", "FR": "front", "RE": "rear",
                  "UP": "upper", "LO": "lower", "MI": "middle", "IN": "inner", "OU": "outer", "TP": "top",
                  "BO": "bottom", "CX": "centre in X", "CY": "centre in Y", "CZ": "centre in Z"}
# fine location 3 names the dummy on dummy channels (RED B 1.6.2), e.g. 11HEAD0000H3ACXA
DUMMIES = {"H2": "Hybrid II 50th male", "H3": "Hybrid III 50th male", "HF": "Hybrid III 5th female",
           "HM": "Hybrid III 95th male", "HA": "FAA Hybrid III 50th", "HB": "FAA Hybrid III 95th",
           "TH": "THOR 50th male", "TF": "THOR 5th female", "T3": "THOR with Hybrid III legs",
           "BR": "BioRID", "BS": "BioSID", "E1": "EuroSID-1", "E2": "ES-2", "ER": "ES-2re (rib extensions)",
           "S2": "SID-IIs", "SI": "US SID", "SH": "SID-H3", "WS": "WorldSID 50th male",
           "WF": "WorldSID 5th female", "Q0": "Q0", "Q1": "Q1", "Q2": "Q1.5", "Q3": "Q3", "Q4": "Q3s",
           "Q6": "Q6", "QA": "Q10", "QB": "Q10 (Euro NCAP)", "P0": "P0 newborn", "P1": "P3/4", "P2": "P1.5",
           "P3": "P3", "P4": "P6", "P5": "P10", "Y1": "CRABI 6 month", "Y2": "CRABI 12 month",
           "Y3": "CRABI 18 month", "Y6": "Hybrid III 3 year old", "Y7": "Hybrid III 6 year old",
           "YA": "Hybrid III 10 year old", "MD": "motorcycle dummy"}
DIMENSIONS = {"AC": "acceleration", "AV": "angular velocity", "AA": "angular acceleration", "AN": "angle",
              "DS": "displacement", "DC": "distance", "DV": "displacement (integrated velocity)",
              "VE": "velocity", "VA": "velocity (integrated acceleration)", "VD": "velocity (differentiated)",
              "FO": "force", "MO": "moment", "EV": "event", "TI": "time", "VO": "voltage", "PR": "pressure",
              "00": "other"}
DIRECTIONS = {"X": "x (J211)", "Y": "y (J211)", "Z": "z (J211)", "R": "resultant", "0": "none",
              "1": "x, sign opposite to J211", "2": "y, sign opposite to J211", "3": "z, sign opposite to J211"}
# filter class letter -> CFC already applied; "0" and "P" are treated as unfiltered
FILTERED_CFC = {"A": 1000, "B": 600, "C": 180, "D": 60, "E": 1000, "F": 600, "G": 180, "H": 60, "L": 20}
UNFILTERED = {"0": "unfiltered", "P": "prefiltered above CFC 1000 only"}
OTHER_FILTERS = {"1": "FIR 100 (NHTSA)", "2": "combined A and B", "3": "combined B and C",
                 "Q": "prefiltered below CFC 60", "S": "special filter (see the channel header)",
                 "V": "from film analysis", "X": "constant channel (no filter)"}

ROTATIONS = {"AV", "AN", "AA", "MO"}                            # about an axis
TRANSLATIONS = {"AC", "DS", "DV", "VE", "VA", "VD", "FO"}       # along an axis
# sheetsim sign of a J211 component: rotations about x, y, z; translations along x, y, z
_J211_TO_SHEETSIM = {"rotation": {"X": 1, "Y": 1, "Z": -1}, "translation": {"X": 1, "Y": -1, "Z": -1}}


def j211_sign(dimension: str, axis: str | None, *, flipped: bool = False, label: str = "") -> tuple[int, str]:
    """(sign, reason): a J211-signed component of ``dimension`` (ISO's two letters: AV, AC,
    ...) along or about ``axis`` (X, Y, Z) in sheetsim's signs; the one rule every format's
    axes go through (ISO codes here, NHTSA's records in sheetsim.lab.nhtsa_codes)."""
    kind = "rotation" if dimension in ROTATIONS else "translation" if dimension in TRANSLATIONS else None
    if axis is None or kind is None:
        return 1, "no axis"
    sign = _J211_TO_SHEETSIM[kind][axis]
    if flipped:
        sign = -sign
    what = {("rotation", "X"): "roll about x forward", ("rotation", "Y"): "pitch about y right, + nose up",
            ("rotation", "Z"): "about z down (sheetsim Z is up)", ("translation", "X"): "x forward",
            ("translation", "Y"): "y right (sheetsim Y is left)",
            ("translation", "Z"): "z down (sheetsim Z is up)"}[(kind, axis)]
    origin = f"{label}: J211 sign reversed, " if flipped else f"{label} J211 " if label else "J211 "
    return sign, f"{origin}{what}: x{sign:+d}"


@dataclass(frozen=True)
class ChannelCode:
    code: str

    @classmethod
    def parse(cls, text) -> "ChannelCode | None":
        """The code if ``text`` is a 16-character ISO code (case-insensitive), else None."""
        code = str(text or "").strip().upper()
        return cls(code) if CODE_RE.match(code) else None

    test_object = property(lambda self: self.code[0])
    position = property(lambda self: self.code[1])
    main_location = property(lambda self: self.code[2:6])
    fine_locations = property(lambda self: (self.code[6:8], self.code[8:10], self.code[10:12]))
    dimension = property(lambda self: self.code[12:14])
    direction = property(lambda self: self.code[14])
    filter_class = property(lambda self: self.code[15])

    @property
    def dummy(self) -> str | None:
        """The dummy a dummy channel names in fine location 3 (H3: Hybrid III 50th male)."""
        return DUMMIES.get(self.fine_locations[2])

    @property
    def axis(self) -> str | None:
        """X, Y or Z (direction letters and digits alike), None for R, 0 and others."""
        return {"X": "X", "Y": "Y", "Z": "Z", "1": "X", "2": "Y", "3": "Z"}.get(self.direction)

    @property
    def filtered_cfc(self) -> int | None:
        """The CFC the lab already applied (None when unfiltered or filtered otherwise)."""
        return FILTERED_CFC.get(self.filter_class)

    @property
    def unfiltered(self) -> bool:
        return self.filter_class in UNFILTERED

    def filter_text(self) -> str:
        c = self.filter_class
        if c in FILTERED_CFC:
            return f"CFC {FILTERED_CFC[c]}"
        return UNFILTERED.get(c) or OTHER_FILTERS.get(c) or f"filter class {c!r} (unknown)"

    def sign_to_sheetsim(self) -> tuple[int, str]:
        """(sign, reason): the factor that turns this channel's J211-signed component into
        sheetsim's sign convention. 1 for quantities without a direction."""
        flipped = self.direction in "123"
        return j211_sign(self.dimension, self.axis, flipped=flipped, label=f"direction {self.direction}" if flipped else "")

    def describe(self) -> str:
        fl = [FINE_LOCATIONS.get(f, f) for f in self.fine_locations[:2] if f != "00"]
        third = self.fine_locations[2]
        if third != "00":
            fl.append(FINE_LOCATIONS.get(third) or (f"dummy {DUMMIES[third]}" if third in DUMMIES else third))
        parts = [TEST_OBJECTS.get(self.test_object, f"object {self.test_object}")]
        if self.position != "0":
            parts.append(POSITIONS.get(self.position, f"position {self.position}"))
        parts.append(MAIN_LOCATIONS.get(self.main_location, self.main_location))
        parts += fl
        parts.append(DIMENSIONS.get(self.dimension, f"dimension {self.dimension}"))
        if self.direction != "0":
            parts.append(DIRECTIONS.get(self.direction, f"direction {self.direction}"))
        parts.append(self.filter_text())
        return ", ".join(parts)


# The built-in mapping: pattern (fnmatch on the upper-case code, '?' one character,
# '[X1]' one of) -> model column. Positions follow RED B: 1 front left, 3 front right,
# 7 rear left, 9 rear right. Signs and units are applied on top (see sign_to_sheetsim).
DEFAULT_MAPPING = (
    ("1?VEHCCG????AV[X1]?", "roll_rate_deg", "vehicle c.g. angular velocity X (roll rate gyro)"),
    ("1?VEHCCG????AV[Y2]?", "pitch_rate_deg", "vehicle c.g. angular velocity Y (pitch rate gyro)"),
    ("1?VEHCCG????AN[X1]?", "roll_deg", "vehicle c.g. angle X (roll)"),
    ("1?VEHCCG????AN[Y2]?", "pitch_deg", "vehicle c.g. angle Y (pitch)"),
    ("1?VEHCCG????AC[Z3]?", "az_g", "vehicle c.g. acceleration Z"),
    *((f"1{pos}{loc}??????DS[Z3]?", f"s_{corner}", f"suspension travel {corner.upper()} ({what}, displacement Z)")
      for pos, corner in (("1", "fl"), ("3", "fr"), ("7", "rl"), ("9", "rr"))
      for loc, what in (("WARC", "wheel arch"), ("SUUN", "suspension unit"))),
)
