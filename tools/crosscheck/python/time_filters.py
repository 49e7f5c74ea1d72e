"""Wall-clock time of one 30-sample run of each filter (measurement generation excluded).

Times each runner on one Monte Carlo run (run 0 of mc_hull.py's seed) --repeat times after
one warm-up call and prints min / median / mean per run.  Prints only; writes nothing.

Usage: python time_filters.py [--repeat 200]
"""

import argparse
import time

import numpy as np

import engagement as eng
import filters as flt
from mc_hull import DEFAULT_SEED, run_rng


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    rng = run_rng(DEFAULT_SEED, 0)
    _, z = eng.draw_run(rng)
    r0, s0 = eng.draw_prior_range_speed(rng, eng.true_range0())
    x0, P0 = eng.prior(z[0], r0, s0, eng.SENSOR_POS[0])
    print("%-10s %-14s %10s %10s %10s  (ms per 30-sample run)" % ("library", "filter", "min",
                                                                  "median", "mean"))
    for lib, name, fn in flt.FILTERS:
        fn(x0, P0, z, eng.SENSOR_POS)  # warm-up
        t = np.empty(args.repeat)
        for i in range(args.repeat):
            t0 = time.perf_counter()
            fn(x0, P0, z, eng.SENSOR_POS)
            t[i] = time.perf_counter() - t0
        print("%-10s %-14s %10.3f %10.3f %10.3f" % (lib, name, 1e3 * t.min(),
                                                    1e3 * np.median(t), 1e3 * t.mean()))


if __name__ == "__main__":
    main()
