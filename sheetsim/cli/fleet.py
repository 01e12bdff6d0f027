"""The measured fleet (NHTSA's inertial database, shipped with sheetsim): ``sheetsim fleet
QUERY`` searches it, ``sheetsim vehicle new`` writes a parameter file for a new vehicle from
what the analyst knows, the rest estimated by the fleet's regressions."""
from __future__ import annotations

import sys
from pathlib import Path

from ..outputs import atomic_write, check_output, wrote
from ..params import fleet
from .common import EXIT_OK, Parser, json_text
from .options import Number

POSITIVE = Number(0, None, lo_open=True)


def fleet_arguments(p):
    p.add_argument("query", nargs="?", default="", help="words of the model year and name, e.g. \"mustang\", "
                                                       "\"1988 ford\" (none: every row)")
    p.add_argument("--body", help="only this body: a code (2S 4S 2C 3H 5H SW MP PU VN) or a word (sedan, "
                                  "coupe, hatchback, wagon, suv, pickup, van)")
    p.add_argument("--unloaded", action="store_true", help="only the unloaded rows (no occupants, no ballast, "
                                                           "no outriggers)")
    p.add_argument("--json", action="store_true", help="a JSON list of the rows")
    p.set_defaults(func=cmd_fleet)


def vehicle_arguments(p):
    vehicle_sub = p.add_subparsers(dest="vehicle_command", required=True, parser_class=Parser, metavar="new")
    q = vehicle_sub.add_parser("new", help="write a partial parameter file over the nearest template: the values "
                                           "given, inertias and c.g. from the fleet's regression with their spreads")
    q.add_argument("--mass", type=POSITIVE, required=True, metavar="KG", help="mass as it is to be run (kg)")
    q.add_argument("--wheelbase", type=POSITIVE, required=True, metavar="M", help="wheelbase (m)")
    q.add_argument("--track", type=POSITIVE, metavar="M", help="track, both axles (m)")
    q.add_argument("--track-f", type=POSITIVE, metavar="M", help="front track (m)")
    q.add_argument("--track-r", type=POSITIVE, metavar="M", help="rear track (m)")
    q.add_argument("--body", required=True, help="body: a word (convertible, sedan, coupe, hatchback, wagon, "
                                                    "suv, pickup, van, ...) or the fleet's code (2S 4S 2C 3H 5H SW "
                                                    "MP PU VN)")
    q.add_argument("--cg-height", type=POSITIVE, metavar="M", help="c.g. height above the ground, as published "
                                                                      "(the file's h_cg is above the wheel centres)")
    q.add_argument("--a-cg", type=POSITIVE, metavar="M", help="c.g. behind the front axle (m)")
    q.add_argument("--i-roll", type=POSITIVE, metavar="KGM2", help="roll inertia about the c.g. (kg m^2)")
    q.add_argument("--i-pitch", type=POSITIVE, metavar="KGM2", help="pitch inertia about the c.g. (kg m^2)")
    q.add_argument("--i-yaw", type=POSITIVE, metavar="KGM2", help="yaw inertia about the c.g. (kg m^2)")
    q.add_argument("--length", type=POSITIVE, metavar="M", help="overall length (default: from the fleet's "
                                                                   "nearest vehicles)")
    q.add_argument("--width", type=POSITIVE, metavar="M", help="overall width without mirrors (default: the "
                                                                  "template's width over track)")
    q.add_argument("--roof-height", type=POSITIVE, metavar="M", help="roof height above the ground (default: "
                                                                        "the fleet's nearest vehicles)")
    q.add_argument("--tyre-radius", type=POSITIVE, metavar="M", help="static loaded tyre radius (default: the "
                                                                        "template's)")
    q.add_argument("--base", help="the template to write over (default: the nearest: convertible, midsize or suv)")
    q.add_argument("--widen", action="store_true", help="go on outside the measured fleet's range (a warning, "
                                                           "the interval widened by the leverage) instead of refusing")
    q.add_argument("-o", "--output", type=Path, required=True, metavar="NEW.toml", help="the parameter file to write")
    q.add_argument("--force", action="store_true", help="overwrite an existing file")
    q.set_defaults(func=cmd_vehicle_new)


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


def cmd_vehicle_new(args) -> int:
    from ..params.newvehicle import new_vehicle
    from ..params.templates import available

    body = fleet.parse_body(args.body)
    if args.base is not None and args.base not in available("vehicles"):
        from ..errors import SheetsimError

        raise SheetsimError(f"--base {args.base!r}: expected a bundled vehicle ({', '.join(available('vehicles'))})")
    out = check_output(args.output, args.force, (".toml",))
    new = new_vehicle(mass=args.mass, wheelbase=args.wheelbase, body=body, track=args.track, track_f=args.track_f,
                      track_r=args.track_r, cg_height=args.cg_height, a_cg=args.a_cg, length=args.length,
                      width=args.width, roof_height=args.roof_height, tyre_radius=args.tyre_radius,
                      I_roll=args.i_roll, I_pitch=args.i_pitch, I_yaw=args.i_yaw, base=args.base, widen=args.widen)
    from ..params.files import load_toml_params

    def write(tmp):
        Path(tmp).write_text(new.text, encoding="utf-8")
        load_toml_params(Path(tmp))           # what is written reads back as a valid parameter set
    for w in new.warnings:
        print(f"sheetsim: warning: {w}", file=sys.stderr)
    wrote(atomic_write(out, write), f"a {body.word} over the {new.base} template, {len(new.estimated)} values "
                                   "estimated from the fleet")
    print(f"# {out}: over the {new.base} template")
    print("# the five nearest measured vehicles (NHTSA LVIPD, unloaded):")
    for v in new.neighbours:
        print("  " + _neighbour_text(v))
    for line in new.placement:
        print("# " + line)
    print("# estimated from the fleet (95 % prediction interval):")
    for name, (value, low, high) in new.estimated.items():
        unit = "kg m^2" if name.startswith("I_") else "m"
        note = "" if name != "I_yaw" or _has_yaw() else "   (not written as a parameter: this sheetsim has no I_yaw)"
        print(f"  {name:<8} {value:9.4g} {unit:<7} ({low:.4g} to {high:.4g}){note}")
    return EXIT_OK


def _has_yaw() -> bool:
    from ..params import PARAM_BY_NAME

    return "I_yaw" in PARAM_BY_NAME


def _neighbour_text(v) -> str:
    from ..params.newvehicle import _neighbour

    return _neighbour(v)


def print_against_fleet(ps, body_text, toml=False) -> int:
    """``params --fleet``: each mass, inertia and c.g. value where the fleet puts it."""
    from ..errors import SheetsimError
    from ..params.fleet_fit import TEMPLATE_GROUP, against_fleet

    if toml:
        raise SheetsimError("--fleet prints a table; give it without --toml")
    if body_text is not None:
        group = fleet.parse_body(body_text).group
    elif ps.vehicle in TEMPLATE_GROUP:
        group = TEMPLATE_GROUP[ps.vehicle]
    else:
        raise SheetsimError(f"--fleet: which body is {ps.vehicle!r}? give --body (a word or a code: sedan, suv, 4S, MP)")
    from ..params.fleet_fit import fleet_fit

    placed = against_fleet(ps, group)
    dimensional = fleet_fit(group).dimensional
    print(f"# {ps.vehicle} against the measured fleet (NHTSA LVIPD, docs/sources.md S3.5): "
          f"{placed[1].said.split('; ', 1)[1]}; {', '.join(dimensional)} dimensional (mass (k L)^2), the rest "
          "by regression on mass, track, wheelbase")
    print(f"# {'name':<8} {'value':>9} {'fleet':>9} {'95 % interval':>21} {'place':>6}  unit    note")
    for p in placed:
        where = "inside" if p.inside else ("BELOW the interval" if p.value < p.low else "ABOVE the interval")
        value = p.value
        label = "c.g. above ground" if p.name == "h_cg" else ""
        print(f"  {p.name:<8} {value:>9.4g} {p.median:>9.4g} {p.low:>10.4g} - {p.high:<8.4g} {100 * p.place:>5.0f}%  "
              f"{p.unit:<7} {where}{'; ' + label if label else ''}; {ps.notes.get(p.name, '')[:60]}")
    outside = [p.name for p in placed if not p.inside]
    print("# " + (f"outside the interval (candidates to revisit): {', '.join(outside)}" if outside
                  else "every value inside its interval"))
    return EXIT_OK
