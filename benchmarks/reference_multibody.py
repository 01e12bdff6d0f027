"""An independent multibody reference for the ADAC corkscrew (issue 31 part 1), in PyBullet.

    .venv/bin/pip install -e '.[reference]'      # pybullet
    .venv/bin/python benchmarks/reference_multibody.py --table benchmarks/reference_table.json

The model (Featherstone multibody, Bullet 3 / PyBullet; its own integrator and contact solver):
- base: the sprung body, mass ``mass - 2 m_wheel_f - 2 m_wheel_r``, c.g. ``h_cg`` above the
  wheel centres and ``a_cg`` behind the front axle, principal inertias roll / pitch / yaw =
  the templates' I_roll, I_pitch and an NHTSA-fleet yaw estimate ``mass (0.51 wheelbase)^2``
  (reference_geometry.py cites the LVIPD), less each wheel assembly's share. A full 6-DOF body:
  yaw, lateral drift and gyroscopic coupling are in, none is switched off.
- per corner: a slider (prismatic joint along the body's own z axis, 1 kg hub) carrying the
  template's trilinear spring (k_e beyond full extension d_e, k_s ride, rear k_s x arb_factor_r,
  k_t beyond bump travel d_t), applied each step as a joint force with the damper (front c_n,
  c_t beyond d_t; rear c_n_r); a wheel on a revolute joint about the body's y axis, free to
  spin (cylinder inertia, started rolling at v / tyre_radius).
- tyre: Bullet's soft contact (contactStiffness = k_tyre, a light contactDamping) on a
  *sphere* of the unloaded radius, so the car sits at ride height with the tyres at their
  static compression. A cylinder gives 2-3 manifold points each with the full stiffness (a
  tyre 2-3 times stiffer, changing as it rolls; measured), so one point contact is the honest
  way to impose k_tyre. Past p_max a second sphere (radius r_free - p_max, on the wheel)
  meets the surface with Bullet's hard, inelastic contact: the rim, which takes the wheel's
  approach speed away (the paper's Fig. 5 limit in spirit, not its formula).
- friction: Coulomb (Bullet's combined coefficient mu x 1), the same on ramp and ground; mu = 0
  is frictionless (the wheels then keep their initial spin).
- ramp: one static convex prism per ``ramp_profile`` segment, ``ramp_width`` wide, centred at
  ground Y ``ramp_side (track_f/2 + ramp_offset_y)``, ending in a vertical drop at
  ``ramp_length``; flat ground Z = 0 (a plane). The body has no collision shape: nothing but
  the tyres and rims touches anything, as in sheetsim's paper configuration.
- start (docs/model.md 5.7): front wheel centres at X = 0 over the toe, ride height, all
  velocities (v, 0, 0), no rotation.

Measured, with sheetsim's axes and signs (docs/model.md section 2): ground X forward, Y left,
Z up; roll + left side up, pitch + nose up, yaw + nose left (about +Z), from
R = Rz(yaw) Ry(-pitch) Rx(roll); roll unwrapped past 180 deg; roll rate = the body-x component
of the angular velocity (a roll gyro). Ramp exit: the front ramp-side wheel centre passes
X = ramp_length. First ground contact: once airborne (the front ramp-side wheel past the lip
and, in one step, no tyre or rim carrying force: the paper's "rear right wheel has cleared the
ground", as sheetsim's 5.8), the first rear point (rear_points table, body coordinates) at or
below Z = 0. A rear corner below the floor before that is the launch scrape (with friction the
lower rear-right corner dips ~10 mm as the rear-right wheel leaves); it is reported apart, as
taking it for the landing would put "first contact" before ramp exit. Crossings are
interpolated linearly within the step.

Different from sheetsim by design: yaw and lateral dynamics are free; tyres are implicit soft
contacts along the true surface normal (not a vertical penetration at the wheel centre's X),
with friction when mu > 0; the rim contact is Bullet's velocity-level constraint, not the
paper's one-step formula; inertias lose the wheels' full parallel-axis terms; the solver is
Bullet's (semi-implicit, iterative). Nothing here calls sheetsim's equations or simulate().
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pybullet as pb

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_geometry as geo  # noqa: E402

MU_ESTIMATE = 0.9   # no template has a tyre-road mu: dry concrete / plywood, an estimate


def build(client: int, v: geo.Vehicle, mu: float, dt: float, iterations: int):
    pb.resetSimulation(physicsClientId=client)
    pb.setGravity(0, 0, -v.g, physicsClientId=client)
    pb.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0, numSolverIterations=iterations,
                                 solverResidualThreshold=1e-9, physicsClientId=client)
    plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=client)
    statics = [pb.createMultiBody(0, plane, physicsClientId=client)]
    for verts in geo.ramp_hulls(v):
        shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, physicsClientId=client)
        statics.append(pb.createMultiBody(0, shape, physicsClientId=client))
    for s in statics:   # Bullet multiplies the two bodies' coefficients: the wheel's decides
        pb.changeDynamics(s, -1, lateralFriction=1.0, restitution=0.0, physicsClientId=client)

    masses, shapes, pos, parents, types, axes = [], [], [], [], [], []
    for i, c in enumerate(v.corners):
        # slider (link 3i), wheel (3i+1), rim (3i+2); parent indices count the base as 0
        masses += [geo.CARRIER_MASS, c.m_wheel - geo.CARRIER_MASS - geo.RIM_MASS, geo.RIM_MASS]
        shapes += [-1,
                   pb.createCollisionShape(pb.GEOM_SPHERE, radius=c.r_free, physicsClientId=client),
                   pb.createCollisionShape(pb.GEOM_SPHERE, radius=c.r_free - c.p_max,
                                           physicsClientId=client)]
        pos += [list(c.mount), [0, 0, 0], [0, 0, 0]]
        parents += [0, 3 * i + 1, 3 * i + 2]
        types += [pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE, pb.JOINT_FIXED]
        axes += [[0, 0, 1], [0, 1, 0], [0, 0, 1]]
    n = len(masses)
    x0 = -v.a_cg
    z0 = v.tyre_radius + v.h_cg
    car = pb.createMultiBody(
        v.m_body, -1, -1, [x0, 0, z0], [0, 0, 0, 1],
        linkMasses=masses, linkCollisionShapeIndices=shapes, linkVisualShapeIndices=[-1] * n,
        linkPositions=pos, linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n, linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=parents, linkJointTypes=types, linkJointAxis=axes,
        physicsClientId=client)
    # Bullet's multibody defaults add 0.04 linear and angular damping, a sleeping state and a
    # 100 rad/s joint speed cap. (PyBullet 3.2.7 quirk, checked: a changeDynamics call with
    # maxJointVelocity applies all its other arguments to the base, so it goes alone.)
    pb.changeDynamics(car, -1, maxJointVelocity=1e4, physicsClientId=client)
    pb.changeDynamics(car, -1, localInertiaDiagonal=list(v.inertia_body), linearDamping=0.0,
                      angularDamping=0.0, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
                      physicsClientId=client)
    for i, c in enumerate(v.corners):
        mw = c.m_wheel - geo.CARRIER_MASS - geo.RIM_MASS
        small = [1e-3] * 3   # hub and rim: point masses in practice
        tyre_c = 2 * geo.TYRE_DAMPING_RATIO * math.sqrt(c.k_tyre * c.m_wheel)
        for link, inertia, extra in (
                (3 * i, small, {}),
                (3 * i + 1, list(geo.wheel_own_inertia(mw, v.tyre_radius)),
                 dict(contactStiffness=c.k_tyre, contactDamping=tyre_c)),
                (3 * i + 2, small, {})):
            pb.changeDynamics(car, link, localInertiaDiagonal=inertia, linearDamping=0.0,
                              angularDamping=0.0, jointDamping=0.0,
                              lateralFriction=mu, restitution=0.0, physicsClientId=client, **extra)
    sliders = [3 * i for i in range(4)]
    wheels = [3 * i + 1 for i in range(4)]
    pb.setJointMotorControlArray(car, sliders + wheels, pb.VELOCITY_CONTROL, forces=[0.0] * 8,
                                 physicsClientId=client)   # no default motors: free joints
    pb.resetBaseVelocity(car, [v.speed, 0, 0], [0, 0, 0], physicsClientId=client)
    for j in wheels:
        pb.resetJointState(car, j, 0.0, v.speed / v.tyre_radius, physicsClientId=client)
    return car, sliders, wheels


def run(name: str, mu: float, dt: float, iterations: int = 100, t_end: float = 1.5,
        v: geo.Vehicle | None = None, flat: bool = False, trace: list | None = None) -> dict:
    """One run; returns the measured events (None where an event did not happen)."""
    v = v or geo.vehicle_from_template(name)
    if flat:   # invariant check: no ramp (a ramp 'beside' the car, far away)
        v.ramp_y = 50.0
    client = pb.connect(pb.DIRECT)
    try:
        car, sliders, wheels = build(client, v, mu, dt, iterations)
        side = "fl" if v.ramp_side > 0 else "fr"
        k_side = [c.name for c in v.corners].index(side)
        prev = None
        roll_unwrapped = 0.0
        out = {"vehicle": name, "mu": mu, "dt": dt, "iterations": iterations,
               "exit": None, "contact": None,
               "airborne_t": None, "scrape": None, "wheel_landing": None,
               "hull": None}
        max_abs_s = 0.0
        nsteps = int(round(t_end / dt))
        for step in range(1, nsteps + 1):
            states = pb.getJointStates(car, sliders, physicsClientId=client)
            forces = []
            for c, (s, sv, _, _) in zip(v.corners, states):
                # prismatic axis is body +z: + joint force lifts the wheel, so spring and
                # damper (+ apart) act as minus the joint force
                forces.append(-(c.spring(s) + c.damper(s, sv)))
            pb.setJointMotorControlArray(car, sliders, pb.TORQUE_CONTROL, forces=forces,
                                         physicsClientId=client)
            pb.stepSimulation(physicsClientId=client)
            t = step * dt
            p, q = pb.getBasePositionAndOrientation(car, physicsClientId=client)
            lin, ang = pb.getBaseVelocity(car, physicsClientId=client)
            R = geo.rotation_from_quaternion(q)
            roll, pitch, yaw = geo.attitude(R)
            roll_unwrapped += (roll - roll_unwrapped + math.pi) % (2 * math.pi) - math.pi
            wheel_x = pb.getLinkState(car, wheels[k_side], computeForwardKinematics=1,
                                      physicsClientId=client)[4][0]
            rear_z = p[2] + v.rear_points @ R[2, :]
            hull_z = p[2] + v.body_points @ R[2, :]
            s_now = [st[0] for st in pb.getJointStates(car, sliders, physicsClientId=client)]
            max_abs_s = max(max_abs_s, max(abs(s) for s in s_now))
            rec = {"t": t, "x": p[0], "y": p[1], "z": p[2], "vy": lin[1], "vx": lin[0],
                   "roll": math.degrees(roll_unwrapped), "pitch": math.degrees(pitch),
                   "yaw": math.degrees(yaw),
                   "roll_rate": math.degrees(float(np.dot(ang, R[:, 0]))),
                   "wheel_x": wheel_x, "rear_min_z": float(rear_z.min()),
                   "rear_point": int(np.argmin(rear_z)) + 1,
                   "hull_min_z": float(hull_z.min()), "hull_point": int(np.argmin(hull_z)) + 1}
            if trace is not None:
                trace.append(rec)
            if prev is not None:
                if out["exit"] is None and rec["wheel_x"] >= v.ramp_length > prev["wheel_x"]:
                    out["exit"] = _interp(prev, rec, "wheel_x", v.ramp_length)
                elif out["exit"] is not None:
                    pushing = [cp[3] for cp in pb.getContactPoints(car, physicsClientId=client)
                               if cp[9] > 0]
                    if out["airborne_t"] is None and not pushing:
                        out["airborne_t"] = t
                    elif out["airborne_t"] is not None and pushing and out["wheel_landing"] is None:
                        # a wheel back on the floor before any rear point: with friction the
                        # yawed car can land on a wheel; the body passes through regardless
                        out["wheel_landing"] = dict(rec, wheel=v.corners[pushing[0] // 3].name)
                if out["airborne_t"] is None and rec["rear_min_z"] <= 0:
                    # a rear corner below the floor while a tyre still pushes: the launch
                    # scrape sheetsim's docs describe (5.8), reported, not the landing
                    if out["scrape"] is None:
                        out["scrape"] = {"t": t, "rear_point": rec["rear_point"], "depth_m": 0.0}
                    out["scrape"]["depth_m"] = max(out["scrape"]["depth_m"], -rec["rear_min_z"])
                if out["airborne_t"] is not None and out["hull"] is None and rec["hull_min_z"] <= 0:
                    # any hull point (body_points: front, roof, rear) on the floor: where a
                    # yawed, nose-down car meets the ground first when a rear point does not
                    out["hull"] = dict(rec)
                if out["airborne_t"] is not None and rec["rear_min_z"] <= 0:
                    # interpolate only across a step that crosses Z = 0 from above
                    out["contact"] = (_interp(prev, rec, "rear_min_z", 0.0)
                                      if prev["rear_min_z"] > 0 else dict(rec))
                    out["contact"]["rear_point"] = rec["rear_point"]
                    break
            prev = rec
        out["max_abs_travel_m"] = max_abs_s
        out["final"] = rec
        return out
    finally:
        pb.disconnect(client)


def _interp(a: dict, b: dict, key: str, level: float) -> dict:
    """Every channel at the point within the step where ``key`` reaches ``level``."""
    f = (level - a[key]) / (b[key] - a[key]) if b[key] != a[key] else 1.0
    return {k: a[k] + f * (b[k] - a[k]) for k in a if isinstance(a[k], float)}


def summary(r: dict) -> dict:
    """The table's row for one run (degrees, seconds, metres)."""
    e, c, w, h = r["exit"] or {}, r["contact"] or {}, r["wheel_landing"], r["hull"]

    def g(d, k, nd=2):
        return round(d[k], nd) if k in d else None
    return {
        "exit_time_s": g(e, "t", 4), "roll_at_exit_deg": g(e, "roll"),
        "pitch_at_exit_deg": g(e, "pitch"), "yaw_at_exit_deg": g(e, "yaw"),
        "roll_rate_at_exit_deg_s": g(e, "roll_rate", 1), "vy_at_exit_m_s": g(e, "vy", 3),
        "contact_time_s": g(c, "t", 4), "roll_at_contact_deg": g(c, "roll"),
        "pitch_at_contact_deg": g(c, "pitch"), "yaw_at_contact_deg": g(c, "yaw"),
        "y_drift_at_contact_m": g(c, "y", 3), "contact_rear_point": c.get("rear_point"),
        "airborne_time_s": r["airborne_t"] and round(r["airborne_t"], 4),
        "launch_scrape_mm": r["scrape"] and round(1000 * r["scrape"]["depth_m"], 1),
        "first_hull_contact": h and {"t_s": round(h["t"], 4), "body_point": h["hull_point"],
                                     "roll_deg": round(h["roll"], 2), "pitch_deg": round(h["pitch"], 2),
                                     "yaw_deg": round(h["yaw"], 2), "y_m": round(h["y"], 3)},
        "wheel_landing_before_contact": (None if not w or (c and w["t"] > c["t"]) else
                                         {"t_s": round(w["t"], 4), "wheel": w["wheel"],
                                          "roll_deg": round(w["roll"], 2),
                                          "pitch_deg": round(w["pitch"], 2),
                                          "yaw_deg": round(w["yaw"], 2)}),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", default="convertible,midsize,suv")
    ap.add_argument("--dts", default="1000,2000,4000,8000,16000", help="steps per second to converge over")
    ap.add_argument("--iterations", type=int, default=100, help="Bullet solver iterations")
    ap.add_argument("--mu", type=float, default=None, help=f"friction run's mu (default: template's, else {MU_ESTIMATE})")
    ap.add_argument("--table", type=Path, help="write the table (JSON) here")
    ap.add_argument("--spin-inertia-factor", type=float, default=1.0,
                    help="scale the wheels' own inertia (1 = solid cylinder; 0 = no gyroscopic couple)")
    ap.add_argument("--flat-check", action="store_true", help="only the at-rest invariant on flat ground")
    a = ap.parse_args(argv)
    names = a.vehicles.split(",")
    geo.SPIN_INERTIA_FACTOR = a.spin_inertia_factor
    if a.flat_check:
        for nm in names:
            v = geo.vehicle_from_template(nm)
            v.speed = 0.0
            r = run(nm, 0.9, 1 / 2000, a.iterations, t_end=1.0, v=v, flat=True)
            f = r["final"]
            print(f"{nm}: after 1 s at rest: dz {1000 * (f['z'] - v.tyre_radius - v.h_cg):+.3f} mm, "
                  f"roll {f['roll']:+.4f} pitch {f['pitch']:+.4f} deg, max |s| {1000 * r['max_abs_travel_m']:.3f} mm")
        return 0
    rates = [int(x) for x in a.dts.split(",")]
    table = {"model": "benchmarks/reference_multibody.py (PyBullet multibody)",
             "pybullet_api_version": pb.getAPIVersion(), "solver_iterations": a.iterations,
             "spin_inertia_factor": a.spin_inertia_factor,
             "signs": "ground X forward, Y left, Z up; roll + left side up, pitch + nose up, "
                      "yaw + nose left; R = Rz(yaw) Ry(-pitch) Rx(roll)",
             "runs": []}
    for nm in names:
        v = geo.vehicle_from_template(nm)
        mu_f = a.mu if a.mu is not None else (v.mu_template if v.mu_template is not None else MU_ESTIMATE)
        for label, mu in (("friction", mu_f), ("frictionless", 0.0)):
            for rate in rates:
                t0 = time.perf_counter()
                r = run(nm, mu, 1.0 / rate, a.iterations)
                row = {"vehicle": nm, "case": label, "mu": mu, "dt_s": 1.0 / rate,
                       "mu_source": ("template" if v.mu_template is not None and label == "friction"
                                     else ("estimate" if label == "friction" else "none")),
                       **summary(r), "wall_s": round(time.perf_counter() - t0, 1)}
                table["runs"].append(row)
                print(json.dumps(row), flush=True)
    finest = max(rates)
    table["table"] = [r for r in table["runs"] if abs(r["dt_s"] - 1.0 / finest) < 1e-12]
    table["table_dt_s"] = 1.0 / finest
    if a.table:
        a.table.write_text(json.dumps(table, indent=1) + "\n")
        print(f"wrote {a.table}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
