"""The bindings' overhead on a study: `towed_tma.mc` against `towed-tma mc` on the same
runs, filters, sensors and threads, both writing the study directory, alternated REPS
times in fresh processes; prints each wall time and the ratio of the medians.

    python python/bench_overhead.py [--reps 5] [--runs 1000] [--threads 2] [--bin PATH]

(A measurement, not a test: the machine's load moves it.)"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "towed-tma"))
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    cli = [a.bin, "mc", "--runs", str(a.runs), "--threads", str(a.threads), "--quiet",
           "--out", os.path.join(tmp, "cli")]
    py = [sys.executable, "-c",
          "import time, towed_tma as tt; t = time.perf_counter(); "
          f"tt.mc(runs={a.runs}, threads={a.threads}, out={os.path.join(tmp, 'py')!r}); "
          "print(time.perf_counter() - t)"]
    times = {"cli": [], "python": []}
    calls = []
    for r in range(a.reps):
        for name, cmd in (("cli", cli), ("python", py)) if r % 2 == 0 else (
                ("python", py), ("cli", cli)):
            t0 = time.perf_counter()
            p = subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True)
            times[name].append(time.perf_counter() - t0)
            extra = ""
            if name == "python":
                calls.append(float(p.stdout.strip()))
                extra = f" (the mc call {calls[-1]:.3f} s)"
            print(f"{name:6s} {times[name][-1]:.3f} s{extra}", flush=True)
    for f in ("per_step.csv", "summary.csv", "study.toml"):
        with open(os.path.join(tmp, "cli", f), "rb") as x, open(os.path.join(tmp, "py", f),
                                                                 "rb") as y:
            assert x.read() == y.read(), f
    mc, mp = statistics.median(times["cli"]), statistics.median(times["python"])
    mcall = statistics.median(calls)
    print(f"median wall: cli {mc:.3f} s, python process {mp:.3f} s (ratio {mp / mc:.3f}); "
          f"the towed_tma.mc call {mcall:.3f} s (ratio to the cli process {mcall / mc:.3f}); "
          "identical output files")


if __name__ == "__main__":
    main()
