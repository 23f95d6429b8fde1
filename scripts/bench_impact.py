"""Benchmark of the main job: the default impact, repeated; median wall time and where it goes.

    scripts/yade-bcm -n -x scripts/bench_impact.py [--repeats 5] [impact options as key=value, e.g. cells=200]

Reports the median wall time, steps and sweeps, the split between particle building, detection
(collider + InteractionLoop), the solver engine (NLGS and its set-up) and Python (the driver's loop),
and the cost of the paper's figure campaign estimated from it.
"""
import argparse
import statistics
import sys

from bcm.impact import ImpactSettings, run

parser = argparse.ArgumentParser(prog="bench_impact.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--repeats", type=int, default=5, help="runs of the same impact (default 5)")
parser.add_argument("settings", nargs="*", help="ImpactSettings overrides, key=value")
args = parser.parse_args(sys.argv[1:])
if args.repeats < 1:
    parser.error("--repeats %d is invalid: must be >= 1" % args.repeats)
overrides = {}
for item in args.settings:
    key, _, value = item.partition("=")
    if key not in ImpactSettings.__dataclass_fields__:
        parser.error("%s: unknown setting (valid: %s)" % (key, ", ".join(ImpactSettings.__dataclass_fields__)))
    overrides[key] = type(getattr(ImpactSettings(), key) or 0.0)(value) if key != "shape" else value
settings = ImpactSettings(**overrides)

runs = []
for k in range(args.repeats):
    r = run(settings, progress=None)
    runs.append(r)
    sys.stderr.write("run %d/%d: %.1f s, %d steps\n" % (k + 1, args.repeats, r["wall_time_s"], r["steps"]))
r = sorted(runs, key=lambda x: x["wall_time_s"])[len(runs) // 2]
wall = r["wall_time_s"]
print("impact: v = %g m/s, %d cells, seed %d, dt = %.3g s, tol = %g (%s)" % (r["velocity"], r["N_cells"], r["seed"], r["dt"], r["tol"],
                                                                          ", ".join("%s=%s" % kv for kv in overrides.items()) or "defaults"))
print("  wall time            median %.2f s of %d (min %.2f, max %.2f)" % (wall, len(runs), min(x["wall_time_s"] for x in runs),
                                                                         max(x["wall_time_s"] for x in runs)))
print("  steps                %d (%.3g s simulated, end: %s), %.1f sweeps/step, %d steps unconverged"
      % (r["steps"], r["simulated_time"], r["end_criterion"], r["sweeps_total"] / r["steps"], r["unconverged_steps"]))
for name, key in (("building", "time_build_s"), ("detection", "time_detection_s"), ("solver", "time_solver_s"), ("python", "time_python_s")):
    print("  %-20s %6.2f s  %5.1f %%   %.3f ms/step" % (name, r[key], 100 * r[key] / wall, 1e3 * r[key] / r["steps"]))
print("  results              D_w = %.4f, N_f = %d, e_k2 = %.4f, closure %.1e (identical over repeats: %s)"
      % (r["D_w"], r["N_f"], r["e_k2"], r["energy_closure_error"], len({(x["D_w"], x["W_k_plus"], x["steps"]) for x in runs}) == 1))
campaign = 650
print("  paper campaign       ~%d impacts (10 seeds each: 6 cell counts, 3 G_f x 8 speeds, 6 C_n, 3 psi x 8 speeds, 5 mu)"
      " ~ %.1f h on 2 cores at this cost per impact" % (campaign, campaign * wall / 2 / 3600))
