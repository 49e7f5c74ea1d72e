"""A study split into shards, run in parallel with concurrent.futures, then merged: the
merged study is the unsharded one, bit for bit (the sums are exact integers, whatever the
split, the order or the thread count).

    python shards_futures.py --runs 2000 --shards 8 --workers 2 --out study

Dask (or Ray) maps the same function over a cluster; only the executor changes:

    from dask.distributed import Client
    client = Client("scheduler-address:8786")
    futures = client.map(run_shard, range(1, k + 1), k=k, runs=runs, seed=seed, out=out)
    dirs = client.gather(futures)
    study = towed_tma.merge(dirs)

(the shard directories must be on storage the workers and the client share, as for the
Slurm scripts of tools/cluster/). `towed_tma.mc` releases the GIL, so a ThreadPoolExecutor
runs shards in parallel too; processes are used here because they are what a cluster has.
"""

import argparse
import concurrent.futures
import os

import towed_tma


def run_shard(i, k, runs, seed, out, scenario=None):
    """Shard i of k (1-based) of a runs-run study, written to out/shard-i-of-k; returns
    the directory."""
    d = os.path.join(out, f"shard-{i}-of-{k}")
    towed_tma.mc(scenario, runs=runs, seed=seed, shard=(i, k), threads=1, out=d)
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=400)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--shards", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scenario", default=None, help="scenario file (default: the paper's)")
    ap.add_argument("--out", default="study-shards")
    ap.add_argument("--check", action="store_true",
                    help="also run the unsharded study and compare the files")
    a = ap.parse_args()
    k = a.shards
    with concurrent.futures.ProcessPoolExecutor(max_workers=a.workers) as ex:
        futures = [ex.submit(run_shard, i, k, a.runs, a.seed, a.out, a.scenario)
                   for i in range(1, k + 1)]
        dirs = [f.result() for f in futures]
    study = towed_tma.merge(dirs, out=os.path.join(a.out, "merged"))
    print(study.table)
    if a.check:
        whole = towed_tma.mc(a.scenario, runs=a.runs, seed=a.seed)
        same = (whole.summary_csv() == study.summary_csv()
                and whole.per_step_csv() == study.per_step_csv())
        print("merged == unsharded:", same)
        if not same:
            raise SystemExit(1)


if __name__ == "__main__":
    main()
