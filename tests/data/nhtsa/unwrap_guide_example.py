"""The EV5 example of NHTSA's Test Reference Guide (Volume I, v5, section 2.2.2), unwrapped:
the guide prints each record wrapped to fit its page ("in actuality, they are continuous and
have been wrapped"), mid-field, with page headers and footers between. guide_example.EV5
beside this script is its output, committed; tests/test_lab_nhtsa.py reads it.

    python tests/data/nhtsa/unwrap_guide_example.py GUIDE.txt > tests/data/nhtsa/guide_example.EV5

The rule:
1. The example is the lines from "# Source: Entree for Windows v5" to the first
   "----- END -----"; page footers and headers ("FILE FORMATS AND INFORMATION RECORDS ...
   PAGE - N -", "NHTSA TEST REFERENCE GUIDES ... VOLUME I:", "VERSION 5 ... VEHICLE TESTS")
   and blank lines are dropped, and every line's indentation.
2. Within a record set, a line continues the record before it until that record holds all
   its fields (the guide's count for the set: TEST 20, OCCUPANT 44, RESTRAINT 7,
   INSTRUMENTATION 20; n fields = n - 1 '|'), so a record is complete by its count, never
   by how a line happens to start. VEHICLE: 80, the example's own count (section 2.4 defines
   81 fields; both of the example's VEHICLE records have 80, a field short, so sheetsim's
   reader counts CARANG and VEHOR from the record's end, before VEHCOM).
3. A continuation is joined with nothing when the break falls at a field boundary ('|' on
   either side) or after a '-' (a number's sign: "-" + "300"), else with one space (the page
   broke at a space: "S/N:" + "J24149" is "S/N: J24149"). Only the text of a field, never the
   count of fields, depends on this choice.
"""
import re
import sys

FIELDS = {"TEST": 20, "VEHICLE": 80, "OCCUPANT": 44, "RESTRAINT": 7, "INSTRUMENTATION": 20}
PAGE = re.compile(r"^(FILE FORMATS AND INFORMATION RECORDS|NHTSA TEST REFERENCE GUIDES|VERSION 5)\b")


def unwrap(guide_text: str) -> str:
    lines = guide_text.splitlines()
    start = next(i for i, s in enumerate(lines) if s.strip() == "# Source: Entree for Windows v5")
    end = next(i for i in range(start, len(lines)) if lines[i].strip() == "----- END -----")
    out, fields = [], None
    for raw in lines[start:end + 1]:
        s = raw.strip()
        if not s or PAGE.match(s):
            continue
        key = re.fullmatch(r"-----\s*(\S+)\s*-----", s)
        if key or s.startswith("#"):
            fields = FIELDS.get(key.group(1)) if key else fields
            out.append(s)
            continue
        if out and fields and not out[-1].startswith(("#", "-----")) and out[-1].count("|") < fields - 1:
            glue = "" if out[-1].endswith(("|", "-")) or s.startswith("|") else " "
            out[-1] += glue + s
        else:
            out.append(s)
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    with open(sys.argv[1], encoding="utf-8") as f:
        sys.stdout.write(unwrap(f.read()))
