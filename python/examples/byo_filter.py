"""Bring your own filter: a FilterPy EKF scored beside the built-in EKF and UKF on the very
runs the Rust harness draws, with the same metrics and paired comparisons as `mc`.

    python byo_filter.py --runs 200
"""

import argparse
import math

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

import towed_tma


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def my_filter(run, sensor, eng):
    """FilterPy's EKF on one run, told where `sensor` says the sensor is."""
    s = run["sensors"][sensor]
    pos, z, t = s["positions"], run["bearings_rad"], run["t_s"]
    kf = ExtendedKalmanFilter(dim_x=4, dim_z=1)
    kf.x, kf.P = s["x0"].copy(), s["P0"].copy()
    kf.R = np.array([[run["bearing_sd_rad"] ** 2]])
    X, P, nis = np.empty((len(z), 4)), np.empty((len(z), 4, 4)), np.zeros(len(z))
    X[0], P[0] = kf.x, kf.P
    hx = lambda x, p: np.array([math.atan2(x[1] - p[1], x[0] - p[0])])  # noqa: E731

    def jac(x, p):
        dx, dy = x[0] - p[0], x[1] - p[1]
        return np.array([[-dy, dx, 0.0, 0.0]]) / (dx * dx + dy * dy)

    for k in range(1, len(z)):
        kf.F, kf.Q = eng.transition(t[k] - t[k - 1]), eng.process_noise(t[k] - t[k - 1])
        kf.predict()
        kf.update(np.array([z[k]]), jac, hx, args=(pos[k],), hx_args=(pos[k],),
                  residual=lambda a, b: np.array([wrap(a[0] - b[0])]))
        X[k], P[k], nis[k] = kf.x, kf.P, kf.y[0] ** 2 / kf.S[0, 0]
    return X, P, nis


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default=None, help="scenario file (default: the paper's)")
    a = ap.parse_args()
    eng = towed_tma.engagement(a.scenario)
    sensors = ["wake", "cable"]
    estimates = {s: [] for s in sensors}
    for run in eng.runs(a.seed, range(a.runs), sensors=sensors):
        for s in sensors:
            estimates[s].append(my_filter(run, s, eng))
    study = towed_tma.score(estimates, a.scenario, name="filterpy", seed=a.seed,
                            runs=range(a.runs), filters=["ekf", "ukf"])
    print(study.table)


if __name__ == "__main__":
    main()
