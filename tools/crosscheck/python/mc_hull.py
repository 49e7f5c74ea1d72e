"""Monte Carlo of the hull-mounted bearing-only benchmark with FilterPy and Stone Soup.

Run i draws everything from its own numpy Generator,
    rng_i = numpy.random.default_rng(numpy.random.SeedSequence(SEED, spawn_key=(i,)))
(identical to SeedSequence(SEED).spawn(N)[i]), in the order: process noise (29 x 4
standard normals, w_k = chol(Q) n_k), bearing noise (30 standard normals), prior range r0
(redrawn while <= 600 m), prior speed s0 (redrawn while <= 0.6 kn).  All filters of one
run use the same truth, bearings and prior (paired comparison).

Usage: python mc_hull.py [--runs 1000] [--seed 20040601] [--out-dir DIR]
"""

import argparse
import math
import os
import time
import warnings

import numpy as np

import engagement as eng
import filters as flt

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.normpath(os.path.join(HERE, "..", "..", "..", "tests", "reference"))
DEFAULT_SEED = 20040601


def fmt(v):
    """Shortest repr that round-trips the double exactly."""
    return repr(float(v) + 0.0)


def run_rng(seed, i):
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED)
    ap.add_argument("--out-dir", default=DEFAULT_OUT)
    args = ap.parse_args()

    n_f = len(flt.FILTERS)
    N, K = args.runs, eng.N_SAMPLES
    pos_err = np.full((n_f, N, K), np.nan)
    vel_err = np.full((n_f, N, K), np.nan)
    failed = np.zeros((n_f, N), dtype=bool)  # exception or non-finite estimate
    warned = np.zeros((n_f, N), dtype=bool)  # library warning (e.g. Cholesky fallback)
    times = np.zeros((n_f, N))
    r_true = eng.true_range0()

    for i in range(N):
        rng = run_rng(args.seed, i)
        X, z = eng.draw_run(rng)
        r0, s0 = eng.draw_prior_range_speed(rng, r_true)
        x0, P0 = eng.prior(z[0], r0, s0, eng.SENSOR_POS[0])
        for j, (_, _, fn) in enumerate(flt.FILTERS):
            with warnings.catch_warnings(record=True) as wl:
                warnings.simplefilter("always")
                t0 = time.perf_counter()
                try:
                    Xe, _ = fn(x0, P0, z, eng.SENSOR_POS)
                except (np.linalg.LinAlgError, ValueError, FloatingPointError):
                    Xe = None
                times[j, i] = time.perf_counter() - t0
            warned[j, i] = any(issubclass(w.category, Warning) for w in wl)
            if Xe is None or not np.all(np.isfinite(Xe)):
                failed[j, i] = True
                continue
            pos_err[j, i] = np.hypot(Xe[:, 0] - X[:, 0], Xe[:, 1] - X[:, 1])
            vel_err[j, i] = np.hypot(Xe[:, 2] - X[:, 2], Xe[:, 3] - X[:, 3])
        if (i + 1) % 100 == 0:
            print("run %d/%d" % (i + 1, N), flush=True)

    os.makedirs(args.out_dir, exist_ok=True)
    per_step = os.path.join(args.out_dir, "hull_mc_per_step.csv")
    summary = os.path.join(args.out_dir, "hull_mc_summary.csv")
    with open(per_step, "w") as fs, open(summary, "w") as fm:
        fs.write("library,filter,step,t_s,runs_kept,rmse_pos_m,rmse_vel_mps,"
                 "mean_sq_pos_m2,sd_sq_pos_m2\n")
        fm.write("library,filter,runs,runs_lost,track_loss_pct,final_rmse_pos_m,"
                 "mean_rmse_pos_m,se_final_rmse_pos_m\n")
        print("\n%-10s %-14s %5s %6s %10s %10s %8s %10s %10s %6s" % (
            "library", "filter", "lost", "loss%", "final_rmse", "mean_rmse", "se_final",
            "ms/run(md)", "ms/run(mn)", "warned"))
        for j, (lib, name, _) in enumerate(flt.FILTERS):
            lost = failed[j] | ~(pos_err[j, :, -1] <= eng.LOST_THRESHOLD)
            kept = ~lost
            nk = int(kept.sum())
            pe2 = pos_err[j, kept] ** 2
            ve2 = vel_err[j, kept] ** 2
            rmse = np.sqrt(pe2.mean(axis=0))
            rmse_v = np.sqrt(ve2.mean(axis=0))
            msq = pe2.mean(axis=0)
            sdsq = pe2.std(axis=0, ddof=1)
            for k in range(K):
                fs.write("%s,%s,%d,%s,%d,%s,%s,%s,%s\n" % (
                    lib, name, k, fmt(eng.TIMES[k]), nk, fmt(rmse[k]), fmt(rmse_v[k]),
                    fmt(msq[k]), fmt(sdsq[k])))
            # delta method: se(sqrt(m)) = se(m) / (2 sqrt(m)), se(m) = sd / sqrt(n)
            se_final = sdsq[-1] / math.sqrt(nk) / (2.0 * rmse[-1])
            n_lost = N - nk
            fm.write("%s,%s,%d,%d,%s,%s,%s,%s\n" % (
                lib, name, N, n_lost, fmt(100.0 * n_lost / N), fmt(rmse[-1]),
                fmt(rmse.mean()), fmt(se_final)))
            print("%-10s %-14s %5d %6.2f %10.2f %10.2f %8.2f %10.3f %10.3f %6d  (failed %d)" % (
                lib, name, n_lost, 100.0 * n_lost / N, rmse[-1], rmse.mean(), se_final,
                1e3 * np.median(times[j]), 1e3 * times[j].mean(), int(warned[j].sum()),
                int(failed[j].sum())))
    print("\nwrote", per_step, "and", summary)


if __name__ == "__main__":
    main()
