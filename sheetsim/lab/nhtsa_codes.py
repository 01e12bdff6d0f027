"""NHTSA's codes, as its test files (EV5 "ASCII X-Y", UDS-1992) carry them: sensor types,
axes, units and data status, each channel's code as sheetsim names it, and the built-in
mapping of the channels a rollover test carries.

A channel of an NHTSA test is named ``SENTYP SENLOC SENATT AXIS`` (sensor type, location,
attachment, axis; a blank field as ``NA``), e.g. ``AV NA VECG XG``: the roll rate at the
vehicle's c.g. about its global x axis. A redundant channel (CHSTAT ``R``) has `` R`` after
it, so the built-in mapping takes the primary one and a mapping file may name the other.
A mapping file maps NHTSA channels by these names, with ``*`` and ``?`` as for ISO codes.

The guide (NHTSA Test Reference Guide, Volume I, v5) gives the fields but not the code
lists (they are NHTSA's code library): the codes below are the ones the guide's examples use
(AC, LC, ET; G'S, NWT, NWM, VOL, NON; SEC; AM, MN) and the usual ones for a rollover test's
channels; a unit code not here is kept as written and refused when its channel is mapped (give
``unit`` in a mapping file).
"""
from __future__ import annotations

from dataclasses import dataclass

from .codes import j211_sign

# sensor type -> (ISO-like dimension, which decides the J211 sign rule; description)
SENSOR_TYPES = {"AC": ("AC", "accelerometer"), "AV": ("AV", "angular rate sensor"),
                "AR": ("AV", "angular rate sensor"), "AA": ("AA", "angular accelerometer"),
                "AN": ("AN", "angle"), "DS": ("DS", "displacement transducer"),
                "SP": ("DS", "string potentiometer"), "VL": ("VE", "velocity"),
                "LC": ("FO", "load cell"), "ET": ("EV", "event/contact switch"), "TT": ("TI", "time")}
# axis code -> (J211 axis, frame)
AXES = {"XG": ("X", "vehicle global"), "YG": ("Y", "vehicle global"), "ZG": ("Z", "vehicle global"),
        "XL": ("X", "local"), "YL": ("Y", "local"), "ZL": ("Z", "local"),
        "RS": (None, "resultant"), "NA": (None, "no axis")}
# unit code -> sheetsim's unit (sheetsim.lab.units)
UNITS = {"G'S": "g", "GS": "g", "MPS": "m/s", "KPH": "km/h", "MS2": "m/s^2", "NWT": "N", "KNW": "kN",
         "MM": "mm", "CM": "cm", "MET": "m", "IN": "in", "DEG": "deg", "RAD": "rad", "DPS": "deg/s",
         "RPS": "rad/s", "DS2": "deg/s^2", "RS2": "rad/s^2", "VOL": "V", "MVL": "mV", "NON": "1",
         "SEC": "s", "MSC": "ms"}
# data status (DASTAT) -> (usable, meaning)
DATA_STATUS = {"AM": (True, "as measured"), "CM": (True, "computed"), "": (True, "not given"),
               "MN": (False, "meaningless"), "CF": (False, "questionable or invalid part of the way")}
ATTACHMENTS = {"VECG": "vehicle c.g.", "HDCG": "head c.g.", "NEKU": "upper neck", "SLED": "sled",
               "SULF": "suspension left front", "SURF": "suspension right front",
               "SULR": "suspension left rear", "SURR": "suspension right rear"}
# test types and configurations the guide names (others are shown as written)
TEST_TYPES = {"NCA": "new car assessment"}
CONFIGURATIONS = {"VTV": "vehicle to vehicle", "ITV": "impactor into vehicle"}


def field(value) -> str:
    """A record's field as a code: stripped, upper case, blank = NA."""
    text = str(value or "").strip().upper()
    return text or "NA"


@dataclass(frozen=True)
class NhtsaCode:
    """A channel's sensor type, location, attachment and axis as NHTSA records them."""

    sentyp: str
    senloc: str
    senatt: str
    axis_code: str
    redundant: bool = False

    @property
    def code(self) -> str:
        return f"{self.sentyp} {self.senloc} {self.senatt} {self.axis_code}" + (" R" if self.redundant else "")

    @property
    def dimension(self) -> str:
        return SENSOR_TYPES.get(self.sentyp, ("00", ""))[0]

    @property
    def axis(self) -> str | None:
        return AXES.get(self.axis_code, (None, ""))[0]

    def sign_to_sheetsim(self) -> tuple[int, str]:
        """NHTSA's axes are SAE J211's (X forward, Y right, Z down; global and local alike):
        the same rule as an ISO code's (sheetsim.lab.codes.j211_sign)."""
        return j211_sign(self.dimension, self.axis, label=f"NHTSA axis {self.axis_code}")

    def describe(self) -> str:
        what = SENSOR_TYPES.get(self.sentyp, (None, f"sensor type {self.sentyp}"))[1]
        where = ATTACHMENTS.get(self.senatt, self.senatt)
        axis, frame = AXES.get(self.axis_code, (None, f"axis {self.axis_code}"))
        parts = [what, where] + ([] if self.senloc == "NA" else [f"occupant location {self.senloc}"])
        parts.append(f"{axis} ({frame}, J211)" if axis else frame)
        return ", ".join(parts) + (", redundant" if self.redundant else "")


def unit_of(code) -> str | None:
    """sheetsim's unit for an NHTSA unit code; an unknown code as written (refused if mapped)."""
    text = str(code or "").strip().upper()
    if not text:
        return None
    return UNITS.get(text, text)


def status_of(dastat, inscom="") -> str:
    """A channel's status: "ok" when usable, else the code, its meaning and the comment."""
    code = str(dastat or "").strip().upper()
    usable, meaning = DATA_STATUS.get(code, (False, "an unknown data status"))
    if usable:
        return "ok"
    comment = str(inscom or "").strip()
    return f"DASTAT {code}: {meaning}" + (f" ({comment})" if comment else "")


def test_kind(header: dict) -> tuple[bool, str]:
    """(a rollover test?, one line saying what the test is and what the model is)."""
    carang, vehor = header.get("cart angle CARANG (deg)"), header.get("orientation on cart VEHOR (deg)")
    what = ", ".join(f"{k} {header[k]}" for k in ("test type", "test configuration") if header.get(k))
    if carang is not None and header.get("impact angle IMPANG (deg)") is None:   # IMPANG blank: a rollover
        return True, (f"warning: an NHTSA dolly rollover test ({what}; cart angle CARANG {carang} deg, vehicle "
                      f"orientation VEHOR {vehor if vehor is not None else 'not given'} deg): NHTSA's rollover tests "
                      "are dolly or tripped tests, not corkscrew ramps; the model is a corkscrew-ramp rollover")
    return False, (f"warning: an NHTSA test ({what or 'type not given'}), not a corkscrew-ramp rollover, which "
                   "is what the model is")


# The built-in mapping of NHTSA channels: (pattern on the name above, column, description).
# Attachments: VECG (the vehicle c.g., as in the guide) and the suspension corners SU + LF/RF/LR/RR.
DEFAULT_MAPPING = (
    ("A[VR] * VECG X?", "roll_rate_deg", "NHTSA: angular rate at the vehicle c.g., x (roll rate)"),
    ("A[VR] * VECG Y?", "pitch_rate_deg", "NHTSA: angular rate at the vehicle c.g., y (pitch rate)"),
    ("AN * VECG X?", "roll_deg", "NHTSA: angle at the vehicle c.g., x (roll)"),
    ("AN * VECG Y?", "pitch_deg", "NHTSA: angle at the vehicle c.g., y (pitch)"),
    ("AC * VECG Z?", "az_g", "NHTSA: acceleration at the vehicle c.g., z"),
    *((f"{sentyp} * SU{corner} Z?", f"s_{col}", f"NHTSA: suspension displacement {corner}, z")
      for corner, col in (("LF", "fl"), ("RF", "fr"), ("LR", "rl"), ("RR", "rr")) for sentyp in ("DS", "SP")),
)
