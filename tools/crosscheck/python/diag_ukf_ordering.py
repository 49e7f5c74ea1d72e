"""Diagnostic (writes nothing): why the Stone Soup UKF differs from the FilterPy UKF (redraw).

Both redraw sigma points from the predicted (mean, covariance) with the same weights; they
differ in (a) the state ordering, [x, vx, y, vy] in Stone Soup against [x, y, vx, vy] here,
which changes the Cholesky square root and so the sigma-point set, and (b) the mean of the
bearing sigma points: Stone Soup's Bearing type takes a weighted circular mean, our FilterPy
set-up a weighted mean about the central sigma point.  This script runs the FilterPy UKF
(redraw) in both orderings with both angle means over the same Monte Carlo runs as
mc_hull.py and checks that the Stone Soup-like combination reproduces Stone Soup.

Usage: python diag_ukf_ordering.py [--runs 1000] [--seed 20040601]
"""

import argparse
import math

import numpy as np
from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

import engagement as eng
import filters as flt
from mc_hull import DEFAULT_SEED, run_rng


def circ_mean(sig, Wm):
    return np.array([math.atan2(np.dot(Wm, np.sin(sig[:, 0])), np.dot(Wm, np.cos(sig[:, 0])))])


def ukf_redraw_ordered(x0, P0, z, sensor, perm, zmean):
    """FilterPy UKF (redraw) with the state stored in order perm of [x, y, vx, vy]."""
    inv = np.argsort(perm)
    F = eng.F_MAT[np.ix_(perm, perm)]
    ix, iy = inv[0], inv[1]

    def hx(x, sensor):
        return np.array([math.atan2(x[ix] - sensor[0], x[iy] - sensor[1])])

    pts = MerweScaledSigmaPoints(4, alpha=flt.UKF_ALPHA, beta=flt.UKF_BETA, kappa=flt.UKF_KAPPA)
    u = UnscentedKalmanFilter(4, 1, eng.T, hx=hx, fx=lambda x, dt: F @ x, points=pts,
                              z_mean_fn=zmean, residual_z=flt._residual_z)
    u.x = x0[perm].copy()
    u.P = P0[np.ix_(perm, perm)].copy()
    u.Q = eng.Q_MAT[np.ix_(perm, perm)]
    u.R = np.array([[eng.SIGMA_B ** 2]])
    X = np.empty((len(z), 4))
    X[0] = x0
    for k in range(1, len(z)):
        u.predict()
        u.sigmas_f = u.points_fn.sigma_points(u.x, u.P)
        u.update(np.array([z[k]]), sensor=sensor[k])
        X[k] = u.x[inv]
    return X


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    args = ap.parse_args()
    ours = np.array([0, 1, 2, 3])
    ss = flt._SS_PERM
    variants = [("order xyvv, ref mean", ours, flt._z_mean_ref),
                ("order xyvv, circ mean", ours, circ_mean),
                ("order xvyv, ref mean", ss, flt._z_mean_ref),
                ("order xvyv, circ mean", ss, circ_mean)]
    fin = np.zeros((len(variants) + 1, args.runs))
    maxdiff_ss = 0.0
    for i in range(args.runs):
        rng = run_rng(args.seed, i)
        X, z = eng.draw_run(rng)
        r0, s0 = eng.draw_prior_range_speed(rng, eng.true_range0())
        x0, P0 = eng.prior(z[0], r0, s0, eng.SENSOR_POS[0])
        for j, (_, perm, zm) in enumerate(variants):
            Xe = ukf_redraw_ordered(x0, P0, z, eng.SENSOR_POS, perm, zm)
            fin[j, i] = math.hypot(*(Xe[-1, :2] - X[-1, :2]))
            if j == 3:
                Xs, _ = flt.run_stonesoup_ukf(x0, P0, z, eng.SENSOR_POS)
                fin[-1, i] = math.hypot(*(Xs[-1, :2] - X[-1, :2]))
                maxdiff_ss = max(maxdiff_ss, float(np.abs(Xs - Xe).max()))
    names = [v[0] for v in variants] + ["Stone Soup UKF"]
    for n, e in zip(names, fin):
        kept = e <= eng.LOST_THRESHOLD
        print("%-24s lost %3d  final RMSE %.2f m" % (n, (~kept).sum(),
                                                    math.sqrt(np.mean(e[kept] ** 2))))
    print("max |Stone Soup - FilterPy(order xvyv, circ mean)| over all runs/steps/states: %.3g"
          % maxdiff_ss)


if __name__ == "__main__":
    main()
