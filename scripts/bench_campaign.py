#!/usr/bin/python3
"""Campaign backends: wall time of one campaign (default: smoke) on local processes against a Dask
LocalCluster of as many workers, and the difference per run (Dask's overhead per task).

    scripts/bench_campaign.py [--campaign smoke] [--seeds 0-1] [--workers 2] [--repeats 3]

Each repeat runs the whole campaign from an empty folder with scripts/campaign.py (figures and summary
left out), once per backend, alternating, and reports the median; the start and stop of a LocalCluster
alone is timed too, to split Dask's cost into a fixed part and a part per run. Plain Python; not a test.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
sys.path.insert(0, HERE)
from bcmpost import campaigns  # noqa: E402


def timed_campaign(name, seeds, backend, out):
    cmd = [sys.executable, os.path.join(HERE, "campaign.py"), name, "--out", out, "--seeds", seeds, "--no-summary"] + backend
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit("bench_campaign: %s failed:\n%s" % (" ".join(cmd), p.stderr[-3000:]))
    return wall


def import_time():
    """Seconds a fresh Python takes to import distributed, beyond starting."""
    def run(code):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True)
        return time.perf_counter() - t0
    return run("import distributed") - run("pass")


def cluster_start_and_stop(workers):
    """Seconds to start a LocalCluster as campaign.py does, connect to it and close it: with the import,
    the fixed part of Dask's cost, paid once per campaign."""
    from distributed import Client, LocalCluster
    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, worker_dashboard_address=None)
    client = Client(cluster)
    client.close()
    cluster.close()
    return time.perf_counter() - t0


def main(argv):
    parser = argparse.ArgumentParser(prog="bench_campaign.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--campaign", default="smoke", help="campaign name or file (default %(default)s)")
    parser.add_argument("--seeds", default="0-1", help="seeds (default %(default)s)")
    parser.add_argument("--workers", type=int, default=2, help="local processes = Dask workers (default %(default)s)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats per backend (default %(default)s)")
    args = parser.parse_args(argv)
    if args.workers < 1 or args.repeats < 1:
        parser.error("--workers and --repeats must be >= 1")
    try:
        runs = len(campaigns.expand(campaigns.load(args.campaign), campaigns.seeds_of(args.seeds)))
    except ValueError as e:
        parser.error(str(e))
    backends = {"local processes (--jobs %d)" % args.workers: ["--jobs", str(args.workers)],
                "Dask LocalCluster (--scheduler local:%d)" % args.workers: ["--scheduler", "local:%d" % args.workers]}
    walls = {name: [] for name in backends}
    with tempfile.TemporaryDirectory() as d:
        for k in range(args.repeats):
            for name, backend in backends.items():
                wall = timed_campaign(args.campaign, args.seeds, backend, os.path.join(d, "%s_%d" % (backend[0][2:], k)))
                walls[name].append(wall)
                print("bench_campaign: repeat %d, %s: %.1f s" % (k + 1, name, wall), flush=True)
    (local, lw), (dask, dw) = [(name, statistics.median(w)) for name, w in walls.items()]
    imported = statistics.median(import_time() for _ in range(args.repeats))
    fixed = imported + statistics.median(cluster_start_and_stop(args.workers) for _ in range(args.repeats))
    print("\n%s, %d runs, %d workers, median of %d:" % (args.campaign, runs, args.workers, args.repeats))
    print("| backend | wall time [s] (median; min–max) | per run [s] |\n|---|---:|---:|")
    for name, w in walls.items():
        med = statistics.median(w)
        print("| %s | %.1f (%.1f–%.1f) | %.2f |" % (name, med, min(w), max(w), med * args.workers / runs))
    print("\nDask costs %.1f s more per campaign: %.1f s once (%.1f s to import distributed, %.1f s to start and stop the "
          "LocalCluster), and %.2f s per run ((difference - once) × workers / runs)"
          % (dw - lw, fixed, imported, fixed - imported, (dw - lw - fixed) * args.workers / runs))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
