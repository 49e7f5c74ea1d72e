#!/usr/bin/env python3
"""MoorDyn v2 reference run of the towed cable + sensor array ("paper scenario").

The tow point follows a closed-form track (straight leg on course 140 deg, a
constant-rate 0.5 deg/s turn to port down to course 20 deg, straight leg on
course 20 deg).  MoorDyn-C (the ``moordyn`` package from PyPI) integrates a
lumped-mass line made of two sections (cable, then array) hanging from that
tow point in a horizontal plane (g = 0, fixed depth, deep water, no current).

Every second from t = 0 to t = 1800 s the script writes the array centroid
(CG), array head (cable/array junction) and array tail (free end) to a CSV
file, together with diagnostics (strain, straightness at t = 0, tow tension)
on stdout and, optionally, in a JSON summary.

Axes: x east, y north, z up.  Courses are nautical (clockwise from north), so
a course c moves the ship along (sin c, cos c).

Usage (see README.md for the exact commands):
    python3 run_paper.py --cable-segs 20 --array-segs 6 --out FILE.csv
"""

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time

import moordyn

# --------------------------------------------------------------------------
# Scenario constants (SI units)
# --------------------------------------------------------------------------
KNOT = 1852.0 / 3600.0
SPEED = 5.0 * KNOT                  # ship speed V (m/s)
COURSE1_DEG = 140.0                 # first leg
COURSE2_DEG = 20.0                  # last leg
TURN_START = 720.0                  # s, start of the port turn
TURN_RATE = math.radians(0.5)       # rad/s (30 deg/min), course decreasing
TURN_END = TURN_START + math.radians(COURSE1_DEG - COURSE2_DEG) / TURN_RATE
T_END = 1800.0                      # s

RHO_W = 1000.0                      # water density (kg/m^3)
DEPTH_Z = -50.0                     # z of the whole (planar) system (m)
WATER_DEPTH = 1000.0                # far below the line: no seabed contact

# Line sections from the tow point: (name, length m, diameter m, kg/m, Cdn, Cdt)
CABLE = ("cable", 723.0, 0.041, 2.33, 2.0, 0.015)
ARRAY = ("array", 273.9, 0.079, 5.07, 1.8, 0.009)


def unit(course_rad):
    """Unit vector (east, north) of a nautical course."""
    return math.sin(course_rad), math.cos(course_rad)


# --------------------------------------------------------------------------
# Closed-form tow point track
# --------------------------------------------------------------------------
class ShipTrack:
    """Tow point position, velocity and acceleration as functions of time.

    For t < 0 a run-in on course 140 deg is prepended: the ship starts at rest
    at t = -runin, its speed rises as a raised cosine to V over ``ramp``
    seconds, then it holds V; the run-in is placed so that the ship passes the
    origin at t = 0 on course 140 deg at speed V, i.e. exactly the state of
    the scenario at t = 0.
    """

    def __init__(self, runin, ramp):
        if ramp > runin:
            raise ValueError("ramp must not exceed the run-in duration")
        self.runin = runin
        self.ramp = ramp
        self.c1 = math.radians(COURSE1_DEG)
        self.c2 = math.radians(COURSE2_DEG)
        self.u1 = unit(self.c1)
        self.u2 = unit(self.c2)
        self.radius = SPEED / TURN_RATE
        # start and end of the turn
        self.p1 = (SPEED * TURN_START * self.u1[0],
                   SPEED * TURN_START * self.u1[1])
        self.p2 = self._arc_position(TURN_END)

    def _arc_position(self, t):
        c = self.c1 - TURN_RATE * (t - TURN_START)
        return (self.p1[0] + self.radius * (math.cos(c) - math.cos(self.c1)),
                self.p1[1] - self.radius * (math.sin(c) - math.sin(self.c1)))

    def state(self, t):
        """Return (x, y, vx, vy, ax, ay) of the tow point at time t."""
        V = SPEED
        if t < 0.0:
            tau = t + self.runin            # time since the ship left rest
            if tau < self.ramp:
                w = math.pi / self.ramp
                s = V * (tau / 2.0 - math.sin(w * tau) / (2.0 * w))
                sp = V * (1.0 - math.cos(w * tau)) / 2.0
                acc = V * w * math.sin(w * tau) / 2.0
            else:
                s = V * (self.ramp / 2.0 + (tau - self.ramp))
                sp = V
                acc = 0.0
            # distance still to run to the origin at t = 0
            d = s - V * (self.runin - self.ramp / 2.0)
            ux, uy = self.u1
            return (d * ux, d * uy, sp * ux, sp * uy, acc * ux, acc * uy)
        if t <= TURN_START:
            ux, uy = self.u1
            return (V * t * ux, V * t * uy, V * ux, V * uy, 0.0, 0.0)
        if t <= TURN_END:
            c = self.c1 - TURN_RATE * (t - TURN_START)
            x, y = self._arc_position(t)
            # centripetal acceleration V*omega, towards port (left)
            return (x, y, V * math.sin(c), V * math.cos(c),
                    -V * TURN_RATE * math.cos(c), V * TURN_RATE * math.sin(c))
        ux, uy = self.u2
        dt = t - TURN_END
        return (self.p2[0] + V * dt * ux, self.p2[1] + V * dt * uy,
                V * ux, V * uy, 0.0, 0.0)


# --------------------------------------------------------------------------
# MoorDyn input file
# --------------------------------------------------------------------------
def write_input(path, n_cable, n_array, ea, ba, dt, tow_xy):
    """Write a MoorDyn v2 input file with the whole line straight behind the
    tow point (towards course 320 deg) at zero tension.

    Points: 1 = tow point (coupled), 2 = cable/array junction (free),
    3 = array tail (free).  Lines: 1 = cable (A = junction, B = tow point),
    2 = array (A = tail, B = junction).  The free points have no mass, no
    volume, no drag: all mass and drag come from the lines themselves (MoorDyn
    lumps half a segment on each end node).
    """
    back = unit(math.radians(COURSE1_DEG + 180.0))    # course 320 deg
    lc, la = CABLE[1], ARRAY[1]
    junc = (tow_xy[0] + lc * back[0], tow_xy[1] + lc * back[1])
    tail = (tow_xy[0] + (lc + la) * back[0], tow_xy[1] + (lc + la) * back[1])

    def ltype(sec):
        name, _, d, w, cdn, cdt = sec
        # columns: name Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx
        return (f"{name:8s} {d:.6g} {w:.6g} {ea:.6g} {ba:.6g} 0 "
                f"{cdn:.6g} 0 {cdt:.6g} 0")

    text = f"""--------------------- MoorDyn Input File ------------------------------------
towed-tma crosscheck: towed cable + array, planar (g = 0), generated by run_paper.py
---------------------- LINE TYPES ----------------------------------------------
TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx
(name) (m) (kg/m) (N) (N-s/-) (N-m^2) (-) (-) (-) (-)
{ltype(CABLE)}
{ltype(ARRAY)}
---------------------- POINTS --------------------------------------------------
ID Attachment X Y Z Mass Volume CdA Ca
(#) (word/ID) (m) (m) (m) (kg) (m^3) (m^2) (-)
1 Coupled {tow_xy[0]:.12g} {tow_xy[1]:.12g} {DEPTH_Z} 0 0 0 0
2 Free {junc[0]:.12g} {junc[1]:.12g} {DEPTH_Z} 0 0 0 0
3 Free {tail[0]:.12g} {tail[1]:.12g} {DEPTH_Z} 0 0 0 0
---------------------- LINES ---------------------------------------------------
ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs
(#) (name) (ID) (ID) (m) (-) (-)
1 {CABLE[0]} 2 1 {lc} {n_cable} -
2 {ARRAY[0]} 3 2 {la} {n_array} -
---------------------- OPTIONS -------------------------------------------------
0 writeLog
{dt:.12g} dtM
RK2 tScheme
0 g
{RHO_W} rho
{WATER_DEPTH} WtrDpth
1 disableOutput
1 disableOutTime
------------------------- need this line ---------------------------------------
"""
    with open(path, "w") as f:
        f.write(text)


# --------------------------------------------------------------------------
# Helpers on MoorDyn line objects
# --------------------------------------------------------------------------
def node_positions(line, n_seg):
    return [moordyn.GetLineNodePos(line, i) for i in range(n_seg + 1)]


def node_velocities(line, n_seg):
    return [moordyn.GetLineNodeVel(line, i) for i in range(n_seg + 1)]


def max_strain(nodes, seg_len):
    return max(math.dist(nodes[i], nodes[i + 1]) / seg_len - 1.0
               for i in range(len(nodes) - 1))


def polyline_length(nodes):
    return sum(math.dist(nodes[i], nodes[i + 1]) for i in range(len(nodes) - 1))


def centroid_of_segments(nodes):
    """Centroid of a uniform line = mean of its segment midpoints."""
    n = len(nodes) - 1
    sx = 0.5 * (nodes[0][0] + nodes[n][0]) + sum(p[0] for p in nodes[1:n])
    sy = 0.5 * (nodes[0][1] + nodes[n][1]) + sum(p[1] for p in nodes[1:n])
    return sx / n, sy / n


# --------------------------------------------------------------------------
# Main run
# --------------------------------------------------------------------------
def run(args):
    n_cable, n_array = args.cable_segs, args.array_segs
    seg_c = CABLE[1] / n_cable
    seg_a = ARRAY[1] / n_array

    # Time step: a fraction of the shortest axial wave transit time of one
    # segment, rounded down so that 1 s is an integer number of steps.
    c_wave = max(math.sqrt(args.ea / CABLE[3]), math.sqrt(args.ea / ARRAY[3]))
    transit = min(seg_c / math.sqrt(args.ea / CABLE[3]),
                  seg_a / math.sqrt(args.ea / ARRAY[3]))
    if args.dt > 0:
        dt = args.dt
    else:
        dt = args.cfl * transit
    steps_per_s = max(1, math.ceil(1.0 / dt - 1e-9))
    dt = 1.0 / steps_per_s

    track = ShipTrack(args.runin, args.ramp)
    x0 = track.state(-args.runin)

    workdir = tempfile.mkdtemp(prefix="moordyn_paper_")
    infile = os.path.join(workdir, "paper.txt")
    write_input(infile, n_cable, n_array, args.ea, args.ba, dt, x0[:2])

    system = moordyn.Create(infile)
    moordyn.SetVerbosity(system, moordyn.LEVEL_WRN)
    # Start from rest with the line straight and unstretched: skip MoorDyn's
    # own initial-condition solver (the run-in below provides the IC).
    err = moordyn.Init_NoIC(system, [x0[0], x0[1], DEPTH_Z],
                            [x0[2], x0[3], 0.0])
    if err != 0:
        sys.exit(f"MoorDyn Init failed with code {err}")
    cable = moordyn.GetLine(system, 1)
    array = moordyn.GetLine(system, 2)

    rows = []
    total_len = CABLE[1] + ARRAY[1]
    diag = {"max_strain": 0.0, "max_strain_t": None,
            "max_elongation_m": 0.0, "max_elongation_t": None,
            "max_tow_tension_N": 0.0, "max_tow_tension_t": None}
    i_start = -int(round(args.runin * steps_per_s))
    i_end = int(round(T_END * steps_per_s))
    sample_every = max(1, steps_per_s // 10)    # strain sampled at 10 Hz
    back = unit(math.radians(COURSE1_DEG + 180.0))

    wall0 = time.time()
    for i in range(i_start, i_end + 1):
        t = i / steps_per_s
        x, y, vx, vy, _, _ = track.state(t)

        output_now = i >= 0 and i % steps_per_s == 0
        if output_now or i % sample_every == 0:
            nc = node_positions(cable, n_cable)
            na = node_positions(array, n_array)
            eps = max(max_strain(nc, seg_c), max_strain(na, seg_a))
            stretch = polyline_length(nc) + polyline_length(na) - total_len
            if t >= 0.0 and eps > diag["max_strain"]:
                diag["max_strain"], diag["max_strain_t"] = eps, t
            if t >= 0.0 and stretch > diag["max_elongation_m"]:
                diag["max_elongation_m"], diag["max_elongation_t"] = stretch, t

        if output_now:
            # cable node N is the tow point, array node 0 is the tail and
            # array node N is the junction (head)
            cg = centroid_of_segments(na)
            head, tail = na[n_array], na[0]
            rows.append((t, cg[0], cg[1], head[0], head[1], tail[0], tail[1]))
            if i == 0:
                diag["t0"] = straightness(nc, na, (x, y), back,
                                          node_velocities(cable, n_cable)
                                          + node_velocities(array, n_array),
                                          (vx, vy))

        if i == i_end:
            break
        if i % (100 * steps_per_s) == 0:
            print(f"t = {t:7.1f} s  wall {time.time() - wall0:7.1f} s",
                  file=sys.stderr, flush=True)
        # Coupled tow point: exact position and velocity at the start of each
        # step; MoorDyn moves it linearly over the (single) internal step.
        force = moordyn.Step(system, [x, y, DEPTH_Z], [vx, vy, 0.0], t, dt)
        tension = math.hypot(force[0], force[1])
        if t >= 0.0 and tension > diag["max_tow_tension_N"]:
            diag["max_tow_tension_N"], diag["max_tow_tension_t"] = tension, t
        if i == 0:
            diag["tow_tension_t0_N"] = tension
    wall = time.time() - wall0
    moordyn.Close(system)
    shutil.rmtree(workdir, ignore_errors=True)

    with open(args.out, "w") as f:
        f.write("t_s,array_cg_x_m,array_cg_y_m,array_head_x_m,array_head_y_m,"
                "array_tail_x_m,array_tail_y_m\n")
        for r in rows:
            f.write(f"{r[0]:.0f}," + ",".join(f"{v:.6f}" for v in r[1:]) + "\n")

    # max_elongation_m is the largest stretch of the whole chain (sum of the
    # stretched segment lengths minus 996.9 m) seen at the 10 Hz samples.
    summary = {
        "moordyn_version": moordyn_version(),
        "cable_segs": n_cable, "array_segs": n_array,
        "EA_N": args.ea, "BA_or_minus_zeta": args.ba,
        "dt_s": dt, "axial_wave_speed_max_m_s": c_wave,
        "segment_transit_min_s": transit, "dt_over_transit": dt / transit,
        "time_scheme": "RK2",
        "runin_s": args.runin, "ramp_s": args.ramp,
        "wall_time_s": wall,
        **diag,
    }
    print(json.dumps(summary, indent=2))
    if args.summary:
        with open(args.summary, "w") as f:
            json.dump(summary, f, indent=2)
            f.write("\n")


def straightness(nc, na, tow, back, vels, v_ship):
    """Straightness, length and velocity check of the line at t = 0."""
    nodes = nc + na
    # perpendicular (lateral) and along-track position relative to the ideal
    # straight line from the tow point towards course 320 deg
    lat = [abs(-(p[0] - tow[0]) * back[1] + (p[1] - tow[1]) * back[0])
           for p in nodes]
    dv = [math.hypot(v[0] - v_ship[0], v[1] - v_ship[1]) for v in vels]
    tail = na[0]
    return {
        "max_lateral_offset_m": max(lat),
        "tow_point_error_m": math.hypot(nc[-1][0] - tow[0], nc[-1][1] - tow[1]),
        "cable_length_m": polyline_length(nc),
        "array_length_m": polyline_length(na),
        "tail_distance_from_tow_m": math.hypot(tail[0] - tow[0],
                                               tail[1] - tow[1]),
        "max_node_velocity_error_m_s": max(dv),
    }


def moordyn_version():
    try:
        from importlib.metadata import version
        return version("moordyn")
    except Exception:        # pragma: no cover - metadata missing
        return "unknown"


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cable-segs", type=int, required=True)
    p.add_argument("--array-segs", type=int, required=True)
    p.add_argument("--out", required=True, help="output CSV file")
    p.add_argument("--summary", help="optional JSON file for diagnostics")
    p.add_argument("--ea", type=float, default=2.0e8,
                   help="axial stiffness EA of both sections (N)")
    p.add_argument("--ba", type=float, default=-1.0,
                   help="MoorDyn BA/-zeta: internal damping (N s), or minus "
                        "the per-segment fraction of critical damping")
    p.add_argument("--cfl", type=float, default=0.5,
                   help="dt as a fraction of the shortest segment axial-wave "
                        "transit time (ignored if --dt is given)")
    p.add_argument("--dt", type=float, default=0.0, help="fixed time step (s)")
    p.add_argument("--runin", type=float, default=300.0,
                   help="duration of the straight run-in before t = 0 (s)")
    p.add_argument("--ramp", type=float, default=60.0,
                   help="duration of the speed ramp at the start of the "
                        "run-in (s)")
    return p.parse_args(argv)


if __name__ == "__main__":
    run(parse_args())
