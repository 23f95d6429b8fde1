#!/usr/bin/python3
"""Speed against error for every solver knob, and the time step's (collision duration's) influence.

    scripts/speed_vs_error.py [--out DIR] [--seeds 0 1] [--hard-cells 100] [--hard-velocity 10] [--jobs 2]

For the default impact and a harder one (faster, optionally more cells), for each seed:
  * a reference with a tight NLGS tolerance and a high sweep limit;
  * numerical knobs at the default δt, one at a time from the defaults: the tolerance (sweep limit
    3000), the sweep limit (at a tolerance of 1e-6), warm start off, sweep order, relaxation, Anderson
    acceleration off, points per interface, the stopping rule (convergence: corrections only, residual only), a pass more over the points carrying compression,
    Newton after 300 sweeps instead of 1000, or never (newton_after 300, 0), Delassus blocks computed every step instead of
    kept 100 steps (delassus_every 1), the impact's first steps solved to tol 1e-4 as the others or to 1e-6 instead of
    3e-6 (impact_tol), or its first 20 steps instead of 10 (impact_steps); each run stops 60 µs after contact (END_TIME; interfaces
    stop failing at ~40 µs) and is compared with the reference at that instant on D_w, η, e_k², N_f,
    W_k⁺ and the largest penetration;
  * the end criterion's window (0.125 to 1 D/v, full runs), against the longest;
  * the time step over two decades around the default (model sensitivity, not an error: in rigid
    contact dynamics δt is the collision duration).
Runs are appended to DIR/runs.jsonl as they finish (resumable: the same command skips finished runs);
DIR gets work-precision plots per quantity (error vs wall time, Pareto front, defaults marked), the δt
plot against the normalised stress C_n s^T δt/(m v), and the tables pareto.csv / pareto.md /
knobs.csv / dt.csv, and recommendation.md (the cheapest settings within 1 % of the reference on D_w
and η, with energy closure ≤ 1e-9, failing the reference's interfaces to within 1 % of them).
"""
import argparse
import collections
import csv
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402

from bcmpost import results, runner  # noqa: E402
from bcmpost.quantities import collision_duration, failure_difference  # noqa: E402
from bcmpost.figures import plt  # noqa: E402

END_TIME = 6e-5  # every knob run is compared at this instant after contact (failures end at ~40 µs)
REFERENCE = ["--tol", "1e-6", "--max-sweeps", "3000"]
QUANTITIES = ("D_w", "eta", "e_k2", "N_f", "W_k_plus", "max_penetration")
#: knob, value, impact.py options (relative to the defaults)
KNOBS = (
    [("default", "-", [])]
    + [("tol", t, ["--tol", t, "--max-sweeps", "3000"]) for t in ("1e-2", "1e-3", "1e-4", "1e-5")]
    + [("max_sweeps", n, ["--tol", "1e-6", "--max-sweeps", n]) for n in ("30", "100", "300", "1000")]
    + [("warm_start", "off", ["--no-warm-start"]),
       ("sweep_order", "alternating", ["--sweep-order", "alternating"]), ("sweep_order", "random", ["--sweep-order", "random"]),
       ("relaxation", "0.8", ["--relaxation", "0.8"]), ("relaxation", "1.2", ["--relaxation", "1.2"]),
       ("anderson", "0", ["--anderson", "0"]), ("anderson_restart", "1", ["--anderson-restart", "1"]),
       ("anderson_restart", "1.1", ["--anderson-restart", "1.1"]), ("points_per_interface", "6", ["--points-per-interface", "6"]),
       ("convergence", "velocity", ["--convergence", "velocity"]), ("convergence", "residual", ["--convergence", "residual"]),
       ("compression_passes", "1", ["--compression-passes", "1"])]
    + [("newton_after", n, ["--newton-after", n]) for n in ("0", "300")]
    + [("delassus_every", "1", ["--delassus-every", "1"])]
    + [("impact_tol", t, ["--impact-tol", t]) for t in ("1e-4", "1e-6")]
    + [("impact_steps", "20", ["--impact-steps", "20"])]
)
VELOCITY_FLOORS = (0.0, 0.02, 0.05, 0.2)  # × the impact velocity (the default: impact.VELOCITY_FLOOR)
WINDOWS = (0.125, 0.25, 0.5, 1.0)   # × D/v, with the quiet end criterion; compared with the longest
DT_FACTORS = (0.1, 0.3, 3.0, 10.0)  # × the default δt (1 is the "default" run)


def relative_error(q, value, ref, W_k_minus):
    """Error of one output against the reference: N_f as an absolute count, W_k⁺ relative to W_k⁻ (it
    may be tiny), the others relative to the reference value (floored so that 0 stays finite)."""
    if q == "N_f":
        return abs(value - ref)
    if q == "W_k_plus":
        return abs(value - ref) / W_k_minus
    floor = {"D_w": 1e-3, "eta": 1e-4, "e_k2": 1e-3, "max_penetration": 1e-9}[q]
    return abs(value - ref) / max(abs(ref), floor)


def plan(args):
    cases = {"default": [], "hard": ["--velocity", repr(args.hard_velocity), "--cells", str(args.hard_cells)]}
    tasks = []
    for case, base in cases.items():
        v = args.hard_velocity if case == "hard" else 6.0
        for seed in args.seeds:
            common = base + ["--seed", str(seed)]
            fixed = common + ["--end-time", repr(END_TIME)]
            tasks.append(((case, seed, "reference", "-"), fixed + REFERENCE))
            for knob, value, options in KNOBS:
                tasks.append(((case, seed, knob, value), fixed + options))
            for fraction in VELOCITY_FLOORS:  # in m/s, so as a fraction of the case's velocity
                tasks.append(((case, seed, "velocity_floor", "%g v" % fraction), fixed + ["--velocity-floor", repr(fraction * v)]))
            for w in WINDOWS:
                tasks.append(((case, seed, "window", "%g" % w), common + ["--window", repr(w * 1e-3 / v)]))
            for f in DT_FACTORS:
                tasks.append(((case, seed, "dt", "%g" % f), fixed + ["--dt", repr(f * collision_duration(1e-3, 2500, 70e9))]))
    return tasks


def summarise(runs):
    """Per case and knob setting: mean wall time and mean errors over seeds."""
    rows = []
    groups = collections.OrderedDict()
    for tag, r in sorted(runs.items(), key=lambda kv: (kv[0][0], kv[0][2], kv[0][3], kv[0][1])):
        case, seed, knob, value = tag
        if knob in ("reference", "dt"):
            continue
        # the end criterion's window is judged against the longest window, the solver's knobs against the
        # tight reference at the same instant
        ref = runs.get((case, seed, "window", "1") if knob == "window" else (case, seed, "reference", "-"))
        if ref is None:
            continue
        errors = {q: relative_error(q, r[q], ref[q], ref["W_k_minus"]) for q in QUANTITIES}
        # D_w's error in interfaces: how many failed in one run and not in the other (runs before 2026-12-18 lack it)
        if "failed_interfaces" in r and "failed_interfaces" in ref:
            errors["interfaces"] = sum(len(d) for d in failure_difference(r, ref))
            errors["interfaces_fraction"] = errors["interfaces"] / max(1, len(ref["failed_interfaces"]))
        groups.setdefault((case, knob, value), []).append((r, errors))
    for (case, knob, value), members in groups.items():
        row = {"case": case, "knob": knob, "value": value, "seeds": len(members),
               "wall_s": np.mean([r["wall_time_s"] for r, _ in members]),
               "sweeps_per_step": np.mean([r["sweeps_total"] / r["steps"] for r, _ in members]),
               "unconverged_steps": np.mean([r["unconverged_steps"] for r, _ in members]),
               "closure": max(r["energy_closure_error"] for r, _ in members)}
        for q in QUANTITIES:
            row["err_" + q] = float(np.mean([e[q] for _, e in members]))
        differing = [e["interfaces"] for _, e in members if "interfaces" in e]
        row["interfaces_differing"] = float(np.mean(differing)) if len(differing) == len(members) else float("nan")
        # the same, as a fraction of the interfaces the reference failed
        row["interfaces_differing_fraction"] = (float(np.mean([e["interfaces_fraction"] for _, e in members]))
                                                if len(differing) == len(members) else float("nan"))
        rows.append(row)
    return rows


def pareto(rows, q):
    """Rows not beaten in both wall time and error on q."""
    front = []
    for r in sorted(rows, key=lambda r: (r["wall_s"], r["err_" + q])):
        if not front or r["err_" + q] < front[-1]["err_" + q]:
            front.append(r)
    return front


def write_csv(path, rows):
    if rows:
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)


def report(runs, out):
    rows = summarise(runs)
    write_csv(os.path.join(out, "knobs.csv"), rows)
    lines = ["# Pareto-optimal settings (mean over seeds; error vs the tight reference)", ""]
    pareto_rows = []
    for case in sorted({r["case"] for r in rows}):
        sel = [r for r in rows if r["case"] == case and r["knob"] != "window"]
        fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
        for ax, q in zip(axes.flat, QUANTITIES):
            for knob in sorted({r["knob"] for r in sel}):
                pts = [r for r in sel if r["knob"] == knob]
                ax.scatter([r["wall_s"] for r in pts], [max(r["err_" + q], 1e-12) for r in pts], label=knob, s=22,
                           marker="*" if knob == "default" else "o", zorder=3 if knob == "default" else 2)
                for r in pts:
                    ax.annotate(r["value"], (r["wall_s"], max(r["err_" + q], 1e-12)), fontsize=6)
            front = pareto(sel, q)
            ax.plot([r["wall_s"] for r in front], [max(r["err_" + q], 1e-12) for r in front], "k-", lw=0.8)
            ax.set_yscale("log")
            ax.set_xlabel("wall time per impact [s]")
            ax.set_ylabel("error on %s" % q + (" (count)" if q == "N_f" else " (relative)"))
            ax.grid(alpha=0.3)
            for r in front:
                pareto_rows.append({"case": r["case"], "quantity": q, "knob": r["knob"], "value": r["value"],
                                    "wall_s": r["wall_s"], "error": r["err_" + q]})
        axes.flat[0].legend(fontsize=7)
        fig.suptitle("Work-precision, %s impact (star: current defaults; line: Pareto front)" % case)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "work_precision_%s.png" % case), dpi=110)
        plt.close(fig)
    write_csv(os.path.join(out, "pareto.csv"), pareto_rows)
    lines += ["| case | quantity | knob | value | wall [s] | error |", "|---|---|---|---|---:|---:|"]
    for r in pareto_rows:
        lines.append("| %s | %s | %s | %s | %.1f | %.2g |" % (r["case"], r["quantity"], r["knob"], r["value"], r["wall_s"], r["error"]))
    with open(os.path.join(out, "pareto.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    recommend([r for r in rows if r["knob"] != "window"], out)
    window_report([r for r in rows if r["knob"] == "window"], out)
    interfaces_report(runs, out)
    dt_report(runs, out)


def interfaces_report(runs, out):
    """D_w's error interface by interface: per case and seed, the reference's damage and its marginal intact interfaces,
    then every setting's interfaces failed only there or only in the reference, each with its peak work fraction in
    the run where it stayed intact (when that run lists it as marginal, i.e. >= 0.95)."""
    lines = ["# D_w interface by interface (against the tight reference, at the same instant)", "",
             "An interface fails or does not: at this damage one interface is ~1-5 % of D_w. `only here` / `only in the "
             "reference`: how many interfaces failed in one run and not in the other, then those that came within 5 % of "
             "failing where they stayed intact, as index (peak work fraction max(G_n/G_fn, G_t/G_ft) there), and how many "
             "peaked below that.", "",
             "| case | seed | reference D_w | its marginal intact interfaces (index: peak) | setting | D_w | only here | only in the reference |",
             "|---|---:|---:|---|---|---:|---|---|"]

    def peaks(run):
        return {k: peak for k, peak in run.get("marginal_interfaces", [])}

    def described(indices, intact_in, shown=6):
        """The marginal ones first (they explain the difference), the others counted"""
        p = peaks(intact_in)
        marginal = sorted((k for k in indices if k in p), key=lambda k: -p[k])
        text = ["%d (%.3f)" % (k, p[k]) for k in marginal[:shown]]
        others = len(indices) - len(text)
        if others:
            text.append("%d %sbelow 0.95" % (others, "more " if len(marginal) > shown else ""))
        return "%d: %s" % (len(indices), ", ".join(text)) if indices else "-"

    for (case, seed, knob, value), ref in sorted(runs.items()):
        if knob != "reference" or "failed_interfaces" not in ref:
            continue
        marginal = ", ".join("%d: %.3f" % (k, peak) for k, peak in ref["marginal_interfaces"]) or "-"
        first = True
        for (c, sd, kn, val), r in sorted(runs.items()):
            if (c, sd) != (case, seed) or kn in ("reference", "window", "dt") or "failed_interfaces" not in r:
                continue
            here, there = failure_difference(r, ref)
            if not here and not there and kn != "default":
                continue
            lines.append("| %s | %s | %s | %s | %s %s | %.4f | %s | %s |"
                         % (case if first else "", seed if first else "", "%.4f" % ref["D_w"] if first else "",
                            marginal if first else "", kn, val, r["D_w"], described(here, ref), described(there, r)))
            first = False
    lines += ["", "Settings not listed fail exactly the reference's interfaces."]
    with open(os.path.join(out, "interfaces.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def window_report(rows, out):
    lines = ["# End criterion: the quiet window (errors against the window D/v)", "",
             "| case | window [D/v] | wall [s] | D_w | eta | e_k2 | W_k+ / W_k- | N_f |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in sorted(rows, key=lambda r: (r["case"], float(r["value"]))):
        lines.append("| %s | %s | %.1f | %.2g | %.2g | %.2g | %.2g | %.2g |" % (r["case"], r["value"], r["wall_s"], r["err_D_w"],
                                                                          r["err_eta"], r["err_e_k2"], r["err_W_k_plus"], r["err_N_f"]))
    with open(os.path.join(out, "window.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


def recommend(rows, out):
    """The cheapest setting within 1 % on D_w and η in every case (mean error over seeds), closure <= 1e-9, whose runs
    also fail the reference's interfaces to within 1 % of them (where the runs list them): a D_w within 1 % reached by
    failing some interfaces the reference does not and missing others is not the reference's fracture."""
    lines = ["# Recommended numerical settings", "",
             "Cheapest measured setting (knobs varied one at a time from the defaults) whose mean error over seeds",
             "against the reference is <= 1 % on D_w and on eta in every case, with energy closure <= 1e-9, and whose",
             "runs differ from the reference by at most 1 % of the interfaces it failed (failed in one and not in the",
             "other, mean over seeds): the same fracture, not compensating errors; total wall time over the cases.",
             "Errors on e_k2 and N_f are shown for information, and D_w's error in interfaces (worst case's mean over",
             "seeds).", "",
             "| knob | value | wall [s] (all cases) | worst D_w error | worst eta error | worst e_k2 error | worst N_f error | interfaces differing | ok |",
             "|---|---|---:|---:|---:|---:|---:|---:|---|"]
    cases = sorted({r["case"] for r in rows})
    settings = collections.OrderedDict()
    for r in rows:
        settings.setdefault((r["knob"], r["value"]), {})[r["case"]] = r
    table = []
    for (knob, value), by_case in settings.items():
        if len(by_case) < len(cases):
            continue
        worst = {q: max(by_case[c]["err_" + q] for c in cases) for q in QUANTITIES}
        differing = [by_case[c]["interfaces_differing"] for c in cases]  # NaN where a case's runs lack the lists
        worst["interfaces"] = float("nan") if any(math.isnan(d) for d in differing) else max(differing)
        fractions = [by_case[c]["interfaces_differing_fraction"] for c in cases]
        same_fracture = any(math.isnan(f) for f in fractions) or max(fractions) <= 0.01  # unknown for runs without the lists
        ok = (worst["D_w"] <= 0.01 and worst["eta"] <= 0.01 and max(by_case[c]["closure"] for c in cases) <= 1e-9
              and same_fracture)
        table.append((sum(by_case[c]["wall_s"] for c in cases), knob, value, worst, ok))
    table.sort(key=lambda t: t[0])
    for wall, knob, value, worst, ok in table:
        lines.append("| %s | %s | %.1f | %.2g | %.2g | %.2g | %.2g | %s | %s |"
                     % (knob, value, wall, worst["D_w"], worst["eta"], worst["e_k2"], worst["N_f"],
                        "-" if math.isnan(worst["interfaces"]) else "%.3g" % worst["interfaces"], "yes" if ok else ""))
    best = next((t for t in table if t[4]), None)
    lines += ["", "Recommended: %s" % ("%s = %s (%.1f s for all cases)" % (best[1], best[2], best[0]) if best
                                        else "none of the measured settings is within 1 % in every case")]
    with open(os.path.join(out, "recommendation.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


def dt_report(runs, out):
    rows = []
    for (case, seed, knob, value), r in sorted(runs.items()):
        if knob in ("dt", "default"):
            rows.append({"case": case, "seed": seed, "dt": r["dt"], "normalised_stress": r["normalised_stress"], "D_w": r["D_w"],
                         "eta": r["eta"], "e_k2": r["e_k2"], "N_f": r["N_f"], "wall_s": r["wall_time_s"], "steps": r["steps"]})
    write_csv(os.path.join(out, "dt.csv"), rows)
    if not rows:
        return
    fig, axes = plt.subplots(1, 5, figsize=(17, 3.6))
    for case in sorted({r["case"] for r in rows}):
        for ax, q in zip(axes, ("D_w", "eta", "e_k2", "N_f", "wall_s")):
            by = collections.defaultdict(list)
            for r in rows:
                if r["case"] == case:
                    by[r["dt"]].append(r)
            x = [np.mean([r["normalised_stress"] for r in g]) for _, g in sorted(by.items())]
            y = [np.mean([r[q] for r in g]) for _, g in sorted(by.items())]
            e = [np.std([r[q] for r in g]) for _, g in sorted(by.items())]
            ax.errorbar(x, y, yerr=e, marker="o", capsize=3, label=case)
            ax.set_xscale("log")
            ax.set_xlabel("C_n s^T δt / (m v)")
            ax.set_ylabel(q if q != "wall_s" else "wall time [s]")
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Time step = collision duration: outputs against the normalised stress (δt from 0.1× to 10× the default)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "dt_sensitivity.png"), dpi=110)
    plt.close(fig)


def main(argv):
    parser = argparse.ArgumentParser(prog="speed_vs_error.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="speed_vs_error", help="output folder (default %(default)s)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1], help="seeds (default 0 1)")
    parser.add_argument("--hard-cells", type=int, default=100, help="cells of the harder impact (default %(default)s)")
    parser.add_argument("--hard-velocity", type=float, default=10.0, help="speed of the harder impact (default %(default)s)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel runs (default: cores)")
    parser.add_argument("--report-only", action="store_true", help="only redo the plots and tables from DIR/runs.jsonl")
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.hard_cells < 1 or not args.hard_velocity > 0:
        parser.error("--jobs and --hard-cells must be >= 1, --hard-velocity > 0")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "runs.jsonl")
    results.drop_partial_line(path, "speed_vs_error")
    runs = results.read_runs(path, lambda r: tuple(r["tag"]), "speed_vs_error")
    todo = [(tag, options) for tag, options in plan(args) if tag not in runs]
    if not args.report_only:
        # seed by seed (a partial study is usable), the most expensive runs first (the cores stay busy)
        expensive = {("reference", "-"), ("tol", "1e-5"), ("dt", "0.1"), ("dt", "0.3"), ("window", "1"), ("max_sweeps", "1000")}
        todo.sort(key=lambda t: (t[0][1], (t[0][2], t[0][3]) not in expensive, t[0][0] != "hard"))
        sys.stderr.write("speed_vs_error: %d runs to do (%d done) on %d cores\n" % (len(todo), len(runs), args.jobs))
        t0 = time.perf_counter()
        for k, (tag, result) in enumerate(runner.parallel(todo, args.jobs), 1):
            if isinstance(result, RuntimeError):
                sys.stderr.write("speed_vs_error: %s failed: %s\n" % (tag, result))
                continue
            result.pop("history", None)
            result["tag"] = list(tag)
            results.append_run(path, result)
            runs[tag] = result
            sys.stderr.write("speed_vs_error: %d/%d %s: %.1f s (D_w %.4f), %.0f s elapsed\n"
                             % (k, len(todo), "/".join(map(str, tag)), result["wall_time_s"], result["D_w"], time.perf_counter() - t0))
    report(runs, args.out)
    print("speed_vs_error: report in %s" % args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
