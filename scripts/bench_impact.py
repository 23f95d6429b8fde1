"""Benchmark of the main job: the default impact in several configurations of the solver (the defaults
against the extrapolated warm start, domains and threads, or Newton), in the same run; where the time goes.

    scripts/yade-bcm -n -x scripts/bench_impact.py [impact settings as key=value, e.g. cells=200] [--repeats 3] [--range]
                                                   [--configs new extrapolated domains4 threads2 newton rigid20us ...]
                                                   [--seeds 0 1 2] [--velocities 6 10] [--tight data/tight_impacts.jsonl]
(the settings first, or after "--": the lists of --configs, --seeds and --velocities would take them in)

For each configuration: the median wall time over the repeats, steps, iterations (Newton) or sweeps (NLGS) per
step, unconverged steps, the cost per point evaluation, the split between particle building, detection
(collider + InteractionLoop), the solver engine and Python; then the ratio of wall times and the
results side by side.  --range adds the slow end of the paper's range with the first configuration: 100 cells at
1, 2 and 4 m/s, seeds 0-2 (one run each), with wall times and unconverged steps.  With --seeds and/or --velocities, instead: every configuration once on every
(velocity, seed) case, a table of cost and results per case with each configuration's differences from the
first one, and the totals (a speed-against-error comparison over cases); --tight data/tight_impacts.jsonl adds each
run's errors against the tight runs of its case (whole impacts at tol 1e-6 or tighter, 20,000 sweeps or more, by
different iterations): against the first one, and outside the range they span (0 inside it: two tight runs of one
impact can differ by more than a criterion, which then cannot tell them apart), their means, and on how many cases
issue 12's criterion holds (D_w within 1 %, e_k2 within 3 %, N_f within 1).
Timings are ratios and per-point costs on this machine, never pass/fail.
"""
import argparse
import statistics
import sys

from bcm.impact import ImpactSettings, run
from bcmpost.regression import CRITERION, errors_against, load_reference, meets_criterion, percent_off, tight_references_of

#: what is compared: name -> (ImpactSettings overrides, description)
CONFIGS = {
    "new": ({}, "the defaults (run with yade -j2: 4 domains on 2 threads, else 1 domain)"),
    "untightened": ({"impact_tol": 1e-4, "domains": 1, "threads": 1},
                    "the defaults until 2026-12-25: every step to tol 1e-4, one domain, one thread"),
    "threads1": ({"threads": 1}, "the defaults on one thread (one domain), as a campaign runs each impact"),
    "extrapolated": ({"warm_start_order": 2}, "warm start extrapolated from the last two steps on intact points"),
    "domains4": ({"domains": 4, "threads": 1}, "the defaults with 4 domains (slabs: even ones side by side, then odd ones), on 1 thread"),
    "threads2": ({"domains": 4, "threads": 2}, "the defaults with 4 domains, on 2 threads (the same results as on 1)"),
    "newton": ({"solver": "newton"}, "the defaults with the proximal Newton solver"),
    "rigid10us": ({"rigid_after": 1e-5}, "fragments whose cells saw no failure for 10 us move as rigid bodies"),
    "rigid20us": ({"rigid_after": 2e-5}, "the same after 20 us"),
    "rigid40us": ({"rigid_after": 4e-5}, "the same after 40 us"),
    "rigid100us": ({"rigid_after": 1e-4}, "the same after 100 us (the measured choice for slow impacts); a fast-closing contact restarts the count"),
    "window170us": ({"window": 1.7e-4}, "the end criterion's window 170 us at every speed (the main job's D/v) instead of D/v, the end guard looking as far ahead"),
    "rho10000": ({"newton_rho": 1e4}, "Newton's proximal step newton_rho = 10^4 instead of 1000, its test at NLGS's scale (until 2026-12-25 10^4 was tested at its own step)"),
    "rho2000": ({"newton_rho": 2e3}, "Newton's proximal step newton_rho = 2000 instead of 1000"),
    "rho500": ({"newton_rho": 500}, "Newton's proximal step newton_rho = 500 instead of 1000"),
    "lenienttest": ({"newton_rho": 2e3, "newton_test_rho": 2e3}, "Newton's proximal step 2000 and its acceptance test at that step, not at NLGS's (the rule until 2026-12-25)"),
    "tol1e-3": ({"tol": 1e-3}, "solver tolerance 1e-3 instead of 1e-4"),
    "tol1e-5": ({"tol": 1e-5}, "solver tolerance 1e-5 instead of 1e-4"),
    "impact10": ({"impact_tol": 1e-6, "impact_steps": 10}, "the impact's first 10 steps solved to tol 1e-6"),
    "impact20": ({"impact_tol": 1e-6, "impact_steps": 20}, "the impact's first 20 steps solved to tol 1e-6"),
    "impact10e5": ({"impact_tol": 1e-5, "impact_steps": 10}, "the impact's first 10 steps solved to tol 1e-5"),
    "impact10t3": ({"impact_tol": 3e-6, "impact_steps": 10}, "the impact's first 10 steps solved to tol 3e-6"),
    "impact20t3": ({"impact_tol": 3e-6, "impact_steps": 20}, "the impact's first 20 steps solved to tol 3e-6"),
    "impact10t3threads2": ({"impact_tol": 3e-6, "impact_steps": 10, "domains": 4, "threads": 2},
                           "the impact's first 10 steps solved to tol 3e-6 on one domain, the others on 4 domains and 2 threads"),
    "impact20t3threads2": ({"impact_tol": 3e-6, "impact_steps": 20, "domains": 4, "threads": 2},
                           "the impact's first 20 steps solved to tol 3e-6 on one domain, the others on 4 domains and 2 threads"),
    "slabsalways": ({"slabs_share": 0.0}, "the defaults with every step in slabs when on 4 domains, whatever its parts (the rule before 2026-12-25, evening)"),
    "steps10": ({"impact_steps": 10}, "the defaults with the impact's first 10 steps solved to 3e-6"),
    "steps15": ({"impact_steps": 15}, "the defaults with the impact's first 15 steps solved to 3e-6"),
    "steps20": ({"impact_steps": 20}, "the defaults with the impact's first 20 steps solved to 3e-6"),
    "guardall": ({"guard_energy": 0.0}, "every fragment's predicted contacts hold the end, however slow (the rule until 2026-12-25)"),
    "noflightend": ({"flight_end": False}, "no end in free flight: only the quiet window ends a run (the rule until 2026-12-25)"),
    "noguard": ({"end_guard": False}, "a quiet end without predicting the fragments' motion over the next window (the default until 2026-12-24)"),
    "rigid100us_onestep": ({"rigid_after": 1e-4, "rigid_wake_restarts": False},
                           "rigid fragments after 100 us, a fast-closing contact freeing them for its step only (the rule before 2026-12-24)"),
    "plastic": ({"law": "plastic"}, "the plastic reading of the law: an opening or slip is kept as an inelastic displacement, its work dissipated"),
    "plastic5000": ({"law": "plastic", "max_sweeps": 5000}, "the plastic reading, NLGS allowed 5000 sweeps per step instead of 3000"),
    "plasticfree": ({"law": "plastic", "rigid_intact": False}, "the plastic reading, every cell on its own"),
    "whole": ({"independent_parts": False}, "each step's problem solved as one, its independent parts (fragments no longer touching) together (the rule until 2026-12-25)"),
    "free": ({"rigid_intact": False}, "every cell on its own: no intact fragment solved as a checked rigid body"),
    "residual": ({"convergence": "residual"}, "NLGS stopped by the laws' natural residual instead of the sweep's corrections"),
    "velocity": ({"convergence": "velocity"}, "NLGS stopped by its sweep's corrections only, not also by the laws' residual (the default until 2026-12-18)"),
    "compression": ({"compression_passes": 1}, "NLGS with one more pass over the points carrying compression after each sweep"),
    "restart1": ({"anderson_restart": 1.0}, "Anderson's memory restarted at every rise of the measure (the rule before 2026-12-18)"),
    "morning": ({"velocity_floor": lambda v: 0.02 * v, "anderson_restart": 1.0},
                "the defaults of the morning of 2026-12-18: velocity floor 0.02 v, Anderson restarted at every rise"),
    "flight2": ({"flight_steps": 2}, "a step after one in which nothing touched and nothing failed is 2 dt long (FlightTimeStepper)"),
    "flight5": ({"flight_steps": 5}, "the same, 5 dt"),
    "flight10": ({"flight_steps": 10}, "the same, 10 dt"),
    "flight20": ({"flight_steps": 20}, "the same, 20 dt"),
    "flight10any": ({"flight_steps": 10, "flight_sweeps": 10**9}, "10 dt, and a long step however many sweeps it takes does not end the flight"),
    "flight10s50": ({"flight_steps": 10, "flight_sweeps": 50}, "10 dt, a long step above 50 sweeps ends the flight"),
    "flight10s200": ({"flight_steps": 10, "flight_sweeps": 200}, "10 dt, a long step above 200 sweeps ends the flight"),
    "nlgsonly": ({"newton_after": 0}, "NLGS alone: no step handed to Newton (the default until 2026-12-22)"),
    "newtonit100": ({"max_iterations": 100}, "Newton, when NLGS hands it a step, allowed 100 iterations instead of 30"),
    "newton300": ({"newton_after": 300}, "a step still unsolved after 300 NLGS sweeps goes to Newton from NLGS's iterate (default: 1000)"),
    "delassus1": ({"delassus_every": 1}, "every point's Delassus block computed every step (the default until 2026-12-22; default: intact interfaces keep theirs 100 steps)"),
    "flighttol3": ({"flight_tol": 1e-3}, "steps in which nothing touches solved to tol 1e-3 (MoreauJeanSolver.flightTolerance)"),
    "flighttol2": ({"flight_tol": 1e-2}, "the same, 1e-2"),
    "nofloor": ({"velocity_floor": 0.0}, "no velocity floor in the convergence measures: every step solved to tol times its own "
                "free relative velocities (the default until 2026-12-18)"),
}

parser = argparse.ArgumentParser(prog="bench_impact.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--configs", nargs="+", default=["new", "extrapolated"], choices=sorted(CONFIGS),
                    help="configurations to compare, the first one is the reference of the ratios (default: new extrapolated): "
                    + "; ".join("%s = %s" % (k, v[1]) for k, v in sorted(CONFIGS.items())))
parser.add_argument("--repeats", type=int, default=3, help="runs of the same impact per configuration (default 3)")
parser.add_argument("--range", action="store_true", help="also 1, 2, 4 m/s x seeds 0-2 with the first configuration")
parser.add_argument("--seeds", type=int, nargs="+", help="cases: these seeds (with --velocities, or the default velocity)")
parser.add_argument("--velocities", type=float, nargs="+", help="cases: these impact velocities [m/s] (with --seeds, or the default seed)")
parser.add_argument("--tight", metavar="FILE", help="with --seeds/--velocities: also each run's errors against the tight runs "
                    "of its case in FILE (JSON lines of impact.py results, e.g. data/tight_impacts.jsonl): against the first, and outside "
                    "the range of them all; their means per configuration and the cases meeting issue 12's criterion")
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


def settings_for(config, **extra):
    """The impact of a configuration: its overrides, then the command line's, then `extra`; a configuration's value
    may be a function of the impact velocity (a floor in units of it)."""
    fields = dict(CONFIGS[config][0], **dict(overrides, **extra))
    velocity = fields.get("velocity", ImpactSettings().velocity)
    return ImpactSettings(**{k: v(velocity) if callable(v) else v for k, v in fields.items()})


def median_run(config, repeats, **extra):
    runs = []
    for k in range(repeats):
        r = run(settings_for(config, **extra), progress=None)
        runs.append(r)
        sys.stderr.write("%s run %d/%d: %.1f s, %d steps\n" % (config, k + 1, repeats, r["wall_time_s"], r["steps"]))
    r = sorted(runs, key=lambda x: x["wall_time_s"])[len(runs) // 2]
    r["repeat_times"] = [x["wall_time_s"] for x in runs]
    r["identical"] = len({(x["D_w"], x["W_k_plus"], x["steps"]) for x in runs}) == 1
    return r


def tight_references(path):
    """The tight references of a JSON-lines file, or an error naming it."""
    try:
        return load_reference(path)
    except (OSError, ValueError) as e:
        parser.error("--tight %s: cannot be read as JSON lines of impact results (%s)" % (path, e))


def case_table():
    """Every configuration once per case; differences from the first configuration on the same case."""
    seeds = args.seeds or [overrides.get("seed", ImpactSettings().seed)]
    velocities = args.velocities or [overrides.get("velocity", ImpactSettings().velocity)]
    total = {c: [0.0, 0, 0] for c in args.configs}  # wall time, sweeps, unconverged steps
    references = tight_references(args.tight) if args.tight else None
    errors = {c: [] for c in args.configs}  # errors_against each run's tight runs
    print("%5s %4s %-14s %8s %6s %9s %6s %7s %7s %7s %4s   %s" % ("v", "seed", "config", "wall s", "steps", "sweeps/st", "unconv",
                                                            "D_w", "eta", "e_k2", "N_f", "against %s: D_w, eta, e_k2, N_f" % args.configs[0]))
    for v in velocities:
        for seed in seeds:
            first = None
            for config in args.configs:
                r = run(settings_for(config, velocity=v, seed=seed), progress=None)
                first = first or r
                total[config][0] += r["wall_time_s"]
                total[config][1] += r["sweeps_total"]
                total[config][2] += r["unconverged_steps"]
                rel = lambda key: percent_off(r[key], first[key])
                print("%5g %4d %-14s %8.1f %6d %9.1f %6d %7.4f %7.4f %7.4f %4d   %+.2f %%, %+.2f %%, %+.2f %%, %+d"
                      % (v, seed, config, r["wall_time_s"], r["steps"], r["sweeps_total"] / r["steps"], r["unconverged_steps"],
                         r["D_w"], r["eta"], r["e_k2"], r["N_f"], rel("D_w"), rel("eta"), rel("e_k2"), r["N_f"] - first["N_f"]))
                tights = tight_references_of(r, references) if references else []
                if tights:
                    if config == args.configs[0] and len(tights) > 1:
                        span = {key: (min(t[key] for t in tights), max(t[key] for t in tights)) for key in ("D_w", "e_k2", "N_f")}
                        print("%5s %4s %-14s its %d tight runs span D_w %.4f-%.4f, e_k2 %.4f-%.4f (%.2f %%), N_f %d-%d"
                              % (("", "", "", len(tights)) + span["D_w"] + span["e_k2"] + (percent_off(span["e_k2"][1], span["e_k2"][0]),)
                                 + span["N_f"]))
                    e = errors_against(r, tights)
                    errors[config].append(e)
                    vs_first, vs_range = e["first"], e["range"]
                    print("%5s %4s %-14s against the tight reference (tol %g, %d steps): D_w %+.2f %%, e_k2 %+.2f %%, N_f %+d%s"
                          % ("", "", "", tights[0]["tol"], tights[0]["steps"], vs_first["D_w"], vs_first["e_k2"], vs_first["N_f"],
                             "" if len(tights) < 2 else "; outside its tight runs' range: D_w %+.2f %%, e_k2 %+.2f %%, N_f %+d"
                             % (vs_range["D_w"], vs_range["e_k2"], vs_range["N_f"])))
                elif references is not None and config == args.configs[0]:
                    print("%5s %4s %-14s (no tight reference of this impact in %s)" % ("", "", "", args.tight))
                sys.stdout.flush()
    base = total[args.configs[0]]
    for config, (wall, sweeps, unconverged) in total.items():
        print("total %-14s %8.1f s (%.2f of %s), %d sweeps (%.2f), %d unconverged steps"
              % (config, wall, wall / base[0], args.configs[0], sweeps, sweeps / max(base[1], 1), unconverged))
        for against, label in (("first", "the first tight run of each case"), ("range", "the range of each case's tight runs")):
            e = [x[against] for x in errors[config]]
            if not e:
                continue
            mean = lambda key: statistics.mean(abs(x[key]) for x in e)
            worst = lambda key: max(abs(x[key]) for x in e)
            print("      %-14s against %s (%d cases): mean |error| D_w %.2f %%, e_k2 %.2f %%, N_f %.1f; worst %.2f %%, %.2f %%, %d;"
                  " D_w within %g %%, e_k2 within %g %%, N_f within %d on %d of %d"
                  % ("", label, len(e), mean("D_w"), mean("e_k2"), mean("N_f"), worst("D_w"), worst("e_k2"), worst("N_f"),
                     CRITERION["D_w"], CRITERION["e_k2"], CRITERION["N_f"], sum(meets_criterion(x) for x in e), len(e)))


if args.seeds or args.velocities:
    case_table()
    sys.exit(0)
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
    # NLGS's own cost per point update, Newton's solves (solver newton, or steps handed over) and evaluations apart
    newton_s, newton_updates = r.get("time_newton_s", 0.0), r.get("newton_updates_total", 0)
    nlgs_updates = r["point_updates_total"] - newton_updates
    if solver == "newton":
        print("  cost per point       %.0f ns per Newton point evaluation (Newton %.2f s of the solver proper %.2f s)"
              % (1e9 * newton_s / max(newton_updates, 1), newton_s, r["time_solve_proper_s"]))
    else:
        print("  cost per point       %.0f ns per NLGS point update (NLGS %.2f s of the solver proper %.2f s; Newton %.2f s)"
              % (1e9 * (r["time_solve_proper_s"] - newton_s) / max(nlgs_updates, 1), r["time_solve_proper_s"] - newton_s,
                 r["time_solve_proper_s"], newton_s))
    rest = r["time_solver_s"] - r["time_solve_proper_s"] - r["time_setup_s"] - r["time_laws_s"]
    for name, seconds in (("building", r["time_build_s"]), ("detection", r["time_detection_s"]), ("solver", r["time_solver_s"]),
                          ("  posing the points", r["time_setup_s"]), ("  NLGS / Newton", r["time_solve_proper_s"]),
                          ("  laws, energies", r["time_laws_s"]), ("  the rest", rest), ("python", r["time_python_s"])):
        print("  %-20s %6.2f s  %5.1f %%   %.3f ms/step" % (name, seconds, 100 * seconds / wall, 1e3 * seconds / steps))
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
            r = run(settings_for(args.configs[0], velocity=v, seed=seed), progress=None)
            print("  %6.1f %5d %8.2f %7d %10.1f %8d %8.4f %6d" % (v, seed, r["wall_time_s"], r["steps"], r["sweeps_total"] / r["steps"],
                                                                   r["unconverged_steps"], r["D_w"], r["N_f"]))
            sys.stdout.flush()
