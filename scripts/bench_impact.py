"""Benchmark of the main job: the default impact in several configurations of the solver (the defaults
against the extrapolated warm start, domains and threads, or Newton), in the same run; where the time goes.

    scripts/yade-bcm -n -x scripts/bench_impact.py [--configs new extrapolated domains2 threads2 newton] [--repeats 3] [--range]
                                                   [impact settings as key=value, e.g. cells=200]

For each configuration: the median wall time over the repeats, steps, iterations (Newton) or sweeps (NLGS) per
step, unconverged steps, the cost per point evaluation, the split between particle building, detection
(collider + InteractionLoop), the solver engine and Python; then the ratio of wall times and the
results side by side.  --range adds the slow end of the paper's range with the first configuration: 100 cells at
1, 2 and 4 m/s, seeds 0-2 (one run each), with wall times and unconverged steps.  Timings are ratios and
per-point costs on this machine, never pass/fail.
"""
import argparse
import statistics
import sys

from bcm.impact import ImpactSettings, run

#: what is compared: name -> (ImpactSettings overrides, description)
CONFIGS = {
    "new": ({}, "the defaults"),
    "extrapolated": ({"warm_start_order": 2}, "warm start extrapolated from the last two steps on intact points"),
    "domains2": ({"domains": 2, "threads": 1}, "the defaults with 2 domains, on 1 thread"),
    "threads2": ({"domains": 2, "threads": 2}, "the defaults with 2 domains, on 2 threads (the same results)"),
    "newton": ({"solver": "newton"}, "the defaults with the proximal Newton solver"),
}

parser = argparse.ArgumentParser(prog="bench_impact.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--configs", nargs="+", default=["new", "extrapolated"], choices=sorted(CONFIGS),
                    help="configurations to compare, the first one is the reference of the ratios (default: new extrapolated): "
                    + "; ".join("%s = %s" % (k, v[1]) for k, v in sorted(CONFIGS.items())))
parser.add_argument("--repeats", type=int, default=3, help="runs of the same impact per configuration (default 3)")
parser.add_argument("--range", action="store_true", help="also 1, 2, 4 m/s x seeds 0-2 with the first configuration")
parser.add_argument("settings", nargs="*", help="ImpactSettings overrides, key=value")
args = parser.parse_args(sys.argv[1:])
if args.repeats < 1:
    parser.error("--repeats %d is invalid: must be >= 1" % args.repeats)
overrides = {}
for item in args.settings:
    key, _, value = item.partition("=")
    if key not in ImpactSettings.__dataclass_fields__:
        parser.error("%s: unknown setting (valid: %s)" % (key, ", ".join(ImpactSettings.__dataclass_fields__)))
    default = getattr(ImpactSettings(), key)
    overrides[key] = value if isinstance(default, str) else type(default or 0.0)(value)


def median_run(config, repeats, **extra):
    runs = []
    for k in range(repeats):
        r = run(ImpactSettings(**dict(CONFIGS[config][0], **dict(overrides, **extra))), progress=None)
        runs.append(r)
        sys.stderr.write("%s run %d/%d: %.1f s, %d steps\n" % (config, k + 1, repeats, r["wall_time_s"], r["steps"]))
    r = sorted(runs, key=lambda x: x["wall_time_s"])[len(runs) // 2]
    r["repeat_times"] = [x["wall_time_s"] for x in runs]
    r["identical"] = len({(x["D_w"], x["W_k_plus"], x["steps"]) for x in runs}) == 1
    return r


results = {c: median_run(c, args.repeats) for c in args.configs}
first = results[args.configs[0]]
print("impact: v = %g m/s, %d cells, seed %d, dt = %.3g s, tol = %g (%s)"
      % (first["velocity"], first["N_cells"], first["seed"], first["dt"], first["tol"],
         ", ".join("%s=%s" % kv for kv in overrides.items()) or "defaults"))
for config, r in results.items():
    wall, steps, solver = r["wall_time_s"], r["steps"], r["solver"]
    print("%s (%s):" % (config, CONFIGS[config][1]))
    print("  steps                %d (%.3g s simulated, end: %s), %d steps unconverged"
          % (steps, r["simulated_time"], r["end_criterion"], r["unconverged_steps"]))
    if solver == "newton":
        print("  Newton               %.1f iterations/step, %.2f factorisations/step, %.1f CG iterations/step; "
              "%d steps (%.0f %%) given to NLGS, %.1f NLGS sweeps/step on average"
              % (r["newton_iterations_total"] / steps, r["factorizations_total"] / steps, r["cg_iterations_total"] / steps,
                 r["newton_fallback_steps"], 100 * r["newton_fallback_steps"] / steps, r["sweeps_total"] / steps))
    else:
        print("  NLGS                 %.1f sweeps/step" % (r["sweeps_total"] / steps))
    print("  cost per point       %.0f ns per point %s (solver proper %.2f s)"
          % (1e9 * r["time_solve_proper_s"] / max(r["point_updates_total"], 1), "evaluation" if solver == "newton" else "update",
             r["time_solve_proper_s"]))
    for name, key in (("building", "time_build_s"), ("detection", "time_detection_s"), ("solver", "time_solver_s"), ("python", "time_python_s")):
        print("  %-20s %6.2f s  %5.1f %%   %.3f ms/step" % (name, r[key], 100 * r[key] / wall, 1e3 * r[key] / steps))
    print("  results              D_w = %.4f, eta = %.4f, N_f = %d, e_k2 = %.4f, closure %.1e (identical over repeats: %s)"
          % (r["D_w"], r["eta"], r["N_f"], r["e_k2"], r["energy_closure_error"], r["identical"]))
a = first
for name in args.configs[1:]:
    b = results[name]
    print("wall time of %s / %s: %.2f; steps %d vs %d; %s against it: D_w %+.2f %%, eta %+.2f %%, e_k2 %+.2f %%, N_f %d vs %d"
          % (name, args.configs[0], b["wall_time_s"] / a["wall_time_s"], b["steps"], a["steps"], args.configs[0],
             100 * (a["D_w"] / b["D_w"] - 1), 100 * (a["eta"] / b["eta"] - 1), 100 * (a["e_k2"] / b["e_k2"] - 1), a["N_f"], b["N_f"]))
campaign = 650
print("paper campaign: ~%d impacts ~ %.1f h on 2 cores at the %s cost per impact"
      % (campaign, campaign * first["wall_time_s"] / 2 / 3600, args.configs[0]))
if args.range:
    print("slow end of the paper's range (%s, one run each):" % args.configs[0])
    print("  %6s %5s %8s %7s %10s %8s %8s %6s" % ("v", "seed", "wall s", "steps", "it/step", "unconv", "D_w", "N_f"))
    for v in (1.0, 2.0, 4.0):
        for seed in (0, 1, 2):
            r = run(ImpactSettings(**dict(CONFIGS[args.configs[0]][0], **dict(overrides, velocity=v, seed=seed))), progress=None)
            print("  %6.1f %5d %8.2f %7d %10.1f %8d %8.4f %6d" % (v, seed, r["wall_time_s"], r["steps"], r["sweeps_total"] / r["steps"],
                                                                   r["unconverged_steps"], r["D_w"], r["N_f"]))
            sys.stdout.flush()
