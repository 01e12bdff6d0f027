"""The measured fleet (NHTSA's inertial database, shipped with sheetsim): ``sheetsim fleet
QUERY`` searches it, ``sheetsim vehicle new`` writes a parameter file for a new vehicle from
what the analyst knows, the rest estimated by the fleet's regressions."""
from __future__ import annotations

from ..params import fleet
from .common import EXIT_OK, Parser, json_text


def register(sub):
    p = sub.add_parser("fleet", help="search NHTSA's measured fleet (mass, tracks, c.g., inertias of 495 "
                                     "measured configurations)")
    p.add_argument("query", nargs="?", default="", help="words of the model year and name, e.g. \"mustang\", "
                                                       "\"1988 ford\" (none: every row)")
    p.add_argument("--body", help="only this body: a code (2S 4S 2C 3H 5H SW MP PU VN) or a word (sedan, "
                                  "coupe, hatchback, wagon, suv, pickup, van)")
    p.add_argument("--unloaded", action="store_true", help="only the unloaded rows (no occupants, no ballast, "
                                                           "no outriggers)")
    p.add_argument("--json", action="store_true", help="a JSON list of the rows")
    p.set_defaults(func=cmd_fleet)


def _num(value, fmt="{:.0f}") -> str:
    return "-" if value is None else fmt.format(value)


def cmd_fleet(args) -> int:
    if args.body is not None:
        fleet.parse_body(args.body)               # a wrong body names itself before any search
    found = fleet.search(args.query, args.body, args.unloaded)
    if args.json:
        print(json_text([row.to_json() for row in found], indent=2))
        return EXIT_OK
    what = " ".join(x for x in (repr(args.query) if args.query else "", f"body {args.body}" if args.body else "") if x)
    if not found:
        print(f"no measured configuration matches {what or 'the search'} (sheetsim fleet with no query lists all "
              f"{len(fleet.rows())})")
        return EXIT_OK
    print(f"# NHTSA LVIPD (docs/sources.md S3.1): {len(found)} measured configuration"
          f"{'s' if len(found) != 1 else ''}{' matching ' + what if what else ''}")
    print(f"# {'year':<4} {'vehicle':<28} {'body':<4} {'load':<22} {'mass':>6} {'track_f':>7} {'track_r':>7} "
          f"{'wheelb':>6} {'a_cg':>5} {'cg_h':>5} {'I_roll':>6} {'I_pitch':>7} {'I_yaw':>6}")
    print(f"# {'':<4} {'':<28} {'':<4} {'':<22} {'kg':>6} {'m':>7} {'m':>7} {'m':>6} {'m':>5} {'m':>5} "
          f"{'kg m2':>6} {'kg m2':>7} {'kg m2':>6}")
    for r in found:
        print(f"  {r.model_year:<4} {r.vehicle[:28]:<28} {r.body_type:<4} {r.load[:22]:<22} {_num(r.mass_kg):>6} "
              f"{_num(r.track_front_m, '{:.3f}'):>7} {_num(r.track_rear_m, '{:.3f}'):>7} "
              f"{_num(r.wheelbase_m, '{:.3f}'):>6} {_num(r.cg_from_front_axle_m, '{:.3f}'):>5} "
              f"{_num(r.cg_height_m, '{:.3f}'):>5} {_num(r.roll_kg_m2):>6} {_num(r.pitch_kg_m2):>7} "
              f"{_num(r.yaw_kg_m2):>6}")
    print("# a_cg: c.g. behind the front axle; cg_h: c.g. above the ground; inertias about the c.g.")
    return EXIT_OK
