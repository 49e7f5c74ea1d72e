#!/usr/bin/env python3
"""Compare MoorDyn reference CSVs against one of them (normally the finest).

For every file, prints the maximum over time of the distance between its
array CG (and head, tail) and those of the reference file, and when it occurs.

Usage:
    python3 compare.py REFERENCE.csv OTHER.csv [OTHER.csv ...]
"""

import csv
import math
import sys


def load(path):
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def max_distance(a, b, what):
    """Max over common time samples of |a - b| for the point `what`."""
    worst, worst_t = 0.0, None
    for ra, rb in zip(a, b):
        if ra["t_s"] != rb["t_s"]:
            raise ValueError("time columns differ")
        d = math.hypot(ra[f"array_{what}_x_m"] - rb[f"array_{what}_x_m"],
                       ra[f"array_{what}_y_m"] - rb[f"array_{what}_y_m"])
        if d > worst:
            worst, worst_t = d, ra["t_s"]
    return worst, worst_t


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    ref = load(argv[1])
    print(f"reference: {argv[1]}")
    for path in argv[2:]:
        other = load(path)
        parts = []
        for what in ("cg", "head", "tail"):
            d, t = max_distance(other, ref, what)
            parts.append(f"{what} {d:.3e} m (t={t:.0f} s)")
        print(f"{path}: max distance " + ", ".join(parts))


if __name__ == "__main__":
    main(sys.argv)
