"""PCRLB of the hull-mounted benchmark along the nominal (noise-free) truth.

J_0 = P0^-1, P0 from the prior formulas at the true first bearing, true range and true
speed (course mean c0 = theta + pi, as in the prior).  Then
    J_{k+1} = (Q + F J_k^-1 F^T)^-1 + H_{k+1}^T R^-1 H_{k+1},
H the bearing gradient at the nominal truth relative to the sensor at t_{k+1}.
Position bound sqrt([J^-1]_11 + [J^-1]_22).

Usage: python pcrlb_hull.py [--out PATH]
"""

import argparse
import math
import os

import numpy as np

import engagement as eng

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.normpath(os.path.join(HERE, "..", "..", "..", "tests", "reference",
                                            "hull_pcrlb.csv"))


def pcrlb(q):
    X = eng.nominal_truth()
    th = eng.bearing(X[0, :2], eng.SENSOR_POS[0])
    r = float(np.hypot(*(X[0, :2] - eng.SENSOR_POS[0])))
    _, P0 = eng.prior(th, r, eng.TGT_SPEED, eng.SENSOR_POS[0])
    F = eng.F_MAT
    Q = eng.process_noise(q)
    Rinv = 1.0 / eng.SIGMA_B ** 2
    J = np.linalg.inv(P0)
    out = []
    for k in range(eng.N_SAMPLES):
        if k > 0:
            H = eng.bearing_jacobian(X[k], eng.SENSOR_POS[k])
            J = np.linalg.inv(Q + F @ np.linalg.solve(J, F.T)) + Rinv * (H.T @ H)
        C = np.linalg.inv(J)
        out.append(math.sqrt(C[0, 0] + C[1, 1]))
    return np.array(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DEFAULT_OUT)
    args = ap.parse_args()
    b0 = pcrlb(0.0)
    bq = pcrlb(eng.Q_PSD)
    with open(args.out, "w") as f:
        f.write("step,t_s,pcrlb_pos_m_q0,pcrlb_pos_m_q\n")
        for k in range(eng.N_SAMPLES):
            f.write("%d,%r,%r,%r\n" % (k, float(eng.TIMES[k]), float(b0[k]), float(bq[k])))
    ref_t = [0, 12, 15, 17, 20, 29]
    ref0 = [2004, 1609, 1200, 349, 116, 59]
    refq = [2004, 1612, 1201, 350, 118, 76]
    print("t_min  q0(ours) q0(doc)  q(ours) q(doc)")
    ok = True
    for t, a, b in zip(ref_t, ref0, refq):
        print("%5d  %8.1f %6d  %8.1f %6d" % (t, b0[t], a, bq[t], b))
        ok &= round(b0[t]) == a and round(bq[t]) == b
    print("all match to the metre:", ok)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
