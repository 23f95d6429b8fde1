#!/usr/bin/python3
"""Solver variants compared on the same hard steps of real impacts, replayed without YADE.

    scripts/bench_hard_steps.py [--out DIR] [--cases "seed=0" "seed=1" "velocity=10"] [--end-time 2e-5]
                                [--above 300] [--configs "" "compressionPasses=1" "anderson=0"]

Each case is an impact (impact.py options as key=value, from the defaults) run until --end-time after contact with
its steps above --above NLGS sweeps written as posed into DIR/<case>/ (impact.py --dump; skipped when that folder
already holds them); then build/bcm_solve_problem solves every written step under each configuration (its
key=value overrides; "" is the step's own settings) and the sweeps, capped steps and solve times are added up per
case, with the ratios to the first configuration. Whole impacts cannot compare solver variants below ~30 %: a change
at round-off sends them on another path (docs/benchmarks.md); the same problems can.
"""
import argparse
import glob
import json
import os
import subprocess
import sys

REPO = os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0])))
TOOL = os.path.join(os.environ.get("BCM_BUILD_DIR", os.path.join(REPO, "build")), "bcm_solve_problem")


def case_folder(out, case):
    return os.path.join(out, case.replace(" ", "_").replace("=", "") or "default")


def write_steps(out, case, end_time, above):
    folder = case_folder(out, case)
    if glob.glob(os.path.join(folder, "step.*")):
        return folder
    options = []
    for item in case.split():
        key, _, value = item.partition("=")
        options += ["--" + key.replace("_", "-"), value]
    command = [os.path.join(REPO, "scripts", "yade-bcm"), "-n", "-x", os.path.join(REPO, "scripts", "impact.py")] + options + [
        "--end-time", repr(end_time), "--dump", folder, "--dump-above", str(above), "--out", folder + ".json"]
    sys.stderr.write("bench_hard_steps: %s\n" % " ".join(command))
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit("bench_hard_steps: the impact %r failed:\n%s" % (case, done.stderr[-2000:]))
    return folder


def replay(folder, config):
    total = {"problems": 0, "sweeps": 0, "capped": 0, "seconds": 0.0}
    for path in sorted(glob.glob(os.path.join(folder, "step.*")), key=lambda p: int(p.rsplit(".", 1)[1])):
        done = subprocess.run([TOOL, path] + config.split(), capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit("bench_hard_steps: %s %s: %s" % (path, config, done.stderr.strip()))
        r = json.loads(done.stdout)
        total["problems"] += 1
        total["sweeps"] += r["sweeps"]
        total["capped"] += not r["converged"]
        total["seconds"] += r["seconds"]
    return total


def main(argv):
    parser = argparse.ArgumentParser(prog="bench_hard_steps.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="hard_steps", help="folder of the written steps (default %(default)s)")
    parser.add_argument("--cases", nargs="+", default=["seed=0", "seed=1", "velocity=10"], help="impacts, as impact.py key=value options")
    parser.add_argument("--end-time", type=float, default=2e-5, help="each impact runs this long after contact [s] (default %(default)s)")
    parser.add_argument("--above", type=int, default=300, help="steps above this many sweeps are written (default %(default)s)")
    parser.add_argument("--configs", nargs="+", default=["", "compressionPasses=1"],
                        help="bcm_solve_problem overrides per configuration; the first is the reference of the ratios")
    args = parser.parse_args(argv)
    if not args.end_time > 0 or args.above < 0:
        parser.error("--end-time must be > 0 and --above >= 0")
    if not os.access(TOOL, os.X_OK):
        sys.exit("bench_hard_steps: %s not found: build the plug-in first (scripts/setup)" % TOOL)
    os.makedirs(args.out, exist_ok=True)
    print("%-24s %-22s %8s %9s %7s %9s   against the first: time, sweeps" % ("case", "config", "problems", "sweeps", "capped", "seconds"))
    for case in args.cases:
        folder = write_steps(args.out, case, args.end_time, args.above)
        first = None
        for config in args.configs:
            t = replay(folder, config)
            first = first or t
            print("%-24s %-22s %8d %9d %7d %9.2f   %.2f, %.2f" % (case, config or "(the step's own)", t["problems"], t["sweeps"], t["capped"], t["seconds"],
                                                              t["seconds"] / max(first["seconds"], 1e-12), t["sweeps"] / max(first["sweeps"], 1)))
            sys.stdout.flush()


if __name__ == "__main__":
    main(sys.argv[1:])
