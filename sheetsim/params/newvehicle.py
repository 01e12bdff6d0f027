"""A new vehicle from what the analyst knows (``sheetsim vehicle new``): a partial parameter file
over the nearest bundled template, with

- what was given, in the model's definitions (a published c.g. height is above the ground; the
  model's ``h_cg`` is above the wheel centres, so the tyre radius comes off);
- each inertia and c.g. value not given estimated by the fleet's fit (``fleet_fit``: the inertias
  from a radius of gyration a constant share of the track or wheelbase, the c.g. by regression),
  its source naming the fit (n, residual sd, the 95 % prediction interval) and its spread
  beside it (``log_sd``), the estimates' correlation as one ``[correlation.fleet]`` group;
- the hull, rear points and outline scaled from the template's to the car's length, width and
  roof height (given, or from the fleet's nearest vehicles).

docs/sources.md S3.5 writes the method down.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from ..errors import ParamError
from .files import load_params
from .fleet import GROUP_WORDS, Body, Measured, vehicles
from .fleet_fit import Prediction, fleet_fit, fleet_range, nearest
from .schema import PARAM_BY_NAME
from .spreads import correlation_toml

# the estimates, by the model's name, and the fleet fit's response each comes from
ESTIMATED = (("I_roll", "I_roll"), ("I_pitch", "I_pitch"), ("I_yaw", "I_yaw"), ("h_cg", "cg_height"),
             ("a_cg", "a_cg"))
OPTION = {"mass": "--mass", "track": "--track", "wheelbase": "--wheelbase"}


@dataclass
class NewVehicle:
    text: str                                   # the parameter file
    base: str
    prediction: Prediction
    neighbours: list[Measured]
    values: dict[str, float]                    # every value written (model names) and I_yaw
    estimated: dict[str, tuple[float, float, float]]   # name -> (value, low, high) of the 95 % interval
    warnings: list[str] = field(default_factory=list)
    placement: list[str] = field(default_factory=list)


def base_for(body: Body) -> str:
    """The nearest bundled template: the convertible for a convertible, the mid-size saloon for
    other cars, the SUV for multipurpose vehicles, pickups and vans."""
    if body.convertible:
        return "convertible"
    return "midsize" if body.group == "car" else "suv"


def _percentile(value: float, pool) -> str:
    """The share of ``pool`` below ``value``, as an ordinal percentile ("87th")."""
    k = round(100.0 * sum(v < value for v in pool) / len(pool))
    return f"{k}{'th' if 10 <= k % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(k % 10, 'th')}"


def _median(values):
    values = sorted(v for v in values if v is not None)
    if not values:
        return None
    k = len(values) // 2
    return values[k] if len(values) % 2 else (values[k - 1] + values[k]) / 2


def new_vehicle(*, mass: float, wheelbase: float, body: Body, track: float | None = None,
                track_f: float | None = None, track_r: float | None = None, cg_height: float | None = None,
                a_cg: float | None = None, length: float | None = None, width: float | None = None,
                roof_height: float | None = None, tyre_radius: float | None = None, I_roll: float | None = None,
                I_pitch: float | None = None, I_yaw: float | None = None, base: str | None = None,
                widen: bool = False) -> NewVehicle:
    if track_f is None and track_r is None:
        if track is None:
            raise ParamError("vehicle new needs the track: --track (both axles) or --track-f and --track-r")
        track_f = track_r = track
    elif track_f is None or track_r is None:
        if track is None:
            raise ParamError("give both --track-f and --track-r, or --track with one of them for the other")
        track_f = track if track_f is None else track_f
        track_r = track if track_r is None else track_r
    for name, value in (("--mass", mass), ("--wheelbase", wheelbase), ("--track-f", track_f), ("--track-r", track_r),
                        ("--cg-height", cg_height), ("--a-cg", a_cg), ("--length", length), ("--width", width),
                        ("--roof-height", roof_height), ("--tyre-radius", tyre_radius), ("--i-roll", I_roll),
                        ("--i-pitch", I_pitch), ("--i-yaw", I_yaw)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ParamError(f"{name} {value:g}: expected a number greater than 0")
    mean_track = (track_f + track_r) / 2
    warnings = []
    fit = fleet_fit(body.group)
    whole, own = fleet_range(), fit.ranges()
    for key, value in (("mass", mass), ("track", mean_track), ("wheelbase", wheelbase)):
        low, high = whole[key]
        unit = "kg" if key == "mass" else "m"
        if not low <= value <= high:
            said = f"{OPTION[key]} {value:g}" if key != "track" else f"the track {value:g}"
            if not widen:
                raise ParamError(f"{said} {unit} is outside the measured fleet ({low:g}-{high:g} {unit}); its "
                                 "fit would extrapolate (--widen to go on, its interval widened by the "
                                 "leverage)")
            warnings.append(f"{said} {unit} is outside the measured fleet ({low:g}-{high:g} {unit}): extrapolated")
        elif not own[key][0] <= value <= own[key][1]:
            warnings.append(f"the {key} {value:g} {unit} is outside the {GROUP_WORDS[body.group]} fitted "
                            f"({own[key][0]:g}-{own[key][1]:g} {unit}): its interval is widened by the leverage")
    pred = fit.predict(mass, mean_track, wheelbase)
    base = base or base_for(body)
    template = load_params(base)
    r = tyre_radius if tyre_radius is not None else template["tyre_radius"]
    neighbours = nearest(mass, mean_track, wheelbase, body.group)

    values: dict[str, float] = {"mass": mass, "wheelbase": wheelbase, "track_f": track_f, "track_r": track_r}
    sources = {"mass": "given (vehicle new --mass): the whole vehicle as it is to be run; add any instrumentation "
                       "and occupants",
               "wheelbase": "given (vehicle new --wheelbase)", "track_f": "given (vehicle new --track/--track-f)",
               "track_r": "given (vehicle new --track/--track-r)"}
    if tyre_radius is not None:
        values["tyre_radius"] = tyre_radius
        sources["tyre_radius"] = "given (vehicle new --tyre-radius): static loaded radius"
    spreads: dict[str, float] = {}
    estimated: dict[str, tuple[float, float, float]] = {}

    def fit_said(response):
        return (f"{fit.describe()} (docs/sources.md S3.5): {fit.said(response)}; n {fit.n}, residual sd "
                f"{fit.residual_sd(response):.3f} in ln, {fit.df(response)} degrees of freedom, leverage "
                f"{pred.leverage(response):.3f}")

    given_inertia = {"I_roll": I_roll, "I_pitch": I_pitch, "I_yaw": I_yaw}
    for name, response in ESTIMATED:
        low, high = pred.interval(response)
        if name == "h_cg":
            if cg_height is not None:
                h = cg_height - r
                if h <= 0:
                    raise ParamError(f"--cg-height {cg_height:g}: the c.g. above the ground must be above the wheel "
                                     f"centres (tyre radius {r:g} m)")
                values["h_cg"] = h
                sources["h_cg"] = (f"given (vehicle new --cg-height {cg_height:g} m above the ground) less the tyre "
                                   f"radius {r:g} m: the model's h_cg is above the wheel centres")
                continue
            H = pred.value("cg_height")
            h = H - r
            if h <= 0:
                raise ParamError(f"the fleet's c.g. height {H:.3f} m is below the tyre radius {r:g} m; give --cg-height")
            values["h_cg"] = h
            # the delta method: sd ln(H - r) = sd ln(H) * H / (H - r)
            spreads["h_cg"] = pred.sigma_lognormal("cg_height") * H / h
            estimated["h_cg"] = (h, low - r, high - r)
            sources["h_cg"] = (f"fleet estimate: c.g. {H:.3f} m above the ground (95 % prediction interval "
                               f"{low:.3f}-{high:.3f}) less the tyre radius {r:g} m; "
                               + fit_said("cg_height"))
            continue
        supplied = a_cg if name == "a_cg" else given_inertia.get(name)
        if supplied is not None:
            values[name] = supplied
            sources[name] = f"given (vehicle new --{name.lower().replace('_', '-')})"
            continue
        value = pred.value(response)
        values[name] = value
        spreads[name] = pred.sigma_lognormal(response)
        estimated[name] = (value, low, high)
        unit = "kg m^2" if name.startswith("I_") else "m"
        sources[name] = (f"fleet estimate, 95 % prediction interval {low:.4g}-{high:.4g} {unit}; "
                         + fit_said(response))

    # the body: length, width and roof height given or from the fleet's nearest vehicles
    def from_neighbours(attr):
        return _median(getattr(v, attr) / (v.wheelbase if attr == "length" else 1.0) for v in neighbours
                       if getattr(v, attr) is not None)

    near_names = ", ".join(v.name for v in neighbours)
    if length is None:
        ratio = from_neighbours("length")
        length = ratio * wheelbase
        length_said = f"the fleet's nearest vehicles' median length / wheelbase {ratio:.3f} x the wheelbase ({near_names})"
    else:
        length_said = "given (vehicle new --length)"
    if roof_height is None:
        roof_height = from_neighbours("roof_height")
        roof_said = f"the median roof height {roof_height:.2f} m of the fleet's nearest vehicles ({near_names})"
    else:
        roof_said = f"given (vehicle new --roof-height {roof_height:g} m)"
    tw, tt = template["body_width"], (template["track_f"] + template["track_r"]) / 2
    if width is None:
        width = tw / tt * mean_track
        width_said = f"the {base} template's width / track {tw / tt:.3f} x the track (the fleet gives no widths)"
    else:
        width_said = "given (vehicle new --width)"
    if length <= wheelbase:
        raise ParamError(f"--length {length:g}: the body must be longer than the wheelbase {wheelbase:g} m")
    if width <= max(track_f, track_r):
        raise ParamError(f"--width {width:g}: the body must be wider than the track {max(track_f, track_r):g} m")
    Lt, lt, ft = template["wheelbase"], template["body_length"], template["front_overhang"]
    front = ft * (length - wheelbase) / (lt - Lt)
    values.update(body_length=length, body_width=width, front_overhang=front)
    sources["body_length"] = length_said
    sources["body_width"] = width_said
    sources["front_overhang"] = (f"the {base} template's share {ft / (lt - Lt):.3f} of its overhangs ahead of the "
                                 "front axle, on this car's")
    ground_t = template["h_cg"] + template["tyre_radius"]
    roof_t = max(z + ground_t for z in template.tables["body_points"]["z"])
    H_new = values["h_cg"] + r
    scale = {"front": front / ft, "mid": wheelbase / Lt,
             "rear": (length - wheelbase - front) / (lt - Lt - ft), "y": width / tw, "z": roof_height / roof_t}

    def point(x, y, z):
        u = template["a_cg"] - x                              # behind the template's front axle
        if u < 0:
            u_new = u * scale["front"]
        elif u <= Lt:
            u_new = u * scale["mid"]
        else:
            u_new = wheelbase + (u - Lt) * scale["rear"]
        return (round(values["a_cg"] - u_new, 3), round(y * scale["y"], 3),
                round((z + ground_t) * scale["z"] - H_new, 3))

    tables = {}
    for name in ("body_points", "rear_points"):
        t = template.tables[name]
        pts = [point(*p) for p in zip(t["x"], t["y"], t["z"])]
        tables[name] = {"x": [p[0] for p in pts], "y": [p[1] for p in pts], "z": [p[2] for p in pts]}
    geometry_said = (f"the {base} template's points (sources.md S6.2) scaled to this car: ahead of the front axle by "
                     f"the front overhang, between the axles by the wheelbase, behind by the rear overhang; across by "
                     f"the width {width:.3f} m; heights above the ground by the roof height {roof_height:.3f} m "
                     f"({roof_said}) over the template's {roof_t:.2f} m")

    # where the car sits among the fleet
    pool = [v for v in vehicles() if v.group == body.group]
    placement = [f"among the {len(pool)} unloaded {GROUP_WORDS[body.group]}: mass at the "
                 f"{_percentile(mass, [v.mass for v in pool])} percentile, track "
                 f"{_percentile(mean_track, [v.track for v in pool])}, wheelbase "
                 f"{_percentile(wheelbase, [v.wheelbase for v in pool])}; the regression's leverage "
                 f"{pred.leverage('cg_height'):.3f} (mean {fit.designs['regression'].shape[1] / fit.n:.3f})"]
    if cg_height is not None:
        placement.append(f"the c.g. height given, {cg_height:g} m, is at {100 * pred.place('cg_height', cg_height):.0f} % "
                         "of the fleet's prediction for this car")
    for name, supplied in given_inertia.items():
        if supplied is not None:
            placement.append(f"{name} given, {supplied:g} kg m^2, is at {100 * pred.place(name, supplied):.0f} % of the "
                             "fleet's prediction for this car")

    text = _file_text(base, body, values, sources, spreads, pred, tables, geometry_said, neighbours, placement,
                      warnings, fit)
    return NewVehicle(text, base, pred, neighbours, values, estimated, warnings, placement)


def _file_text(base, body, values, sources, spreads, pred, tables, geometry_said, neighbours, placement, warnings,
               fit) -> str:
    def q(text):
        return json.dumps(text, ensure_ascii=False)

    has_yaw = "I_yaw" in PARAM_BY_NAME
    lines = [f"# A new vehicle from the measured fleet, written by 'sheetsim vehicle new' over the {base} template",
             f"# ({body.word}: {GROUP_WORDS[body.group]}). Given values are in the model's definitions; the",
             "# estimates carry their fleet spread (log_sd: the sd of ln(value)); 'sheetsim uq --init --params",
             "# THIS.toml' samples them, the ones from the fleet's fit together ([correlation.fleet]).",
             "# Everything else (suspension, tyres, ramp) is the template's: edit what you know.",
             "#", "# the five nearest measured vehicles (NHTSA LVIPD, unloaded; sheetsim fleet NAME):"]
    lines += ["#   " + _neighbour(v) for v in neighbours]
    lines += ["#   " + p for p in placement]
    lines += ["#   warning: " + w for w in warnings]
    if not has_yaw:
        low, high = pred.interval("I_yaw")
        lines += [f"# I_yaw (not a parameter of this sheetsim: the model has no yaw degree of freedom yet): fleet "
                  f"estimate {values['I_yaw']:.0f} kg m^2, 95 % {low:.0f}-{high:.0f}, log_sd "
                  f"{spreads.get('I_yaw', 0):.3f}" if "I_yaw" in spreads else
                  f"# I_yaw (not a parameter of this sheetsim): given {values['I_yaw']:g} kg m^2"]
    description = f"new vehicle from the measured fleet ({body.word}, {values['mass']:g} kg) over the {base} template"
    lines += [f"vehicle = {q(base)}", f"description = {q(description)}", "", "[params]"]
    order = ("mass", "wheelbase", "track_f", "track_r", "tyre_radius", "h_cg", "a_cg", "I_roll", "I_pitch", "I_yaw",
             "body_length", "body_width", "front_overhang")
    for name in order:
        if name not in values or name not in PARAM_BY_NAME:
            continue
        estimate = name in spreads or not sources[name].startswith("given")
        extra = ", estimate = true" if estimate else ""
        if name in spreads:
            extra += f", log_sd = {round(spreads[name], 5)!r}"
        lines.append(f"{name} = {{ value = {round(values[name], 4)!r}{extra}, source = {q(sources[name])} }}"
                     f"   # {PARAM_BY_NAME[name].unit}")
    for name, t in tables.items():
        lines += ["", f"[tables.{name}]", "# x forward, y left, z up, from the c.g. (m)"]
        lines += [f"{f} = [{', '.join(repr(v) for v in t[f])}]" for f in ("x", "y", "z")]
        lines += ["estimate = true", f"source = {q(geometry_said)}"]
    joint = [n for n, _ in ESTIMATED if n in spreads and n in PARAM_BY_NAME]
    if len(joint) >= 2:
        response = dict(ESTIMATED)
        idx = [pred.names.index(response[n]) for n in joint]
        corr = [[pred.correlation[i][j] for j in idx] for i in idx]
        lines += ["", "# the estimates' prediction errors are correlated: they came from one fit on the same vehicles"]
        lines += correlation_toml("fleet", joint, corr, f"{fit.describe()}: the prediction errors' correlation "
                                  "(the residuals' on the same vehicles, widened by the leverages; docs/sources.md S3.5)")
    return "\n".join(lines) + "\n"


def _neighbour(v: Measured) -> str:
    return (f"{v.name:<32} {v.body_type}  {v.mass:6.0f} kg  track {v.track:.3f}  wheelbase {v.wheelbase:.3f}  "
            f"c.g. {v.cg_height:.3f} up, {v.a_cg:.3f} back  I_roll {v.I_roll:4.0f}  I_pitch {v.I_pitch:4.0f}  "
            f"I_yaw {v.I_yaw:4.0f}")
