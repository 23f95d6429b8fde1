#!/usr/bin/python3
"""Parameter sweep of impacts: a grid of runs of scripts/impact.py in parallel, one JSON line per run.

    scripts/sweep.py RESULTS.jsonl [--velocity V ...] [--Gf G ...] [--Cn C ...] [--psi P ...] [--mu M ...]
                     [--cells N ...] [--seeds 0-9] [--jobs 2 | --scheduler ADDRESS] [-- more impact.py options]

Each finished run is appended to RESULTS.jsonl at once (one line, flushed and synced), by this process
only, so an interrupted sweep loses at most the runs in progress; a failed run is retried once. Run again with the same arguments to
resume: runs already in the file (same grid point, seed and extra options) are skipped. Needs no YADE
itself: each run is a separate `scripts/yade-bcm -n -x scripts/impact.py` process (one per core, or on the
workers of a Dask cluster with --scheduler, as scripts/campaign.py, which runs named grids from data files).
"""
import argparse
import itertools
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from bcmpost import campaigns, results, runner  # noqa: E402
from bcmpost.paths import cannot_write  # noqa: E402

#: grid axes: (option of this script, option of impact.py, key in the results)
AXES = (("velocity", "--velocity", "velocity"), ("Gf", "--Gf", "Gfn"), ("Cn", "--Cn", "Cn"), ("psi", "--psi", None),
        ("mu", "--mu", "mu"), ("cells", "--cells", "cells"))


def seeds_of(text):
    """'0-9' or '0,3,5' or '4' -> list of seeds."""
    try:
        return campaigns.seeds_of(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError("--" + str(e))


def run_key(point, seed, extra):
    """Identity of a run in the results file."""
    return json.dumps({"grid": point, "seed": seed, "extra": list(extra)}, sort_keys=True)


def options_of(point, seed, extra):
    """impact.py options of one grid point and seed."""
    options = ["--seed", str(seed)]
    for name, option, _ in AXES:
        if point.get(name) is not None:
            options += [option, repr(point[name])]
    return options + list(extra)


def main(argv):
    parser = argparse.ArgumentParser(prog="sweep.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", help="results file (JSON lines), appended to")
    for name, option, _ in AXES:
        kind = int if name == "cells" else float
        parser.add_argument("--" + name, type=kind, nargs="+", help="values of impact.py %s (default: its default)" % option)
    parser.add_argument("--seeds", type=seeds_of, default=[0], help="seeds, e.g. 0-9 (default 0)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel local runs (default: the number of cores)")
    where.add_argument("--scheduler", help="run on Dask instead: tcp://HOST:PORT of a scheduler, or local:N (see docs/campaigns.md)")
    parser.add_argument("--task-timeout", type=float, help="seconds after which a run is killed and counted failed (default: none)")
    parser.add_argument("--dry-run", action="store_true", help="list the runs still to do and stop")
    # options after "--" go to every impact.py run (split here: argparse mixes them with the positionals)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    args = parser.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    args.extra = extra
    if args.jobs < 1:
        parser.error("--jobs %d is invalid: must be >= 1" % args.jobs)
    if args.task_timeout is not None and not args.task_timeout > 0:
        parser.error("--task-timeout %g is invalid: must be > 0 seconds" % args.task_timeout)
    reason = cannot_write(args.results)
    if reason:
        parser.error("results file %s: cannot write there (%s)" % (args.results, reason))
    axes = [(name, getattr(args, name) or [None]) for name, _, _ in AXES]
    grid = [dict(zip([a for a, _ in axes], values)) for values in itertools.product(*[v for _, v in axes])]
    results.drop_partial_line(args.results, "sweep")
    done = set(results.read_runs(args.results, lambda r: r["run_key"], "sweep"))
    todo = [(p, s) for p in grid for s in args.seeds if run_key(p, s, args.extra) not in done]
    total = len(grid) * len(args.seeds)
    sys.stderr.write("sweep: %d runs in the grid, %d already in %s, %d to do\n" % (total, total - len(todo), args.results, len(todo)))
    if args.dry_run:
        for p, s in todo:
            print(json.dumps({"grid": p, "seed": s}))
        return 0
    backend = runner.backend_for(args.scheduler, args.jobs)
    progress = runner.Progress("sweep", total, done=total - len(todo), every=1)
    failures = 0
    try:
        tasks = [((p, s), options_of(p, s, args.extra)) for p, s in todo]
        for (p, s), outcome, attempt, final in runner.run_tasks(tasks, backend, args.task_timeout):
            if not outcome["ok"]:
                failures += final
                point = {a: v for a, v in p.items() if v is not None}
                progress.note("sweep: %s, seed %d failed (attempt %d%s): %s%s" % (point, s, attempt, "" if final else ", will retry",
                                                                               outcome["error"], "\n" + outcome["stderr_tail"] if final else ""))
            else:
                result = outcome["result"]
                result["run_key"] = run_key(p, s, args.extra)
                result["grid"] = p
                results.append_run(args.results, result)  # the only writer: this thread
            if final:
                progress.update(outcome["ok"])
    except KeyboardInterrupt:
        sys.stderr.write("sweep: interrupted; finished runs are in %s, run the same command to resume\n" % args.results)
        raise
    finally:
        backend.close()
        progress.finish()
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
