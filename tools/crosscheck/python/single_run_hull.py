"""Exact single-run references for a recorded bearing sequence (hull-mounted sensor).

1. Seeds s = 0, 1, 2, ...: rng = numpy.random.default_rng(s), one run drawn exactly as a
   Monte Carlo run (process noise 29 x 4, then bearing noise 30); the first seed whose noisy
   bearing sequence crosses +/-180 deg (|z_{k+1} - z_k| > 180 deg) is kept.
   Writes hull_bearings.csv (and the drawn truth, hull_bearings_truth.csv).
2. Reads the bearings back from the CSV text (degrees -> radians with math.radians, i.e.
   deg * (pi/180), as Rust's f64::to_radians) and runs, with a fixed prior (r0 = 7000 m,
   s0 = 6 kn, theta = z1, c0 = z1 + pi, sigmas as in the benchmark):
   FilterPy EKF, FilterPy UKF with propagated sigma points, FilterPy UKF with redrawn ones.

Usage: python single_run_hull.py [--out-dir DIR] [--max-seed 100000]
"""

import argparse
import csv
import math
import os

import numpy as np

import engagement as eng
import filters as flt

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.normpath(os.path.join(HERE, "..", "..", "..", "tests", "reference"))

PRIOR_RANGE = 7000.0
PRIOR_SPEED = 6.0 * eng.KN


def fmt(v):
    return repr(float(v) + 0.0)  # + 0.0 turns -0.0 into 0.0


def wrap_deg180(d):
    """Degrees to (-180, 180]."""
    d = 180.0 - math.fmod(180.0 - d, 360.0)
    if d <= -180.0:
        d += 360.0
    if d > 180.0:
        d -= 360.0
    return d


def deg360(d):
    d = d % 360.0
    return 0.0 if d >= 360.0 else d


def find_seed(max_seed):
    for s in range(max_seed):
        X, z = eng.draw_run(np.random.default_rng(s))
        zd = np.degrees(z)
        if np.any(np.abs(np.diff(zd)) > 180.0):
            return s, X, z
    raise RuntimeError("no seed below %d crosses +/-180 deg" % max_seed)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out-dir", default=DEFAULT_OUT)
    ap.add_argument("--max-seed", type=int, default=100000)
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)

    seed, X, z = find_seed(args.max_seed)
    true_b = np.array([eng.bearing(X[k, :2], eng.SENSOR_POS[k]) for k in range(eng.N_SAMPLES)])
    true_deg = np.degrees(true_b)
    nom = eng.nominal_truth()
    nom_deg = np.degrees([eng.bearing(nom[k, :2], eng.SENSOR_POS[k])
                          for k in range(eng.N_SAMPLES)])
    noisy_deg = [wrap_deg180(math.degrees(v)) for v in z]
    cross = [k + 1 for k in range(eng.N_SAMPLES - 1)
             if abs(noisy_deg[k + 1] - noisy_deg[k]) > 180.0]
    true_cross = [k + 1 for k in range(eng.N_SAMPLES - 1)
                  if abs(true_deg[k + 1] - true_deg[k]) > 180.0]
    print("seed", seed)
    print("noisy bearing crosses +/-180 at steps", cross)
    print("true bearing (this run's truth) crosses at steps", true_cross,
          "; ends at %.3f deg" % true_deg[-1])
    print("nominal (noise-free) truth bearing ends at %.3f deg" % nom_deg[-1])
    print("last 6 noisy bearings [deg]:", [round(v, 3) for v in noisy_deg[-6:]])
    print("last 6 true bearings  [deg]:", [round(v, 3) for v in true_deg[-6:]])

    bpath = os.path.join(args.out_dir, "hull_bearings.csv")
    with open(bpath, "w") as f:
        f.write("t_s,bearing_deg,ship_x_m,ship_y_m,sensor_x_m,sensor_y_m\n")
        for k in range(eng.N_SAMPLES):
            f.write(",".join(fmt(v) for v in (
                eng.TIMES[k], noisy_deg[k], eng.SHIP_POS[k, 0], eng.SHIP_POS[k, 1],
                eng.SENSOR_POS[k, 0], eng.SENSOR_POS[k, 1])) + "\n")
    tpath = os.path.join(args.out_dir, "hull_bearings_truth.csv")
    with open(tpath, "w") as f:
        f.write("t_s,x_m,y_m,vx_mps,vy_mps,true_bearing_deg\n")
        for k in range(eng.N_SAMPLES):
            f.write(",".join(fmt(v) for v in (eng.TIMES[k], *X[k], true_deg[k])) + "\n")

    # read back exactly what the CSV says
    with open(bpath) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    zb = np.array([math.radians(float(r["bearing_deg"])) for r in rows])
    sens = np.array([[float(r["sensor_x_m"]), float(r["sensor_y_m"])] for r in rows])
    x0, P0 = eng.prior(zb[0], PRIOR_RANGE, PRIOR_SPEED, sens[0])

    runs = [("hull_track_filterpy_ekf.csv", flt.run_filterpy_ekf),
            ("hull_track_filterpy_ukf_propagate.csv", flt.run_filterpy_ukf_propagate),
            ("hull_track_filterpy_ukf_redraw.csv", flt.run_filterpy_ukf_redraw)]
    cols = ("t_s,x_m,y_m,vx_mps,vy_mps,sd_x_m,sd_y_m,range_m,bearing_deg,course_deg,speed_kn,"
            "p_xx,p_xy,p_xvx,p_xvy,p_yy,p_yvx,p_yvy,p_vxvx,p_vxvy,p_vyvy")
    for name, fn in runs:
        Xe, Pe = fn(x0, P0, zb, sens)
        path = os.path.join(args.out_dir, name)
        with open(path, "w") as f:
            f.write(cols + "\n")
            for k in range(len(t)):
                x, P = Xe[k], Pe[k]
                dx, dy = x[0] - sens[k, 0], x[1] - sens[k, 1]
                vals = [t[k], x[0], x[1], x[2], x[3], math.sqrt(P[0, 0]), math.sqrt(P[1, 1]),
                        math.hypot(dx, dy), deg360(math.degrees(math.atan2(dx, dy))),
                        deg360(math.degrees(math.atan2(x[2], x[3]))),
                        math.hypot(x[2], x[3]) / eng.KN]
                vals += [P[i, j] for i in range(4) for j in range(i, 4)]
                f.write(",".join(fmt(v) for v in vals) + "\n")
        err = np.hypot(Xe[:, 0] - X[:, 0], Xe[:, 1] - X[:, 1])
        asym = max(np.abs(P - P.T).max() for P in Pe)
        mineig = min(np.linalg.eigvalsh(0.5 * (P + P.T)).min() for P in Pe)
        print("%-40s final pos err %.3f m, max |P-P^T| %.3g, min eig %.4g" % (
            name, err[-1], asym, mineig))
    print("wrote", bpath, tpath, "and the three track files in", args.out_dir)


if __name__ == "__main__":
    main()
